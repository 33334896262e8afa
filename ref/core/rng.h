// Counter-based random numbers: every value is a pure function of
// (seed, iteration, role, path index, dimension), so images do not depend on threads or schedule.
#pragma once

#include <cstdint>

namespace bdpm {

// The independent uses of random numbers inside one iteration.
enum class RngRole : uint32_t {
    LightPath = 1,
    CameraPath = 2,
    CameraRayCount = 3,  // fractional / stochastic rounding of N_C(p)
    ReferencePath = 4,   // the path tracer
    Test = 5,
};

// SplitMix64 finaliser: a bijective 64-bit mixer with full avalanche.
inline uint64_t mix64(uint64_t z) {
    z += 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

// The stream of one path: next() returns the values for dimensions 0, 1, 2, ...
class PathRng {
public:
    PathRng(uint64_t seed, uint64_t iteration, RngRole role, uint64_t pathIndex)
        : key_(keyOf(streamsPrefix(seed, iteration, role), pathIndex)) {}

    // A stream's key in two steps, for code that starts many streams of one (seed, iteration, role) in one
    // loop: the part they share, then each path's key; and a stream from its key, at a dimension.
    static uint64_t streamsPrefix(uint64_t seed, uint64_t iteration, RngRole role) {
        return mix64(mix64(mix64(seed) ^ iteration) ^ static_cast<uint64_t>(role));
    }
    static uint64_t keyOf(uint64_t prefix, uint64_t pathIndex) { return mix64(prefix ^ pathIndex); }
    static PathRng fromKey(uint64_t key, uint64_t dimension) { return PathRng(key, dimension); }

    // Uniform in [0, 1) with 53 random bits.
    double uniform() { return uniformOf(key_, dimension_++); }
    // The value of a given dimension, without advancing the stream.
    double uniformAt(uint64_t dimension) const { return uniformOf(key_, dimension); }
    uint64_t dimension() const { return dimension_; }
    // For code that draws many streams' values in one loop (a wavefront's lanes): the stream's key, the value
    // of (key, dimension), and moving the stream on past values drawn that way.
    uint64_t key() const { return key_; }
    static double uniformOf(uint64_t key, uint64_t dimension) {
        return static_cast<double>(mix64(key ^ mix64(dimension)) >> 11) * 0x1.0p-53;
    }
    void skip(uint64_t count) { dimension_ += count; }

private:
    PathRng(uint64_t key, uint64_t dimension) : key_(key), dimension_(dimension) {}
    uint64_t key_;
    uint64_t dimension_ = 0;
};

}  // namespace bdpm
