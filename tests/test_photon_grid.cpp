// Photon hash grid: range queries against a brute-force scan, degenerate inputs, visiting order, and
// the number of photons a 2x2x2 query tests per photon found.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

#include "ref/camera/camera_paths.h"
#include "ref/photon/photon_grid.h"

namespace bdpm {
namespace {

// Portable uniform doubles from a fixed-seed mt19937_64 (std::uniform_real_distribution is not portable).
class TestRandom {
public:
    explicit TestRandom(uint64_t seed) : engine_(seed) {}
    double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
    double uniform(double low, double high) { return low + (high - low) * uniform(); }
    size_t index(size_t count) { return static_cast<size_t>(engine_() % count); }
    Vec3 unitVector() {
        const double z = uniform(-1, 1);
        const double phi = 2 * kPi * uniform();
        const double s = std::sqrt(std::max(0.0, 1 - z * z));
        return {s * std::cos(phi), s * std::sin(phi), z};
    }

private:
    std::mt19937_64 engine_;
};

enum class CloudKind { Uniform, BoxWalls, Clusters, Duplicates };

// A photon cloud in the cube [lower, lower + size]^3 whose two extreme corners are photons, so its
// bounds (and the scene size) are exactly the cube. Photon identity: lightPathIndex = input index.
std::vector<Photon> makeCloud(CloudKind kind, size_t count, const Vec3& lower, double size, double radius,
                              TestRandom& random) {
    std::vector<Photon> photons;
    const Vec3 upper = lower + Vec3(size, size, size);
    auto add = [&](const Vec3& position) {
        Photon photon;
        photon.position = position;
        photon.incidentDirection = random.unitVector();
        photon.power = 1;
        photon.lightPathIndex = static_cast<uint32_t>(photons.size());
        photons.push_back(photon);
    };
    auto insideCube = [&]() {
        return Vec3(random.uniform(lower.x, upper.x), random.uniform(lower.y, upper.y),
                    random.uniform(lower.z, upper.z));
    };
    add(lower);
    add(upper);
    std::vector<Vec3> seeds;
    for (int seed = 0; seed < 30; ++seed) seeds.push_back(insideCube());
    while (photons.size() < count) {
        Vec3 position = insideCube();
        if (kind == CloudKind::BoxWalls) {
            // On one of the six faces, the coordinate exactly on the plane.
            const int axis = static_cast<int>(random.index(3));
            position[axis] = random.index(2) == 0 ? lower[axis] : upper[axis];
        } else if (kind == CloudKind::Clusters) {
            // Around a seed at the scale of the radius, a fifth of them duplicating an earlier photon.
            if (random.uniform() < 0.2) {
                position = photons[random.index(photons.size())].position;
            } else {
                const Vec3& seed = seeds[random.index(seeds.size())];
                const double spread = 2 * radius;
                position =
                    componentMin(upper, componentMax(lower, seed + Vec3(random.uniform(-spread, spread),
                                                                        random.uniform(-spread, spread),
                                                                        random.uniform(-spread, spread))));
            }
        } else if (kind == CloudKind::Duplicates) {
            position = seeds[random.index(seeds.size())];
        }
        add(position);
    }
    return photons;
}

// The reference: every photon, with the same expression as the grid's test.
std::vector<uint32_t> bruteForce(const std::vector<Photon>& photons, const Vec3& centre,
                                 const Vec3& frontNormal, double radius) {
    std::vector<uint32_t> found;
    for (const Photon& photon : photons)
        if (lengthSquared(photon.position - centre) <= radius * radius &&
            dot(photon.incidentDirection, frontNormal) < 0)
            found.push_back(photon.lightPathIndex);
    std::sort(found.begin(), found.end());
    return found;
}

// Identities in visiting order (not sorted, so duplicates and order stay visible).
std::vector<uint32_t> gridQuery(const PhotonGrid& grid, const Vec3& centre, const Vec3& frontNormal,
                                double radius, uint64_t* testedCount = nullptr) {
    std::vector<uint32_t> visited;
    const uint64_t tested = grid.query(
        centre, frontNormal, radius, [&](const Photon& photon) { visited.push_back(photon.lightPathIndex); });
    if (testedCount) *testedCount = tested;
    return visited;
}

std::vector<uint32_t> sorted(std::vector<uint32_t> values) {
    std::sort(values.begin(), values.end());
    return values;
}

// Random query centres of several kinds: anywhere, near or exactly at a photon, on cell corners and
// faces (computed from cellSize() and the cloud's lower corner, which is the grid's origin).
Vec3 makeQueryCentre(const std::vector<Photon>& photons, const Vec3& lower, double size, double cellSize,
                     double radius, TestRandom& random) {
    const Vec3 photonPosition = photons[random.index(photons.size())].position;
    auto cellBoundary = [&](int axis) {
        const double cell = std::floor((photonPosition[axis] - lower[axis]) / cellSize) + random.index(2);
        return lower[axis] + cellSize * cell;
    };
    switch (random.index(6)) {
        case 0: {
            const double margin = 2 * radius;
            return Vec3(random.uniform(lower.x - margin, lower.x + size + margin),
                        random.uniform(lower.y - margin, lower.y + size + margin),
                        random.uniform(lower.z - margin, lower.z + size + margin));
        }
        case 1:
            return photonPosition +
                   Vec3(random.uniform(-1.5, 1.5), random.uniform(-1.5, 1.5), random.uniform(-1.5, 1.5)) *
                       radius;
        case 2:
            return photonPosition;
        case 3:
            return {cellBoundary(0), cellBoundary(1), cellBoundary(2)};
        case 4: {
            Vec3 centre = photonPosition;
            const int axis = static_cast<int>(random.index(3));
            centre[axis] = cellBoundary(axis);
            return centre;
        }
        default: {
            // Cell centres: the farthest a centre can be from its nearest corner.
            Vec3 centre;
            for (int axis = 0; axis < 3; ++axis) centre[axis] = cellBoundary(axis) + 0.5 * cellSize;
            return centre;
        }
    }
}

struct QueryTally {
    uint64_t queries = 0;
    uint64_t found = 0;
    uint64_t tested = 0;
};

// Builds the grid over photons and compares queryCount random queries with the brute force, as sets.
void checkAgainstBruteForce(const std::vector<Photon>& photons, const Vec3& lower, double size,
                            double buildRadius, int queryCount, TestRandom& random, QueryTally& tally) {
    PhotonGrid grid;
    grid.build(photons, buildRadius);
    REQUIRE(grid.cellSize() >= 2 * buildRadius);
    REQUIRE(grid.photonCount() == photons.size());
    // A power of two in [4N, 8N).
    REQUIRE((grid.tableSize() & (grid.tableSize() - 1)) == 0);
    REQUIRE(grid.tableSize() >= 4 * photons.size());
    REQUIRE(grid.tableSize() < 8 * photons.size());
    for (int query = 0; query < queryCount; ++query) {
        // Half the queries at the build radius, half at a smaller one.
        const double radius = query % 2 == 0 ? buildRadius : buildRadius * random.uniform(0.25, 1.0);
        const Vec3 centre = makeQueryCentre(photons, lower, size, grid.cellSize(), buildRadius, random);
        const Vec3 frontNormal = random.unitVector();
        uint64_t tested = 0;
        const std::vector<uint32_t> visited = gridQuery(grid, centre, frontNormal, radius, &tested);
        const std::vector<uint32_t> expected = bruteForce(photons, centre, frontNormal, radius);
        INFO("build radius " << buildRadius << ", radius " << radius << ", centre " << centre.x << " "
                             << centre.y << " " << centre.z << ", cell size " << grid.cellSize());
        REQUIRE(sorted(visited) == expected);
        REQUIRE(tested >= visited.size());
        REQUIRE(tested <= photons.size());
        ++tally.queries;
        tally.found += visited.size();
        tally.tested += tested;
    }
}

}  // namespace

TEST_CASE("photon grid: range queries equal brute force for random clouds and radii", "[grid]") {
    TestRandom random(20210924);
    const CloudKind kinds[] = {CloudKind::Uniform, CloudKind::BoxWalls, CloudKind::Clusters,
                               CloudKind::Duplicates};
    const double fixedFractions[] = {1e-6, 1e-4, 0.01, 0.0083, 0.0015, 0.3, 1.0, 3.0};
    QueryTally tally;
    for (CloudKind kind : kinds) {
        for (double fraction : fixedFractions) {
            const double size = 2.5;
            const Vec3 lower(-1.25, 0.5, -3);
            const double radius = fraction * size;
            const std::vector<Photon> photons = makeCloud(kind, 1500, lower, size, radius, random);
            checkAgainstBruteForce(photons, lower, size, radius, 200, random, tally);
        }
        for (int trial = 0; trial < 6; ++trial) {
            // Log-uniform between 1e-6 of the scene size and 4 times the scene size.
            const double size = random.uniform(0.1, 10);
            const Vec3 lower(random.uniform(-5, 5), random.uniform(-5, 5), random.uniform(-5, 5));
            const double radius = size * std::pow(10.0, random.uniform(-6, std::log10(4.0)));
            const std::vector<Photon> photons = makeCloud(kind, 1000, lower, size, radius, random);
            checkAgainstBruteForce(photons, lower, size, radius, 200, random, tally);
        }
    }
    // The queries must find something, or the comparison says little.
    REQUIRE(tally.found > tally.queries);
}

TEST_CASE(
    "photon grid: cells that share a bucket are kept once, in cell order, as the scalar reference keeps them",
    "[grid]") {
    // The conflict-detection code (builds with AVX-512 CD) against the scalar loop it replaced, which other
    // builds run (there the two are one code, and the examples and the tiny grids below still check it).
    auto kept = [](const PhotonGrid::Cells& cells) {
        return std::vector<uint64_t>(cells.buckets, cells.buckets + cells.count);
    };
    const uint64_t example[8] = {5, 3, 5, 7, 3, 3, 9, 5};
    REQUIRE(kept(PhotonGrid::distinctBuckets(example)) == std::vector<uint64_t>{5, 3, 7, 9});
    const uint64_t same[8] = {4, 4, 4, 4, 4, 4, 4, 4};
    REQUIRE(kept(PhotonGrid::distinctBuckets(same)) == std::vector<uint64_t>{4});
    const uint64_t distinct[8] = {8, 1, 7, 2, 6, 3, 5, 0};
    REQUIRE(kept(PhotonGrid::distinctBuckets(distinct)) == std::vector<uint64_t>(distinct, distinct + 8));
    // Random patterns of repeats among 8 values (alphabets of 1 to 8 letters, so every count of distinct
    // values), and large values that differ only in high bits.
    TestRandom random(8);
    for (int trial = 0; trial < 100000; ++trial) {
        const uint64_t letters = 1 + trial % 8;
        uint64_t bucket[8];
        for (uint64_t& value : bucket)
            value = (random.index(letters) << (trial % 3 == 0 ? 60 : 0)) + (trial % 5 == 0 ? 1ull << 40 : 0);
        INFO("trial " << trial);
        REQUIRE(kept(PhotonGrid::distinctBuckets(bucket)) ==
                kept(PhotonGrid::distinctBucketsReference(bucket)));
    }
    // Cells share buckets only in tables of fewer than 8: a grid of one photon has 4 buckets, so every
    // query's 8 cells share them, and the photon must still be visited once (a bucket kept twice would visit
    // it twice, and the sorted visits would differ from the brute force). Grids of 2 to 6 photons
    // (makeCloud's two corners and up to 4 more) have 8 to 32 buckets, whose cells never share one (below).
    for (size_t count = 1; count <= 6; ++count) {
        for (int trial = 0; trial < 50; ++trial) {
            std::vector<Photon> photons =
                makeCloud(CloudKind::Clusters, std::max<size_t>(count, 2), {0, 0, 0}, 1, 0.2, random);
            photons.resize(count);
            PhotonGrid grid;
            grid.build(photons, 0.2);
            REQUIRE(grid.tableSize() == (count == 1 ? 4u : PhotonGrid::tableSizeFor(count)));
            for (int query = 0; query < 20; ++query) {
                const Vec3 centre = makeQueryCentre(photons, {0, 0, 0}, 1, grid.cellSize(), 0.2, random);
                const Vec3 frontNormal = random.unitVector();
                REQUIRE(grid.cellsAround(centre).count == (count == 1 ? 4 : 8));
                REQUIRE(sorted(gridQuery(grid, centre, frontNormal, 0.2)) ==
                        bruteForce(photons, centre, frontNormal, 0.2));
            }
        }
    }
}

TEST_CASE("photon grid: the 8 cells of a query's block differ in their keys' low 3 bits", "[grid]") {
    // Why cellsAround keeps all 8 buckets of a table of 8 or more without looking for shared ones: a bucket
    // is the cell key's low bits, whose lowest 3 are the cell's parity on each axis, and the block's cells
    // (corner - 1 and corner on every axis) have the 8 parities. Random blocks far and near the origin.
    TestRandom random(3);
    Bounds3 box;
    box.extend(Vec3(-1e6, -1e6, -1e6));
    box.extend(Vec3(1e6, 1e6, 1e6));
    const PhotonGrid::Frame frame = PhotonGrid::frameAround(box, 0.5);
    for (int trial = 0; trial < 20000; ++trial) {
        const double scale = trial % 2 == 0 ? 1e6 : 10;
        const Vec3 centre(random.uniform(-scale, scale), random.uniform(-scale, scale),
                          random.uniform(-scale, scale));
        // A point in each of the block's 8 cells: half a cell to either side of the nearest cell corner.
        uint32_t seen = 0;
        for (int cell = 0; cell < 8; ++cell) {
            const Vec3 offset((cell >> 2 & 1) - 0.5, (cell >> 1 & 1) - 0.5, (cell & 1) - 0.5);
            Vec3 point;
            for (int axis = 0; axis < 3; ++axis) {
                const double corner =
                    std::floor((centre[axis] - frame.origin[axis]) * frame.inverseCellSize + 0.5);
                point[axis] = frame.origin[axis] + (corner + offset[axis]) * frame.cellSize;
            }
            seen |= 1u << (PhotonGrid::cellKey(frame, point) & 7);
        }
        INFO("trial " << trial);
        REQUIRE(seen == 0xFFu);
    }
}

TEST_CASE("photon grid: far from the origin and radii down to 1e-12 of the scene size", "[grid]") {
    TestRandom random(7);
    const double fractions[] = {1e-12, 1e-9, 1e-6, 1e-3};
    QueryTally tally;
    for (double fraction : fractions) {
        for (CloudKind kind : {CloudKind::Uniform, CloudKind::Clusters, CloudKind::BoxWalls}) {
            const double size = 1;
            const Vec3 lower(1e5, -1e5, 1e5 + 0.5);
            const double radius = fraction * size;
            const std::vector<Photon> photons = makeCloud(kind, 1000, lower, size, radius, random);
            checkAgainstBruteForce(photons, lower, size, radius, 200, random, tally);
        }
    }
    REQUIRE(tally.found > tally.queries);

    // A radius below the spacing of doubles at the photons still finds the photon at the centre itself.
    const Vec3 lower(1e5, 1e5, 1e5);
    const std::vector<Photon> photons = makeCloud(CloudKind::Uniform, 500, lower, 1e-3, 1e-300, random);
    for (double radius : {1e-12, 1e-300}) {
        PhotonGrid grid;
        grid.build(photons, radius);
        REQUIRE(grid.cellSize() >= 2 * radius);
        for (const Photon& photon : photons) {
            const Vec3 frontNormal = -photon.incidentDirection;
            const std::vector<uint32_t> visited = gridQuery(grid, photon.position, frontNormal, radius);
            REQUIRE(sorted(visited) == bruteForce(photons, photon.position, frontNormal, radius));
            REQUIRE(std::count(visited.begin(), visited.end(), photon.lightPathIndex) == 1);
        }
    }
}

TEST_CASE("photon grid: photons at exactly the query radius are included as by the brute force", "[grid]") {
    // Dyadic values make the 3-4-5 distances exact: 0.1875^2 + 0.25^2 == 0.3125^2 in double.
    {
        const double radius = 0.3125;
        const Vec3 centre(0.5, 0.5, 0.5);
        const Vec3 offsets[] = {{0.1875, 0.25, 0}, {-0.25, 0, 0.1875}, {0, -0.3125, 0}, {0, 0, 0.3125}};
        std::vector<Photon> photons;
        for (const Vec3& offset : offsets) {
            for (double stretch : {1.0, 1 + 0x1.0p-40}) {
                // The stretched copy lies just outside the sphere (by far more than a rounding).
                Photon photon;
                photon.position = centre + offset * stretch;
                photon.incidentDirection = {0, 0, -1};
                photon.lightPathIndex = static_cast<uint32_t>(photons.size());
                photons.push_back(photon);
            }
        }
        PhotonGrid grid;
        grid.build(photons, radius);
        const Vec3 frontNormal(0, 0, 1);
        const std::vector<uint32_t> visited = sorted(gridQuery(grid, centre, frontNormal, radius));
        REQUIRE(visited == bruteForce(photons, centre, frontNormal, radius));
        REQUIRE(visited == std::vector<uint32_t>{0, 2, 4, 6});
    }

    // Centres on cell corners, faces and centres, photons at +-R along each axis and on diagonals:
    // whatever the rounding makes of the distance, grid and brute force must agree.
    TestRandom random(99);
    uint64_t exactlyOnSphere = 0;
    // Powers of two make centre +- R and the squared distance exact, so equality occurs; the others do not.
    for (double radius : {0x1.0p-19, 0x1.0p-10, 0.03125, 0.3125, 3e-6, 0.0249}) {
        const double size = 3;
        const Vec3 lower(-7, 1e5, 2);
        std::vector<Photon> bounds = makeCloud(CloudKind::Uniform, 2, lower, size, radius, random);
        PhotonGrid probe;
        probe.build(bounds, radius);
        const double cellSize = probe.cellSize();

        std::vector<Vec3> centres;
        std::vector<Photon> photons = bounds;
        const double cellsPerSide = std::floor(size / cellSize);
        for (int sample = 0; sample < 60; ++sample) {
            Vec3 centre;
            const double shift = sample % 3 == 0 ? 0.0 : (sample % 3 == 1 ? 0.5 : random.uniform());
            for (int axis = 0; axis < 3; ++axis) {
                const double cell = std::floor(random.uniform(1, std::max(1.0, cellsPerSide - 1)));
                centre[axis] = lower[axis] + cellSize * (cell + (axis == sample % 3 ? shift : 0.0));
            }
            centres.push_back(centre);
            for (int axis = 0; axis < 3; ++axis) {
                for (double sign : {-1.0, 1.0}) {
                    Photon photon;
                    photon.position = centre;
                    photon.position[axis] += sign * radius;
                    photon.incidentDirection = {0, -1, 0};
                    photon.lightPathIndex = static_cast<uint32_t>(photons.size());
                    photons.push_back(photon);
                }
            }
            Photon diagonal;
            diagonal.position = centre + Vec3(1, 1, 1) * (radius / std::sqrt(3.0));
            diagonal.incidentDirection = {0, -1, 0};
            diagonal.lightPathIndex = static_cast<uint32_t>(photons.size());
            photons.push_back(diagonal);
        }
        PhotonGrid grid;
        grid.build(photons, radius);
        REQUIRE(grid.cellSize() == cellSize);
        const Vec3 frontNormal(0, 1, 0);
        for (const Vec3& centre : centres) {
            const std::vector<uint32_t> expected = bruteForce(photons, centre, frontNormal, radius);
            REQUIRE(sorted(gridQuery(grid, centre, frontNormal, radius)) == expected);
            for (const Photon& photon : photons)
                if (lengthSquared(photon.position - centre) == radius * radius) ++exactlyOnSphere;
        }
    }
    // The equality case must have occurred, or this section tested only strict inequalities.
    REQUIRE(exactlyOnSphere > 0);
}

TEST_CASE("photon grid: centres next to a cell's midpoint with photons at R across the next boundary",
          "[grid]") {
    // A centre just below a cell's midpoint picks the lower corner, and a photon at distance R then sits
    // within rounding of the far boundary: without a rounding margin on the cell size it is missed.
    TestRandom random(4242);
    uint64_t foundCount = 0;
    for (int trial = 0; trial < 60; ++trial) {
        const double radius = std::pow(10.0, random.uniform(-12, -1));
        const Vec3 lower(random.uniform(-2, 2), random.uniform(-2, 2), random.uniform(-2, 2));
        const double size = 1;
        std::vector<Photon> photons = makeCloud(CloudKind::Uniform, 2, lower, size, radius, random);
        PhotonGrid probe;
        probe.build(photons, radius);
        const double cellSize = probe.cellSize();
        const int axis = trial % 3;
        const double cell = std::floor(random.uniform(1, size / cellSize - 2));
        const double midpoint = lower[axis] + cellSize * (cell + 0.5);
        std::vector<Vec3> centres;
        for (int step = -12; step <= 12; ++step) {
            Vec3 centre = lower + Vec3(0.5, 0.5, 0.5) * size;
            centre[axis] = midpoint;
            for (int ulp = 0; ulp < std::abs(step); ++ulp)
                centre[axis] = std::nextafter(centre[axis], step * 1e300);
            centres.push_back(centre);
            for (double sign : {-1.0, 1.0}) {
                double onSphere = centre[axis] + sign * radius;
                for (int ulp = 0; ulp < 3; ++ulp) onSphere = std::nextafter(onSphere, -sign * 1e300);
                for (int ulp = 0; ulp < 6; ++ulp) {
                    Photon photon;
                    photon.position = centre;
                    photon.position[axis] = onSphere;
                    photon.incidentDirection = {0, 0, -1};
                    photon.lightPathIndex = static_cast<uint32_t>(photons.size());
                    photons.push_back(photon);
                    onSphere = std::nextafter(onSphere, sign * 1e300);
                }
            }
        }
        PhotonGrid grid;
        grid.build(photons, radius);
        REQUIRE(grid.cellSize() == cellSize);
        for (const Vec3& centre : centres) {
            const std::vector<uint32_t> expected = bruteForce(photons, centre, {0, 0, 1}, radius);
            INFO("radius " << radius << ", axis " << axis << ", cell " << cell);
            REQUIRE(sorted(gridQuery(grid, centre, {0, 0, 1}, radius)) == expected);
            foundCount += expected.size();
        }
    }
    REQUIRE(foundCount > 0);
}

TEST_CASE("photon grid: only light arriving from the front side is returned", "[grid]") {
    const Vec3 directions[] = {{0, 0, -1}, {0, 0, 1}, {1, 0, 0}, {0.6, 0, -0.8}, {0.6, 0, 0.8}};
    std::vector<Photon> photons;
    for (const Vec3& direction : directions) {
        Photon photon;
        photon.position = {0.01 * photons.size(), 0, 0};
        photon.incidentDirection = direction;
        photon.lightPathIndex = static_cast<uint32_t>(photons.size());
        photons.push_back(photon);
    }
    PhotonGrid grid;
    grid.build(photons, 0.5);
    // Light travelling down (negative z) reaches a surface facing up; a grazing direction (dot = 0) does not.
    REQUIRE(sorted(gridQuery(grid, {0, 0, 0}, {0, 0, 1}, 0.5)) == std::vector<uint32_t>{0, 3});
    REQUIRE(sorted(gridQuery(grid, {0, 0, 0}, {0, 0, -1}, 0.5)) == std::vector<uint32_t>{1, 4});
    REQUIRE(gridQuery(grid, {0, 0, 0}, {0, 0, 0}, 0.5).empty());
}

TEST_CASE("photon grid: a visited or stored photon carries every field of its input photon", "[grid]") {
    // The grid keeps a photon in two parts (the tested position, the rest); a part paired with another
    // photon's would still pass the identity-only comparisons above. Every field differs between photons
    // here, so any mix-up of parts fails.
    TestRandom random(29);
    std::vector<Photon> photons = makeCloud(CloudKind::Clusters, 3000, {-1, 2, 0.5}, 1.0, 0.02, random);
    for (Photon& photon : photons) {
        photon.power = 1 + photon.lightPathIndex;
        photon.generation = static_cast<uint16_t>(1 + photon.lightPathIndex % 7);
    }
    auto sameFields = [](const Photon& a, const Photon& b) {
        return a.position == b.position && a.incidentDirection == b.incidentDirection && a.power == b.power &&
               a.lightPathIndex == b.lightPathIndex && a.generation == b.generation;
    };
    PhotonGrid grid;
    grid.build(photons, 0.02);
    REQUIRE(grid.photonCount() == photons.size());
    for (size_t k = 0; k < grid.photonCount(); ++k) {
        const Photon stored = grid.photon(k);
        REQUIRE(sameFields(stored, photons[stored.lightPathIndex]));
    }
    uint64_t visited = 0;
    for (int query = 0; query < 300; ++query) {
        const Vec3 centre = photons[random.index(photons.size())].position;
        grid.query(centre, random.unitVector(), 0.02, [&](const Photon& photon) {
            ++visited;
            REQUIRE(sameFields(photon, photons[photon.lightPathIndex]));
        });
    }
    REQUIRE(visited > 500);  // not vacuous: 973 photons visited with these seeds
}

TEST_CASE("photon grid: degenerate inputs", "[grid]") {
    SECTION("zero photons: queries find and test nothing") {
        PhotonGrid grid;
        grid.build({}, 0.1);
        REQUIRE(grid.tableSize() >= 1);
        uint64_t tested = 1;
        REQUIRE(gridQuery(grid, {0, 0, 0}, {0, 0, 1}, 0.1, &tested).empty());
        REQUIRE(tested == 0);
        PhotonGrid unbuilt;
        REQUIRE(gridQuery(unbuilt, {0, 0, 0}, {0, 0, 1}, 0.1, &tested).empty());
        REQUIRE(tested == 0);
    }
    SECTION("a radius larger than the scene finds every front-side photon") {
        TestRandom random(3);
        const std::vector<Photon> photons = makeCloud(CloudKind::BoxWalls, 300, {0, 0, 0}, 1, 10, random);
        PhotonGrid grid;
        grid.build(photons, 10);
        for (const Vec3& centre : {Vec3(0.5, 0.5, 0.5), Vec3(-3, 4, 1), Vec3(0, 0, 0)}) {
            const Vec3 frontNormal(0, 0, 1);
            const std::vector<uint32_t> visited = sorted(gridQuery(grid, centre, frontNormal, 10));
            REQUIRE(visited == bruteForce(photons, centre, frontNormal, 10));
            size_t frontCount = 0;
            for (const Photon& photon : photons) frontCount += photon.incidentDirection.z < 0 ? 1 : 0;
            REQUIRE(visited.size() == frontCount);
        }
    }
    SECTION("non-finite photons and centres are never found and do not disturb the others") {
        TestRandom random(5);
        std::vector<Photon> photons = makeCloud(CloudKind::Uniform, 200, {0, 0, 0}, 1, 0.05, random);
        const double infinity = std::numeric_limits<double>::infinity();
        const double nan = std::numeric_limits<double>::quiet_NaN();
        for (const Vec3& position : {Vec3(nan, 0, 0), Vec3(infinity, 0.5, 0.5), Vec3(0.5, -infinity, 0.5)}) {
            Photon photon;
            photon.position = position;
            photon.incidentDirection = {0, 0, -1};
            photon.lightPathIndex = static_cast<uint32_t>(photons.size());
            photons.push_back(photon);
        }
        PhotonGrid grid;
        grid.build(photons, 0.05);
        // The finite cloud spans the unit cube, so the cell size is set by it alone.
        REQUIRE(grid.cellSize() < 0.11);
        for (int query = 0; query < 200; ++query) {
            const Vec3 centre = photons[random.index(200)].position;
            const Vec3 frontNormal = random.unitVector();
            REQUIRE(sorted(gridQuery(grid, centre, frontNormal, 0.05)) ==
                    bruteForce(photons, centre, frontNormal, 0.05));
        }
        for (const Vec3& centre : {Vec3(nan, 0, 0), Vec3(infinity, 0.5, 0.5), Vec3(1e300, -1e300, 0)})
            REQUIRE(gridQuery(grid, centre, {0, 0, 1}, 0.05).empty());
    }
    SECTION("a radius that is not finite and positive is rejected, naming the value") {
        PhotonGrid grid;
        const std::vector<Photon> photons(3);
        const double nan = std::numeric_limits<double>::quiet_NaN();
        REQUIRE_THROWS_WITH(grid.build(photons, 0.0), Catch::Contains("got 0"));
        REQUIRE_THROWS_WITH(grid.build(photons, -0.25), Catch::Contains("got -0.25"));
        REQUIRE_THROWS_WITH(grid.build(photons, nan), Catch::Contains("got nan"));
        REQUIRE_THROWS_WITH(grid.build(photons, std::numeric_limits<double>::infinity()),
                            Catch::Contains("got inf"));
        REQUIRE_THROWS_AS(grid.build(photons, -1.0), std::invalid_argument);
    }
}

TEST_CASE("photon grid: visiting order is deterministic and keeps input order within a bucket", "[grid]") {
    TestRandom random(11);
    const std::vector<Photon> photons = makeCloud(CloudKind::Clusters, 3000, {0, 0, 0}, 1, 0.01, random);
    PhotonGrid first, second;
    first.build(photons, 0.01);
    second.build(photons, 0.01);
    uint64_t nonEmpty = 0;
    for (int query = 0; query < 500; ++query) {
        const Vec3 centre =
            photons[random.index(photons.size())].position +
            Vec3(random.uniform(-0.01, 0.01), random.uniform(-0.01, 0.01), random.uniform(-0.01, 0.01));
        const Vec3 frontNormal = random.unitVector();
        const std::vector<uint32_t> visited = gridQuery(first, centre, frontNormal, 0.01);
        REQUIRE(visited == gridQuery(second, centre, frontNormal, 0.01));
        nonEmpty += visited.size() > 1 ? 1 : 0;
    }
    REQUIRE(nonEmpty > 100);

    // Photons at one position share a bucket; the stable sort keeps them in increasing input index.
    for (size_t a = 0; a + 1 < first.photonCount(); ++a)
        for (size_t b = a + 1; b < first.photonCount(); ++b)
            if (first.photon(a).position == first.photon(b).position)
                REQUIRE(first.photon(a).lightPathIndex < first.photon(b).lightPathIndex);
}

TEST_CASE("photon grid: photons tested per photon found match the 2x2x2 cell volume", "[grid]") {
    // All light arrives from the front, so found = photons within the sphere. The queries stay 2.5 R
    // inside the cube, where the 2x2x2 block lies inside the cloud. Expected ratio tested/found:
    // block of edge 4R over the sphere (volume cloud) or over its disc (planar cloud), plus hash collisions.
    // The +-10 % (+15 % planar, for collisions) bounds are ~10 standard errors of 2000 queries of ~30
    // photons.
    TestRandom random(2021);
    const size_t photonCount = 20000;
    const int queryCount = 2000;
    auto measure = [&](bool planar, double radius) {
        std::vector<Photon> photons =
            makeCloud(CloudKind::Uniform, photonCount, {0, 0, 0}, 1, radius, random);
        for (Photon& photon : photons) {
            if (planar) photon.position.z = 0.5;
            photon.incidentDirection = {0, 0, -1};
        }
        PhotonGrid grid;
        grid.build(photons, radius);
        double tested = 0, found = 0;
        for (int query = 0; query < queryCount; ++query) {
            const double low = 2.5 * radius, high = 1 - 2.5 * radius;
            const Vec3 centre(random.uniform(low, high), random.uniform(low, high),
                              planar ? 0.5 : random.uniform(low, high));
            uint64_t testedCount = 0;
            found += static_cast<double>(gridQuery(grid, centre, {0, 0, 1}, radius, &testedCount).size());
            tested += static_cast<double>(testedCount);
        }
        return std::make_pair(tested / queryCount, tested / found);
    };
    {
        // R such that a sphere holds ~30 photons: N (4/3) pi R^3 = 30.
        const double radius = std::cbrt(30.0 / (photonCount * 4.0 / 3.0 * kPi));
        const auto measured = measure(false, radius);
        const double expected = 64 / (4.0 / 3.0 * kPi);
        WARN("[grid] volume cloud: " << measured.first << " photons tested per query, tested/found "
                                     << measured.second << " (2x2x2 cells: 48/pi = " << expected << ")");
        REQUIRE(measured.second > 0.9 * expected);
        REQUIRE(measured.second < 1.1 * expected);
    }
    {
        // Photons on the plane z = 0.5: N pi R^2 = 30.
        const double radius = std::sqrt(30.0 / (photonCount * kPi));
        const auto measured = measure(true, radius);
        const double expected = 16 / kPi;
        WARN("[grid] planar cloud: " << measured.first << " photons tested per query, tested/found "
                                     << measured.second << " (2x2 cells: 16/pi = " << expected << ")");
        REQUIRE(measured.second > 0.9 * expected);
        REQUIRE(measured.second < 1.15 * expected);
    }
}

}  // namespace bdpm

