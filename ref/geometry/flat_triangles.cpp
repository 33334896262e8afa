// The flat scan: edge functions of kLanes triangles per step, then the hit distance for the few that pass.
#include "ref/geometry/flat_triangles.h"

#include <cstring>
#include <limits>

#include "ref/geometry/watertight.h"

namespace bdpm {

using namespace watertight;

FlatTriangles::FlatTriangles(const std::vector<Triangle>& triangles) : triangleCount_(triangles.size()) {
    blocks_.resize((triangles.size() + kLanes - 1) / kLanes);
    for (size_t index = 0; index < blocks_.size() * kLanes; ++index) {
        // Padding: a point triangle at the first vertex of the last triangle has det = 0 for every ray.
        const Triangle& source = triangles[std::min(index, triangles.size() - 1)];
        const Vec3 vertices[3] = {source.p0, index < triangles.size() ? source.p1 : source.p0,
                                  index < triangles.size() ? source.p2 : source.p0};
        Block& block = blocks_[index / kLanes];
        for (int vertex = 0; vertex < 3; ++vertex)
            for (int axis = 0; axis < 3; ++axis)
                block.coordinate[vertex][axis][index % kLanes] = vertices[vertex][axis];
    }
}

namespace {

// The doubles one SIMD register holds on the target (GCC/Clang vector extension); a block of kLanes
// triangles is kLanes / kVectorLanes registers wide.
#if defined(__AVX512F__)
constexpr int kVectorLanes = 8;
#elif defined(__AVX__)
constexpr int kVectorLanes = 4;
#else
constexpr int kVectorLanes = 2;
#endif
typedef double DoubleV __attribute__((vector_size(kVectorLanes * sizeof(double))));
typedef int64_t IntV __attribute__((vector_size(kVectorLanes * sizeof(int64_t))));
static_assert(FlatTriangles::kLanes % kVectorLanes == 0, "a block is whole registers");

inline DoubleV loadLanes(const double* lanes) {
    DoubleV v;
    std::memcpy(&v, lanes, sizeof v);
    return v;
}

inline IntV laneOffsets() {
    IntV offsets;
    for (int lane = 0; lane < kVectorLanes; ++lane) offsets[lane] = lane;
    return offsets;
}

// Branch-free reductions over the lanes.
inline bool anyLane(IntV v) {
    int64_t any = 0;
    for (int lane = 0; lane < kVectorLanes; ++lane) any |= v[lane];
    return any != 0;
}

}  // namespace

template <int Kz, bool AnyHit>
bool FlatTriangles::scan(const Ray& ray, Hit& hit) const {
    constexpr int kx = (Kz + 1) % 3, ky = (Kz + 2) % 3;
    const ShearFrame frame = makeShearFrame<Kz>(ray);
    const double ox = component<kx>(ray.origin), oy = component<ky>(ray.origin),
                 oz = component<Kz>(ray.origin);
    const double sx = frame.shearX, sy = frame.shearY, sz = frame.shearZ;
    const IntV skipped = IntV{} + static_cast<int64_t>(ray.originTriangle);
    const IntV offsets = laneOffsets();
    // Per lane: the closest hit among the triangles of that lane (strictly closer, so the earlier one, the
    // lower index, keeps a tie), and its index.
    DoubleV laneT = DoubleV{} + ray.tMax;
    IntV laneIndex = IntV{} + std::numeric_limits<int64_t>::max();
    DoubleV laneV{}, laneW{}, laneDet{};  // the closest hit's edge functions, for its barycentrics
    for (size_t blockIndex = 0; blockIndex < blocks_.size(); ++blockIndex) {
        const Block& block = blocks_[blockIndex];
        for (int first = 0; first < kLanes; first += kVectorLanes) {
            // The watertight test's arithmetic, operation for operation, on all lanes at once.
            const DoubleV az = loadLanes(block.coordinate[0][Kz] + first) - oz;
            const DoubleV bz = loadLanes(block.coordinate[1][Kz] + first) - oz;
            const DoubleV cz = loadLanes(block.coordinate[2][Kz] + first) - oz;
            const DoubleV ax = (loadLanes(block.coordinate[0][kx] + first) - ox) - sx * az;
            const DoubleV ay = (loadLanes(block.coordinate[0][ky] + first) - oy) - sy * az;
            const DoubleV bx = (loadLanes(block.coordinate[1][kx] + first) - ox) - sx * bz;
            const DoubleV by = (loadLanes(block.coordinate[1][ky] + first) - oy) - sy * bz;
            const DoubleV cx = (loadLanes(block.coordinate[2][kx] + first) - ox) - sx * cz;
            const DoubleV cy = (loadLanes(block.coordinate[2][ky] + first) - oy) - sy * cz;
            const DoubleV u = cx * by - cy * bx;
            const DoubleV v = ax * cy - ay * cx;
            const DoubleV w = bx * ay - by * ax;
            const IntV negative = (u < 0) | (v < 0) | (w < 0);
            const IntV positive = (u > 0) | (v > 0) | (w > 0);
            const DoubleV det = u + v + w;
            const DoubleV t = (u * (sz * az) + v * (sz * bz) + w * (sz * cz)) / det;
            const IntV index = offsets + static_cast<int64_t>(blockIndex * kLanes + first);
            // Inside (edge functions of one sign, zeros count as inside), not edge-on, in front, closer.
            const IntV closer =
                ~(negative & positive) & (det != 0) & (t > 0) & (t < laneT) & (index != skipped);
            if constexpr (AnyHit) {
                if (anyLane(closer)) return true;
            } else {
                laneT = closer ? t : laneT;
                laneIndex = closer ? index : laneIndex;
                laneV = closer ? v : laneV;
                laneW = closer ? w : laneW;
                laneDet = closer ? det : laneDet;
            }
        }
    }
    if constexpr (AnyHit) {
        return false;
    } else {
        // The closest lane; among equal t the lowest index (branch-free: the lanes are unpredictable).
        double bestT = laneT[0];
        for (int lane = 1; lane < kVectorLanes; ++lane) bestT = laneT[lane] < bestT ? laneT[lane] : bestT;
        int64_t bestIndex = std::numeric_limits<int64_t>::max();
        int bestLane = 0;
        for (int lane = 0; lane < kVectorLanes; ++lane) {
            const bool better = laneT[lane] == bestT && laneIndex[lane] < bestIndex;
            bestIndex = better ? laneIndex[lane] : bestIndex;
            bestLane = better ? lane : bestLane;
        }
        if (bestIndex == std::numeric_limits<int64_t>::max()) return false;
        // The record the scalar test would fill from the same edge functions.
        const EdgeFunctions e{0, laneV[bestLane], laneW[bestLane], laneDet[bestLane], laneT[bestLane]};
        fillHit(e, static_cast<uint32_t>(bestIndex), hit);
        return true;
    }
}

bool FlatTriangles::intersect(const Ray& ray, Hit& hit) const {
    if (blocks_.empty()) return false;
    switch (dominantAxis(ray.direction)) {
        case 0:
            return scan<0, false>(ray, hit);
        case 1:
            return scan<1, false>(ray, hit);
        default:
            return scan<2, false>(ray, hit);
    }
}

bool FlatTriangles::occluded(const Ray& ray) const {
    if (blocks_.empty()) return false;
    Hit unused;
    switch (dominantAxis(ray.direction)) {
        case 0:
            return scan<0, true>(ray, unused);
        case 1:
            return scan<1, true>(ray, unused);
        default:
            return scan<2, true>(ray, unused);
    }
}

}  // namespace bdpm
