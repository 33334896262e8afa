// The memory estimate against what `bdpm` runs use (their peak resident memory, VmHWM, in their summaries),
// the limit it is checked against, and the refusal of runs the machine cannot hold.
#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include "ref/core/error.h"
#include "ref/io/json.h"
#include "ref/io/run_schema.h"
#include "ref/render/memory_estimate.h"
#include "ref/render/render_json.h"
#include "ref/scene/scene_parser.h"
#include "tests/allocation_probe.h"
#include "tests/child_process.h"
#include "tests/cli_test_support.h"

namespace {

namespace fs = std::filesystem;
using namespace bdpm;
using namespace bdpm::test;
namespace key = run_schema::key;

// The CLI's defaults (bdpmRenderOptions) with N_L and a uniform N_C.
RenderSettings cliSettings(const Scene& scene, uint32_t lightPaths, double cameraPaths) {
    RenderSettings settings;
    settings.lightPathCount = lightPaths;
    settings.radiusFraction = 0.0083;
    settings.diffuseDepth = 1;
    settings.directLight = DirectLight::NextEvent;
    settings.cameraRays.assign(scene.pixelCount(), cameraPaths);
    return settings;
}

// Runs bdpm with args and returns the peak resident bytes its summary records.
double peakOf(const std::vector<std::string>& args, const std::string& summary) {
    std::vector<std::string> argv = {kBinary};
    argv.insert(argv.end(), args.begin(), args.end());
    ChildProcess child(argv);
    const ChildProcess::Exit exit = child.wait();
    INFO("stderr: " << child.err());
    REQUIRE(exit.exited);
    REQUIRE(exit.status == 0);
    return readJsonFile(summary).at(key::kMemory).at(key::kPeakResidentBytes).number();
}

}  // namespace

// [resident]: measured resident memory, which AddressSanitizer's redzones and quarantine inflate (render
// 256x256: 371 MiB against 222 MiB in the plain build), so the sanitized build leaves it out.
TEST_CASE("memory: the estimate bounds the peak resident memory a run adds, within a factor 1.5",
          "[memory][cli][resident]") {
    TempFolder folder;
    const std::string scene256 = cornellOfSide(folder, 256), scene128 = cornellOfSide(folder, 128),
                      scene8 = cornellOfSide(folder, 8);
    // The program's own memory (code, libraries, an 8x8 render's few KiB): what every run has before it
    // allocates what the estimate counts.
    const double baseline = peakOf({"render", scene8, "--out", folder.file("base"), "--light-paths", "10",
                                    "--camera-paths", "1", "--iterations", "1", "--threads", "2"},
                                   folder.file("base/render.json"));

    struct Case {
        std::string name;
        std::vector<std::string> args;
        std::string summary;
        MemoryEstimate estimate;
    };
    std::vector<Case> cases;
    {
        // Photons dominate: 4e5 light paths (photons, the grid's copy and tables), and the per-pixel state.
        const Scene scene = parseSceneFile(scene256);
        RenderSetMember member{"render", cliSettings(scene, 400000, 1), 1, ""};
        cases.push_back({"render 256x256, N_L = 4e5",
                         {"render", scene256, "--out", folder.file("photons"), "--light-paths", "400000",
                          "--camera-paths", "1", "--iterations", "1", "--threads", "2"},
                         folder.file("photons/render.json"),
                         renderSetMemory(scene, {member}, 2)});
    }
    {
        // The estimators: per-pixel V, B, C statistics, the state file and coeffs.exr at 256x256.
        const Scene scene = parseSceneFile(scene256);
        cases.push_back({"estimate 256x256, N_C = 2",
                         {"estimate", scene256, "--out", folder.file("estimate"), "--light-paths", "10000",
                          "--camera-paths", "2", "--iterations", "1", "--threads", "2"},
                         folder.file("estimate/coeffs.json"),
                         estimateMemory(scene, cliSettings(scene, 10000, 2), 2, 1)});
    }
    {
        // Three renderers at once, each with its photons, grid and accumulators.
        const Scene scene = parseSceneFile(scene128);
        const std::string set = folder.file("set.json");
        writeText(set,
                  "{\"members\": [{\"name\": \"a\"}, {\"name\": \"b\", \"seed\": 2}, "
                  "{\"name\": \"c\", \"camera_paths\": 2}]}");
        std::vector<RenderSetMember> members = {{"a", cliSettings(scene, 100000, 1), 2, ""},
                                                {"b", cliSettings(scene, 100000, 1), 2, ""},
                                                {"c", cliSettings(scene, 100000, 2), 2, ""}};
        cases.push_back({"render-set of 3 at 128x128, N_L = 1e5",
                         {"render-set", scene128, "--set", set, "--out", folder.file("set"), "--light-paths",
                          "100000", "--camera-paths", "1", "--iterations", "2", "--threads", "2"},
                         folder.file("set/a/render.json"),
                         renderSetMemory(scene, members, 2)});
    }
    for (const Case& run : cases) {
        const double growth = peakOf(run.args, run.summary) - baseline;
        // The command's own estimate is the one the test computed.
        CHECK(readJsonFile(run.summary).at(key::kMemory).at(key::kMemoryEstimateBytes).number() ==
              Approx(run.estimate.total()).epsilon(1e-12));
        const double ratio = run.estimate.total() / growth;
        WARN(run.name << ": estimate " << formatBytes(run.estimate.total()) << ", peak growth "
                      << formatBytes(growth) << " above the program's " << formatBytes(baseline) << ", ratio "
                      << ratio << "; " << run.estimate.describe(9));
        // From above: every part is sized as the code sizes it, with bounds where the paths decide. Within
        // 1.5: the bounds' slack (twice the raw image size for each encoded output, the state file counted
        // twice, the allocator's 3 %) is far below half of these runs' memory.
        CHECK(ratio >= 1.0);
        CHECK(ratio <= 1.5);
    }
}

