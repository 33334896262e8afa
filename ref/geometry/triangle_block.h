// Eight triangles in structure-of-arrays doubles, and the watertight test of one ray against all of them in
// SIMD registers of the target's width: the flat scan's whole work and the wide BVH's leaf test. The
// arithmetic is watertight.h's, operation for operation, so every lane decides as the scalar test does.
#pragma once

#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "ref/geometry/watertight.h"

namespace bdpm {

struct alignas(64) TriangleBlock {
    static constexpr int kLanes = 8;
    // coordinate[vertex][axis][lane]. Padding lanes hold a point triangle (det = 0: never hit).
    double coordinate[3][3][kLanes];
    int64_t index[kLanes];  // input index of each lane's triangle; padding: the largest int64
};

// Packs triangles[0, count) (at most kLanes), whose input indices are indices[0, count), into one block.
inline TriangleBlock packTriangles(const Triangle* triangles, const uint32_t* indices, size_t count) {
    TriangleBlock block;
    for (int lane = 0; lane < TriangleBlock::kLanes; ++lane) {
        const bool real = static_cast<size_t>(lane) < count;
        // Padding: a point triangle at the first vertex of the first triangle has det = 0 for every ray.
        const Triangle& source = triangles[real ? lane : 0];
        const Vec3 vertices[3] = {source.p0, real ? source.p1 : source.p0, real ? source.p2 : source.p0};
        for (int vertex = 0; vertex < 3; ++vertex)
            for (int axis = 0; axis < 3; ++axis)
                block.coordinate[vertex][axis][lane] = vertices[vertex][axis];
        block.index[lane] = real ? indices[lane] : std::numeric_limits<int64_t>::max();
    }
    return block;
}

namespace simd {

// The doubles one SIMD register holds on the target (GCC/Clang vector extension); a block is
// kLanes / kVectorLanes registers wide.
#if defined(__AVX512F__)
constexpr int kVectorLanes = 8;
#elif defined(__AVX__)
constexpr int kVectorLanes = 4;
#else
constexpr int kVectorLanes = 2;
#endif
typedef double DoubleV __attribute__((vector_size(kVectorLanes * sizeof(double))));
typedef int64_t IntV __attribute__((vector_size(kVectorLanes * sizeof(int64_t))));
static_assert(TriangleBlock::kLanes % kVectorLanes == 0, "a block is whole registers");

template <class V, class T>
inline V load(const T* lanes) {
    V v;
    std::memcpy(&v, lanes, sizeof v);
    return v;
}

// Branch-free reduction over the lanes.
inline bool anyLane(IntV v) {
    int64_t any = 0;
    for (int lane = 0; lane < kVectorLanes; ++lane) any |= v[lane];
    return any != 0;
}

// The per-ray constants of the block test, in the dominant-axis frame Kz.
template <int Kz>
struct BlockRay {
    explicit BlockRay(const Ray& ray) : frame(watertight::makeShearFrame<Kz>(ray)) {
        constexpr int kx = (Kz + 1) % 3, ky = (Kz + 2) % 3;
        ox = watertight::component<kx>(ray.origin);
        oy = watertight::component<ky>(ray.origin);
        oz = watertight::component<Kz>(ray.origin);
        skipped = IntV{} + static_cast<int64_t>(ray.originTriangle);
    }
    watertight::ShearFrame frame;
    double ox, oy, oz;
    IntV skipped;
};

// watertight.h's test in lanes, operation for operation (hitTriangle after the translation): from the
// vertices a, b, c translated to the ray origin, components along kx, ky and Kz, and the shear. Sets the edge
// functions v, w, det and the hit distance t of each lane and returns the mask of lanes hit with t > 0 (edge
// functions of one sign with zeros inside; not edge-on). The flat scan's lanes are triangles (one ray), the
// packets' lanes are rays (one triangle).
inline IntV shearedHitLanes(DoubleV ax, DoubleV ay, DoubleV az, DoubleV bx, DoubleV by, DoubleV bz,
                            DoubleV cx, DoubleV cy, DoubleV cz, DoubleV sx, DoubleV sy, DoubleV sz,
                            DoubleV& t, DoubleV& v, DoubleV& w, DoubleV& det) {
    const DoubleV shearedAx = ax - sx * az, shearedAy = ay - sy * az;
    const DoubleV shearedBx = bx - sx * bz, shearedBy = by - sy * bz;
    const DoubleV shearedCx = cx - sx * cz, shearedCy = cy - sy * cz;
    const DoubleV u = shearedCx * shearedBy - shearedCy * shearedBx;
    v = shearedAx * shearedCy - shearedAy * shearedCx;
    w = shearedBx * shearedAy - shearedBy * shearedAx;
    const IntV negative = (u < 0) | (v < 0) | (w < 0);
    const IntV positive = (u > 0) | (v > 0) | (w > 0);
    det = u + v + w;
    t = (u * (sz * az) + v * (sz * bz) + w * (sz * cz)) / det;
    return ~(negative & positive) & (det != 0) & (t > 0);
}

// One register's worth of a block, lanes [first, first + kVectorLanes): the hit distance t and the edge
// functions v, w, det of each lane; the result is the mask of lanes the ray hits with t > 0 (shearedHitLanes)
// that are not the ray's origin triangle.
template <int Kz>
inline IntV testLanes(const TriangleBlock& block, int first, const BlockRay<Kz>& r, DoubleV& t, DoubleV& v,
                      DoubleV& w, DoubleV& det, IntV& index) {
    constexpr int kx = (Kz + 1) % 3, ky = (Kz + 2) % 3;
    // Broadcast as x - 0, which is x for every x: 0 + x would turn a shear of -0 into +0, and with it the
    // sign of a zero edge function, which the scalar test keeps.
    const DoubleV shear[3] = {r.frame.shearX - DoubleV{}, r.frame.shearY - DoubleV{},
                              r.frame.shearZ - DoubleV{}};
    DoubleV translated[3][3];  // [vertex][kx, ky, Kz]
    for (int vertex = 0; vertex < 3; ++vertex) {
        translated[vertex][0] = load<DoubleV>(block.coordinate[vertex][kx] + first) - r.ox;
        translated[vertex][1] = load<DoubleV>(block.coordinate[vertex][ky] + first) - r.oy;
        translated[vertex][2] = load<DoubleV>(block.coordinate[vertex][Kz] + first) - r.oz;
    }
    const IntV hit = shearedHitLanes(translated[0][0], translated[0][1], translated[0][2], translated[1][0],
                                     translated[1][1], translated[1][2], translated[2][0], translated[2][1],
                                     translated[2][2], shear[0], shear[1], shear[2], t, v, w, det);
    index = load<IntV>(block.index + first);
    return hit & (index != r.skipped);
}

}  // namespace simd
}  // namespace bdpm
