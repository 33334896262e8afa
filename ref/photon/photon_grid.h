// Uniform hash grid over the photons of one iteration, for fixed-radius range queries
// [paper_notes.md section 1, "Photon grid"]; built in parallel.
#pragma once

#include <cassert>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <vector>

#if defined(__AVX512CD__)
#include <immintrin.h>
#endif

#include "ref/photon/photon.h"

namespace bdpm {

// Runs body(part) for every part in [0, partCount), in any order and on any threads; returns when all are
// done.
using ParallelFor = std::function<void(size_t partCount, const std::function<void(size_t part)>& body)>;

class PhotonGrid {
public:
    PhotonGrid() = default;

    // Builds the grid over photons (copied, reordered by bucket, input order kept within a bucket) for
    // queries of radius up to queryRadius. The cell edge is at least 2 * queryRadius, so a query touches
    // at most 2x2x2 cells. Throws std::invalid_argument when queryRadius is not finite and positive.
    void build(const std::vector<Photon>& photons, double queryRadius);
    // The same over the concatenation of chunks (in order), in partCount parts run by parallelFor: each part,
    // a run of whole chunks, hashes its photons and sorts them by bucket range; then each range (as many as
    // parts) counts and places its own buckets' photons. The result is that of the serial build whatever
    // partCount is (a stable counting sort has one result). The scratch is 20 bytes a photon whatever
    // partCount is, 4 with one part (which has nothing to sort by range).
    void build(const std::vector<std::vector<Photon>>& chunks, double queryRadius, size_t partCount,
               const ParallelFor& parallelFor);

    // Where the cells lie: a box's lower corner (the origin) and the cell size for queries of radius up to
    // buildRadius. build(photons, ...) takes the frame of the photons' own bounds. A caller that knows ahead
    // a box that holds the photons (the scene's) fixes the frame before they exist, takes each photon's
    // cellKey while the photon is in its cache, and builds from the keys: that build reads no photon until it
    // places it, where the other reads each twice from memory first (its bounds, then its cell).
    struct Frame {
        Vec3 origin;                 // the box's lower corner
        double inverseCellSize = 1;  // 1 / cellSize: what a cell coordinate multiplies by
        double cellSize = 1;
        double buildRadius = 0;
        Vec3 upper;  // the box's upper corner
        // Whether a photon at position may be built with this frame's keys: inside the box, or not finite (a
        // non-finite photon is never within a finite distance, so any valid cell does).
        bool admits(const Vec3& position) const {
            if (!isFinite(position)) return true;
            for (int axis = 0; axis < 3; ++axis)
                if (!(position[axis] >= origin[axis] && position[axis] <= upper[axis])) return false;
            return true;
        }
    };
    // The frame of a box that holds the photons, as build takes it from their bounds: the cell edge is 2R
    // widened by the rounding margin, which grows with the box's size. Throws std::invalid_argument when
    // queryRadius is not finite and positive.
    static Frame frameAround(const Bounds3& box, double queryRadius);
    // A photon's cell key in a frame: its cell's hash before the table's mask, the low 32 bits (all that a
    // table of up to 2^32 buckets keeps).
    static uint32_t cellKey(const Frame& frame, const Vec3& position);
    // The keys of photons into keys (resized); returns whether the frame admits every photon.
    static bool cellKeys(const Frame& frame, const std::vector<Photon>& photons, std::vector<uint32_t>& keys);
    // The build over chunks (as above) in a fixed frame, with keys[c][k] the cellKey of chunks[c][k]; the
    // frame must admit every photon (cellKeys says whether it does). Its result is that of build over the
    // photons with the frame's origin and cell size. Throws std::invalid_argument when the keys do not match
    // the chunks.
    void build(const std::vector<std::vector<Photon>>& chunks, const std::vector<std::vector<uint32_t>>& keys,
               const Frame& frame, size_t partCount, const ParallelFor& parallelFor);

