// Photon hash grid build: bounds, cell size with a rounding margin, and a stable counting sort by bucket.
#include "ref/photon/photon_grid.h"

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

uint64_t tableSizeFor(size_t photonCount) {
    // Smallest power of two >= 2 * photonCount (at least 1), so that buckets hold ~0.5 photon on average.
    uint64_t size = 1;
    while (size < 2 * static_cast<uint64_t>(photonCount)) size <<= 1;
    return size;
}

}  // namespace

void PhotonGrid::build(const std::vector<Photon>& photons, double queryRadius) {
    if (!(queryRadius > 0) || !std::isfinite(queryRadius))
        throw std::invalid_argument("PhotonGrid::build: query radius must be finite and > 0, got " +
                                    formatRadius(queryRadius));
    // Bucket offsets are uint32 and the table holds 2x the photons.
    if (photons.size() > (size_t{1} << 30))
        throw std::invalid_argument("PhotonGrid::build: too many photons: " + std::to_string(photons.size()));

    // Bounds of the finite positions; a non-finite photon is never within a finite distance, so it only
    // has to land in some valid cell (the clamped one).
    Bounds3 bounds;
    for (const Photon& photon : photons)
        if (isFinite(photon.position)) bounds.extend(photon.position);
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

    const uint64_t tableSize = tableSizeFor(photons.size());
    tableMask_ = tableSize - 1;

    // Counting sort by bucket, stable: photons of one bucket keep their input order.
    std::vector<uint32_t> photonBucket(photons.size());
    cellStart_.assign(tableSize + 1, 0);
    for (size_t index = 0; index < photons.size(); ++index) {
        const Vec3& position = photons[index].position;
        const uint64_t bucket = cellHash(cellCoordinate(position.x, 0), cellCoordinate(position.y, 1),
                                         cellCoordinate(position.z, 2));
        photonBucket[index] = static_cast<uint32_t>(bucket);
        ++cellStart_[bucket + 1];
    }
    for (uint64_t bucket = 0; bucket < tableSize; ++bucket) cellStart_[bucket + 1] += cellStart_[bucket];

    photons_.resize(photons.size());
    std::vector<uint32_t> nextSlot(cellStart_.begin(), cellStart_.end() - 1);
    for (size_t index = 0; index < photons.size(); ++index)
        photons_[nextSlot[photonBucket[index]]++] = photons[index];
}

}  // namespace bdpm
