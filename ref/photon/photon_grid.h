// Uniform hash grid over the photons of one iteration, for fixed-radius range queries
// [METHOD.md section 2, step 2].
#pragma once

#include <cassert>
#include <cmath>
#include <cstdint>
#include <vector>

#include "ref/photon/photon.h"

namespace bdpm {

class PhotonGrid {
public:
    PhotonGrid() = default;

    // Builds the grid over photons (copied, reordered by bucket, input order kept within a bucket) for
    // queries of radius up to queryRadius. The cell edge is at least 2 * queryRadius, so a query touches
    // at most 2x2x2 cells. Throws std::invalid_argument when queryRadius is not finite and positive.
    void build(const std::vector<Photon>& photons, double queryRadius);

    // Calls visit(const Photon&) for every photon with |position - centre| <= radius, where
    // radius <= the build radius, and dot(incidentDirection, frontNormal) < 0 (light arriving
    // from the front side of the query surface). Order is deterministic: by ascending bucket, then by
    // input order. Returns the number of photons whose distance was tested. Allocates nothing.
    template <class Visitor>
    uint64_t query(const Vec3& centre, const Vec3& frontNormal, double radius, Visitor&& visit) const;

    const std::vector<Photon>& photons() const { return photons_; }
    double cellSize() const { return cellSize_; }
    double buildRadius() const { return buildRadius_; }
    size_t tableSize() const { return cellStart_.empty() ? 0 : cellStart_.size() - 1; }

private:
    // Cell coordinates are clamped to +-2^50, where double holds every integer and int64 cannot overflow.
    static constexpr double kCellCoordinateLimit = 1125899906842624.0;

    static int64_t floorToCell(double cellUnits);
    static uint64_t mixHash(uint64_t key);
    uint64_t cellHash(int64_t ix, int64_t iy, int64_t iz) const;
    int64_t cellCoordinate(double value, int axis) const;

    std::vector<Photon> photons_;      // sorted by hash bucket
    std::vector<uint32_t> cellStart_;  // bucket b holds photons_[cellStart_[b], cellStart_[b + 1])
    Vec3 origin_;                      // lower corner of the finite photon positions' bounds
    double buildRadius_ = 0;
    double cellSize_ = 1;
    double inverseCellSize_ = 1;
    uint64_t tableMask_ = 0;
};

// Per-axis multipliers of the cell hash: large odd 64-bit constants, so that neighbouring cells spread.
constexpr uint64_t kGridHashX = 0x9E3779B97F4A7C15ull;
constexpr uint64_t kGridHashY = 0xC2B2AE3D27D4EB4Full;
constexpr uint64_t kGridHashZ = 0x165667B19E3779F9ull;

inline int64_t PhotonGrid::floorToCell(double cellUnits) {
    // NaN goes to the lower limit, so it yields a valid (and never matching) cell.
    if (!(cellUnits >= -kCellCoordinateLimit)) cellUnits = -kCellCoordinateLimit;
    if (cellUnits > kCellCoordinateLimit) cellUnits = kCellCoordinateLimit;
    return static_cast<int64_t>(std::floor(cellUnits));
}

inline uint64_t PhotonGrid::mixHash(uint64_t key) {
    // MurmurHash3 64-bit finaliser: every input bit affects the low bits kept by the mask.
    key ^= key >> 33;
    key *= 0xFF51AFD7ED558CCDull;
    key ^= key >> 33;
    key *= 0xC4CEB9FE1A85EC53ull;
    key ^= key >> 33;
    return key;
}

inline uint64_t PhotonGrid::cellHash(int64_t ix, int64_t iy, int64_t iz) const {
    const uint64_t key = static_cast<uint64_t>(ix) * kGridHashX + static_cast<uint64_t>(iy) * kGridHashY +
                         static_cast<uint64_t>(iz) * kGridHashZ;
    return mixHash(key) & tableMask_;
}

inline int64_t PhotonGrid::cellCoordinate(double value, int axis) const {
    return floorToCell((value - origin_[axis]) * inverseCellSize_);
}

template <class Visitor>
uint64_t PhotonGrid::query(const Vec3& centre, const Vec3& frontNormal, double radius,
                           Visitor&& visit) const {
    if (cellStart_.empty()) return 0;
    assert(!(radius > buildRadius_));

    // Nearest cell corner per axis: the sphere lies in the cells corner - 1 and corner along each axis.
    int64_t corner[3];
    for (int axis = 0; axis < 3; ++axis)
        corner[axis] = floorToCell((centre[axis] - origin_[axis]) * inverseCellSize_ + 0.5);

    // The hash is linear before mixing, so the 8 keys are sums of per-axis terms.
    uint64_t termX[2], termY[2], termZ[2];
    for (int side = 0; side < 2; ++side) {
        termX[side] = static_cast<uint64_t>(corner[0] - 1 + side) * kGridHashX;
        termY[side] = static_cast<uint64_t>(corner[1] - 1 + side) * kGridHashY;
        termZ[side] = static_cast<uint64_t>(corner[2] - 1 + side) * kGridHashZ;
    }

    // Distinct buckets in ascending order (insertion sort with deduplication; at most 8).
    uint64_t buckets[8];
    int bucketCount = 0;
    for (int cell = 0; cell < 8; ++cell) {
        const uint64_t bucket =
            mixHash(termX[cell & 1] + termY[(cell >> 1) & 1] + termZ[cell >> 2]) & tableMask_;
        int slot = bucketCount;
        while (slot > 0 && buckets[slot - 1] > bucket) --slot;
        if (slot > 0 && buckets[slot - 1] == bucket) continue;
        for (int moved = bucketCount; moved > slot; --moved) buckets[moved] = buckets[moved - 1];
        buckets[slot] = bucket;
        ++bucketCount;
    }

    const double radiusSquared = radius * radius;
    uint64_t testedCount = 0;
    for (int index = 0; index < bucketCount; ++index) {
        const uint32_t begin = cellStart_[buckets[index]];
        const uint32_t end = cellStart_[buckets[index] + 1];
        testedCount += end - begin;
        for (uint32_t photonIndex = begin; photonIndex < end; ++photonIndex) {
            const Photon& photon = photons_[photonIndex];
            if (lengthSquared(photon.position - centre) <= radiusSquared &&
                dot(photon.incidentDirection, frontNormal) < 0)
                visit(photon);
        }
    }
    return testedCount;
}

}  // namespace bdpm
