// The CI gate: the verifier's ci profile on the paper's Cornell box, end to end, passes every claim of the
// paper and its report opens, through scripts/run_experiment.sh as `make verify-ci` runs it (with its second
// look). Registered in CMakeLists.txt as its own serial CTest (it measures iteration times); `make
// verify-seeds` runs the same profile, one look per seed, on many seeds.
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdint>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "tests/cli_test_support.h"

namespace {

using bdpm::test::readText;

std::vector<uint8_t> decodeBase64(const std::string& text) {
    std::vector<uint8_t> bytes;
    uint32_t buffer = 0;
    int bits = 0;
    for (char c : text) {
        int value;
        if (c >= 'A' && c <= 'Z')
            value = c - 'A';
        else if (c >= 'a' && c <= 'z')
            value = c - 'a' + 26;
        else if (c >= '0' && c <= '9')
            value = c - '0' + 52;
        else if (c == '+')
            value = 62;
        else if (c == '/')
            value = 63;
        else
            break;  // '=' padding ends the data
        buffer = (buffer << 6) | static_cast<uint32_t>(value);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            bytes.push_back(static_cast<uint8_t>((buffer >> bits) & 0xff));
        }
    }
    return bytes;
}

uint32_t crc32(const uint8_t* data, size_t size) {
    uint32_t crc = 0xffffffffu;
    for (size_t k = 0; k < size; ++k) {
        crc ^= data[k];
        for (int bit = 0; bit < 8; ++bit) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
    }
    return ~crc;
}

uint32_t bigEndian(const uint8_t* p) {
    return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | uint32_t(p[3]);
}

// A PNG decodes structurally: the signature, an IHDR first, every chunk's CRC, and an IEND last.
bool pngIsWellFormed(const std::vector<uint8_t>& png) {
    static const uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (png.size() < 8 || !std::equal(kSignature, kSignature + 8, png.begin())) return false;
    size_t at = 8;
    std::string first, last;
    while (at + 12 <= png.size()) {
        const uint32_t length = bigEndian(&png[at]);
        if (at + 12 + length > png.size()) return false;
        const std::string type(png.begin() + at + 4, png.begin() + at + 8);
        if (crc32(&png[at + 4], length + 4) != bigEndian(&png[at + 8 + length])) return false;
        if (first.empty()) first = type;
        last = type;
        at += 12 + length;
    }
    return at == png.size() && first == "IHDR" && last == "IEND";
}

// Each FAIL or UNDECIDED line of `check`'s output with the four lines that follow it (statistic, band, power,
// and why).
std::string verdictsNotPassing(const std::string& log) {
    std::istringstream lines(log);
    std::string line, found;
    int following = 0;
    while (std::getline(lines, line)) {
        if (line.rfind("FAIL  ", 0) == 0 || line.rfind("UNDECIDED  ", 0) == 0) following = 5;
        if (following > 0) {
            found += line + "\n";
            --following;
        }
    }
    return found.empty() ? "none\n" : found;
}

}  // namespace

TEST_CASE("verify: the ci profile passes or skips every claim, and its report opens", "[verify][ci]") {
    const std::string out = std::string(BDPM_BINARY_DIR) + "/verify_ci_profile";
    const std::string source = BDPM_SOURCE_DIR;
    const std::string command = "bash '" + source + "/scripts/run_experiment.sh' '" +
                                std::string(BDPM_BINARY_DIR) + "' '" + source +
                                "/scenes/cornell_paper.scene' '" + out + "' ci > '" + out + ".log' 2>&1";
    const int status = std::system(command.c_str());
    const std::string whole = readText(out + ".log");
    // The verdicts that count are the last look's: the second look's, pooled, when there was one.
    const size_t second = whole.find("== second look");
    const std::string log = second == std::string::npos ? whole : whole.substr(second);
    // The verdicts that are not PASS or SKIP first, with their statistic and band lines: a CI log that keeps
    // only the head and tail of a long message still names them.
    INFO("not PASS or SKIP:\n" << verdictsNotPassing(log));
    INFO(whole);
    REQUIRE(WIFEXITED(status));
    // 0: every claim PASS or SKIP; 1: a claim FAILs and 3: one is UNDECIDED (its lines in the log say which
    // and why); 2: an output of bdpm missing, malformed or not what its role says; 4: a verifier bug.
    CHECK(WEXITSTATUS(status) == 0);
    int verdicts = 0;
    for (const char* verdict : {"PASS  ", "FAIL  ", "UNDECIDED  ", "SKIP  "})
        for (size_t at = log.find(verdict); at != std::string::npos; at = log.find(verdict, at + 1))
            ++verdicts;
    CHECK(verdicts == 20);  // 19 sub-claims for the one radius, and claim 6 (SKIP)
    if (second != std::string::npos) {
        INFO("the second look pooled seed 2 into the verdicts and the report");
        CHECK(log.find("2 runs pooled") != std::string::npos);
        CHECK(readText(out + "/report.html").find("runs of seed 2") != std::string::npos);
    }

    // The report names every claim and every embedded image decodes.
    const std::string html = readText(out + "/report.html");
    REQUIRE(!html.empty());
    for (const char* claim : {"1a ", "1b ", "1c ", "1d ", "2a ", "2b ", "2c ", "3 ",  "4a ", "4b ",
                              "5a ", "5b ", "5c ", "6 ",  "7 ",  "8a ", "8b ", "9a ", "9b ", "9c "}) {
        INFO(claim);
        CHECK(html.find(std::string("<td>") + claim) != std::string::npos);
    }
    const std::string marker = "data:image/png;base64,";
    int images = 0;
    for (size_t at = html.find(marker); at != std::string::npos; at = html.find(marker, at + 1)) {
        const size_t begin = at + marker.size();
        const std::vector<uint8_t> png = decodeBase64(html.substr(begin, html.find('"', begin) - begin));
        INFO("image " << images);
        CHECK(pngIsWellFormed(png));
        ++images;
    }
    CHECK(images >= 10);
}