    // Sizes (and touches) the build's arrays for photonCount photons in partCount parts, so that a first
    // build of about that size pays no allocation or page faults.
    void reserve(size_t photonCount, size_t partCount);

    // Calls visit(const Photon&) for every photon with |position - centre| <= radius, where
    // radius <= the build radius, and dot(incidentDirection, frontNormal) < 0 (light arriving
    // from the front side of the query surface). Order is deterministic: by cell of the 2x2x2 block, then
    // by input order. Returns the number of photons whose distance was tested. Allocates nothing.
    template <class Visitor>
    uint64_t query(const Vec3& centre, const Vec3& frontNormal, double radius, Visitor&& visit) const {
        return query(cellsAround(centre), centre, frontNormal, radius, visit);
    }

    // A query in two steps, so that a caller can locate the cells of later queries and ask the memory for
    // what they will read while it runs this one (query(centre, ...) is cellsAround, then query(cells, ...)).
    struct Cells {
        uint64_t buckets[8];  // the distinct buckets of the query's 2x2x2 block, in cell order (x slowest)
        int count = 0;
    };
    Cells cellsAround(const Vec3& centre) const;
    // The distinct values of bucket[0..8), in order of first appearance: what cellsAround keeps of its 8
    // cells' buckets in a table of fewer than 8 buckets, where cells share them (a shared bucket is visited
    // once; larger tables never put two cells of a block in one bucket). distinctBuckets runs cellsAround's
    // code (AVX-512 conflict detection where the build has it); distinctBucketsReference is the scalar loop
    // it replaces, which other builds run.
    static Cells distinctBuckets(const uint64_t (&bucket)[8]);
    static Cells distinctBucketsReference(const uint64_t (&bucket)[8]);
    template <class Visitor>
    uint64_t query(const Cells& cells, const Vec3& centre, const Vec3& frontNormal, double radius,
                   Visitor&& visit) const;
    // Prefetches the bucket starts of cells; once they have arrived, prefetchPhotons the first photons of
    // each bucket. Both change nothing but the cache.
    void prefetchBucketStarts(const Cells& cells) const {
        for (int index = 0; index < cells.count; ++index)
            __builtin_prefetch(&cellStart_[cells.buckets[index]]);
    }
    void prefetchPhotons(const Cells& cells) const {
        // The first photon's tested part and its rest (read if it lies within the radius): 32 bytes aligned
        // to 32 each, within one line.
        for (int index = 0; index < cells.count; ++index) {
            const uint32_t first = cellStart_[cells.buckets[index]];
            __builtin_prefetch(&tested_[first]);
            __builtin_prefetch(&rest_[first]);
        }
    }

    // The stored photons, sorted by bucket.
    size_t photonCount() const { return tested_.size(); }
    Photon photon(size_t index) const {
        Photon photon;
        photon.position = tested_[index].position;
        photon.lightPathIndex = tested_[index].lightPathIndex;
        photon.generation = tested_[index].generation;
        photon.incidentDirection = rest_[index].incidentDirection;
        photon.power = rest_[index].power;
        return photon;
    }
    double cellSize() const { return frame_.cellSize; }
    double buildRadius() const { return frame_.buildRadius; }
    size_t tableSize() const { return cellStart_.empty() ? 0 : cellStart_.size() - 1; }
    // Bytes that queries read from: the sorted photons and the bucket starts.
    size_t footprintBytes() const {
        return photonCount() * kBytesPerPhoton + cellStart_.size() * sizeof(uint32_t);
    }
    // counts[0..count) into running sums from start (counts[k] becomes start + counts[0] + ... + counts[k],
    // modulo 2^32); returns the last sum (start when count is 0). What the build turns its bucket counts into
    // bucket ends with: runningSums in AVX-512 lanes where the build has them, runningSumsReference the
    // scalar loop, which other builds run.
    static uint32_t runningSums(uint32_t* counts, size_t count, uint32_t start);
    static uint32_t runningSumsReference(uint32_t* counts, size_t count, uint32_t start);
    // A stored photon's bytes: its tested part and the rest.
    static constexpr size_t kBytesPerPhoton = 64;
    // The bucket table's size for photonCount photons: the smallest power of two >= 4 * photonCount, 4 bytes
    // an entry (the bucket starts; the build counts in it too).
    static uint64_t tableSizeFor(size_t photonCount);
    // The build's scratch per photon: its bucket and its sort entry (the bucket only, with one part).
    static constexpr size_t kSortBytesPerPhoton = 20;

private:
    struct Span {
        const Photon* photons;
        const uint32_t* keys;  // the photons' cell keys, or null: the build hashes their positions
        size_t count;
        size_t firstIndex;  // index of photons[0] in the concatenation
    };
    // The chunks as spans of their concatenation, with their keys when given (keys must match the chunks:
    // std::invalid_argument otherwise).
    static std::vector<Span> spansOf(const std::vector<std::vector<Photon>>& chunks,
                                     const std::vector<std::vector<uint32_t>>* keys);
    // The build over the concatenated spans: in the frame of their bounds (a pass over their positions), or
    // in a given one.
    void buildFromSpans(const std::vector<Span>& spans, double queryRadius, size_t partCount,
                        const ParallelFor& parallelFor);
    void buildInFrame(const std::vector<Span>& spans, const Frame& frame, size_t partCount,
                      const ParallelFor& parallelFor);

