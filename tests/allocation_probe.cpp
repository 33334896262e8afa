#include "tests/allocation_probe.h"

#include <cstdlib>
#include <new>

#if defined(__SANITIZE_ADDRESS__)
#define BDPM_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define BDPM_ASAN 1
#endif
#endif

namespace bdpm::test {
namespace {

struct ProbeState {
    bool active = false;
    uint64_t refuseAbove = 0;
    uint64_t requested = 0;
    uint64_t largest = 0;
};

thread_local ProbeState probeState;

}  // namespace

AllocationProbe::AllocationProbe(uint64_t refuseAbove) { probeState = ProbeState{true, refuseAbove, 0, 0}; }
AllocationProbe::~AllocationProbe() { probeState.active = false; }

uint64_t AllocationProbe::requestedBytes() const { return probeState.requested; }
uint64_t AllocationProbe::largestRequest() const { return probeState.largest; }

#ifdef BDPM_ASAN
bool AllocationProbe::available() { return false; }
#else
bool AllocationProbe::available() { return true; }

namespace {

// Counts a request while a probe is alive; throws for one above its limit.
void count(std::size_t size) {
    ProbeState& state = probeState;
    if (!state.active) return;
    state.requested += size;
    if (size > state.largest) state.largest = size;
    if (size > state.refuseAbove) throw std::bad_alloc();
}

void* allocate(std::size_t size) {
    count(size);
    void* memory = std::malloc(size == 0 ? 1 : size);
    if (memory == nullptr) throw std::bad_alloc();
    return memory;
}

// The over-aligned form (types declared alignas(32) and up, such as the photon grid's parts), counted alike.
void* allocateAligned(std::size_t size, std::align_val_t alignment) {
    count(size);
    const std::size_t align = static_cast<std::size_t>(alignment);
    // aligned_alloc wants a size that is a multiple of the alignment.
    void* memory = std::aligned_alloc(align, (size + align - 1) / align * align + (size == 0 ? align : 0));
    if (memory == nullptr) throw std::bad_alloc();
    return memory;
}

}  // namespace
#endif

}  // namespace bdpm::test

#ifndef BDPM_ASAN
// The replaceable allocation functions ([new.delete]), plain and over-aligned.
void* operator new(std::size_t size) { return bdpm::test::allocate(size); }
void* operator new[](std::size_t size) { return bdpm::test::allocate(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
    try {
        return bdpm::test::allocate(size);
    } catch (const std::bad_alloc&) {
        return nullptr;
    }
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
    try {
        return bdpm::test::allocate(size);
    } catch (const std::bad_alloc&) {
        return nullptr;
    }
}
void operator delete(void* memory) noexcept { std::free(memory); }
void operator delete[](void* memory) noexcept { std::free(memory); }
void operator delete(void* memory, std::size_t) noexcept { std::free(memory); }
void operator delete[](void* memory, std::size_t) noexcept { std::free(memory); }
void operator delete(void* memory, const std::nothrow_t&) noexcept { std::free(memory); }
void operator delete[](void* memory, const std::nothrow_t&) noexcept { std::free(memory); }
void* operator new(std::size_t size, std::align_val_t alignment) {
    return bdpm::test::allocateAligned(size, alignment);
}
void* operator new[](std::size_t size, std::align_val_t alignment) {
    return bdpm::test::allocateAligned(size, alignment);
}
void* operator new(std::size_t size, std::align_val_t alignment, const std::nothrow_t&) noexcept {
    try {
        return bdpm::test::allocateAligned(size, alignment);
    } catch (const std::bad_alloc&) {
        return nullptr;
    }
}
void* operator new[](std::size_t size, std::align_val_t alignment, const std::nothrow_t&) noexcept {
    try {
        return bdpm::test::allocateAligned(size, alignment);
    } catch (const std::bad_alloc&) {
        return nullptr;
    }
}
void operator delete(void* memory, std::align_val_t) noexcept { std::free(memory); }
void operator delete[](void* memory, std::align_val_t) noexcept { std::free(memory); }
void operator delete(void* memory, std::size_t, std::align_val_t) noexcept { std::free(memory); }
void operator delete[](void* memory, std::size_t, std::align_val_t) noexcept { std::free(memory); }
void operator delete(void* memory, std::align_val_t, const std::nothrow_t&) noexcept { std::free(memory); }
void operator delete[](void* memory, std::align_val_t, const std::nothrow_t&) noexcept { std::free(memory); }
#endif
