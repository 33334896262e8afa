// Faults: an estimate killed at random moments and resumed each time ends with the coefficients of one
// uninterrupted run, bit for bit, and never loses more than the iteration under way; the checkpoint
// schedule's parser.
#include <catch2/catch.hpp>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "ref/core/error.h"
#include "ref/io/exr_io.h"
#include "ref/io/json.h"
#include "ref/io/run_schema.h"
#include "ref/render/render_loop.h"
#include "ref/statistics/variance_decomposition.h"
#include "tests/child_process.h"
#include "tests/cli_test_support.h"

namespace {

using namespace bdpm;
using namespace bdpm::test;

// The largest iteration number (counted from 1) the in-iteration progress printed: that iteration was under
// way, so the one before it had finished, and with --checkpoint-every 1 its checkpoint was written before the
// next began (the estimate saves between iterations).
long long lastIterationPrinted(const std::string& err) {
    long long last = 0;
    const std::string mark = "estimate: iteration ";
    for (size_t at = err.find(mark); at != std::string::npos; at = err.find(mark, at + 1))
        last = std::max(last, std::stoll(err.substr(at + mark.size())));
    return last;
}

}  // namespace

TEST_CASE("checkpoints: K iterations, N seconds or only at the end, and bad text named", "[faults]") {
    const CheckpointSchedule every3 = CheckpointSchedule::parse("3", "--checkpoint-every");
    CHECK(every3.iterations == 3);
    CHECK(!every3.due(2, 1e9));
    CHECK(every3.due(3, 0));
    const CheckpointSchedule timed = CheckpointSchedule::parse("2.5s", "--checkpoint-every");
    CHECK(timed.iterations == 0);
    CHECK(timed.seconds == 2.5);
    CHECK(!timed.due(1000, 2.4));
    CHECK(timed.due(1, 2.5));
    const CheckpointSchedule never = CheckpointSchedule::parse("0", "--checkpoint-every");
    CHECK(!never.due(1 << 30, 1e9));
    for (const char* bad : {"", "s", "-1", "2.5", "x", "3 s", "1e10", "nans", "-2s"}) {
        INFO("'" << bad << "'");
        try {
            CheckpointSchedule::parse(bad, "--checkpoint-every");
            FAIL("accepted");
        } catch (const InputError& error) {
            CHECK(std::string(error.what()).find("--checkpoint-every '" + std::string(bad) + "'") !=
                  std::string::npos);
        }
    }
}

TEST_CASE("faults: an estimate killed at random moments and resumed equals one uninterrupted run",
          "[faults][cli]") {
    TempFolder folder;
    // 40 iterations of about 0.1 s each on 2 threads: a run of about 4 s.
    std::vector<std::string> estimate = {kBinary, "estimate", cornellOfSide(folder, 48)};
    std::istringstream options(
        "--iterations 40 --light-paths 20000 --camera-paths 40 --threads 2 --seed 7 "
        "--progress-after 0 --checkpoint-every 1");
    for (std::string word; options >> word;) estimate.push_back(word);
    const auto with = [&](std::vector<std::string> argv, const std::string& out, bool resume) {
        argv.insert(argv.begin() + 3, {"--out", out});
        if (resume) argv.push_back("--resume");
        return argv;
    };
    const std::string killed = folder.file("killed"), whole = folder.file("whole");

    // The uninterrupted run first: the reference, and its wall time sets the moments of the kills.
    ChildProcess uninterrupted(with(estimate, whole, false));
    REQUIRE(uninterrupted.wait().status == 0);
    const double wholeSeconds = uninterrupted.elapsed();

    // Kill at random moments, 2-12 % of the whole run after each start (about 14 kills on any machine, slow
    // or sanitized; a fixed seed: the moments, not where they fall, are reproducible), until a resumed run
    // finishes. Each attempt resumes what the last one saved.
    std::mt19937 random(20261215);
    std::uniform_real_distribution<double> delay(0.02 * wholeSeconds, 0.12 * wholeSeconds);
    int kills = 0, attempts = 0;
    long long saved = 0;
    bool finished = false;
    while (!finished) {
        REQUIRE(attempts < 200);  // an attempt saves 7 % of the run on average: far fewer are needed
        ++attempts;
        ChildProcess run(with(estimate, killed, attempts > 1));
        const double moment = delay(random);
        while (run.elapsed() < moment && run.readSome(moment - run.elapsed())) {
        }
        run.kill(SIGKILL);
        const ChildProcess::Exit exit = run.wait();
        if (exit.exited) {
            INFO("stderr: " << run.err());
            REQUIRE(exit.status == 0);
            finished = true;
            break;
        }
        REQUIRE(exit.signal == SIGKILL);
        ++kills;
        // What the killed run left is whole: a state that loads, a summary that parses, an image that reads,
        // the summary at least as new as the state.
        if (!std::ifstream(killed + "/" + run_schema::file::kCoeffsState).good())
            continue;  // killed at start
        const VarianceAccumulator state =
            VarianceAccumulator::load(killed + "/" + run_schema::file::kCoeffsState);
        const Json summary = readJsonFile(killed + "/" + run_schema::file::kCoeffsJson);
        CHECK_NOTHROW(readExr(killed + "/" + run_schema::file::kCoeffsExr));
        CHECK(summary.at(run_schema::key::kIterationsDone).integer() >= state.iterationCount());
        // Never behind what it had saved before, and at most the iteration under way lost.
        INFO("attempt " << attempts << " killed after " << moment << " s; stderr: " << run.err());
        CHECK(state.iterationCount() >= saved);
        CHECK(state.iterationCount() >= lastIterationPrinted(run.err()) - 1);
        saved = state.iterationCount();
    }
    INFO(kills << " kills in " << attempts << " attempts");
    CHECK(kills >= 5);

    const ExrImage resumed = readExr(killed + "/" + run_schema::file::kCoeffsExr);
    const ExrImage reference = readExr(whole + "/" + run_schema::file::kCoeffsExr);
    for (const char* channel : {"V", "B", "C", "A_exact", "mean", "variance"}) {
        INFO(channel);
        CHECK(resumed.channels.at(channel) == reference.channels.at(channel));
    }
    const Json summary = readJsonFile(killed + "/" + run_schema::file::kCoeffsJson);
    CHECK(summary.at(run_schema::key::kIterationsDone).integer() == 40);
    CHECK(summary.at(run_schema::key::kIterationRecords).size() == 40);
}