TEST_CASE("memory: the parts follow the settings", "[memory]") {
    const Scene scene = parseSceneFile(kCornell);
    // 1 / (1 - 0.5) = 2 photons per path at most on average; the reserve holds 2.2.
    CHECK(photonCapacityBound(scene, 1000) == Approx(2200));
    Scene bright = scene;
    for (SceneObject& object : bright.objects) object.albedo = 0.95;
    // 20 per path on average at most, beyond the reserve's cap: twice 1.1 times that.
    CHECK(photonCapacityBound(bright, 1000) == Approx(2 * 1.1 * 20 * 1000));
    // The light is 10 units below the ceiling: N_L / (4 pi 10^2) / (1 - rho) per unit area.
    const double density = 1e4 / (4 * kPi * 100) / 0.5;
    CHECK(photonsPerQueryBound(scene, 10000, 1.0) == Approx(density * 3 * kPi));
    CHECK(photonsPerQueryBound(scene, 10000, 1000.0) == Approx(photonCapacityBound(scene, 10000)));

    const MemoryEstimate one = rendererMemory(scene, cliSettings(scene, 10000, 1), 2);
    const MemoryEstimate more = rendererMemory(scene, cliSettings(scene, 20000, 1), 2);
    CHECK(more.part(memory_part::kPhotons) == Approx(2 * one.part(memory_part::kPhotons)));
    CHECK(more.part(memory_part::kPixelState) == one.part(memory_part::kPixelState));
    // 65536 pixels of accumulators with 32 variance batches: over 1 KiB each.
    CHECK(one.part(memory_part::kPixelState) > 65536 * 1024.0);
    // The camera buffers hold the largest job's paths: a job's pixels x 100 paths, one merge vertex each,
    // their merge ends, direct light, pixels and indices; N_C and two ray counts per pixel; and with the
    // wavefront its state of kWavefrontPaths paths, which does not grow with N_C.
    RenderSettings hundred = cliSettings(scene, 10000, 100);
    const double jobPixels = BdpmRenderer::pixelsPerJob(hundred.timePixels);
    CHECK(rendererMemory(scene, hundred, 1).part(memory_part::kCameraBuffers) ==
          Approx(jobPixels * 100 * (sizeof(MergeVertex) + sizeof(uint32_t) + sizeof(double)) +
                 jobPixels * 3 * sizeof(int)));
    // With per-pixel timers the jobs are smaller, and so are their buffers.
    RenderSettings timed = hundred;
    timed.timePixels = true;
    const double timedPixels = BdpmRenderer::kPixelsPerTimedJob;
    REQUIRE(timedPixels < jobPixels);
    CHECK(rendererMemory(scene, timed, 1).part(memory_part::kCameraBuffers) ==
          Approx(timedPixels * 100 * (sizeof(MergeVertex) + sizeof(uint32_t) + sizeof(double)) +
                 timedPixels * 3 * sizeof(int)));
    hundred.pipeline = RenderPipeline::Wavefront;
    const double perPath = sizeof(MergeVertex) + 3 * sizeof(uint32_t) + sizeof(double);
    const double jobBuffers = jobPixels * 100 * perPath + jobPixels * 3 * sizeof(int);
    RenderSettings twoHundred = cliSettings(scene, 10000, 200);
    twoHundred.pipeline = RenderPipeline::Wavefront;
    const MemoryEstimate paths = rendererMemory(scene, hundred, 1);
    const MemoryEstimate morePaths = rendererMemory(scene, twoHundred, 1);
    CHECK(morePaths.part(memory_part::kCameraBuffers) - paths.part(memory_part::kCameraBuffers) ==
          Approx(jobPixels * 100 * perPath));
    const double wavefrontState = paths.part(memory_part::kCameraBuffers) - jobBuffers;
    CHECK(wavefrontState / kWavefrontPaths > 200);
    CHECK(wavefrontState / kWavefrontPaths < 1000);
    // A set holds every member's renderer at once.
    const RenderSetMember member{"m", cliSettings(scene, 10000, 1), 4, ""};
    CHECK(renderSetMemory(scene, {member, member}, 2).part(memory_part::kPhotons) ==
          Approx(2 * one.part(memory_part::kPhotons)));
    // JSON of an iteration record: what kJsonBytesPerRecord bounds (everything allocated, freed or not).
    if (bdpm::test::AllocationProbe::available()) {
        const std::vector<IterationRecord> records(100);
        bdpm::test::AllocationProbe probe(uint64_t(1) << 30);
        const Json list = iterationRecordsJson(records);
        const std::string text = list.dump();
        CHECK(static_cast<double>(probe.requestedBytes()) / 100 < kJsonBytesPerRecord);
    }
}

