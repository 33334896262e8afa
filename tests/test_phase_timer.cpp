// The phase timers against scripted clocks: chained stretches, and a stalled clock reading.
#include <catch2/catch.hpp>

#include "ref/render/phase_timer.h"

namespace bdpm {
namespace {

// A thread's simulated timeline: work runs on the thread (both clocks advance), and a CPU reading can stall
// while the thread runs something else (an interrupt in its context: both advance during the reading, after
// the value is taken).
struct Timeline {
    double wall = 100, cpu = 10;
    double stallInNextCpuReading = 0;
    void run(double seconds) {
        wall += seconds;
        cpu += seconds;
    }
};
Timeline timeline;

double scriptedWall() { return timeline.wall; }
double scriptedCpu() {
    const double reading = timeline.cpu + 1e-6;
    timeline.run(1e-6 + timeline.stallInNextCpuReading);
    timeline.stallInNextCpuReading = 0;
    return reading;
}

}  // namespace

TEST_CASE(
    "phase timers: chained stretches, and a stalled clock reading, keep each phase's CPU within its wall "
    "time",
    "[render][timing]") {
    // Two phases alternate in one run, as the camera and merge steps of a thread's jobs do: 1 ms of work
    // each. A CPU reading takes 1 us. Without a stall each phase gets its 1 ms per stretch on both clocks, to
    // the readings' microseconds; the tolerance is 10 of them. Then the closing reading of a camera stretch
    // stalls for 2 ms: the next (merge) stretch must not count those 2 ms of CPU time that lie outside its
    // wall time (before the guard it took 3 ms of CPU against 1 ms of wall time). The stall's CPU time goes
    // to no phase.
    timeline = Timeline();
    ThreadClock clock;
    clock.clocks = TimerClocks{scriptedWall, scriptedCpu};
    PhaseTimer camera, merge;
    const uint64_t run = 7;
    for (int job = 0; job < 3; ++job) {
        camera.time(clock, run, [] { timeline.run(1e-3); });
        merge.time(clock, run, [] { timeline.run(1e-3); });
    }
    CHECK(camera.cpu == Approx(3e-3).margin(1e-5));
    CHECK(merge.cpu == Approx(3e-3).margin(1e-5));
    CHECK(camera.wall == Approx(3e-3).margin(1e-5));
    CHECK(merge.wall == Approx(3e-3).margin(1e-5));
    camera.time(clock, run, [] {
        timeline.run(1e-3);
        timeline.stallInNextCpuReading = 2e-3;
    });
    const double mergeCpuBefore = merge.cpu, mergeWallBefore = merge.wall;
    merge.time(clock, run, [] { timeline.run(1e-3); });
    const double mergeCpu = merge.cpu - mergeCpuBefore, mergeWall = merge.wall - mergeWallBefore;
    INFO("merge stretch after the stall: CPU " << mergeCpu << " s, wall " << mergeWall << " s");
    CHECK(mergeCpu <= mergeWall + PhaseTimer::kLongestChainedReading);
    CHECK(mergeCpu == Approx(1e-3).margin(1e-5));
    // The stalled camera stretch: its wall time holds the stall, its CPU time only its work.
    CHECK(camera.cpu == Approx(4e-3).margin(1e-5));
    CHECK(camera.wall == Approx(6e-3).margin(1e-5));
}

}  // namespace bdpm
