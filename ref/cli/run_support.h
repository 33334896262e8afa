// What every `bdpm` command shares: the render options and settings, the scene, the output folder, the
// geometry and thread pool, Ctrl-C and progress. Commands parse their options, start a SceneRun and call
// library code.
#pragma once

#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "ref/cli/arguments.h"
#include "ref/io/json.h"
#include "ref/render/bdpm_renderer.h"
#include "ref/render/memory_estimate.h"
#include "ref/render/render_loop.h"
#include "ref/render/thread_pool.h"
#include "ref/scene/scene.h"
#include "ref/scene/scene_geometry.h"

namespace bdpm::cli {

// Options shared by every command that renders with BDPM (render, estimate, timing): --out, --iterations,
// --light-paths, --camera-paths, --camera-map and --camera-map-channel, --radius, --bdd, --direct, --seed,
// --threads, --rounding, --time-pixels, --max-memory.
std::vector<OptionSpec> bdpmRenderOptions(const std::string& defaultIterations,
                                          const std::string& defaultLightPaths,
                                          const std::string& defaultCameraPaths);
// The render settings other than the camera rays (N_L, R, BDD, direct light, seed, rounding, per-pixel
// timers); throws InputError naming the option and value.
RenderSettings renderSettingsFrom(const Arguments& args);
// The same with the camera rays: --camera-map (its --camera-map-channel) or a uniform --camera-paths.
RenderSettings renderSettingsFrom(const Arguments& args, const Scene& scene);
// --threads, 0 meaning every core.
int threadCountFrom(const Arguments& args);
// Every option as given or defaulted, as text: the "options" of a summary's parameters.
Json optionsJson(const Arguments& args);

// --max-memory: the memory a run may use, as bdpm reference also takes it.
OptionSpec maxMemoryOption();
// --max-memory if given, else what the machine has (machineMemoryLimit); empty when neither is known.
std::optional<MemoryLimit> memoryLimitFrom(const Arguments& args);
// Refuses a run whose estimate exceeds memoryLimitFrom(args) with an InputError (exit status 2) that names
// the estimate, its largest parts and the limit. Called before the output folder is made and before anything
// the estimate counts is allocated.
void checkMemoryFor(const Arguments& args, const MemoryEstimate& estimate, const std::string& command);

// The one positional SCENE (with --out required), parsed.
Scene sceneFrom(const Arguments& args);

// The start of every command that renders `scene`, once its options are checked (so that a bad option
// leaves no output folder): reads --threads, creates --out and checks it is writable, builds the geometry,
// starts the workers, installs the Ctrl-C handler and, for commands with --progress-after, the progress
// reporter within iterations. scene must outlive the SceneRun. Under MPI (estimate, render, timing) only rank
// 0 makes the folder and prints progress within iterations.
class SceneRun {
public:
    SceneRun(const Arguments& args, const Scene& scene);

    const Scene& scene;
    const int threads;
    const std::optional<double> progressAfter;  // --progress-after, for the commands that have it
    const std::string outDir;
    const SceneGeometry geometry;
    ThreadPool pool;
    // Progress lines within long iterations (commands with --progress-after).
    std::optional<IterationProgressReporter> iterationReporter;
};

// Creates dir if needed, checks a file can be written there, locks it for this process
// (holdOutputFolderLock) and removes the temporaries of killed writers; throws InputError naming dir.
void prepareOutputFolder(const std::string& dir);

// Installs a SIGINT handler (under mpirun also SIGTERM and SIGUSR1) that only sets a flag; long loops poll
// interrupted() between iterations.
void installInterruptHandler();
bool interrupted();
// The exit status of a command that may have been interrupted: 130 after Ctrl-C or when its run stopped
// (under MPI: for Ctrl-C on any rank), else 0.
int exitStatus(bool stopped = false);

// Progress on stderr, at most about once per second: done/total, elapsed, estimated remaining.
class Progress {
public:
    Progress(std::string label, long long total);
    void update(long long done);
    void finish(long long done);

private:
    std::string label_;
    long long total_;
    std::chrono::steady_clock::time_point start_, lastPrint_;
};

// Prints nothing and stops a run on Ctrl-C: the monitor of the MPI ranks other than 0.
class QuietMonitor : public RunMonitor {
public:
    bool advance(long long) override { return !interrupted(); }
};

// Reports every run of the library to stderr through Progress and stops it on Ctrl-C.
class ProgressMonitor : public RunMonitor {
public:
    void begin(const std::string& label, long long total) override;
    bool advance(long long done) override;
    void end(long long done) override;

private:
    std::optional<Progress> progress_;  // the current run's
};

}  // namespace bdpm::cli
