// README.md against the code: the channels its output table lists are the schema's (which the commands are
// checked against in test_run_schema.cpp), and every command it shows exists with every option it shows.
#include <catch2/catch.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "ref/io/run_schema.h"
#include "tests/cli_test_support.h"

using namespace bdpm::test;
namespace schema = bdpm::run_schema;

namespace {

const std::string kReadme = std::string(BDPM_SOURCE_DIR) + "/README.md";

std::vector<std::string> linesOf(const std::string& text) {
    std::vector<std::string> lines;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
}

// The words in backticks of text, in order.
std::vector<std::string> backticked(const std::string& text) {
    std::vector<std::string> words;
    const std::regex quoted("`([^`]*)`");
    for (auto match = std::sregex_iterator(text.begin(), text.end(), quoted); match != std::sregex_iterator();
         ++match)
        words.push_back((*match)[1]);
    return words;
}

// The channels of the README's row for an EXR: the backticked words of its last cell; `variance_batch0` ..
// `variance_batchN` stands for the whole range.
std::set<std::string> readmeChannels(const std::string& row) {
    const std::string cell = row.substr(row.rfind('|', row.size() - 2));
    std::set<std::string> channels;
    int lastBatch = -1;
    for (const std::string& word : backticked(cell)) {
        if (word.rfind("variance_batch", 0) == 0) {
            lastBatch = std::max(lastBatch, std::stoi(word.substr(std::string("variance_batch").size())));
            continue;
        }
        if (word != "--time-pixels") channels.insert(word);
    }
    for (int batch = 0; batch <= lastBatch; ++batch) channels.insert(schema::channel::varianceBatch(batch));
    return channels;
}

std::set<std::string> asSet(const std::vector<std::string>& names) { return {names.begin(), names.end()}; }

}  // namespace

TEST_CASE("readme: the output table lists exactly the schema's channels of every EXR", "[readme]") {
    const std::vector<std::string> lines = linesOf(readText(kReadme));
    const std::vector<std::pair<std::string, std::vector<std::string>>> files = {
        {schema::file::kRenderExr, schema::renderChannels(true)},
        {schema::file::kReferenceExr, schema::referenceChannels()},
        {schema::file::kCoeffsExr, schema::coefficientChannels()},
        {schema::file::kPredictedExr, schema::predictedChannels()},
        {schema::file::kTimingExr, schema::timingChannels()},
        {schema::file::kOptimalExr, schema::optimalChannels()}};
    for (const auto& [name, declared] : files) {
        INFO("README row of " << name);
        const std::string start = "| `" + name + "` |";
        std::vector<std::string> rows;
        for (const std::string& line : lines)
            if (line.rfind(start, 0) == 0) rows.push_back(line);
        REQUIRE(rows.size() == 1);
        CHECK(readmeChannels(rows[0]) == asSet(declared));
    }
    // The batch count and block the README states in words are the schema's.
    const std::string batchRow = "block k / " + std::to_string(schema::kVarianceBatches) +
                                 " of iterations is dealt to the " +
                                 std::to_string(schema::kVarianceBatches) + " batches";
    CHECK(readText(kReadme).find(batchRow) != std::string::npos);
}

TEST_CASE("readme: every command shown runs with --help and knows every option shown", "[readme][cli]") {
    // A command's usage is the backticked text of a "- `bdpm COMMAND ...`" item, which may wrap over lines.
    const std::vector<std::string> lines = linesOf(readText(kReadme));
    std::vector<std::string> usages;
    for (size_t k = 0; k < lines.size(); ++k) {
        if (lines[k].rfind("- `bdpm ", 0) != 0) continue;
        std::string item = lines[k];
        for (size_t next = k + 1; next < lines.size() && lines[next].rfind("  ", 0) == 0; ++next)
            item += " " + lines[next];
        usages.push_back(backticked(item).at(0));
    }
    std::set<std::string> commands;
    TempFolder folder;
    for (const std::string& usage : usages) {
        std::istringstream words(usage);
        std::string program, command;
        words >> program >> command;
        commands.insert(command);
        INFO("README: " << usage);
        const RunResult help = runBdpm(command + " --help", folder);
        CHECK(help.status == 0);
        CHECK(help.err.empty());
        const std::regex option("--[a-z][a-z-]*");
        for (auto match = std::sregex_iterator(usage.begin(), usage.end(), option);
             match != std::sregex_iterator(); ++match) {
            const std::string name = match->str();
            if (name == "--help") continue;
            INFO("option " << name);
            CHECK(help.out.find("  " + name + " ") != std::string::npos);
        }
    }
    // Every command of `bdpm --help` is shown.
    const std::string overview = runBdpm("--help", folder).out;
    for (const char* command : {"render", "render-set", "reference", "estimate", "merge", "predict", "timing",
                                "optimize", "query"}) {
        INFO("command " << command);
        CHECK(commands.count(command) == 1);
        CHECK(overview.find(std::string("\n  ") + command + " ") != std::string::npos);
    }
}
