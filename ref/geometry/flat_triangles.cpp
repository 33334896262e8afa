// The flat scan: edge functions of kLanes triangles per step, then the hit distance for the few that pass.
#include "ref/geometry/flat_triangles.h"

#include <algorithm>
#include <limits>

#include "ref/geometry/triangle_block.h"
#include "ref/geometry/watertight.h"

namespace bdpm {

using namespace watertight;

FlatTriangles::FlatTriangles(const std::vector<Triangle>& triangles) {
    std::vector<uint32_t> order(triangles.size());
    for (size_t k = 0; k < order.size(); ++k) order[k] = static_cast<uint32_t>(k);
    for (size_t first = 0; first < triangles.size(); first += TriangleBlock::kLanes)
        blocks_.push_back(packTriangles(triangles.data() + first, order.data() + first,
                                        std::min<size_t>(TriangleBlock::kLanes, triangles.size() - first)));
}

template <int Kz, bool AnyHit>
bool FlatTriangles::scan(const Ray& ray, Hit& hit) const {
    using namespace simd;
    const BlockRay<Kz> blockRay(ray);
    // Per lane: the closest hit among the triangles of that lane (strictly closer, so the earlier one, the
    // lower index, keeps a tie), its index and edge functions.
    DoubleV laneT = DoubleV{} + ray.tMax;
    IntV laneIndex = IntV{} + std::numeric_limits<int64_t>::max();
    DoubleV laneV{}, laneW{}, laneDet{};
    for (const TriangleBlock& block : blocks_) {
        for (int first = 0; first < TriangleBlock::kLanes; first += kVectorLanes) {
            DoubleV t, v, w, det;
            IntV index;
            const IntV closer = testLanes<Kz>(block, first, blockRay, t, v, w, det, index) & (t < laneT);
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
    return withDominantAxis(ray.direction,
                            [&](auto axis) { return scan<decltype(axis)::value, false>(ray, hit); });
}

bool FlatTriangles::occluded(const Ray& ray) const {
    if (blocks_.empty()) return false;
    Hit unused;
    return withDominantAxis(ray.direction,
                            [&](auto axis) { return scan<decltype(axis)::value, true>(ray, unused); });
}

}  // namespace bdpm