    // Cell coordinates are clamped to +-2^50, where double holds every integer and int64 cannot overflow.
    static constexpr double kCellCoordinateLimit = 1125899906842624.0;

    static int64_t floorToCell(double cellUnits);
    static uint64_t mixHash(uint64_t key);
    // Eight 64-bit lanes (one AVX-512 register): a query's 8 cells.
    typedef uint64_t CellLanes __attribute__((vector_size(8 * sizeof(uint64_t))));
    static Cells distinctBucketsOf(CellLanes bucketLanes);
    // mixHash in place, of one key or of a vector of keys (lane by lane).
    template <class Key>
    static void mix(Key& key);
    // A cell's hash, before the table's mask and after it.
    static uint64_t unmaskedCellHash(int64_t ix, int64_t iy, int64_t iz);
    uint64_t cellHash(int64_t ix, int64_t iy, int64_t iz) const {
        return unmaskedCellHash(ix, iy, iz) & tableMask_;
    }
    static int64_t cellCoordinate(const Frame& frame, double value, int axis);

    // The photons sorted by hash bucket, in two arrays: what a query tests for every photon of its cells,
    // two to a cache line, and the rest, read only for the photons within the radius (a query at the speed
    // settings tests 5.2 and merges 0.4, paper_notes.md section 8).
    struct alignas(32) TestedPart {
        Vec3 position;
        uint32_t lightPathIndex;
        uint16_t generation;
    };
    struct alignas(32) RestPart {
        Vec3 incidentDirection;
        double power;
    };
    static_assert(sizeof(TestedPart) + sizeof(RestPart) == kBytesPerPhoton, "two 32-byte parts");
    std::vector<TestedPart> tested_;
    std::vector<RestPart> rest_;
    std::vector<uint32_t> cellStart_;  // bucket b holds photons [cellStart_[b], cellStart_[b + 1])
    uint64_t tableMask_ = 0;
    Frame frame_;  // the finite photon positions' bounds, or the caller's box
    // Build scratch, kept so that steady iterations allocate nothing.
    struct SortEntry {
        const Photon* photon;
        uint32_t bucket;
    };
    static_assert(sizeof(uint32_t) + sizeof(SortEntry) == kSortBytesPerPhoton, "the scratch per photon");
    std::vector<uint32_t> photonBucket_;  // bucket of each input photon
    // Each part's photons by bucket range, in input order within a range.
    std::vector<SortEntry> sortEntries_;
    // Per part, rangeRowStride apart: where each range's entries start in sortEntries_, and where the last
    // ends. The parts count into these rows, so rows are whole cache lines apart (with a line to spare, for
    // the array's alignment).
    std::vector<size_t> partRanges_;
    static size_t rangeRowStride(size_t ranges) { return (ranges + 1 + 7) / 8 * 8 + 8; }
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

template <class Key>
inline void PhotonGrid::mix(Key& key) {
    // MurmurHash3 64-bit finaliser: every input bit affects the low bits kept by the mask.
    key ^= key >> 33;
    key *= 0xFF51AFD7ED558CCDull;
    key ^= key >> 33;
    key *= 0xC4CEB9FE1A85EC53ull;
    key ^= key >> 33;
}

inline uint64_t PhotonGrid::mixHash(uint64_t key) {
    mix(key);
    return key;
}

inline uint64_t PhotonGrid::unmaskedCellHash(int64_t ix, int64_t iy, int64_t iz) {
    // The 2x2x2 cells of a super-cell (coordinates >> 1) share one hash and take 8 consecutive buckets, so
    // a query's block, which lies in 1 to 8 super-cells (3.4 on average), reads few cache lines of cellStart_
    // and few runs of photons_.
    const uint64_t key = static_cast<uint64_t>(ix >> 1) * kGridHashX +
                         static_cast<uint64_t>(iy >> 1) * kGridHashY +
                         static_cast<uint64_t>(iz >> 1) * kGridHashZ;
    const uint64_t subCell = static_cast<uint64_t>(((ix & 1) << 2) | ((iy & 1) << 1) | (iz & 1));
    return (mixHash(key) << 3) | subCell;
}

inline int64_t PhotonGrid::cellCoordinate(const Frame& frame, double value, int axis) {
    return floorToCell((value - frame.origin[axis]) * frame.inverseCellSize);
}

inline uint32_t PhotonGrid::cellKey(const Frame& frame, const Vec3& position) {
    return static_cast<uint32_t>(unmaskedCellHash(cellCoordinate(frame, position.x, 0),
                                                  cellCoordinate(frame, position.y, 1),
                                                  cellCoordinate(frame, position.z, 2)));
}

inline PhotonGrid::Cells PhotonGrid::cellsAround(const Vec3& centre) const {
    if (cellStart_.empty()) return Cells();

    // Nearest cell corner per axis: the sphere lies in the cells corner - 1 and corner along each axis.
    int64_t corner[3];
    for (int axis = 0; axis < 3; ++axis)
        corner[axis] = floorToCell((centre[axis] - frame_.origin[axis]) * frame_.inverseCellSize + 0.5);

    // Per axis the block's cells corner - 1 and corner: their super-cells' hash terms (equal when both lie in
    // one super-cell) and their sub-cell bits.
    const uint64_t multiplier[3] = {kGridHashX, kGridHashY, kGridHashZ};
    uint64_t term[3][2], subCellBit[3][2];
    for (int axis = 0; axis < 3; ++axis) {
        for (int side = 0; side < 2; ++side) {
            const int64_t cell = corner[axis] - 1 + side;
            term[axis][side] = static_cast<uint64_t>(cell >> 1) * multiplier[axis];
            subCellBit[axis][side] = static_cast<uint64_t>(cell & 1) << (2 - axis);
        }
    }
    // cellHash of each of the 8 cells, in cell order (x slowest), all 8 at once in 64-bit lanes (one AVX-512
    // register): hashing each distinct super-cell once took branches that mispredict, and cost more
    // (paper_notes.md section 8).
    const CellLanes termX = {term[0][0], term[0][0], term[0][0], term[0][0],
                             term[0][1], term[0][1], term[0][1], term[0][1]};
    const CellLanes termY = {term[1][0], term[1][0], term[1][1], term[1][1],
                             term[1][0], term[1][0], term[1][1], term[1][1]};
    const CellLanes termZ = {term[2][0], term[2][1], term[2][0], term[2][1],
                             term[2][0], term[2][1], term[2][0], term[2][1]};
    const CellLanes subCell = {subCellBit[0][0] | subCellBit[1][0] | subCellBit[2][0],
                               subCellBit[0][0] | subCellBit[1][0] | subCellBit[2][1],
                               subCellBit[0][0] | subCellBit[1][1] | subCellBit[2][0],
                               subCellBit[0][0] | subCellBit[1][1] | subCellBit[2][1],
                               subCellBit[0][1] | subCellBit[1][0] | subCellBit[2][0],
                               subCellBit[0][1] | subCellBit[1][0] | subCellBit[2][1],
                               subCellBit[0][1] | subCellBit[1][1] | subCellBit[2][0],
                               subCellBit[0][1] | subCellBit[1][1] | subCellBit[2][1]};
    CellLanes key = termX + termY + termZ;
    mix(key);
    const CellLanes buckets = ((key << 3) | subCell) & tableMask_;
    // A table of 8 buckets or more keeps the sub-cell bits, which differ between any two cells of the block
    // (corner - 1 and corner differ in parity on every axis): then no two share a bucket. Only tables of 1
    // to 4 buckets (grids of at most one photon) have shared ones to drop.
    if (tableMask_ >= 7) {
        Cells cells;
        std::memcpy(cells.buckets, &buckets, sizeof cells.buckets);
        cells.count = 8;
        return cells;
    }
    return distinctBucketsOf(buckets);
}

inline PhotonGrid::Cells PhotonGrid::distinctBucketsReference(const uint64_t (&bucket)[8]) {
    // Without branches: whether a cell repeats an earlier one cannot be predicted.
    Cells cells;
    for (int cell = 0; cell < 8; ++cell) {
        bool seen = false;
        for (int earlier = 0; earlier < cell; ++earlier) seen |= bucket[earlier] == bucket[cell];
        cells.buckets[cells.count] = bucket[cell];
        cells.count += seen ? 0 : 1;
    }
    return cells;
}

inline PhotonGrid::Cells PhotonGrid::distinctBucketsOf(CellLanes bucketLanes) {
#if defined(__AVX512CD__)
    // Each lane's conflict mask has a bit per earlier lane of equal value: the lanes whose mask is empty are
    // the first appearances, packed down in lane order. With the scalar loop cellsAround took 25 ns, with
    // this 10 (a driver outside the repository, paper_notes.md section 8).
    const __m512i lanes = (__m512i)bucketLanes;
    const __m512i earlierEqual = _mm512_conflict_epi64(lanes);
    const __mmask8 first = _mm512_testn_epi64_mask(earlierEqual, earlierEqual);
    Cells cells;
    _mm512_storeu_si512(cells.buckets, _mm512_maskz_compress_epi64(first, lanes));
    cells.count = __builtin_popcount(first);
    return cells;
#else
    uint64_t bucket[8];
    std::memcpy(bucket, &bucketLanes, sizeof bucket);
    return distinctBucketsReference(bucket);
#endif
}

inline PhotonGrid::Cells PhotonGrid::distinctBuckets(const uint64_t (&bucket)[8]) {
    CellLanes lanes;
    std::memcpy(&lanes, bucket, sizeof lanes);
    return distinctBucketsOf(lanes);
}

template <class Visitor>
uint64_t PhotonGrid::query(const Cells& cells, const Vec3& centre, const Vec3& frontNormal, double radius,
                           Visitor&& visit) const {
    if (cellStart_.empty()) return 0;  // never built: no cells, no build radius
    assert(!(radius > frame_.buildRadius));
    const double radiusSquared = radius * radius;
    uint64_t testedCount = 0;
    for (int index = 0; index < cells.count; ++index) {
        const uint32_t begin = cellStart_[cells.buckets[index]];
        const uint32_t end = cellStart_[cells.buckets[index] + 1];
        testedCount += end - begin;
        for (uint32_t photonIndex = begin; photonIndex < end; ++photonIndex) {
            if (lengthSquared(tested_[photonIndex].position - centre) <= radiusSquared &&
                dot(rest_[photonIndex].incidentDirection, frontNormal) < 0)
                visit(photon(photonIndex));
        }
    }
    return testedCount;
}

}  // namespace bdpm