namespace bdpm {

TEST_CASE("photon grid: the bucket counts' running sums equal the scalar reference's", "[grid]") {
    // The AVX-512 scan (builds with AVX-512 F) against the scalar loop, which other builds run (there the two
    // are one code, and the example still checks it). Lengths around the register's 16 lanes and long
    // ones, starts that make the sums wrap past 2^32 as the scalar uint32 sums do, and the table's counts
    // (mostly 0 and 1) as well as large ones. Integers, so equal exactly.
    std::vector<uint32_t> example = {3, 0, 1, 4};
    REQUIRE(PhotonGrid::runningSums(example.data(), example.size(), 10) == 18);
    REQUIRE(example == std::vector<uint32_t>{13, 13, 14, 18});
    REQUIRE(PhotonGrid::runningSums(example.data(), 0, 7) == 7);
    TestRandom random(16);
    for (size_t count : {1, 15, 16, 17, 31, 32, 33, 47, 100, 1000, 4099}) {
        for (int trial = 0; trial < 20; ++trial) {
            const uint32_t start = trial % 4 == 0 ? 0xFFFFFFF0u : static_cast<uint32_t>(random.index(1000));
            std::vector<uint32_t> counts(count);
            for (uint32_t& value : counts)
                value =
                    static_cast<uint32_t>(trial % 2 == 0 ? random.index(3) : random.index(uint64_t(1) << 31));
            std::vector<uint32_t> expected = counts;
            INFO("count " << count << ", trial " << trial);
            const uint32_t last = PhotonGrid::runningSums(counts.data(), count, start);
            REQUIRE(last == PhotonGrid::runningSumsReference(expected.data(), count, start));
            REQUIRE(counts == expected);
        }
    }
}

TEST_CASE("photon grid: the parallel build over chunks equals the serial build bit for bit", "[grid]") {
    // A stable counting sort has one result, so however the chunks are split into parts and whichever
    // thread runs a part, the stored order (and hence every query's visiting order) is the serial one.
    TestRandom random(12);
    const std::vector<Photon> photons = makeCloud(CloudKind::Clusters, 5000, {0, 0, 0}, 1, 0.01, random);
    PhotonGrid serial;
    serial.build(photons, 0.01);
    // Chunks of uneven sizes, some empty.
    std::vector<std::vector<Photon>> chunks;
    for (size_t first = 0, size = 0; first < photons.size(); first += size, ++size)
        chunks.emplace_back(photons.begin() + first,
                            photons.begin() + std::min(photons.size(), first + size));
    // Parts run in reverse order, as a worst case of scheduling.
    const ParallelFor reversed = [](size_t partCount, const std::function<void(size_t)>& body) {
        for (size_t part = partCount; part-- > 0;) body(part);
    };
    for (size_t parts : {size_t(1), size_t(2), size_t(3), size_t(7), size_t(1000)}) {
        PhotonGrid parallel;
        parallel.build(chunks, 0.01, parts, reversed);
        INFO("parts " << parts);
        REQUIRE(parallel.photonCount() == serial.photonCount());
        REQUIRE(parallel.tableSize() == serial.tableSize());
        REQUIRE(parallel.cellSize() == serial.cellSize());
        for (size_t k = 0; k < photons.size(); ++k) {
            REQUIRE(parallel.photon(k).position == serial.photon(k).position);
            REQUIRE(parallel.photon(k).lightPathIndex == serial.photon(k).lightPathIndex);
        }
        for (int query = 0; query < 200; ++query) {
            const Vec3 centre = photons[random.index(photons.size())].position;
            const Vec3 frontNormal = random.unitVector();
            REQUIRE(gridQuery(parallel, centre, frontNormal, 0.01) ==
                    gridQuery(serial, centre, frontNormal, 0.01));
        }
    }
}

TEST_CASE(
    "photon grid: a chunk's cell keys are cellKey of each photon, and the frame admits as Frame::admits",
    "[grid]") {
    // cellKeys runs 8 photons at a time in lanes where the build has AVX-512 and cellKey on the rest: every
    // key must be cellKey's, bit for bit, and the answer the conjunction of Frame::admits, whatever the
    // chunk's length (the tail) and wherever a photon outside the frame sits among the lanes. The positions
    // include cell boundaries, the frame's faces, far outside (the coordinate limit), negative zero and
    // non-finite values.
    TestRandom random(31);
    const Bounds3 box{{-1, 2, 0.5}, {3, 4, 2}};
    const PhotonGrid::Frame frame = PhotonGrid::frameAround(box, 0.01);
    const double infinity = std::numeric_limits<double>::infinity();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    auto coordinate = [&](int axis, bool inside) {
        const double lower = box.lower[axis], upper = box.upper[axis];
        switch (random.index(inside ? 4 : 9)) {
            case 0:
                return random.uniform(lower, upper);
            case 1:
                return random.index(2) == 0 ? lower : upper;
            case 2:
                return lower + frame.cellSize * static_cast<double>(random.index(100));
            case 3:
                return axis == 0 ? -0.0 : lower;
            case 4:
                return lower - random.uniform(1e-12, 1.0);
            case 5:
                return upper + random.uniform(1e-12, 1.0);
            case 6:
                return random.index(2) == 0 ? 1e300 : -1e300;
            case 7:
                return random.index(2) == 0 ? infinity : -infinity;
            default:
                return nan;
        }
    };
    size_t admittedChunks = 0, refusedChunks = 0;
    for (int trial = 0; trial < 2000; ++trial) {
        std::vector<Photon> photons(random.index(41));
        // Most chunks inside the frame; in the others some photons anywhere.
        const bool allInside = random.index(3) != 0;
        for (Photon& photon : photons) {
            const bool inside = allInside || random.index(4) != 0;
            photon.position = {coordinate(0, inside), coordinate(1, inside), coordinate(2, inside)};
        }
        std::vector<uint32_t> keys(3, 7);  // resized by cellKeys
        const bool admitted = PhotonGrid::cellKeys(frame, photons, keys);
        REQUIRE(keys.size() == photons.size());
        bool expected = true;
        for (size_t k = 0; k < photons.size(); ++k) {
            INFO("trial " << trial << ", photon " << k << " of " << photons.size() << " at "
                          << photons[k].position.x << " " << photons[k].position.y << " "
                          << photons[k].position.z);
            REQUIRE(keys[k] == PhotonGrid::cellKey(frame, photons[k].position));
            expected = expected && frame.admits(photons[k].position);
        }
        REQUIRE(admitted == expected);
        (admitted ? admittedChunks : refusedChunks) += photons.empty() ? 0 : 1;
    }
    // Both answers occur, so neither is a constant.
    REQUIRE(admittedChunks > 500);
    REQUIRE(refusedChunks > 300);
    SECTION("Frame::admits: the box, faces included, and any non-finite position") {
        REQUIRE(frame.admits({-1, 2, 0.5}));
        REQUIRE(frame.admits({3, 4, 2}));
        REQUIRE(frame.admits({0, 3, 1}));
        REQUIRE_FALSE(frame.admits({std::nextafter(-1.0, -2.0), 3, 1}));
        REQUIRE_FALSE(frame.admits({0, 3, std::nextafter(2.0, 3.0)}));
        REQUIRE_FALSE(frame.admits({1e300, 3, 1}));
        REQUIRE(frame.admits({nan, 3, 1}));
        REQUIRE(frame.admits({0, -infinity, 1}));
    }
}

TEST_CASE("photon grid: the build from keys in a fixed frame equals the build from positions in that frame",
          "[grid]") {
    // In the frame of the photons' own bounds the keyed build must be the ordinary build bit for bit (the
    // same photons in the same slots, the same queries in the same order), whatever the parts. In a larger
    // frame, as the renderer's (the scene's box), the cells differ but every query must still equal the
    // brute force, also at radii below the build radius.
    TestRandom random(37);
    const double radius = 0.01;
    const std::vector<Photon> photons = makeCloud(CloudKind::Clusters, 5000, {0, 0, 0}, 1, radius, random);
    std::vector<std::vector<Photon>> chunks;
    for (size_t first = 0, size = 0; first < photons.size(); first += size, size += 3)
        chunks.emplace_back(photons.begin() + first,
                            photons.begin() + std::min(photons.size(), first + size));
    const ParallelFor reversed = [](size_t partCount, const std::function<void(size_t)>& body) {
        for (size_t part = partCount; part-- > 0;) body(part);
    };
    auto keysOf = [&](const PhotonGrid::Frame& frame) {
        std::vector<std::vector<uint32_t>> keys(chunks.size());
        for (size_t c = 0; c < chunks.size(); ++c) REQUIRE(PhotonGrid::cellKeys(frame, chunks[c], keys[c]));
        return keys;
    };
    PhotonGrid ordinary;
    ordinary.build(photons, radius);
    Bounds3 cloudBounds;
    for (const Photon& photon : photons) cloudBounds.extend(photon.position);
    const PhotonGrid::Frame ownFrame = PhotonGrid::frameAround(cloudBounds, radius);
    REQUIRE(ownFrame.cellSize == ordinary.cellSize());
    const std::vector<std::vector<uint32_t>> ownKeys = keysOf(ownFrame);
    for (size_t parts : {size_t(1), size_t(2), size_t(3), size_t(1000)}) {
        INFO("parts " << parts);
        PhotonGrid keyed;
        keyed.build(chunks, ownKeys, ownFrame, parts, reversed);
        REQUIRE(keyed.photonCount() == ordinary.photonCount());
        REQUIRE(keyed.tableSize() == ordinary.tableSize());
        for (size_t k = 0; k < photons.size(); ++k)
            REQUIRE(keyed.photon(k).lightPathIndex == ordinary.photon(k).lightPathIndex);
        for (int query = 0; query < 200; ++query) {
            const Vec3 centre = photons[random.index(photons.size())].position;
            const Vec3 frontNormal = random.unitVector();
            REQUIRE(gridQuery(keyed, centre, frontNormal, radius) ==
                    gridQuery(ordinary, centre, frontNormal, radius));
        }
    }
    // A frame from a box 1.7 times the cloud's, off its centre: other cells, the same photons found.
    const PhotonGrid::Frame largerFrame =
        PhotonGrid::frameAround(Bounds3{{-0.4, -0.1, -0.3}, {1.3, 1.2, 1.05}}, radius);
    REQUIRE(largerFrame.cellSize > ownFrame.cellSize);
    const std::vector<std::vector<uint32_t>> largerKeys = keysOf(largerFrame);
    REQUIRE(largerKeys != ownKeys);
    for (size_t parts : {size_t(1), size_t(2), size_t(7)}) {
        INFO("parts " << parts);
        PhotonGrid keyed;
        keyed.build(chunks, largerKeys, largerFrame, parts, reversed);
        REQUIRE(keyed.cellSize() == largerFrame.cellSize);
        for (int query = 0; query < 400; ++query) {
            const double queryRadius = query % 2 == 0 ? radius : radius * random.uniform(0.25, 1.0);
            const Vec3 centre =
                makeQueryCentre(photons, largerFrame.origin, 1, keyed.cellSize(), radius, random);
            const Vec3 frontNormal = random.unitVector();
            REQUIRE(sorted(gridQuery(keyed, centre, frontNormal, queryRadius)) ==
                    bruteForce(photons, centre, frontNormal, queryRadius));
        }
    }
    SECTION("keys that do not match the chunks are rejected") {
        PhotonGrid keyed;
        std::vector<std::vector<uint32_t>> fewerChunks(ownKeys.begin(), ownKeys.end() - 1);
        REQUIRE_THROWS_AS(keyed.build(chunks, fewerChunks, ownFrame, 1, reversed), std::invalid_argument);
        std::vector<std::vector<uint32_t>> shortChunk = ownKeys;
        shortChunk.back().pop_back();
        REQUIRE_THROWS_WITH(keyed.build(chunks, shortChunk, ownFrame, 1, reversed), Catch::Contains("keys"));
    }
}

TEST_CASE("photon grid: the merge lookahead hands out every vertex's own cells, whatever the run's length",
          "[grid]") {
    // The lookahead keeps the located cells in a ring of kStartsAhead slots, filled ahead of the queries; a
    // slot handed out before it is filled, or overwritten too soon, gives some vertex another vertex's cells.
    // Lengths around the ring's size and the prefetch distance, and an unbuilt grid (no cells at all); and
    // the same without running ahead (grids the caches hold).
    TestRandom random(17);
    const std::vector<Photon> photons = makeCloud(CloudKind::Uniform, 2000, {0, 0, 0}, 1, 0.02, random);
    PhotonGrid grid;
    grid.build(photons, 0.02);
    const PhotonGrid unbuilt;
    for (bool runAhead : {true, false})
        for (const PhotonGrid* g : {static_cast<const PhotonGrid*>(&grid), &unbuilt})
            for (size_t count : {0, 1, 7, 8, 9, 15, 16, 17, 31, 33, 200}) {
                std::vector<MergeVertex> merges(count);
                for (MergeVertex& merge : merges)
                    merge.position = Vec3(random.uniform(), random.uniform(), random.uniform());
                MergeLookahead lookahead(*g, merges, runAhead);
                for (size_t m = 0; m < count; ++m) {
                    INFO("run ahead " << runAhead << ", count " << count << ", vertex " << m);
                    const PhotonGrid::Cells handed = lookahead.cells(m),
                                            own = g->cellsAround(merges[m].position);
                    REQUIRE(handed.count == own.count);
                    REQUIRE(std::equal(handed.buckets, handed.buckets + handed.count, own.buckets));
                }
            }
}

}  // namespace bdpm
