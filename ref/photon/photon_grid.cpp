// Photon hash grid build: bounds, cell size with a rounding margin, and a stable counting sort by bucket.
#include "ref/photon/photon_grid.h"

#include <algorithm>
#include <cstddef>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace bdpm {

namespace {

// How many sort entries ahead the placement asks for the lines it will read and write.
constexpr size_t kPlacementAhead = 16;
// How many bytes ahead a part's sort by range asks for the lines of each range's entries.
constexpr uintptr_t kEntryStoresAhead = 512;

std::string formatRadius(double value) {
    std::ostringstream text;
    text << std::setprecision(17) << value;
    return text.str();
}

}  // namespace

uint64_t PhotonGrid::tableSizeFor(size_t photonCount) {
    // Smallest power of two >= 4 * photonCount (at least 1): buckets hold 0.125-0.25 photon on average, so a
    // query's buckets add fewer photons of other cells to those it tests. Against 2x, merge CPU 1.07 at the
    // speed settings and 1.29 at N_L = 10^4 with R = 0.0015; 8x costs the build more than it saves on the
    // larger grid (paper_notes.md section 8, stop 31).
    uint64_t size = 1;
    while (size < 4 * static_cast<uint64_t>(photonCount)) size <<= 1;
    return size;
}

void PhotonGrid::build(const std::vector<Photon>& photons, double queryRadius) {
    const ParallelFor serial = [](size_t partCount, const std::function<void(size_t)>& body) {
        for (size_t part = 0; part < partCount; ++part) body(part);
    };
    buildFromSpans({Span{photons.data(), nullptr, photons.size(), 0}}, queryRadius, 1, serial);
}

PhotonGrid::Frame PhotonGrid::frameAround(const Bounds3& box, double queryRadius) {
    if (!(queryRadius > 0) || !std::isfinite(queryRadius))
        throw std::invalid_argument("PhotonGrid::build: query radius must be finite and > 0, got " +
                                    formatRadius(queryRadius));
    Frame frame;
    frame.origin = box.empty() ? Vec3() : box.lower;
    frame.upper = box.empty() ? Vec3() : box.upper;
    const double extent = box.largestEdge();
    // Cell edge 2R, widened by a relative 1e-9 and by 64 ulps of the extent: the cell coordinates of a
    // photon and of a centre each carry ~3 roundings relative to the extent (plus one for the corner),
    // so a photon the distance test accepts still falls in the 2x2x2 block around the nearest corner.
    // The ulp term also keeps extent / cellSize below 2^46, far from the int64 and 2^53 limits.
    constexpr double kEpsilon = std::numeric_limits<double>::epsilon();
    frame.buildRadius = queryRadius;
    frame.cellSize = 2 * queryRadius * (1 + 1e-9) + 64 * kEpsilon * (extent + queryRadius);
    frame.inverseCellSize = 1 / frame.cellSize;
    return frame;
}

