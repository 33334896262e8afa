// End-to-end tests of the `bdpm` command: every bad input gives one "bdpm: " line naming the file, the line
// and the value, exit status 2 and no output file; good runs write complete outputs; Ctrl-C ends cleanly.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "ref/io/exr_io.h"
#include "ref/io/json.h"
#include "tests/cli_test_support.h"

namespace {

namespace fs = std::filesystem;
using namespace bdpm::test;

// Names in dir that a run may leave behind: outputs, their temporaries and the write probe.
std::vector<std::string> entriesOf(const std::string& dir) {
    std::vector<std::string> names;
    std::error_code error;
    if (!fs::is_directory(dir, error)) return names;
    for (const fs::directory_entry& entry : fs::directory_iterator(dir))
        names.push_back(entry.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}

bool isLeftover(const std::string& name) {
    return name.find(".tmp-") != std::string::npos || name.find(".bdpm-write-probe") != std::string::npos;
}

// The contract for a bad input: status 2, exactly one stderr line "bdpm: PREFIX..." containing every
// fragment, nothing on stdout, and outDir absent or empty (no output, no half-written temporary).
void requireInputError(const RunResult& run, const std::string& prefix,
                       const std::vector<std::string>& fragments, const std::string& outDir) {
    INFO("stderr: " << run.err);
    CHECK(run.status == 2);
    CHECK(run.out.empty());
    CHECK(std::count(run.err.begin(), run.err.end(), '\n') == 1);
    CHECK(!run.err.empty());
    CHECK(run.err.back() == '\n');
    CHECK(run.err.rfind("bdpm: " + prefix, 0) == 0);
    for (const std::string& fragment : fragments) {
        INFO("fragment: " << fragment);
        CHECK(run.err.find(fragment) != std::string::npos);
    }
    const std::vector<std::string> left = entriesOf(outDir);
    INFO("left in " << outDir << ": " << left.size() << " entries");
    CHECK(left.empty());
}

// A small valid scene (16 x 12); the bad-scene cases change or drop one numbered line of it.
std::vector<std::string> baseSceneLines() {
    return {
        "object room albedo 0.5",                   // line 1
        "quad 0 0 0   0 0 5   4 0 5   4 0 0",       // line 2
        "quad 0 3 0   4 3 0   4 3 5   0 3 5",       // line 3
        "object block albedo 0.5",                  // line 4
        "box 2 0.5 3   1 1 1",                      // line 5
        "light 2 2.8 2.5   100",                    // line 6
        "camera 2 1.5 0.2   2 1.2 5   0 1 0   70",  // line 7
        "resolution 16 12",                         // line 8
    };
}

constexpr int kBaseWidth = 16, kBaseHeight = 12;

std::string writeScene(const TempFolder& folder, const std::vector<std::string>& lines) {
    std::string text;
    for (const std::string& line : lines) text += line + "\n";
    const std::string path = folder.file("case.scene");
    writeText(path, text);
    return path;
}

// A one-channel N_C_real map (what --camera-map reads by default) with every pixel 1 except `pixel`, which
// gets `value`.
std::string writeCameraMap(const TempFolder& folder, int width, int height, int pixel, float value) {
    bdpm::ExrImage image;
    image.width = width;
    image.height = height;
    image.channels["N_C_real"].assign(static_cast<size_t>(width) * height, 1.0f);
    if (pixel >= 0) image.channels["N_C_real"][pixel] = value;
    const std::string path = folder.file("map.exr");
    bdpm::writeExr(path, image);
    return path;
}

// Checks an EXR has the named channels, all of the scene's size.
void requireChannels(const bdpm::ExrImage& image, int width, int height,
                     const std::vector<std::string>& names) {
    CHECK(image.width == width);
    CHECK(image.height == height);
    for (const std::string& name : names) {
        INFO("channel " << name);
        REQUIRE(image.has(name));
        CHECK(image.channels.at(name).size() == static_cast<size_t>(width) * height);
    }
}

bool allFinite(const std::vector<float>& values) {
    return std::all_of(values.begin(), values.end(), [](float v) { return std::isfinite(v); });
}

void requireNoLeftovers(const std::string& dir) {
    for (const std::string& name : entriesOf(dir)) {
        INFO("left in " << dir << ": " << name);
        CHECK(!isLeftover(name));
    }
}

// Every iteration record carries the paper's time terms.
void requireIterationRecords(const bdpm::Json& summary, size_t count) {
    const std::vector<bdpm::Json>& records = summary.at("iterations").items();
    REQUIRE(records.size() == count);
    for (const bdpm::Json& record : records)
        for (const char* key : {"T_L", "T_C", "T_M", "wall"}) {
            INFO("record key " << key);
            REQUIRE(record.contains(key));
            CHECK(record.at(key).number() >= 0);
        }
}

}  // namespace

TEST_CASE("cli: a malformed scene names the file, the line and the value", "[cli]") {
    TempFolder folder;
    const std::string outDir = folder.file("out");
    struct Case {
        const char* what;
        int line;  // 1-based line of baseSceneLines() to replace
        const char* replacement;
        const char* value;
    };
    const Case cases[] = {
        {"unknown keyword", 3, "qaud 0 3 0   4 3 0   4 3 5   0 3 5", "'qaud'"},
        {"malformed number", 6, "light 2 2.8 2.5   1,5", "'1,5'"},
        {"NaN light power", 6, "light 2 2.8 2.5   nan", "'nan'"},
        {"negative box size", 5, "box 2 0.5 3   1 -1 1", "'-1'"},
    };
    for (const Case& c : cases) {
        SECTION(c.what) {
            std::vector<std::string> lines = baseSceneLines();
            lines[c.line - 1] = c.replacement;
            const std::string scene = writeScene(folder, lines);
            const RunResult run = runBdpm("render " + scene + " --out " + outDir + " --threads 1", folder);
            requireInputError(run, scene + ":" + std::to_string(c.line) + ": ", {c.value}, outDir);
        }
    }
}

TEST_CASE("cli: a scene without a light or a camera is a whole-file error", "[cli]") {
    TempFolder folder;
    const std::string outDir = folder.file("out");
    // No line can be blamed for a missing statement, so the message is "FILE: no light" (scenes/README.md).
    SECTION("missing light") {
        std::vector<std::string> lines = baseSceneLines();
        lines.erase(lines.begin() + 5);
        const std::string scene = writeScene(folder, lines);
        requireInputError(runBdpm("render " + scene + " --out " + outDir, folder), scene + ": no light", {},
                          outDir);
    }
    SECTION("missing camera") {
        std::vector<std::string> lines = baseSceneLines();
        lines.erase(lines.begin() + 6);
        const std::string scene = writeScene(folder, lines);
        requireInputError(runBdpm("render " + scene + " --out " + outDir, folder), scene + ": no camera", {},
                          outDir);
    }
    SECTION("missing scene file") {
        const std::string scene = folder.file("absent.scene");
        requireInputError(runBdpm("render " + scene + " --out " + outDir, folder), scene + ": cannot open",
                          {}, outDir);
    }
}

TEST_CASE("cli: zero rays, zero iterations and a bad radius are rejected with the option and value",
          "[cli]") {
    TempFolder folder;
    const std::string outDir = folder.file("out");
    const std::string scene = writeScene(folder, baseSceneLines());
    struct Case {
        const char* option;
        const char* value;
    };
    // --camera-paths is an integer >= 1: a uniform zero would trace no camera path at all; zeros are
    // meaningful only per pixel in a --camera-map (with fractional or stochastic rounding).
    const Case cases[] = {{"--light-paths", "0"},  {"--iterations", "0"}, {"--camera-paths", "0"},
                          {"--radius", "0"},       {"--radius", "-1"},    {"--radius", "nan"},
                          {"--light-paths", "-5"}, {"--iterations", "2x"}};
    for (const Case& c : cases) {
        SECTION(std::string(c.option) + " " + c.value) {
            const RunResult run = runBdpm(
                "render " + scene + " --out " + outDir + " --threads 1 " + c.option + " " + c.value, folder);
            requireInputError(run, "command line: ", {c.option, quoted(c.value)}, outDir);
        }
    }
}

TEST_CASE("cli: an N_C map of the wrong size or with a negative or NaN value is rejected", "[cli]") {
    TempFolder folder;
    const std::string outDir = folder.file("out");
    const std::string scene = writeScene(folder, baseSceneLines());
    SECTION("wrong size") {
        const std::string map = writeCameraMap(folder, kBaseWidth - 1, kBaseHeight, -1, 0);
        const RunResult run =
            runBdpm("render " + scene + " --out " + outDir + " --camera-map " + map, folder);
        requireInputError(run, map + ": ", {"15x12", "16x12"}, outDir);
    }
    SECTION("negative value") {
        const std::string map = writeCameraMap(folder, kBaseWidth, kBaseHeight, 2 * kBaseWidth + 3, -1.0f);
        const RunResult run =
            runBdpm("render " + scene + " --out " + outDir + " --camera-map " + map, folder);
        requireInputError(run, map + ": ", {"(3, 2)", "-1"}, outDir);
    }
    SECTION("NaN value") {
        const std::string map =
            writeCameraMap(folder, kBaseWidth, kBaseHeight, 5, std::numeric_limits<float>::quiet_NaN());
        const RunResult run =
            runBdpm("render " + scene + " --out " + outDir + " --camera-map " + map, folder);
        requireInputError(run, map + ": ", {"(5, 0)", "nan"}, outDir);
    }
}

TEST_CASE("cli: an unwritable output folder is rejected before rendering", "[cli]") {
    TempFolder folder;
    const std::string scene = writeScene(folder, baseSceneLines());
    // Permission bits do not stop root, so the folder is made impossible: its parent is a regular file.
    const std::string blocker = folder.file("blocker");
    writeText(blocker, "not a folder\n");
    const std::string outDir = blocker + "/out";
    const RunResult run = runBdpm("render " + scene + " --out " + outDir + " --threads 1", folder);
    requireInputError(run, outDir + ": ", {}, outDir);
    CHECK(fs::is_regular_file(blocker));
    CHECK(readText(blocker) == "not a folder\n");
    requireNoLeftovers(folder.file(""));
}

TEST_CASE("cli: unknown options and commands are one-line errors", "[cli]") {
    TempFolder folder;
    const std::string outDir = folder.file("out");
    const std::string scene = writeScene(folder, baseSceneLines());
    SECTION("unknown option") {
        const RunResult run = runBdpm("render " + scene + " --out " + outDir + " --bogus 3", folder);
        requireInputError(run, "command line: ", {"'--bogus'"}, outDir);
    }
    SECTION("option without its value") {
        const RunResult run = runBdpm("render " + scene + " --out " + outDir + " --radius", folder);
        requireInputError(run, "command line: ", {"'--radius'"}, outDir);
    }
    SECTION("unknown command") {
        const RunResult run = runBdpm("frobnicate " + scene + " --out " + outDir, folder);
        requireInputError(run, "", {"'frobnicate'"}, outDir);
    }
}

TEST_CASE("cli: --help lists every command and every option with its default", "[cli]") {
    TempFolder folder;
    SECTION("bdpm --help") {
        const RunResult run = runBdpm("--help", folder);
        CHECK(run.status == 0);
        CHECK(run.err.empty());
        for (const char* command :
             {"render", "reference", "estimate", "merge", "predict", "timing", "optimize"}) {
            INFO("command " << command);
            CHECK(run.out.find(std::string("\n  ") + command + " ") != std::string::npos);
        }
    }
    // Option name -> default as documented in ref/cli/render_command.cpp ("" = required or no default).
    const auto requireOptions = [](const std::string& help,
                                   const std::vector<std::pair<std::string, std::string>>& options) {
        for (const auto& [name, defaultValue] : options) {
            INFO("option --" << name);
            const size_t start = help.find("\n  --" + name + " ");
            REQUIRE(start != std::string::npos);
            const std::string line = help.substr(start + 1, help.find('\n', start + 1) - start - 1);
            INFO("line: " << line);
            if (defaultValue.empty())
                CHECK(line.find("(default:") == std::string::npos);
            else
                CHECK(line.find("(default: " + defaultValue + ")") != std::string::npos);
        }
    };
    SECTION("bdpm render --help") {
        const RunResult run = runBdpm("render --help", folder);
        CHECK(run.status == 0);
        CHECK(run.err.empty());
        requireOptions(run.out, {{"out", ""},
                                 {"iterations", "16"},
                                 {"light-paths", "10000"},
                                 {"camera-paths", "4"},
                                 {"camera-map", ""},
                                 {"radius", "0.0083"},
                                 {"camera-map-channel", "N_C_real"},
                                 {"bdd", "1"},
                                 {"direct", "shadow"},
                                 {"seed", "1"},
                                 {"threads", "0"},
                                 {"rounding", "paper"},
                                 {"time-pixels", ""}});
    }
    SECTION("bdpm reference --help") {
        const RunResult run = runBdpm("reference --help", folder);
        CHECK(run.status == 0);
        CHECK(run.err.empty());
        requireOptions(run.out, {{"out", ""}, {"samples", "256"}, {"seed", "1"}, {"threads", "0"}});
    }
}

TEST_CASE("cli: a tiny render writes render.exr, render.png and render.json", "[cli]") {
    TempFolder folder;
    const std::string outDir = folder.file("out");
    const RunResult run = runBdpm("render " + kCornell + " --out " + outDir +
                                      " --iterations 1 --light-paths 200 --camera-paths 1 --threads 1",
                                  folder);
    INFO("stderr: " << run.err);
    REQUIRE(run.status == 0);

    const bdpm::ExrImage image = bdpm::readExr(outDir + "/render.exr");
    requireChannels(image, 256, 256, {"mean", "variance", "mean_stderr", "N_C", "iterations", "object_id"});
    CHECK(allFinite(image.channels.at("mean")));
    // One iteration of one camera path per pixel: every pixel has N_C = 1 and one counted iteration.
    for (const char* name : {"N_C", "iterations"}) {
        const std::vector<float>& values = image.channels.at(name);
        INFO("channel " << name);
        CHECK(std::all_of(values.begin(), values.end(), [](float v) { return v == 1.0f; }));
    }
    CHECK(fs::file_size(outDir + "/render.png") > 0);

    const bdpm::Json summary = bdpm::readJsonFile(outDir + "/render.json");
    CHECK(summary.at("command").string() == "render");
    CHECK(summary.at("iterations_done").number() == 1);
    CHECK(summary.at("interrupted").boolean() == false);
    requireIterationRecords(summary, 1);
    requireNoLeftovers(outDir);
}

TEST_CASE("cli: a one-sample reference writes reference.exr, reference.png and reference.json", "[cli]") {
    TempFolder folder;
    const std::string outDir = folder.file("out");
    const RunResult run =
        runBdpm("reference " + kCornell + " --out " + outDir + " --samples 1 --threads 1", folder);
    INFO("stderr: " << run.err);
    REQUIRE(run.status == 0);

    const bdpm::ExrImage image = bdpm::readExr(outDir + "/reference.exr");
    requireChannels(image, 256, 256, {"mean", "variance", "mean_stderr", "samples", "object_id"});
    CHECK(allFinite(image.channels.at("mean")));
    const std::vector<float>& samples = image.channels.at("samples");
    CHECK(std::all_of(samples.begin(), samples.end(), [](float v) { return v == 1.0f; }));
    CHECK(fs::file_size(outDir + "/reference.png") > 0);

    const bdpm::Json summary = bdpm::readJsonFile(outDir + "/reference.json");
    CHECK(summary.at("command").string() == "reference");
    CHECK(summary.at("samples_done").number() == 1);
    CHECK(summary.at("interrupted").boolean() == false);
    requireNoLeftovers(outDir);
}

TEST_CASE("cli: SIGINT during a long render writes complete outputs and exits with 130", "[cli]") {
    TempFolder folder;
    const std::string outDir = folder.file("out");
    const std::string errPath = folder.file("stderr.txt");
    // clang-format off
    const std::vector<std::string> words = {kBinary, "render", kCornell, "--out", outDir,
                                            "--iterations", "100000", "--light-paths", "200",
                                            "--camera-paths", "1", "--threads", "1"};
    // clang-format on
    std::vector<char*> argv;
    for (const std::string& word : words) argv.push_back(const_cast<char*>(word.c_str()));
    argv.push_back(nullptr);

    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) {
        const int errFd = ::open(errPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        const int nullFd = ::open("/dev/null", O_WRONLY);
        ::dup2(errFd, 2);
        ::dup2(nullFd, 1);
        ::execv(kBinary.c_str(), argv.data());
        ::_exit(127);
    }

    // Wait at least 1.5 s and until the first progress line: by then the handler is installed and at least
    // one iteration is done (progress prints after >= 1 s of iterations). 30 s bounds a stalled machine.
    using Clock = std::chrono::steady_clock;
    const Clock::time_point start = Clock::now();
    const auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
    bool running = true;
    while (elapsed() < 30) {
        if (elapsed() >= 1.5 && readText(errPath).find(" iterations, ") != std::string::npos) break;
        int wait = 0;
        if (::waitpid(child, &wait, WNOHANG) == child) {
            running = false;
            break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    INFO("stderr: " << readText(errPath));
    REQUIRE(running);
    CHECK(!fs::exists(outDir + "/render.json"));
    REQUIRE(::kill(child, SIGINT) == 0);

    // The render ends its current iteration, writes its outputs and exits.
    int wait = 0;
    pid_t done = 0;
    for (int k = 0; k < 600 && done == 0; ++k) {
        done = ::waitpid(child, &wait, WNOHANG);
        if (done == 0) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (done == 0) {
        ::kill(child, SIGKILL);
        ::waitpid(child, &wait, 0);
        FAIL("bdpm did not exit within 30 s of SIGINT");
    }
    INFO("stderr after exit: " << readText(errPath));
    REQUIRE(WIFEXITED(wait));
    CHECK(WEXITSTATUS(wait) == 130);

    const bdpm::Json summary = bdpm::readJsonFile(outDir + "/render.json");
    CHECK(summary.at("interrupted").boolean() == true);
    const double iterationsDone = summary.at("iterations_done").number();
    CHECK(iterationsDone >= 1);
    CHECK(iterationsDone < 100000);
    requireIterationRecords(summary, static_cast<size_t>(iterationsDone));
    const bdpm::ExrImage image = bdpm::readExr(outDir + "/render.exr");
    requireChannels(image, 256, 256, {"mean", "variance", "mean_stderr", "N_C", "iterations", "object_id"});
    CHECK(allFinite(image.channels.at("mean")));
    const std::vector<float>& counted = image.channels.at("iterations");
    CHECK(std::all_of(counted.begin(), counted.end(),
                      [&](float v) { return v == static_cast<float>(iterationsDone); }));
    CHECK(fs::file_size(outDir + "/render.png") > 0);
    requireNoLeftovers(outDir);
}

TEST_CASE("cli: estimate --resume continues the same random numbers and merge adds estimates",
          "[cli][pipeline]") {
    TempFolder folder;
    const std::string scene = smallCornell(folder);
    const std::string common = " --light-paths 500 --camera-paths 3 --radius 0.03 --threads 2";
    // Two iterations, then resumed up to four, equal four at once bit for bit: iteration k always has its own
    // numbers.
    requireSuccess(
        runBdpm("estimate " + scene + " --out " + folder.file("split") + " --iterations 2" + common, folder));
    requireSuccess(
        runBdpm("estimate " + scene + " --out " + folder.file("split") + " --iterations 4 --resume" + common,
                folder));
    requireSuccess(
        runBdpm("estimate " + scene + " --out " + folder.file("whole") + " --iterations 4" + common, folder));
    const bdpm::ExrImage split = bdpm::readExr(folder.file("split/coeffs.exr"));
    const bdpm::ExrImage whole = bdpm::readExr(folder.file("whole/coeffs.exr"));
    for (const char* channel : {"V", "B", "C", "A_exact", "mean", "variance"})
        CHECK(split.channels.at(channel) == whole.channels.at(channel));
    CHECK(bdpm::readJsonFile(folder.file("split/coeffs.json")).at("iterations").size() == 4);

    // A resume with other parameters is refused.
    const RunResult mismatch =
        runBdpm("estimate " + scene + " --out " + folder.file("split") +
                    " --iterations 1 --resume --light-paths 600 --camera-paths 3 --radius 0.03",
                folder);
    CHECK(mismatch.status == 2);
    CHECK(mismatch.err.find("light_paths") != std::string::npos);

    // Merging seeds 1 and 2 gives 8 iterations whose mean is the average of the two means (equal counts).
    requireSuccess(
        runBdpm("estimate " + scene + " --out " + folder.file("seed2") + " --iterations 4 --seed 2" + common,
                folder));
    requireSuccess(runBdpm(
        "merge " + folder.file("whole") + " " + folder.file("seed2") + " --out " + folder.file("merged"),
        folder));
    const bdpm::Json merged = bdpm::readJsonFile(folder.file("merged/coeffs.json"));
    CHECK(merged.at("iterations_done").number() == 8);
    const bdpm::ExrImage seed2 = bdpm::readExr(folder.file("seed2/coeffs.exr"));
    const bdpm::ExrImage both = bdpm::readExr(folder.file("merged/coeffs.exr"));
    for (size_t p = 0; p < both.channels.at("V").size(); ++p) {
        const double expected = 0.5 * (double(whole.channels.at("V")[p]) + double(seed2.channels.at("V")[p]));
        // Float channels: 2^-23 relative rounding of each input and of the output.
        REQUIRE(both.channels.at("V")[p] == Approx(expected).epsilon(1e-6).margin(1e-30));
    }
    // Merging an estimate with itself would count the same random numbers twice.
    const RunResult twice = runBdpm(
        "merge " + folder.file("whole") + " " + folder.file("whole") + " --out " + folder.file("twice"),
        folder);
    CHECK(twice.status == 2);
    CHECK(twice.err.find("already merged") != std::string::npos);
}

TEST_CASE("cli: estimate -> timing -> optimize -> render -> predict runs end to end", "[cli][pipeline]") {
    TempFolder folder;
    const std::string scene = smallCornell(folder);
    const std::string common = " --radius 0.03 --bdd 1 --threads 2";
    requireSuccess(runBdpm("estimate " + scene + " --out " + folder.file("e") +
                               " --iterations 8 --light-paths 1000 --camera-paths 4" + common,
                           folder));
    requireSuccess(runBdpm("timing " + scene + " --coeffs " + folder.file("e/coeffs.exr") + " --out " +
                               folder.file("t") + " --iterations 2 --light-paths 1000" + common,
                           folder));
    const bdpm::Json timing = bdpm::readJsonFile(folder.file("t/timing.json"));
    for (const char* key : {"t_L", "hat_A_tC", "hat_B_tC"}) {
        INFO(key);
        CHECK(timing.at(key).number() > 0);
    }
    // The per-pair merge sums are slopes in N_L: at 24x24 pixels the per-query cost dominates, and noise may
    // make a slope come out at its floor of 0 (splitQueryCost), never below.
    for (const char* key : {"hat_A_tM", "hat_B_tM"}) {
        INFO(key);
        CHECK(timing.at(key).number() >= 0);
        CHECK(timing.at("paper_single_level").at(key).number() > 0);
    }
    CHECK(bdpm::readExr(folder.file("t/timing.exr")).has("t_C"));
    const RunResult optimise =
        runBdpm("optimize --coeffs " + folder.file("e/coeffs.exr") + " --timing " +
                    folder.file("t/timing.json") + " --eps 0.1 --out " + folder.file("o"),
                folder);
    requireSuccess(optimise);
    CHECK(optimise.out.find("optimal rays: N_L = ") != std::string::npos);
    const bdpm::Json optimal = bdpm::readJsonFile(folder.file("o/optimal.json"));
    const double nC = optimal.at("n_C").number();
    CHECK(nC >= 5);
    CHECK(nC <= 50);
    // The real map (5) has mean n_C.
    const bdpm::ExrImage map = bdpm::readExr(folder.file("o/optimal.exr"));
    double sum = 0;
    for (float rays : map.channels.at("N_C_real")) sum += rays;
    CHECK(sum / map.channels.at("N_C_real").size() == Approx(nC).epsilon(1e-5));
    const std::string lightPaths = std::to_string(static_cast<long long>(optimal.at("light_paths").number()));
    requireSuccess(runBdpm("render " + scene + " --out " + folder.file("r") + " --camera-map " +
                               folder.file("o/optimal.exr") + " --light-paths " + lightPaths +
                               " --iterations 2" + common,
                           folder));
    // With the paper's rounding the used rays are max(1, round(N_C_real)).
    const bdpm::ExrImage render = bdpm::readExr(folder.file("r/render.exr"));
    CHECK(render.channels.at("N_C") == map.channels.at("N_C_paper"));
    requireSuccess(runBdpm("predict --coeffs " + folder.file("e/coeffs.exr") + " --out " + folder.file("p") +
                               " --light-paths " + lightPaths + " --camera-map " +
                               folder.file("r/render.exr"),
                           folder));
    const bdpm::ExrImage predicted = bdpm::readExr(folder.file("p/predicted.exr"));
    for (const char* channel : {"D", "D_paper", "D_paper_exactA", "D_4"}) CHECK(predicted.has(channel));
    // (D') with A = V - B - C is (D) exactly.
    for (size_t p = 0; p < predicted.channels.at("D").size(); ++p)
        REQUIRE(predicted.channels.at("D_paper_exactA")[p] ==
                Approx(predicted.channels.at("D")[p]).epsilon(1e-5).margin(1e-30));
}

TEST_CASE("cli: query prints one value of a summary, as the scripts read it", "[cli]") {
    TempFolder folder;
    const std::string summary = folder.file("s.json");
    writeText(summary,
              R"({"light_paths": 9007199254740993, "n_C": 5.5, "name": "box", "list": [1, {"a": true}]})");
    const RunResult integer = runBdpm("query " + summary + " light_paths", folder);
    CHECK(integer.status == 0);
    CHECK(integer.out == "9007199254740993\n");  // exact: the scripts pass it on as --light-paths
    CHECK(runBdpm("query " + summary + " name", folder).out == "box\n");
    CHECK(runBdpm("query " + summary + " list 1 a", folder).out == "true\n");
    CHECK(runBdpm("query " + summary + " list", folder).out == "[1,{\"a\":true}]\n");
    requireInputError(runBdpm("query " + summary + " sigma", folder), summary + ": ", {"'sigma'"},
                      folder.file("none"));
    requireInputError(runBdpm("query " + summary, folder), "command line: ", {"key"}, folder.file("none"));
}