TEST_CASE("memory: sizes, the machine's limit and the refusal message", "[memory]") {
    CHECK(parseMemorySize("123", "--max-memory") == 123);
    CHECK(parseMemorySize("64K", "--max-memory") == 65536);
    CHECK(parseMemorySize("1.5g", "--max-memory") == 1.5 * 1073741824.0);
    CHECK(parseMemorySize("2GiB", "--max-memory") == 2 * 1073741824.0);
    CHECK(parseMemorySize("1TB", "--max-memory") == 1099511627776.0);
    for (const char* bad : {"", "G", "-1G", "0", "1X", "1GG", "nan", "1e999"})
        CHECK_THROWS_WITH(parseMemorySize(bad, "--max-memory"),
                          Catch::StartsWith(std::string("command line: --max-memory '") + bad + "'"));
    CHECK(formatBytes(512) == "512 bytes");
    CHECK(formatBytes(1536) == "1.5 KiB");
    CHECK(formatBytes(1.25 * 1099511627776.0) == "1.25 TiB");

    // Linux always has /proc/meminfo.
    const std::optional<MemoryLimit> machine = machineMemoryLimit();
    REQUIRE(machine);
    CHECK(machine->bytes > 0);
    CHECK_THAT(machine->source, Catch::StartsWith("available ("));

    MemoryEstimate estimate;
    estimate.add(memory_part::kPhotons, 3.0 * 1073741824.0);
    estimate.add(memory_part::kPixelState, 1048576.0);
    estimate.add(memory_part::kPhotonGrid, 2.0 * 1073741824.0);
    estimate.add(memory_part::kOutputs, 1024.0);
    CHECK_NOTHROW(
        checkMemory(estimate, MemoryLimit{6.0 * 1073741824.0, "allowed by --max-memory"}, "bdpm x"));
    CHECK_THROWS_WITH(
        checkMemory(estimate, MemoryLimit{4.0 * 1073741824.0, "allowed by --max-memory"}, "bdpm x"),
        Catch::Equals(
            "memory: bdpm x needs about 5 GiB (photons 3 GiB, photon grid 2 GiB, per-pixel state 1 "
            "MiB, ...), more than the 4 GiB allowed by --max-memory: lower --light-paths, the camera "
            "paths or the resolution, or set --max-memory"));
}

