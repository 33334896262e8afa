// What one call allocates: the test program replaces the global operator new so that, while a probe is alive,
// every request of this thread is counted. The fuzz tests bound what one input may allocate with it.
// Under AddressSanitizer, which owns operator new, there is no count (available() is false); ASan's own
// allocation limit applies there instead.
#pragma once

#include <cstdint>

namespace bdpm::test {

class AllocationProbe {
public:
    // A request above refuseAbove throws std::bad_alloc without allocating (it is still counted), so that a
    // reader asking for terabytes fails the test instead of the machine.
    explicit AllocationProbe(uint64_t refuseAbove);
    ~AllocationProbe();
    AllocationProbe(const AllocationProbe&) = delete;
    AllocationProbe& operator=(const AllocationProbe&) = delete;

    static bool available();
    uint64_t requestedBytes() const;  // sum of all requests since construction
    uint64_t largestRequest() const;
};

}  // namespace bdpm::test
