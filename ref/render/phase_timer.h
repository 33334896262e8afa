// The phase timers of one iteration: each thread's wall and thread CPU time per phase (T_L, T_C, T_M), with
// one reading of each clock per timed stretch (paper_notes.md section 8).
#pragma once

#include <chrono>
#include <cstdint>

#include "ref/core/thread_cpu_clock.h"

namespace bdpm {

// The clocks a thread's timers read, in seconds: a steady wall clock (read in user space) and the calling
// thread's CPU clock (a system call). Tests give others.
struct TimerClocks {
    double (*wallSeconds)();
    double (*cpuSeconds)();
};

inline double steadyWallSeconds() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
inline constexpr TimerClocks kSystemClocks{steadyWallSeconds, threadCpuSeconds};

// A thread's latest clock readings within one run of the pool. A thread runs a run's jobs back to back, so
// the end of one timed stretch is the start of its next: one reading of the thread CPU clock per stretch
// instead of two (with jobs of 512 pixels, 280 an iteration at the speed settings instead of 550; 150 with
// today's 1024, `strace -c`). A reading is a system call, about 1.3 us on the 2-core VM of paper_notes.md
// section 8, where the wall clock is read in user space.
struct ThreadClock {
    TimerClocks clocks = kSystemClocks;
    uint64_t run = 0;  // the pool run the readings were taken in; 0: none yet, or the last one stalled
    double wall = 0, cpu = 0;
};

// Wall and thread CPU time of one phase on one thread.
struct PhaseTimer {
    double wall = 0, cpu = 0;
    // A stretch's closing CPU reading lies between two wall readings. Whatever the thread ran between the CPU
    // reading and the wall reading after it counts in the next stretch's CPU time but not in its wall time,
    // so when the two wall readings are this far apart (the reading stalled: an interrupt, the VM's vCPU
    // taken away), the next stretch reads both clocks afresh. A stalled reading's CPU time then goes to no
    // phase, and no phase's CPU time exceeds its wall time by more than this per stretch. (A 1.5 ms stall in
    // CI once put a merge step's CPU time at 2.7 ms against 1.2 ms of wall time.)
    static constexpr double kLongestChainedReading = 50e-6;

    template <class Work>
    void time(ThreadClock& clock, uint64_t run, Work&& work) {
        // The first stretch of a run on this thread reads the clocks: before it the thread may have waited.
        if (clock.run != run) {
            clock.run = run;
            clock.wall = clock.clocks.wallSeconds();
            clock.cpu = clock.clocks.cpuSeconds();
        }
        const double wallStart = clock.wall, cpuStart = clock.cpu;
        work();
        const double beforeCpuReading = clock.clocks.wallSeconds();
        clock.cpu = clock.clocks.cpuSeconds();
        clock.wall = clock.clocks.wallSeconds();
        cpu += clock.cpu - cpuStart;
        wall += clock.wall - wallStart;
        if (clock.wall - beforeCpuReading >= kLongestChainedReading) clock.run = 0;
    }
};

}  // namespace bdpm
