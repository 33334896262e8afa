#include "ref/cli/run_support.h"

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "ref/core/error.h"
#include "ref/distributed/ranks.h"
#include "ref/io/camera_ray_map.h"
#include "ref/io/output_folder_lock.h"
#include "ref/io/run_schema.h"
#include "ref/render/render_json.h"
#include "ref/scene/scene_parser.h"

namespace bdpm::cli {
namespace {

std::atomic<bool> interruptFlag{false};

void onInterrupt(int) { interruptFlag = true; }

std::string formatSeconds(double seconds) {
    char text[32];
    if (seconds < 120)
        std::snprintf(text, sizeof text, "%.0fs", seconds);
    else
        std::snprintf(text, sizeof text, "%.0fm%02.0fs", std::floor(seconds / 60), std::fmod(seconds, 60));
    return text;
}

// --progress-after of the commands that have it.
std::optional<double> progressAfterFrom(const Arguments& args) {
    if (!args.hasOption("progress-after")) return std::nullopt;
    const double after = args.real("progress-after");
    if (after < 0)
        throw InputError("command line: --progress-after '" + args.text("progress-after") +
                         "': must be >= 0");
    return after;
}

// The output folder, prepared by rank 0 alone: under MPI the only rank that writes.
std::string preparedOutputFolder(const std::string& dir) {
    if (Ranks::world().isRoot()) prepareOutputFolder(dir);
    return dir;
}

}  // namespace

std::vector<OptionSpec> bdpmRenderOptions(const std::string& defaultIterations,
                                          const std::string& defaultLightPaths,
                                          const std::string& defaultCameraPaths) {
    return {
        {"out", "", "output folder (required)"},
        {"iterations", defaultIterations, "iterations K"},
        {"light-paths", defaultLightPaths, "light paths per iteration N_L"},
        {"camera-paths", defaultCameraPaths, "uniform camera paths per pixel N_C"},
        {"camera-map", "", "EXR with N_C(p) per pixel (see --camera-map-channel); overrides --camera-paths"},
        {"camera-map-channel", run_schema::channel::kCameraRaysReal,
         "channel of --camera-map: N_C_real is optimal.exr's real map (5), rounded by --rounding"},
        {"radius", "0.0083", "merge radius R as a fraction of the scene size"},
        {"bdd", "1", "diffuse depth of camera paths (BDD)"},
        {"direct", "shadow",
         "direct light at x_1..x_BDD: shadow = a shadow ray to the light, all photons merged at x_{BDD+1} "
         "(C/N_L small, as (4)-(9) assume); photons = first-generation photons at x_1..x_BDD"},
        {"seed", "1", "random seed"},
        {"threads", "0", "worker threads (0 = all cores)"},
        {"rounding", "paper",
         "integer N_C(p): paper = max(1, round(x)); fractional = floor/ceil averaging x over iterations; "
         "stochastic"},
        {"time-pixels", "", "also time each pixel's camera paths and merges (t_C, t_M channels)", true},
        {"pipeline", "paths",
         "paths = one camera or light path at a time, one ray at a time (the reference); wavefront = a job's "
         "paths one bounce at a time, rays in 16-ray packets: the same image bits, faster, t_C(p) from "
         "counted rays"},
        maxMemoryOption(),
        {"progress-after", "1",
         "seconds an iteration runs before progress within it is printed (phase and jobs done)"},
    };
}

OptionSpec maxMemoryOption() {
    return {"max-memory", "",
            "refuse to start when the run's estimated memory exceeds this: bytes or NNK, NNM, NNG, NNT "
            "(default: what the machine has available)"};
}

std::optional<MemoryLimit> memoryLimitFrom(const Arguments& args) {
    if (!args.given("max-memory")) return machineMemoryLimit();
    const double bytes = parseMemorySize(args.text("max-memory"), "--max-memory");
    return MemoryLimit{bytes, "allowed by --max-memory"};
}

void checkMemoryFor(const Arguments& args, const MemoryEstimate& estimate, const std::string& command) {
    const std::optional<MemoryLimit> limit = memoryLimitFrom(args);
    if (limit) checkMemory(estimate, *limit, command);
}

int threadCountFrom(const Arguments& args) {
    const long long threads = args.integer("threads", 0);
    return threads == 0 ? ThreadPool::hardwareThreads() : static_cast<int>(threads);
}

Json optionsJson(const Arguments& args) {
    Json options = Json::object();
    for (const auto& [name, value] : args.allValues()) options[name] = value;
    return options;
}

RenderSettings renderSettingsFrom(const Arguments& args) {
    RenderSettings settings;
    settings.lightPathCount = static_cast<uint32_t>(args.integer("light-paths", 1));
    settings.radiusFraction = args.positiveReal("radius");
    settings.diffuseDepth = static_cast<int>(args.integer("bdd", 0));
    if (!directLightFromName(args.text("direct"), settings.directLight))
        throw InputError("command line: --direct '" + args.text("direct") + "': expected shadow or photons");
    settings.seed = static_cast<uint64_t>(args.integer("seed", 0));
    if (!roundingFromName(args.text("rounding"), settings.rounding))
        throw InputError("command line: --rounding '" + args.text("rounding") +
                         "': expected paper, fractional or stochastic");
    settings.timePixels = args.flag("time-pixels");
    if (!pipelineFromName(args.text("pipeline"), settings.pipeline))
        throw InputError("command line: --pipeline '" + args.text("pipeline") +
                         "': expected paths or wavefront");
    return settings;
}

RenderSettings renderSettingsFrom(const Arguments& args, const Scene& scene) {
    RenderSettings settings = renderSettingsFrom(args);
    if (args.given("camera-map")) {
        settings.cameraRays = readCameraRayMap(args.text("camera-map"), args.text("camera-map-channel"),
                                               scene.camera.width, scene.camera.height);
    } else {
        settings.cameraRays.assign(scene.pixelCount(), static_cast<double>(args.integer("camera-paths", 1)));
    }
    return settings;
}

Scene sceneFrom(const Arguments& args) {
    args.requireSceneAndOut();
    return parseSceneFile(args.positional()[0]);
}

SceneRun::SceneRun(const Arguments& args, const Scene& runScene)
    : scene(runScene),
      threads(threadCountFrom(args)),
      progressAfter(Ranks::world().isRoot() ? progressAfterFrom(args) : std::nullopt),
      outDir(preparedOutputFolder(args.text("out"))),
      geometry(runScene),
      pool(threads) {
    installInterruptHandler();
    if (progressAfter) {
        const std::string label = args.command();
        iterationReporter.emplace(pool.iterationProgress(), *progressAfter, [label](const std::string& line) {
            std::fprintf(stderr, "%s: %s\n", label.c_str(), line.c_str());
        });
    }
}

void prepareOutputFolder(const std::string& dir) {
    std::error_code error;
    std::filesystem::create_directories(dir, error);
    if (error || !std::filesystem::is_directory(dir))
        throw InputError(dir + ": cannot create output folder" + (error ? " (" + error.message() + ")" : ""));
    const std::string probe = dir + "/.bdpm-write-probe-" + std::to_string(::getpid());
    std::ofstream out(probe);
    const bool writable = static_cast<bool>(out << "probe");
    out.close();
    std::remove(probe.c_str());
    if (!writable) throw InputError(dir + ": output folder is not writable");
    holdOutputFolderLock(dir);
    removeStaleTemporaries(dir);
}

void installInterruptHandler() {
    interruptFlag = false;
    std::signal(SIGINT, onInterrupt);
    // mpirun passes Ctrl-C on to the ranks as SIGTERM, and SIGKILL a second later
    // (odls_base_sigkill_timeout); SIGUSR1 it forwards as it is, with no deadline. Under MPI both stop the
    // run alike.
    if (Ranks::world().size() > 1) {
        std::signal(SIGTERM, onInterrupt);
        std::signal(SIGUSR1, onInterrupt);
    }
}

bool interrupted() { return interruptFlag; }

int exitStatus(bool stopped) { return interrupted() || stopped ? 130 : 0; }

Progress::Progress(std::string label, long long total)
    : label_(std::move(label)), total_(total), start_(std::chrono::steady_clock::now()), lastPrint_(start_) {}

void Progress::update(long long done) {
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - lastPrint_).count() < 1.0) return;
    lastPrint_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double remaining = done > 0 ? elapsed * static_cast<double>(total_ - done) / done : 0.0;
    std::fprintf(stderr, "%s: %lld/%lld iterations, %s elapsed, ~%s remaining\n", label_.c_str(), done,
                 total_, formatSeconds(elapsed).c_str(), formatSeconds(remaining).c_str());
}

void Progress::finish(long long done) {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    std::fprintf(stderr, "%s: %lld/%lld iterations in %s%s\n", label_.c_str(), done, total_,
                 formatSeconds(elapsed).c_str(), done < total_ ? " (interrupted)" : "");
}

void ProgressMonitor::begin(const std::string& label, long long total) { progress_.emplace(label, total); }

bool ProgressMonitor::advance(long long done) {
    if (progress_) progress_->update(done);
    return !interrupted();
}

void ProgressMonitor::end(long long done) {
    if (progress_) progress_->finish(done);
    progress_.reset();
}

}  // namespace bdpm::cli