TEST_CASE("memory: bdpm refuses a run the machine cannot hold at once, and one above --max-memory",
          "[memory][cli]") {
    TempFolder folder;
    // A user's mistake: 4e9 light paths need about 1.4 TiB; refused before anything is allocated or written.
    const auto start = std::chrono::steady_clock::now();
    const RunResult huge = runBdpm("render " + quoted(kCornell) + " --out " + folder.file("huge") +
                                       " --light-paths 4000000000 --camera-paths 1 --iterations 1",
                                   folder);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    WARN("refused in " << seconds << " s: " << huge.err);
    CHECK(huge.status == 2);
    CHECK(seconds < 1.0);
    CHECK_THAT(huge.err, Catch::StartsWith("bdpm: memory: bdpm render needs about ") &&
                             Catch::Contains("photon grid") && Catch::Contains("photons") &&
                             Catch::Contains("available (") && Catch::EndsWith("--max-memory\n"));
    CHECK(std::count(huge.err.begin(), huge.err.end(), '\n') == 1);
    CHECK(!fs::exists(folder.file("huge")));

    // A small run that runs, refused under --max-memory 1M; nothing written.
    const std::string scene = smallCornell(folder);
    const std::string small = "render " + scene + " --light-paths 300 --camera-paths 1 --iterations 1";
    requireSuccess(runBdpm(small + " --out " + folder.file("runs"), folder));
    const RunResult limited =
        runBdpm(small + " --out " + folder.file("limited") + " --max-memory 1M", folder);
    CHECK(limited.status == 2);
    CHECK_THAT(limited.err, Catch::StartsWith("bdpm: memory: bdpm render needs about ") &&
                                Catch::Contains("more than the 1 MiB allowed by --max-memory"));
    CHECK(!fs::exists(folder.file("limited")));
    // And every command that renders takes the option.
    for (const char* command : {"render", "render-set", "estimate", "timing", "reference"})
        CHECK(runBdpm(std::string(command) + " --help", folder).out.find("  --max-memory ") !=
              std::string::npos);
    const RunResult estimate = runBdpm("estimate " + scene + " --out " + folder.file("e") +
                                           " --light-paths 300 --camera-paths 2 --max-memory 100K",
                                       folder);
    CHECK(estimate.status == 2);
    CHECK_THAT(estimate.err, Catch::StartsWith("bdpm: memory: bdpm estimate needs about "));
    const RunResult reference =
        runBdpm("reference " + scene + " --out " + folder.file("ref") + " --max-memory 1K", folder);
    CHECK(reference.status == 2);
    CHECK_THAT(reference.err, Catch::StartsWith("bdpm: memory: bdpm reference needs about "));
}
