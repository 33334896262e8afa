// Photon hash grid build: bounds, cell size with a rounding margin, and a stable counting sort by bucket.
#include "ref/photon/photon_grid.h"

#include <algorithm>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace bdpm {

namespace {

std::string formatRadius(double value) {
    std::ostringstream text;
    text << std::setprecision(17) << value;
    return text.str();
}

}  // namespace

uint64_t PhotonGrid::tableSizeFor(size_t photonCount) {
    // Smallest power of two >= 2 * photonCount (at least 1), so that buckets hold ~0.5 photon on average.
    uint64_t size = 1;
    while (size < 2 * static_cast<uint64_t>(photonCount)) size <<= 1;
    return size;
}

void PhotonGrid::build(const std::vector<Photon>& photons, double queryRadius) {
    const ParallelFor serial = [](size_t partCount, const std::function<void(size_t)>& body) {
        for (size_t part = 0; part < partCount; ++part) body(part);
    };
    buildFromSpans({Span{photons.data(), photons.size(), 0}}, queryRadius, 1, serial);
}

void PhotonGrid::reserve(size_t photonCount, size_t partCount) {
    tested_.resize(photonCount);
    rest_.resize(photonCount);
    photonBucket_.resize(photonCount);
    partCounts_.resize(std::max<size_t>(1, partCount) * tableSizeFor(photonCount));
    cellStart_.resize(tableSizeFor(photonCount) + 1);
}

void PhotonGrid::build(const std::vector<std::vector<Photon>>& chunks, double queryRadius, size_t partCount,
                       const ParallelFor& parallelFor) {
    std::vector<Span> spans;
    size_t total = 0;
    for (const std::vector<Photon>& chunk : chunks) {
        spans.push_back({chunk.data(), chunk.size(), total});
        total += chunk.size();
    }
    buildFromSpans(spans, queryRadius, partCount, parallelFor);
}

void PhotonGrid::buildFromSpans(const std::vector<Span>& spans, double queryRadius, size_t partCount,
                                const ParallelFor& parallelFor) {
    if (!(queryRadius > 0) || !std::isfinite(queryRadius))
        throw std::invalid_argument("PhotonGrid::build: query radius must be finite and > 0, got " +
                                    formatRadius(queryRadius));
    size_t photonCount = 0;
    for (const Span& span : spans) photonCount += span.count;
    // Bucket offsets are uint32 and the table holds 2x the photons.
    if (photonCount > (size_t{1} << 30))
        throw std::invalid_argument("PhotonGrid::build: too many photons: " + std::to_string(photonCount));
    const size_t parts = std::max<size_t>(1, std::min(partCount, spans.size()));
    // Part p owns spans [firstSpan(p), firstSpan(p + 1)).
    auto firstSpan = [&](size_t part) { return part * spans.size() / parts; };
    auto forEachPhoton = [&](size_t part, auto&& visit) {
        for (size_t s = firstSpan(part); s < firstSpan(part + 1); ++s)
            for (size_t k = 0; k < spans[s].count; ++k) visit(spans[s].firstIndex + k, spans[s].photons[k]);
    };

    // Bounds of the finite positions; a non-finite photon is never within a finite distance, so it only
    // has to land in some valid cell (the clamped one).
    std::vector<Bounds3> partBounds(parts);
    parallelFor(parts, [&](size_t part) {
        forEachPhoton(part, [&](size_t, const Photon& photon) {
            if (isFinite(photon.position)) partBounds[part].extend(photon.position);
        });
    });
    Bounds3 bounds;
    for (const Bounds3& b : partBounds)
        if (!b.empty()) {
            bounds.extend(b.lower);
            bounds.extend(b.upper);
        }
    origin_ = bounds.empty() ? Vec3() : bounds.lower;
    const double extent = bounds.largestEdge();

    // Cell edge 2R, widened by a relative 1e-9 and by 64 ulps of the extent: the cell coordinates of a
    // photon and of a centre each carry ~3 roundings relative to the extent (plus one for the corner),
    // so a photon the distance test accepts still falls in the 2x2x2 block around the nearest corner.
    // The ulp term also keeps extent / cellSize below 2^46, far from the int64 and 2^53 limits.
    constexpr double kEpsilon = std::numeric_limits<double>::epsilon();
    buildRadius_ = queryRadius;
    cellSize_ = 2 * queryRadius * (1 + 1e-9) + 64 * kEpsilon * (extent + queryRadius);
    inverseCellSize_ = 1 / cellSize_;

    const uint64_t tableSize = tableSizeFor(photonCount);
    tableMask_ = tableSize - 1;

    // Stable counting sort by bucket: each part counts its photons per bucket ...
    photonBucket_.resize(photonCount);
    partCounts_.resize(parts * tableSize);
    parallelFor(parts, [&](size_t part) {
        uint32_t* counts = partCounts_.data() + part * tableSize;
        std::fill(counts, counts + tableSize, 0u);
        forEachPhoton(part, [&](size_t index, const Photon& photon) {
            const Vec3& position = photon.position;
            const uint64_t bucket = cellHash(cellCoordinate(position.x, 0), cellCoordinate(position.y, 1),
                                             cellCoordinate(position.z, 2));
            photonBucket_[index] = static_cast<uint32_t>(bucket);
            ++counts[bucket];
        });
    });
    // ... the buckets' starts and each part's first slot in each bucket follow by prefix sums over (bucket,
    // part), in bucket ranges: sums per range, then the offsets within each range ...
    cellStart_.resize(tableSize + 1);
    std::vector<uint64_t> rangeStart(parts + 1, 0);
    auto firstBucket = [&](size_t range) { return range * tableSize / parts; };
    parallelFor(parts, [&](size_t range) {
        uint64_t sum = 0;
        for (uint64_t bucket = firstBucket(range); bucket < firstBucket(range + 1); ++bucket)
            for (size_t part = 0; part < parts; ++part) sum += partCounts_[part * tableSize + bucket];
        rangeStart[range + 1] = sum;
    });
    for (size_t range = 0; range < parts; ++range) rangeStart[range + 1] += rangeStart[range];
    parallelFor(parts, [&](size_t range) {
        uint32_t next = static_cast<uint32_t>(rangeStart[range]);
        for (uint64_t bucket = firstBucket(range); bucket < firstBucket(range + 1); ++bucket) {
            cellStart_[bucket] = next;
            for (size_t part = 0; part < parts; ++part) {
                uint32_t& slot = partCounts_[part * tableSize + bucket];
                const uint32_t count = slot;
                slot = next;
                next += count;
            }
        }
    });
    cellStart_[tableSize] = static_cast<uint32_t>(photonCount);
    // ... and each part moves its photons to their slots, keeping input order within a bucket.
    tested_.resize(photonCount);
    rest_.resize(photonCount);
    parallelFor(parts, [&](size_t part) {
        uint32_t* nextSlot = partCounts_.data() + part * tableSize;
        forEachPhoton(part, [&](size_t index, const Photon& photon) {
            const uint32_t slot = nextSlot[photonBucket_[index]]++;
            // Field by field: a part built whole and copied is read back by a wide load that cannot be
            // forwarded from its narrower stores.
            TestedPart& tested = tested_[slot];
            tested.position = photon.position;
            tested.lightPathIndex = photon.lightPathIndex;
            tested.generation = photon.generation;
            RestPart& rest = rest_[slot];
            rest.incidentDirection = photon.incidentDirection;
            rest.power = photon.power;
        });
    });
}

}  // namespace bdpm
