// The memory this process has used: its peak resident set (VmHWM of /proc/self/status), which every summary
// records next to the memory estimate made before the run (ref/render/memory_estimate.h).
#pragma once

#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>

namespace bdpm {

// Peak resident bytes of this process so far; 0 where /proc/self/status is not readable.
inline uint64_t peakResidentBytes() {
    std::ifstream status("/proc/self/status");
    for (std::string line; std::getline(status, line);) {
        if (line.rfind("VmHWM:", 0) != 0) continue;
        std::istringstream words(line.substr(6));
        uint64_t kibibytes = 0;
        std::string unit;
        if (words >> kibibytes >> unit && unit == "kB") return kibibytes * 1024;
    }
    return 0;
}

}  // namespace bdpm