bool PhotonGrid::cellKeys(const Frame& frame, const std::vector<Photon>& photons,
                          std::vector<uint32_t>& keys) {
    keys.resize(photons.size());
    size_t k = 0;
    bool admitted = true;
#if defined(__AVX512F__) && defined(__AVX512DQ__)
    // 8 photons at a time in 64-bit lanes, with cellKey's and Frame::admits' operations in their order, so
    // the same keys and the same answer (cellKey in a loop took 6 ns a photon; GCC does not vectorise it,
    // for its floor).
    static_assert(sizeof(Photon) == 8 * sizeof(double) && offsetof(Photon, position) == 0,
                  "a photon's coordinates 8 doubles apart");
    typedef double DoubleLanes __attribute__((vector_size(8 * sizeof(double))));
    typedef int64_t SignedLanes __attribute__((vector_size(8 * sizeof(int64_t))));
    typedef uint32_t KeyLanes __attribute__((vector_size(8 * sizeof(uint32_t))));
    const __m512i photonStride = _mm512_setr_epi64(0, 8, 16, 24, 32, 40, 48, 56);
    const uint64_t multiplier[3] = {kGridHashX, kGridHashY, kGridHashZ};
    constexpr double kLargest = std::numeric_limits<double>::max();
    SignedLanes outside = {};
    for (; k + 8 <= photons.size(); k += 8) {
        const double* const first = &photons[k].position.x;
        CellLanes key = {}, subCell = {};
        SignedLanes finite = ~SignedLanes{}, inside = ~SignedLanes{};
        for (int axis = 0; axis < 3; ++axis) {
            const DoubleLanes value = (DoubleLanes)_mm512_mask_i64gather_pd(
                _mm512_setzero_pd(), 0xFF, photonStride, first + axis, sizeof(double));
            // floorToCell: NaN and values below the limit go to the lower limit.
            DoubleLanes cellUnits = (value - frame.origin[axis]) * frame.inverseCellSize;
            cellUnits = cellUnits >= -kCellCoordinateLimit ? cellUnits : -kCellCoordinateLimit;
            cellUnits = cellUnits > kCellCoordinateLimit ? kCellCoordinateLimit : cellUnits;
            const DoubleLanes floored = (DoubleLanes)_mm512_maskz_roundscale_pd(
                0xFF, (__m512d)cellUnits, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
            const SignedLanes cell = __builtin_convertvector(floored, SignedLanes);
            // unmaskedCellHash's terms.
            key += (CellLanes)(cell >> 1) * multiplier[axis];
            subCell |= (CellLanes)(cell & 1) << (2 - axis);
            finite &= (value >= -kLargest) & (value <= kLargest);
            inside &= (value >= frame.origin[axis]) & (value <= frame.upper[axis]);
        }
        mix(key);
        const KeyLanes lowBits = __builtin_convertvector((key << 3) | subCell, KeyLanes);
        std::memcpy(keys.data() + k, &lowBits, sizeof lowBits);
        outside |= finite & ~inside;
    }
    for (int lane = 0; lane < 8; ++lane) admitted &= outside[lane] == 0;
#endif
    for (; k < photons.size(); ++k) {
        keys[k] = cellKey(frame, photons[k].position);
        admitted &= frame.admits(photons[k].position);
    }
    return admitted;
}

uint32_t PhotonGrid::runningSumsReference(uint32_t* counts, size_t count, uint32_t start) {
    for (size_t k = 0; k < count; ++k) {
        start += counts[k];
        counts[k] = start;
    }
    return start;
}

uint32_t PhotonGrid::runningSums(uint32_t* counts, size_t count, uint32_t start) {
    size_t k = 0;
#if defined(__AVX512F__)
    // 16 counts at a time: their prefix within the register by four shifted adds (by 1, 2, 4 and 8 lanes,
    // zeros shifted in), then the sum so far in every lane. The scalar loop is one dependent add per bucket,
    // and the table has four to eight buckets per photon. Integer sums, so the same values in any order.
    // (The zero-masking forms with every lane kept: GCC 12's unmasked ones warn of an uninitialized
    // pass-through.)
    constexpr __mmask16 kAllLanes = 0xFFFF;
    const __m512i zero = _mm512_setzero_si512(), lastLane = _mm512_set1_epi32(15);
    __m512i carry = _mm512_set1_epi32(static_cast<int>(start));
    for (; k + 16 <= count; k += 16) {
        __m512i sums = _mm512_loadu_si512(counts + k);
        sums = _mm512_add_epi32(sums, _mm512_maskz_alignr_epi32(kAllLanes, sums, zero, 15));
        sums = _mm512_add_epi32(sums, _mm512_maskz_alignr_epi32(kAllLanes, sums, zero, 14));
        sums = _mm512_add_epi32(sums, _mm512_maskz_alignr_epi32(kAllLanes, sums, zero, 12));
        sums = _mm512_add_epi32(sums, _mm512_maskz_alignr_epi32(kAllLanes, sums, zero, 8));
        sums = _mm512_add_epi32(sums, carry);
        _mm512_storeu_si512(counts + k, sums);
        carry = _mm512_maskz_permutexvar_epi32(kAllLanes, lastLane, sums);
    }
    start = static_cast<uint32_t>(_mm512_cvtsi512_si32(carry));
#endif
    return runningSumsReference(counts + k, count - k, start);
}

void PhotonGrid::reserve(size_t photonCount, size_t partCount) {
    tested_.resize(photonCount);
    rest_.resize(photonCount);
    cellStart_.resize(tableSizeFor(photonCount) + 1);
    photonBucket_.resize(photonCount);
    if (partCount > 1) sortEntries_.resize(photonCount);  // one part sorts nothing (buildFromSpans)
    const size_t parts = std::max<size_t>(1, partCount);
    partRanges_.resize(parts * rangeRowStride(parts));
}

std::vector<PhotonGrid::Span> PhotonGrid::spansOf(const std::vector<std::vector<Photon>>& chunks,
                                                  const std::vector<std::vector<uint32_t>>* keys) {
    if (keys && keys->size() != chunks.size())
        throw std::invalid_argument("PhotonGrid::build: " + std::to_string(keys->size()) +
                                    " key chunks for " + std::to_string(chunks.size()) + " photon chunks");
    std::vector<Span> spans;
    size_t total = 0;
    for (size_t c = 0; c < chunks.size(); ++c) {
        if (keys && (*keys)[c].size() != chunks[c].size())
            throw std::invalid_argument("PhotonGrid::build: chunk " + std::to_string(c) + " has " +
                                        std::to_string(chunks[c].size()) + " photons and " +
                                        std::to_string((*keys)[c].size()) + " keys");
        spans.push_back({chunks[c].data(), keys ? (*keys)[c].data() : nullptr, chunks[c].size(), total});
        total += chunks[c].size();
    }
    return spans;
}

void PhotonGrid::build(const std::vector<std::vector<Photon>>& chunks, double queryRadius, size_t partCount,
                       const ParallelFor& parallelFor) {
    buildFromSpans(spansOf(chunks, nullptr), queryRadius, partCount, parallelFor);
}

void PhotonGrid::build(const std::vector<std::vector<Photon>>& chunks,
                       const std::vector<std::vector<uint32_t>>& keys, const Frame& frame, size_t partCount,
                       const ParallelFor& parallelFor) {
    buildInFrame(spansOf(chunks, &keys), frame, partCount, parallelFor);
}

void PhotonGrid::buildFromSpans(const std::vector<Span>& spans, double queryRadius, size_t partCount,
                                const ParallelFor& parallelFor) {
    const size_t parts = std::max<size_t>(1, std::min(partCount, spans.size()));
    // Part p owns spans [p * spans.size() / parts, (p + 1) * spans.size() / parts), as in buildInFrame.
    auto firstSpan = [&](size_t part) { return part * spans.size() / parts; };
    // Bounds of the finite positions; a non-finite photon is never within a finite distance, so it only
    // has to land in some valid cell (the clamped one).
    std::vector<Bounds3> partBounds(parts);
    parallelFor(parts, [&](size_t part) {
        for (size_t s = firstSpan(part); s < firstSpan(part + 1); ++s)
            for (size_t k = 0; k < spans[s].count; ++k)
                if (isFinite(spans[s].photons[k].position))
                    partBounds[part].extend(spans[s].photons[k].position);
    });
    Bounds3 bounds;
    for (const Bounds3& b : partBounds)
        if (!b.empty()) bounds.extend(b);
    buildInFrame(spans, frameAround(bounds, queryRadius), partCount, parallelFor);
}

void PhotonGrid::buildInFrame(const std::vector<Span>& spans, const Frame& frame, size_t partCount,
                              const ParallelFor& parallelFor) {
    size_t photonCount = 0;
    for (const Span& span : spans) photonCount += span.count;
    // Bucket offsets and buckets are uint32, and the table holds up to 8x the photons (at most 2^32 buckets).
    if (photonCount > (size_t{1} << 30))
        throw std::invalid_argument("PhotonGrid::build: too many photons: " + std::to_string(photonCount));
    const size_t parts = std::max<size_t>(1, std::min(partCount, spans.size()));
    // Part p owns spans [firstSpan(p), firstSpan(p + 1)).
    auto firstSpan = [&](size_t part) { return part * spans.size() / parts; };
    auto forEachPhoton = [&](size_t part, auto&& visit) {
        for (size_t s = firstSpan(part); s < firstSpan(part + 1); ++s)
            for (size_t k = 0; k < spans[s].count; ++k) visit(spans[s].firstIndex + k, spans[s].photons[k]);
    };
    frame_ = frame;

    const uint64_t tableSize = tableSizeFor(photonCount);
    tableMask_ = tableSize - 1;
    int tableBits = 0;
    while ((uint64_t(1) << tableBits) < tableSize) ++tableBits;

    // A stable counting sort by bucket in two passes, so that no two threads write the same cache lines:
    // parts that each scatter their photons over the whole sorted array write lines the other core writes
    // too, and that build took as long on 2 threads as on 1 (paper_notes.md section 8). The buckets fall
    // into `parts` ranges of consecutive buckets, one per thread. First each part sorts its photons by range,
    // stably, into its own stretch of sortEntries_ (the stretch of its input indices) ... With one part the
    // sort by range is the input order, so the range reads the photons and their buckets as they are.
    const bool inputOrder = parts == 1;
    const size_t ranges = parts;
    const size_t stride = rangeRowStride(ranges);
    auto rangeOf = [&](uint64_t bucket) { return static_cast<size_t>((bucket * ranges) >> tableBits); };
    auto firstBucket = [&](size_t range) { return (range * tableSize + ranges - 1) / ranges; };
    photonBucket_.resize(photonCount);
    if (!inputOrder) sortEntries_.resize(photonCount);
    partRanges_.resize(parts * stride);
    parallelFor(parts, [&](size_t part) {
        // Row part of partRanges_: the part's photons per range, then where each range starts in sortEntries_
        // (rows are whole cache lines apart).
        size_t* const row = partRanges_.data() + part * stride;
        std::fill(row, row + ranges + 1, size_t{0});
        const size_t partFirst = firstSpan(part) < spans.size() ? spans[firstSpan(part)].firstIndex : 0;
        // Each photon's bucket: from its key (the photon itself is not read), or hashed from its position.
        for (size_t s = firstSpan(part); s < firstSpan(part + 1); ++s) {
            const Span& span = spans[s];
            for (size_t k = 0; k < span.count; ++k) {
                const uint64_t bucket = span.keys
                                            ? span.keys[k] & tableMask_
                                            : cellHash(cellCoordinate(frame_, span.photons[k].position.x, 0),
                                                       cellCoordinate(frame_, span.photons[k].position.y, 1),
                                                       cellCoordinate(frame_, span.photons[k].position.z, 2));
                photonBucket_[span.firstIndex + k] = static_cast<uint32_t>(bucket);
                ++row[rangeOf(bucket) + 1];
            }
        }
        row[0] = partFirst;
        for (size_t range = 0; range < ranges; ++range) row[range + 1] += row[range];
        if (inputOrder) return;
        // row[range] is now the range's first entry; placing advances it to the next range's first.
        const uintptr_t entriesEnd = reinterpret_cast<uintptr_t>(sortEntries_.data() + sortEntries_.size());
        forEachPhoton(part, [&](size_t index, const Photon& photon) {
            const uint32_t bucket = photonBucket_[index];
            size_t& next = row[rangeOf(bucket)];
            // The entries' lines were last read by the other ranges' threads: asked for ahead, for writing.
            const uintptr_t ahead =
                reinterpret_cast<uintptr_t>(sortEntries_.data() + next) + kEntryStoresAhead;
            if (ahead < entriesEnd) __builtin_prefetch(reinterpret_cast<const void*>(ahead), 1);
            SortEntry& entry = sortEntries_[next++];
            entry.photon = &photon;
            entry.bucket = bucket;
        });
        // row[range] is now the range's end; shifted up by one, row[range] and row[range + 1] are its start
        // and end.
        for (size_t range = ranges; range-- > 0;) row[range + 1] = row[range];
        row[0] = partFirst;
    });
    // ... then each range counts its buckets' photons, turns the counts into bucket ends (its first slot is
    // the number of photons in the ranges before it) and places its photons from the last one back, so that
    // each bucket ends at its start and keeps input order (parts in order, each in input order).
    std::vector<uint64_t> rangeStart(ranges + 1, 0);
    for (size_t range = 0; range < ranges; ++range) {
        rangeStart[range + 1] = rangeStart[range];
        for (size_t part = 0; part < parts; ++part) {
            const size_t* row = partRanges_.data() + part * stride;
            rangeStart[range + 1] += row[range + 1] - row[range];
        }
    }
    cellStart_.resize(tableSize + 1);
    tested_.resize(photonCount);
    rest_.resize(photonCount);
    // Field by field: a part built whole and copied is read back by a wide load that cannot be forwarded
    // from its narrower stores.
    auto place = [&](uint32_t slot, const Photon& photon) {
        TestedPart& tested = tested_[slot];
        tested.position = photon.position;
        tested.lightPathIndex = photon.lightPathIndex;
        tested.generation = photon.generation;
        RestPart& rest = rest_[slot];
        rest.incidentDirection = photon.incidentDirection;
        rest.power = photon.power;
    };
    // Asks, for writing, for the lines of slot counts[bucket] - 1: where the bucket's next photon to be
    // placed goes, unless others of the bucket come first (then nearby). Inside the arrays: a photon not yet
    // placed keeps its bucket's count above its slot.
    auto askForSlotLines = [&](const uint32_t* counts, uint32_t bucket) {
        const uint32_t slot = counts[bucket] - 1;
        __builtin_prefetch(&tested_[slot], 1);
        __builtin_prefetch(&rest_[slot], 1);
    };
    parallelFor(ranges, [&](size_t range) {
        // The range's buckets in cellStart_ itself: their counts, then their ends, then their starts.
        uint32_t* const counts = cellStart_.data();
        std::fill(counts + firstBucket(range), counts + firstBucket(range + 1), 0u);
        if (inputOrder) {
            for (size_t k = 0; k < photonCount; ++k) ++counts[photonBucket_[k]];
        } else {
            for (size_t part = 0; part < parts; ++part) {
                const size_t* row = partRanges_.data() + part * stride;
                for (size_t k = row[range]; k < row[range + 1]; ++k) ++counts[sortEntries_[k].bucket];
            }
        }
        runningSums(counts + firstBucket(range), firstBucket(range + 1) - firstBucket(range),
                    static_cast<uint32_t>(rangeStart[range]));
        if (inputOrder) {
            for (size_t s = spans.size(); s-- > 0;)
                for (size_t k = spans[s].count; k-- > 0;) {
                    const size_t index = spans[s].firstIndex + k;
                    if (index >= kPlacementAhead)
                        askForSlotLines(counts, photonBucket_[index - kPlacementAhead]);
                    place(--counts[photonBucket_[index]], spans[s].photons[k]);
                }
            return;
        }
        for (size_t part = parts; part-- > 0;) {
            const size_t* row = partRanges_.data() + part * stride;
            for (size_t k = row[range + 1]; k-- > row[range];) {
                // The lines of a photon kPlacementAhead entries on: its input (the other part's may be in the
                // other core's cache) and where it goes.
                if (k >= row[range] + kPlacementAhead) {
                    const SortEntry& later = sortEntries_[k - kPlacementAhead];
                    __builtin_prefetch(later.photon);
                    askForSlotLines(counts, later.bucket);
                }
                const SortEntry& entry = sortEntries_[k];
                place(--counts[entry.bucket], *entry.photon);
            }
        }
    });
    cellStart_[tableSize] = static_cast<uint32_t>(photonCount);
}

}  // namespace bdpm
