// Progress within long iterations: quiet for short ones, throttled, never a bit of difference in the outputs,
// and a line within 2 s of a long first iteration's start.
#include <catch2/catch.hpp>
#include <chrono>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "ref/render/bdpm_renderer.h"
#include "ref/render/iteration_progress.h"
#include "tests/child_process.h"
#include "tests/cli_test_support.h"
#include "tests/render_test_support.h"

namespace {

using namespace bdpm;
using namespace bdpm::test;
using Phase = IterationProgress::Phase;

class Lines {
public:
    void add(const std::string& line) {
        std::lock_guard<std::mutex> lock(mutex_);
        lines_.push_back(line);
    }
    size_t count() {
        std::lock_guard<std::mutex> lock(mutex_);
        return lines_.size();
    }
    std::string last() {
        std::lock_guard<std::mutex> lock(mutex_);
        return lines_.empty() ? "" : lines_.back();
    }

private:
    std::mutex mutex_;
    std::vector<std::string> lines_;
};

void sleepSeconds(double seconds) { std::this_thread::sleep_for(std::chrono::duration<double>(seconds)); }

}  // namespace

TEST_CASE("progress: a snapshot names the iteration, the phase and the jobs done", "[progress]") {
    IterationProgress progress;
    CHECK(!progress.snapshot().running);
    progress.beginIteration(3);
    progress.beginPhase(Phase::CameraPaths, 256);
    for (int k = 0; k < 37; ++k) progress.finishJob();
    IterationProgress::Snapshot snapshot = progress.snapshot();
    CHECK(snapshot.running);
    CHECK(snapshot.jobsDone == 37);
    snapshot.seconds = 12.34;
    CHECK(describeProgress(snapshot) == "iteration 4: camera paths and merging, 37/256 jobs, 12.3 s into it");
    progress.beginPhase(Phase::PhotonGrid, 0);
    snapshot = progress.snapshot();
    snapshot.seconds = 1;
    CHECK(describeProgress(snapshot) == "iteration 4: photon grid, 1.0 s into it");
    progress.endIteration();
    CHECK(!progress.snapshot().running);
}

TEST_CASE("progress: the reporter waits for a long iteration, then prints at most 4 lines a second",
          "[progress]") {
    IterationProgress progress;
    Lines lines;
    {
        const IterationProgressReporter reporter(progress, 0.8,
                                                 [&](const std::string& line) { lines.add(line); });
        progress.beginIteration(0);
        progress.beginPhase(Phase::LightPaths, 10);
        // Before 0.8 s into the iteration: nothing (an iteration this short stays quiet).
        sleepSeconds(0.5);
        CHECK(lines.count() == 0);
        // Then a line (within 5 s even on a loaded machine).
        for (int wait = 0; wait < 100 && lines.count() == 0; ++wait) sleepSeconds(0.05);
        REQUIRE(lines.count() >= 1);
        CHECK_THAT(lines.last(), Catch::StartsWith("iteration 1: light paths, 0/10 jobs, "));
        // Phases changing every 10 ms for 1 s: a line per look at most, 4 a second (one more for the edges).
        const size_t before = lines.count();
        const auto start = std::chrono::steady_clock::now();
        for (int k = 0; k < 100; ++k) {
            progress.beginPhase(k % 2 ? Phase::CameraPaths : Phase::PhotonGrid, 0);
            sleepSeconds(0.01);
        }
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        CHECK(lines.count() - before <= IterationProgressReporter::kLinesPerSecond * seconds + 1);
        // After the iteration: quiet again.
        progress.endIteration();
        sleepSeconds(0.3);
        const size_t after = lines.count();
        sleepSeconds(0.6);
        CHECK(lines.count() == after);
    }
}

TEST_CASE("progress: a reporter reading the renderer's progress changes no bit of the image", "[progress]") {
    const Scene scene = loadScene("cornell_paper.scene", 32, 32);
    const SceneGeometry geometry(scene);
    const RenderSettings settings = uniformSettings(scene, 2000, 3, 0.03, 1, 7);
    const PixelAccumulators plain = renderBdpm(geometry, settings, 3, 2);
    ThreadPool pool(2);
    Lines lines;
    PixelAccumulators reported;
    {
        // Printing from the start of every iteration: the reporter reads while the workers write.
        const IterationProgressReporter reporter(pool.iterationProgress(), 0,
                                                 [&](const std::string& line) { lines.add(line); });
        BdpmRenderer renderer(geometry, settings, pool);
        for (int k = 0; k < 3; ++k) renderer.renderIteration(k);
        reported = renderer.accumulators();
    }
    CHECK(reported.pathLuminanceSum == plain.pathLuminanceSum);
    CHECK(reported.cameraPathCount == plain.cameraPathCount);
    for (size_t p = 0; p < plain.pathEstimate.size(); ++p) {
        REQUIRE(reported.pathEstimate[p].mean() == plain.pathEstimate[p].mean());
        REQUIRE(reported.pathEstimate[p].sumWeightedSquaredDeviations() ==
                plain.pathEstimate[p].sumWeightedSquaredDeviations());
    }
}

TEST_CASE("progress: bdpm prints within iterations only when asked, with the same image bits",
          "[progress][cli]") {
    TempFolder folder;
    const std::string scene = cornellOfSide(folder, 48);
    // Iterations of about a second (0.1 s with 150 camera paths was too short on a quiet machine): the
    // reporter, forced on from the start and looking every 0.25 s, sees them.
    const std::string common = " --light-paths 2000 --camera-paths 1500 --iterations 2 --threads 2 --seed 5";
    const RunResult forced = runBdpm(
        "render " + scene + " --out " + folder.file("forced") + common + " --progress-after 0", folder);
    requireSuccess(forced);
    // Not asked: no line for iterations shorter than --progress-after (its default of 1 s is about an
    // iteration here, so a busy machine would make the run print, as it should).
    const RunResult quiet = runBdpm(
        "render " + scene + " --out " + folder.file("quiet") + common + " --progress-after 60", folder);
    requireSuccess(quiet);
    INFO("forced: " << forced.err << "quiet: " << quiet.err);
    CHECK(forced.err.find("render: iteration ") != std::string::npos);
    CHECK(quiet.err.find("render: iteration ") == std::string::npos);
    CHECK(readText(folder.file("forced/render.exr")) == readText(folder.file("quiet/render.exr")));
}

TEST_CASE("progress: a long first iteration prints a line within 2 s", "[progress][cli]") {
    TempFolder folder;
    // 64x64 pixels with 4000 camera paths each: a first iteration of several seconds.
    ChildProcess render({kBinary, "render", cornellOfSide(folder, 64), "--out", folder.file("long"),
                         "--light-paths", "1000", "--camera-paths", "4000", "--iterations", "1", "--threads",
                         "2"});
    // The line's own clock, "X s into it", not the time since the start: the start-up before the iteration
    // (scene, memory estimate, geometry) took over 2 s under AddressSanitizer on a busy machine. The line
    // comes once the iteration has run --progress-after (1 s), at the reporter's next look (every 0.25 s).
    const bool printed =
        render.waitForText("render: iteration 1: ", 60.0) && render.waitForText(" s into it", 60.0);
    INFO("stderr after " << render.elapsed() << " s: " << render.err());
    REQUIRE(printed);
    const std::string& err = render.err();
    const size_t end = err.find(" s into it"), start = err.rfind(", ", end);
    REQUIRE(start != std::string::npos);
    CHECK(std::stod(err.substr(start + 2, end - start - 2)) <= 2.0);
    render.kill(SIGKILL);
    render.wait();
}
