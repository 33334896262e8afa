// CPU time of the calling thread: what a phase costs whatever else the machine runs.
#pragma once

#include <time.h>

namespace bdpm {

// CLOCK_THREAD_CPUTIME_ID in seconds (a system call of well under a microsecond: read per job or per pixel,
// never per ray or query).
inline double threadCpuSeconds() {
    timespec now;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
    return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

}  // namespace bdpm
