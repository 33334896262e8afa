// BVH against the linear scan, watertightness on closed meshes, and leak-free ray spawning far from the
// origin; the flat scan's 16-ray packets against its single rays.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <utility>
#include <vector>

#include "ref/core/rng.h"
#include "ref/geometry/bvh.h"
#include "ref/geometry/flat_triangles.h"
#include "ref/geometry/ray_caster.h"
#include "ref/geometry/wide_bvh.h"
#include "ref/scene/scene_parser.h"

namespace bdpm {
namespace {

Vec3 uniformSphere(PathRng& rng) {
    const double z = 1 - 2 * rng.uniform();
    const double r = std::sqrt(std::max(0.0, 1 - z * z));
    const double phi = 2 * kPi * rng.uniform();
    return {r * std::cos(phi), r * std::sin(phi), z};
}

Vec3 uniformBox(PathRng& rng, const Vec3& lower, const Vec3& upper) {
    return {lower.x + (upper.x - lower.x) * rng.uniform(), lower.y + (upper.y - lower.y) * rng.uniform(),
            lower.z + (upper.z - lower.z) * rng.uniform()};
}

// Random triangles in [-1, 1]^3 of widely varying size, plus exact duplicates (ties must go to the lower
// index).
std::vector<Triangle> randomSoup(uint32_t count, uint64_t seed) {
    std::vector<Triangle> triangles;
    for (uint32_t i = 0; i < count; ++i) {
        PathRng rng(seed, 0, RngRole::Test, i);
        const Vec3 centre = uniformBox(rng, {-1, -1, -1}, {1, 1, 1});
        const double size = std::pow(10.0, -2.5 * rng.uniform());
        Triangle t;
        t.p0 = centre + uniformSphere(rng) * size;
        t.p1 = centre + uniformSphere(rng) * size;
        t.p2 = centre + uniformSphere(rng) * size;
        triangles.push_back(t);
        if (i % 10 == 3) triangles.push_back(t);
    }
    return triangles;
}

// A closed mesh: vertex positions are computed once and shared, so adjacent triangles have bitwise equal
// edges.
std::vector<Triangle> fromIndexed(const std::vector<Vec3>& vertices, const std::vector<uint32_t>& indices) {
    std::vector<Triangle> triangles;
    for (size_t i = 0; i + 2 < indices.size(); i += 3) {
        Triangle t;
        t.p0 = vertices[indices[i]];
        t.p1 = vertices[indices[i + 1]];
        t.p2 = vertices[indices[i + 2]];
        triangles.push_back(t);
    }
    return triangles;
}

// Unit icosahedron subdivided `levels` times, vertices projected onto the unit sphere.
std::vector<Triangle> icosphere(int levels) {
    const double g = (1 + std::sqrt(5.0)) / 2;
    std::vector<Vec3> vertices = {{-1, g, 0},  {1, g, 0},  {-1, -g, 0}, {1, -g, 0}, {0, -1, g},  {0, 1, g},
                                  {0, -1, -g}, {0, 1, -g}, {g, 0, -1},  {g, 0, 1},  {-g, 0, -1}, {-g, 0, 1}};
    for (Vec3& v : vertices) v = normalize(v);
    std::vector<uint32_t> indices = {0, 11, 5,  0, 5,  1, 0, 1, 7, 0, 7,  10, 0, 10, 11, 1, 5, 9, 5, 11,
                                     4, 11, 10, 2, 10, 7, 6, 7, 1, 8, 3,  9,  4, 3,  4,  2, 3, 2, 6, 3,
                                     6, 8,  3,  8, 9,  4, 9, 5, 2, 4, 11, 6,  2, 10, 8,  6, 7, 9, 8, 1};
    for (int level = 0; level < levels; ++level) {
        std::vector<uint32_t> next;
        std::vector<std::pair<uint64_t, uint32_t>> midpoints;
        auto midpoint = [&](uint32_t a, uint32_t b) {
            const uint64_t key = (static_cast<uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
            for (const auto& m : midpoints)
                if (m.first == key) return m.second;
            vertices.push_back(normalize((vertices[a] + vertices[b]) * 0.5));
            midpoints.push_back({key, static_cast<uint32_t>(vertices.size() - 1)});
            return midpoints.back().second;
        };
        for (size_t i = 0; i < indices.size(); i += 3) {
            const uint32_t a = indices[i], b = indices[i + 1], c = indices[i + 2];
            const uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
            next.insert(next.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
        }
        indices = next;
    }
    return fromIndexed(vertices, indices);
}

// The surface of [0, 1]^3, each face an n x n grid of quads split into two triangles, face after face.
std::vector<Triangle> closedBox(int n) {
    std::vector<Vec3> vertices;
    std::vector<uint32_t> indices;
    // Lattice point (i, j, k) / n: the same expression on every face, so shared edges are bitwise equal.
    auto vertex = [&](int i, int j, int k) {
        const Vec3 p{static_cast<double>(i) / n, static_cast<double>(j) / n, static_cast<double>(k) / n};
        for (size_t v = 0; v < vertices.size(); ++v)
            if (vertices[v] == p) return static_cast<uint32_t>(v);
        vertices.push_back(p);
        return static_cast<uint32_t>(vertices.size() - 1);
    };
    for (int axis = 0; axis < 3; ++axis) {
        for (int side = 0; side <= n; side += n) {
            for (int a = 0; a < n; ++a) {
                for (int b = 0; b < n; ++b) {
                    auto lattice = [&](int da, int db) {
                        int c[3];
                        c[axis] = side;
                        c[(axis + 1) % 3] = a + da;
                        c[(axis + 2) % 3] = b + db;
                        return vertex(c[0], c[1], c[2]);
                    };
                    const uint32_t v00 = lattice(0, 0), v10 = lattice(1, 0), v01 = lattice(0, 1),
                                   v11 = lattice(1, 1);
                    // Alternate the diagonal so both orientations of shared diagonals are exercised.
                    if ((a + b) % 2 == 0)
                        indices.insert(indices.end(), {v00, v10, v11, v00, v11, v01});
                    else
                        indices.insert(indices.end(), {v00, v10, v01, v10, v11, v01});
                }
            }
        }
    }
    return fromIndexed(vertices, indices);
}

struct Placement {
    double scale;
    Vec3 offset;
};
// The scene as given, far from the origin and small, far from the origin and large (transformScene's map).
const Placement kPlacements[] = {{1, {0, 0, 0}}, {1e-3, {1e5, 1e5, 1e5}}, {1e3, {1e5, 1e5, 1e5}}};

std::vector<Triangle> placed(std::vector<Triangle> triangles, const Placement& placement) {
    for (Triangle& t : triangles) {
        t.p0 = t.p0 * placement.scale + placement.offset;
        t.p1 = t.p1 * placement.scale + placement.offset;
        t.p2 = t.p2 * placement.scale + placement.offset;
    }
    return triangles;
}

Vec3 place(const Vec3& p, const Placement& placement) { return p * placement.scale + placement.offset; }

// Every ray caster over one triangle list: the scalar binary BVH (the reference), the 8-wide float-box BVH
// collapsed from it, and the flat SIMD scan, single rays and packets.
struct Casters {
    explicit Casters(const std::vector<Triangle>& triangles, const BvhBuildOptions& options = {})
        : bvh(triangles, options),
          wide(bvh),
          wideOf8(Bvh(triangles, WideBvh::kLeafOptions)),
          flat(triangles),
          flatCaster(triangles, RayCasterKind::Flat) {}
    Bvh bvh;
    WideBvh wide;     // collapsed from the reference tree itself
    WideBvh wideOf8;  // as the ray caster builds it: leaves of up to 8 triangles, one block each
    FlatTriangles flat;
    RayCaster flatCaster;  // the flat scan's packets behind RayCaster's arrays of rays
    // The rays requireCastersAgree has checked one at a time, to be cast again as one packet, and the number
    // of packets cast so far.
    mutable std::vector<Ray> pending;
    mutable int packets = 0;
};

// The packets cycle through every size from 1 to 16 (7 is prime to 16), so partial ones are tested as much as
// full ones; their rays come from consecutive calls, so they mix dominant axes and origin triangles.
size_t packetSize(int packet) { return static_cast<size_t>(1 + (7 * packet) % FlatTriangles::kPacketSize); }

// The pending rays as one packet, through FlatTriangles and through RayCaster: the hits and occlusion of the
// single-ray flat scan bit for bit (which requireCastersAgree has compared with the BVHs), and a miss leaves
// its Hit untouched.
void requirePacketAgrees(const Casters& casters) {
    const std::vector<Ray>& rays = casters.pending;
    const int count = static_cast<int>(rays.size());
    if (count == 0) return;
    const Hit untouched{-1, 12345, -1, -1};
    std::vector<Hit> packetHits(rays.size(), untouched), casterHits(rays.size(), untouched);
    std::vector<uint8_t> packetFound(rays.size(), 2), casterFound(rays.size(), 2);
    std::vector<uint8_t> packetOccluded(rays.size(), 2), casterOccluded(rays.size(), 2);
    casters.flat.intersectPacket(rays.data(), count, packetHits.data(), packetFound.data());
    casters.flat.occludedPacket(rays.data(), count, packetOccluded.data());
    casters.flatCaster.intersect(rays.data(), count, casterHits.data(), casterFound.data());
    casters.flatCaster.occluded(rays.data(), count, casterOccluded.data());
    for (size_t k = 0; k < rays.size(); ++k) {
        INFO("packet " << casters.packets << " of " << count << " rays, lane " << k << ", origin "
                       << rays[k].origin.x << " " << rays[k].origin.y << " " << rays[k].origin.z);
        Hit hit;
        const bool found = casters.flat.intersect(rays[k], hit);
        const bool occluded = casters.flat.occluded(rays[k]);
        for (const Hit* other : {&packetHits[k], &casterHits[k]}) {
            const Hit& expected = found ? hit : untouched;
            REQUIRE(other->triangle == expected.triangle);
            REQUIRE(other->t == expected.t);
            REQUIRE(other->b1 == expected.b1);
            REQUIRE(other->b2 == expected.b2);
        }
        REQUIRE(packetFound[k] == (found ? 1 : 0));
        REQUIRE(casterFound[k] == (found ? 1 : 0));
        REQUIRE(packetOccluded[k] == (occluded ? 1 : 0));
        REQUIRE(casterOccluded[k] == (occluded ? 1 : 0));
    }
    casters.pending.clear();
    ++casters.packets;
}

// The wide BVH and the flat scan return exactly the binary BVH's hit (triangle, t, barycentrics): the same
// double-precision triangle test decides, and the float boxes only ever cull what the ray cannot reach. The
// ray then waits for its packet (requirePacketAgrees; a test calls that once more at its end for the rest).
void requireCastersAgree(const Casters& casters, const Ray& ray) {
    Hit bvhHit, wideHit, wideOf8Hit, flatHit;
    const bool bvhFound = casters.bvh.intersect(ray, bvhHit);
    REQUIRE(casters.wide.intersect(ray, wideHit) == bvhFound);
    REQUIRE(casters.wideOf8.intersect(ray, wideOf8Hit) == bvhFound);
    REQUIRE(casters.flat.intersect(ray, flatHit) == bvhFound);
    if (bvhFound) {
        for (const Hit& other : {wideHit, wideOf8Hit, flatHit}) {
            REQUIRE(other.triangle == bvhHit.triangle);
            REQUIRE(other.t == bvhHit.t);
            REQUIRE(other.b1 == bvhHit.b1);
            REQUIRE(other.b2 == bvhHit.b2);
        }
    }
    const bool bvhOccluded = casters.bvh.occluded(ray);
    REQUIRE(casters.wide.occluded(ray) == bvhOccluded);
    REQUIRE(casters.wideOf8.occluded(ray) == bvhOccluded);
    REQUIRE(casters.flat.occluded(ray) == bvhOccluded);
    casters.pending.push_back(ray);
    if (casters.pending.size() == packetSize(casters.packets)) requirePacketAgrees(casters);
}

// Checks the BVH against the linear scan for one ray; the same per-triangle arithmetic runs in both, so the
// closest hit agrees exactly (triangle, t and barycentrics), not just to a tolerance. The other casters must
// agree with the BVH in the same way.
void requireSameAsLinear(const Casters& casters, const std::vector<Triangle>& triangles, const Ray& ray) {
    const Bvh& bvh = casters.bvh;
    Hit bvhHit, linearHit;
    const bool bvhFound = bvh.intersect(ray, bvhHit);
    const bool linearFound = intersectLinear(triangles, ray, linearHit);
    REQUIRE(bvhFound == linearFound);
    if (bvhFound) {
        INFO("t " << bvhHit.t << " vs " << linearHit.t);
        REQUIRE(bvhHit.triangle == linearHit.triangle);
        REQUIRE(bvhHit.t == linearHit.t);
        REQUIRE(bvhHit.b1 == linearHit.b1);
        REQUIRE(bvhHit.b2 == linearHit.b2);
        REQUIRE(bvhHit.t > 0);
        REQUIRE(bvhHit.t < ray.tMax);
        REQUIRE(bvhHit.triangle != ray.originTriangle);
    }
    REQUIRE(bvh.occluded(ray) == occludedLinear(triangles, ray));
    REQUIRE(bvh.occluded(ray) == linearFound);
    requireCastersAgree(casters, ray);
}

}  // namespace

TEST_CASE("bvh: watertight triangle test matches the closed form", "[bvh]") {
    Triangle triangle;
    triangle.p0 = {0, 0, 0};
    triangle.p1 = {1, 0, 0};
    triangle.p2 = {0, 1, 0};
    Ray ray;
    ray.origin = {0.25, 0.125, 1};
    ray.direction = {0, 0, -2};
    double t = 0, b1 = 0, b2 = 0;
    REQUIRE(intersectTriangle(ray, triangle, t, b1, b2));
    // Every quantity here is a short sum of dyadic numbers, so the result is exact up to one rounding.
    CHECK(t == Approx(0.5).margin(1e-15));
    CHECK(b1 == Approx(0.25).margin(1e-15));
    CHECK(b2 == Approx(0.125).margin(1e-15));
    const Hit hit{t, 0, b1, b2};
    CHECK(hitPoint(triangle, hit).x == Approx(0.25).margin(1e-15));
    CHECK(hitPoint(triangle, hit).y == Approx(0.125).margin(1e-15));
    CHECK(geometricNormal(triangle).z == 1.0);

    ray.tMax = 0.5;  // the hit must lie strictly before tMax
    CHECK_FALSE(intersectTriangle(ray, triangle, t, b1, b2));
    ray.tMax = 0.6;
    CHECK(intersectTriangle(ray, triangle, t, b1, b2));
    ray.direction = {0, 0, 2};  // pointing away: t < 0
    CHECK_FALSE(intersectTriangle(ray, triangle, t, b1, b2));
    ray.origin = {0.25, 0.125, -1};  // from behind: two-sided
    CHECK(intersectTriangle(ray, triangle, t, b1, b2));
    ray.origin = {0.75, 0.5, -1};  // outside the hypotenuse
    CHECK_FALSE(intersectTriangle(ray, triangle, t, b1, b2));
    ray.origin = {0.5, 0.5, -1};  // exactly on the hypotenuse: edges count as inside
    CHECK(intersectTriangle(ray, triangle, t, b1, b2));
}

TEST_CASE("bvh: empty scene hits nothing", "[bvh]") {
    const Bvh bvh(std::vector<Triangle>{});
    Ray ray;
    ray.direction = {0, 0, 1};
    Hit hit;
    CHECK_FALSE(bvh.intersect(ray, hit));
    CHECK_FALSE(bvh.occluded(ray));
    CHECK_FALSE(hit.valid());
}

TEST_CASE("bvh: tree structure is a flat depth-first SAH tree over a permutation", "[bvh]") {
    for (uint32_t size : {1u, 3u, 5000u}) {
        const std::vector<Triangle> triangles = randomSoup(size, 11);
        for (int maxLeafSize : {1, 4}) {
            BvhBuildOptions options;
            options.maxLeafSize = maxLeafSize;
            const Bvh bvh(triangles, options);
            const std::vector<BvhNode>& nodes = bvh.nodes();
            REQUIRE(!nodes.empty());
            std::vector<int> seen(triangles.size(), 0);
            // Returns the depth below node `index`; checks each child box is exactly the union of its
            // contents.
            std::function<int(uint32_t, const Bounds3&, int)> check = [&](uint32_t index, const Bounds3& box,
                                                                          int depth) -> int {
                const BvhNode& node = nodes[index];
                Bounds3 contents;
                for (int c = 0; c < 2; ++c) contents.extend(node.childBox(c));
                CHECK(contents.lower == box.lower);
                CHECK(contents.upper == box.upper);
                int maxDepth = depth;
                for (int c = 0; c < 2; ++c) {
                    if (node.isLeaf(c)) {
                        CHECK(node.childCount[c] <= static_cast<uint32_t>(maxLeafSize));
                        Bounds3 leaf;
                        for (uint32_t i = node.child[c]; i < node.child[c] + node.childCount[c]; ++i) {
                            ++seen[i];
                            leaf.extend(bvh.triangles()[i].p0);
                            leaf.extend(bvh.triangles()[i].p1);
                            leaf.extend(bvh.triangles()[i].p2);
                        }
                        CHECK(leaf.lower == node.childBox(c).lower);
                        CHECK(leaf.upper == node.childBox(c).upper);
                    } else if (!node.childBox(c).empty()) {
                        // The left child is the next node; the right one comes after the left subtree.
                        if (c == 0) REQUIRE(node.child[c] == index + 1);
                        if (c == 1 && node.isLeaf(0)) REQUIRE(node.child[c] == index + 1);
                        if (c == 1 && !node.isLeaf(0)) REQUIRE(node.child[c] > index + 1);
                        REQUIRE(node.child[c] < nodes.size());
                        maxDepth = std::max(maxDepth, check(node.child[c], node.childBox(c), depth + 1));
                    }
                }
                return maxDepth;
            };
            Bounds3 all;
            for (const Triangle& t : triangles) {
                all.extend(t.p0);
                all.extend(t.p1);
                all.extend(t.p2);
            }
            CHECK(check(0, all, 0) < 64);  // the traversal stack holds 64 entries
            for (size_t i = 0; i < triangles.size(); ++i) {
                CHECK(seen[i] == 1);
                const Triangle& original = triangles[bvh.originalIndices()[i]];
                CHECK(original.p0 == bvh.triangles()[i].p0);
            }
        }
    }
}

TEST_CASE("bvh: closest hit and any hit equal the linear scan on random soups", "[bvh]") {
    int rayCount = 0;
    for (uint32_t size : {1u, 6u, 40u, 400u, 3000u}) {
        const std::vector<Triangle> triangles = randomSoup(size, size);
        for (int maxLeafSize : {1, 4}) {
            BvhBuildOptions options;
            options.maxLeafSize = maxLeafSize;
            const Casters casters(triangles, options);
            for (uint32_t i = 0; i < 10000; ++i) {
                PathRng rng(size, maxLeafSize, RngRole::Test, i);
                Ray ray;
                ray.origin = uniformBox(rng, {-1.5, -1.5, -1.5}, {1.5, 1.5, 1.5});
                // Axis-aligned directions now and then: zero components exercise the slab test's 1/0.
                ray.direction =
                    i % 17 == 0 ? Vec3{0, 0, rng.uniform() < 0.5 ? -1.0 : 1.0} : uniformSphere(rng);
                ray.direction *= 0.1 + 3 * rng.uniform();  // t is in units of |direction|
                if (i % 3 == 0) ray.tMax = 2 * rng.uniform();
                if (i % 5 == 0) ray.originTriangle = static_cast<uint32_t>(rng.uniform() * triangles.size());
                requireSameAsLinear(casters, triangles, ray);
                ++rayCount;
            }
            requirePacketAgrees(casters);
        }
    }
    CHECK(rayCount >= 100000);
}

TEST_CASE("bvh: rays aimed at shared edges and vertices of closed meshes hit (no cracks)", "[bvh]") {
    const std::vector<std::vector<Triangle>> meshes = {icosphere(3), closedBox(4)};
    const Vec3 interiorLower[] = {{-0.5, -0.5, -0.5}, {0.05, 0.05, 0.05}};
    const Vec3 interiorUpper[] = {{0.5, 0.5, 0.5}, {0.95, 0.95, 0.95}};
    int rayCount = 0;
    for (size_t m = 0; m < meshes.size(); ++m) {
        for (const Placement& placement : kPlacements) {
            const std::vector<Triangle> triangles = placed(meshes[m], placement);
            const Casters casters(triangles);
            const Bvh& bvh = casters.bvh;
            for (uint32_t i = 0; i < 6000; ++i) {
                PathRng rng(100 + m, static_cast<uint64_t>(placement.scale), RngRole::Test, i);
                const Triangle& target = triangles[static_cast<size_t>(rng.uniform() * triangles.size())];
                const Vec3 corners[] = {target.p0, target.p1, target.p2};
                const int a = static_cast<int>(rng.uniform() * 3), b = (a + 1) % 3;
                // A vertex, an edge midpoint or a random point of an edge.
                const double s = i % 3 == 0 ? 0.0 : (i % 3 == 1 ? 0.5 : rng.uniform());
                const Vec3 aim = corners[a] + (corners[b] - corners[a]) * s;
                Ray ray;
                ray.origin = i % 50 == 0
                                 ? place((interiorLower[m] + interiorUpper[m]) * 0.5, placement)
                                 : place(uniformBox(rng, interiorLower[m], interiorUpper[m]), placement);
                ray.direction = aim - ray.origin;
                INFO("mesh " << m << " scale " << placement.scale << " i " << i);
                Hit hit;
                // From inside a closed mesh every ray must hit, however close it passes to an edge or a
                // vertex.
                REQUIRE(bvh.intersect(ray, hit));
                REQUIRE(bvh.occluded(ray));
                requireSameAsLinear(casters, triangles, ray);
                ++rayCount;
            }
            requirePacketAgrees(casters);
        }
    }
    CHECK(rayCount >= 30000);
}

TEST_CASE("bvh: spawned rays on a closed box never hit their own face and never leak", "[bvh]") {
    constexpr int kGrid = 3;
    const std::vector<Triangle> unitBox = closedBox(kGrid);
    // closedBox emits 2 n^2 triangles per face.
    auto faceOf = [](uint32_t triangle) { return triangle / (2 * kGrid * kGrid); };
    for (const Placement& placement : kPlacements) {
        const std::vector<Triangle> triangles = placed(unitBox, placement);
        const Casters casters(triangles);
        const Bvh& bvh = casters.bvh;
        const Vec3 centre = place({0.5, 0.5, 0.5}, placement);
        // Hit points lie on the box up to their rounding error, u * max |coordinate| with u ~ 1.1e-16: allow
        // 1000x.
        const double slack = 1e-13 * (placement.scale + std::fabs(placement.offset.x));
        const Vec3 lower = place({0, 0, 0}, placement) - Vec3{slack, slack, slack};
        const Vec3 upper = place({1, 1, 1}, placement) + Vec3{slack, slack, slack};
        for (bool skipOrigin : {true, false}) {
            uint32_t inwardCount = 0, outwardCount = 0;
            for (uint32_t i = 0; i < 20000; ++i) {
                PathRng rng(7, skipOrigin, RngRole::Test, i);
                const uint32_t index = static_cast<uint32_t>(rng.uniform() * triangles.size());
                const Triangle& triangle = triangles[index];
                Hit surface;
                surface.b1 = rng.uniform();
                surface.b2 = rng.uniform() * (1 - surface.b1);
                const Vec3 point = hitPoint(triangle, surface);
                Vec3 normal = geometricNormal(triangle);
                if (dot(normal, centre - point) < 0) normal = -normal;  // the inward normal
                // Every direction, including grazing ones that leave the face at angles down to 1e-12.
                Vec3 direction = uniformSphere(rng);
                if (i % 4 == 0) {
                    Vec3 tangent, bitangent;
                    makeBasis(normal, tangent, bitangent);
                    const double phi = 2 * kPi * rng.uniform();
                    const double lift =
                        std::pow(10.0, -3 - 9 * rng.uniform()) * (rng.uniform() < 0.5 ? -1 : 1);
                    direction = tangent * std::cos(phi) + bitangent * std::sin(phi) + normal * lift;
                }
                const Ray ray = spawnRay(point, normal, direction, skipOrigin ? index : kNoTriangle);
                Hit hit;
                const bool found = bvh.intersect(ray, hit);
                INFO("placement " << placement.scale << " skip " << skipOrigin << " i " << i << " t "
                                  << hit.t);
                requireCastersAgree(casters, ray);
                if (dot(direction, normal) > 0) {
                    ++inwardCount;
                    // Inward: the ray must meet another face of the closed box.
                    REQUIRE(found);
                    REQUIRE(hit.triangle != index);
                    REQUIRE(faceOf(hit.triangle) != faceOf(index));
                    const Vec3 p = hitPoint(triangles[hit.triangle], hit);
                    REQUIRE(componentMax(p, lower) == p);
                    REQUIRE(componentMin(p, upper) == p);
                } else {
                    ++outwardCount;
                    // Outward: nothing lies outside a convex box, so any hit would be a self-intersection.
                    REQUIRE_FALSE(found);
                    REQUIRE_FALSE(bvh.occluded(ray));
                }
            }
            CHECK(inwardCount > 5000);
            CHECK(outwardCount > 5000);
        }

        // A diffuse random walk: every bounce starts where the previous one hit, as a light path does.
        PathRng rng(8, 0, RngRole::Test, 0);
        Hit hit;
        REQUIRE(bvh.intersect(Ray{centre, {0.3, 0.2, 1.0}}, hit));
        for (int bounce = 0; bounce < 20000; ++bounce) {
            const Triangle& triangle = triangles[hit.triangle];
            const Vec3 point = hitPoint(triangle, hit);
            Vec3 normal = geometricNormal(triangle);
            if (dot(normal, centre - point) < 0) normal = -normal;
            Vec3 direction = uniformSphere(rng);
            if (dot(direction, normal) < 0) direction = -direction;
            const uint32_t from = hit.triangle;
            hit = Hit{};
            const Ray ray = spawnRay(point, normal, direction, from);
            requireCastersAgree(casters, ray);
            REQUIRE(bvh.intersect(ray, hit));
            REQUIRE(faceOf(hit.triangle) != faceOf(from));
        }
        requirePacketAgrees(casters);
    }
}

TEST_CASE("bvh: spawnRayTo reaches surface targets and the light, and is blocked by what lies between",
          "[bvh]") {
    for (const Placement& placement : kPlacements) {
        std::vector<Triangle> triangles = placed(closedBox(2), placement);
        const Bvh openBvh(triangles);
        // A blocker: a large horizontal triangle at height 0.5 over the part of the box with x + z < 1.
        Triangle blocker;
        blocker.p0 = place({-0.1, 0.5, -0.1}, placement);
        blocker.p1 = place({1.1, 0.5, -0.1}, placement);
        blocker.p2 = place({-0.1, 0.5, 1.1}, placement);
        triangles.push_back(blocker);
        const Bvh blockedBvh(triangles);
        const Casters blocked(triangles);
        const Vec3 light = place({0.5, 0.99, 0.5}, placement);
        for (uint32_t i = 0; i < 2000; ++i) {
            PathRng rng(9, 0, RngRole::Test, i);
            // A point on the floor (y = 0) and a point on the ceiling (y = 1), both on the box's triangles.
            const Vec3 floorPoint =
                place({0.01 + 0.98 * rng.uniform(), 0, 0.01 + 0.98 * rng.uniform()}, placement);
            const Vec3 ceilingPoint =
                place({0.01 + 0.98 * rng.uniform(), 1, 0.01 + 0.98 * rng.uniform()}, placement);
            const Vec3 up{0, 1, 0};
            const Ray toCeiling = spawnRayTo(floorPoint, up, ceilingPoint, kNoTriangle);
            const Ray toLight = spawnRayTo(floorPoint, up, light, kNoTriangle);
            CHECK_FALSE(openBvh.occluded(toCeiling));
            CHECK_FALSE(openBvh.occluded(toLight));
            CHECK(occludedLinear(triangles, toCeiling) == blockedBvh.occluded(toCeiling));
            requireCastersAgree(blocked, toCeiling);
            requireCastersAgree(blocked, toLight);
            // The segment crosses height 0.5 at the mean of its endpoints' (x, z): blocked when that is under
            // it.
            const Vec3 crossing = (floorPoint + ceilingPoint) * 0.5 - placement.offset;
            const double margin = std::fabs(crossing.x + crossing.z - placement.scale);
            if (margin > 1e-6 * placement.scale) {
                CHECK(blockedBvh.occluded(toCeiling) == (crossing.x + crossing.z < placement.scale));
            }
        }
        requirePacketAgrees(blocked);
    }
}

namespace {

// A triangle has p as a vertex, bit for bit (closed meshes share their vertices exactly).
bool hasVertex(const Triangle& triangle, const Vec3& p) {
    return triangle.p0 == p || triangle.p1 == p || triangle.p2 == p;
}

Scene cornellBox() { return parseSceneFile(std::string(BDPM_SOURCE_DIR) + "/scenes/cornell_paper.scene"); }

// Beside kPlacements: the Cornell box (555 units) moved a million units away and shrunk to 0.06 or grown to
// 6e6 units, so that a bound taken relative to the world origin instead of the scene would be far too loose
// and one in absolute units far too tight.
const Placement kFarPlacements[] = {{1, {0, 0, 0}}, {1e-4, {1e6, 1e6, 1e6}}, {1e4, {1e6, 1e6, 1e6}}};

// A ray into one of three Cornell-box walls (wall 0: the floor y = 0, 1: the back wall z = 555, 2: the wall
// x = 555) nearly along its normal, the dominant axis: from distance away from it, at (u, v) along the wall,
// tilted by sideways; placed.
Ray rayIntoWall(int wall, double distance, double u, double v, double sideways, const Placement& placement) {
    const Vec3 origins[] = {{u, distance, v}, {u, v, 555 - distance}, {555 - distance, u, v}};
    const Vec3 directions[] = {{sideways, -1, 0.1}, {0.1, sideways, 1}, {1, 0.1, sideways}};
    Ray ray;
    ray.origin = place(origins[wall], placement);
    ray.direction = directions[wall] * placement.scale;
    return ray;
}

}  // namespace

TEST_CASE("flat packets: rays aimed at shared edges and vertices hit one of the triangles around them",
          "[bvh]") {
    // One edge function is then about 0 in both triangles beside the edge (or in all around the vertex), so
    // the float rounding decides its sign: with a prefilter bound too small for that rounding, both triangles
    // can be rejected and the ray slips through. The double test never lets it (watertight), so every ray
    // must hit, a triangle around its aim, with the single-ray scan's exact hit.
    const std::vector<std::vector<Triangle>> meshes = {icosphere(3), closedBox(4)};
    const Vec3 interiorLower[] = {{-0.5, -0.5, -0.5}, {0.05, 0.05, 0.05}};
    const Vec3 interiorUpper[] = {{0.5, 0.5, 0.5}, {0.95, 0.95, 0.95}};
    std::vector<Placement> placements(std::begin(kPlacements), std::end(kPlacements));
    placements.insert(placements.end(), std::begin(kFarPlacements) + 1, std::end(kFarPlacements));
    int rayCount = 0;
    for (size_t m = 0; m < meshes.size(); ++m) {
        for (const Placement& placement : placements) {
            const std::vector<Triangle> triangles = placed(meshes[m], placement);
            const FlatTriangles flat(triangles);
            for (uint32_t packet = 0; packet < 500; ++packet) {
                const int count = 1 + static_cast<int>(packet % FlatTriangles::kPacketSize);
                Ray rays[FlatTriangles::kPacketSize];
                Vec3 ends[FlatTriangles::kPacketSize][2];
                for (int lane = 0; lane < count; ++lane) {
                    PathRng rng(200 + m, static_cast<uint64_t>(placement.scale * 1e4), RngRole::Test,
                                packet * FlatTriangles::kPacketSize + lane);
                    const Triangle& target = triangles[static_cast<size_t>(rng.uniform() * triangles.size())];
                    const Vec3 corners[] = {target.p0, target.p1, target.p2};
                    const int a = static_cast<int>(rng.uniform() * 3), b = (a + 1) % 3;
                    // Even lanes aim at a vertex, odd ones at an edge's midpoint.
                    const bool vertex = lane % 2 == 0;
                    ends[lane][0] = corners[a];
                    ends[lane][1] = vertex ? corners[a] : corners[b];
                    const Vec3 aim = vertex ? corners[a] : (corners[a] + corners[b]) * 0.5;
                    rays[lane].origin = place(uniformBox(rng, interiorLower[m], interiorUpper[m]), placement);
                    rays[lane].direction = aim - rays[lane].origin;
                }
                Hit hits[FlatTriangles::kPacketSize];
                uint8_t found[FlatTriangles::kPacketSize];
                flat.intersectPacket(rays, count, hits, found);
                for (int lane = 0; lane < count; ++lane) {
                    INFO("mesh " << m << " scale " << placement.scale << " packet " << packet << " lane "
                                 << lane);
                    REQUIRE(found[lane] == 1);
                    Hit hit;
                    REQUIRE(flat.intersect(rays[lane], hit));
                    REQUIRE(hits[lane].triangle == hit.triangle);
                    REQUIRE(hits[lane].t == hit.t);
                    REQUIRE(hits[lane].b1 == hit.b1);
                    REQUIRE(hits[lane].b2 == hit.b2);
                    // The meshes are convex: the ray leaves through a triangle that touches its aim.
                    const Triangle& hitTriangle = triangles[hit.triangle];
                    REQUIRE(hasVertex(hitTriangle, ends[lane][0]));
                    REQUIRE(hasVertex(hitTriangle, ends[lane][1]));
                    ++rayCount;
                }
            }
        }
    }
    CHECK(rayCount >= 30000);
}

TEST_CASE("flat packets: the Cornell box far from the origin, small and large, gives the single-ray hits",
          "[bvh]") {
    // No tolerance anywhere: the packets must return the single-ray triangle, t and barycentrics bit for bit
    // (requireCastersAgree, requirePacketAgrees), for rays from inside, rays aimed at the box's vertices and
    // edges, diffuse bounces leaving a surface (originTriangle set) and shadow segments to the light.
    const Scene base = cornellBox();
    for (const Placement& placement : kFarPlacements) {
        const std::vector<Triangle> triangles = placed(base.triangles, placement);
        const Casters casters(triangles);
        const Vec3 light = place(base.light.position, placement);
        for (uint32_t i = 0; i < 8000; ++i) {
            PathRng rng(300, static_cast<uint64_t>(placement.scale * 1e4), RngRole::Test, i);
            Ray ray;
            ray.origin = place(uniformBox(rng, {1, 1, 1}, {554, 554, 554}), placement);
            ray.direction = uniformSphere(rng);
            if (i % 4 == 1) {
                const Triangle& target = triangles[static_cast<size_t>(rng.uniform() * triangles.size())];
                const double s = i % 8 == 1 ? 0.0 : 0.5;
                ray.direction = target.p0 + (target.p1 - target.p0) * s - ray.origin;
            }
            Hit hit;
            if (i % 4 >= 2 && casters.flat.intersect(ray, hit)) {
                // A bounce or a shadow ray from where the first ray lands.
                const Triangle& triangle = triangles[hit.triangle];
                const Vec3 point = hitPoint(triangle, hit);
                Vec3 normal = geometricNormal(triangle);
                if (dot(normal, ray.direction) > 0) normal = -normal;
                Vec3 direction = uniformSphere(rng);
                if (dot(direction, normal) < 0) direction = -direction;
                ray = i % 4 == 2 ? spawnRay(point, normal, direction, hit.triangle)
                                 : spawnRayTo(point, normal, light, hit.triangle);
            }
            INFO("scale " << placement.scale << " i " << i);
            requireCastersAgree(casters, ray);
        }
        // Rays from just in front of a wall into it, nearly along its normal (the dominant axis): the wall's
        // vertices lie 1e-8 to 1e-6 room sizes ahead along that axis, within the float rounding (6e-8 of the
        // scene's reach) of the behind-the-origin test, which must still pass the wall. (It does even with
        // E_z = 0, rounding being monotone, but not with a bound of the wrong sign.) Not closer: 1e6 away at
        // scale 1e-4 a double's spacing is 2e-9 room sizes.
        for (uint32_t i = 0; i < 4000; ++i) {
            PathRng rng(301, static_cast<uint64_t>(placement.scale * 1e4), RngRole::Test, i);
            const double gap = 555 * std::pow(10.0, -8 + 2 * rng.uniform());
            const double u = 1 + 553 * rng.uniform(), v = 1 + 553 * rng.uniform();
            const double sideways = 0.3 * (rng.uniform() - 0.5);
            const Ray ray = rayIntoWall(static_cast<int>(i % 3), gap, u, v, sideways, placement);
            INFO("scale " << placement.scale << " into a wall, i " << i);
            Hit hit;
            REQUIRE(casters.flat.intersect(ray, hit));
            requireCastersAgree(casters, ray);
        }
        requirePacketAgrees(casters);
    }
}

TEST_CASE("flat packets: rays ending just before or just past a wall give the single-ray hits and occlusion",
          "[bvh]") {
    // The any-hit packets reject a triangle whose nearest vertex along the dominant axis lies beyond tMax by
    // more than their bound. A wall met along its normal has all its vertices at the hit's distance, so
    // tMax a relative 1e-15 to 1e-3 before or past it puts the float comparison inside its rounding (6e-8 of
    // the scene's reach): with the bound's margin dropped (B = float(tMax |d_kz| s)) this test fails, and
    // no other of this file does.
    const Scene base = cornellBox();
    for (const Placement& placement : kFarPlacements) {
        const std::vector<Triangle> triangles = placed(base.triangles, placement);
        const Casters casters(triangles);
        for (uint32_t i = 0; i < 6000; ++i) {
            PathRng rng(302, static_cast<uint64_t>(placement.scale * 1e4), RngRole::Test, i);
            const double u = 1 + 553 * rng.uniform(), v = 1 + 553 * rng.uniform();
            const double depth = 1 + 553 * rng.uniform();
            const double sideways = 0.3 * (rng.uniform() - 0.5);
            Ray ray = rayIntoWall(static_cast<int>(i % 3), depth, u, v, sideways, placement);
            Hit hit;
            if (!casters.flat.intersect(ray, hit)) continue;
            const double relative = std::pow(10.0, -15 + 12 * rng.uniform());
            const double offsets[] = {-relative, 0.0, relative};
            ray.tMax = hit.t * (1 + offsets[(i / 3) % 3]);
            INFO("scale " << placement.scale << " i " << i << " tMax " << ray.tMax << " hit " << hit.t);
            requireCastersAgree(casters, ray);
        }
        requirePacketAgrees(casters);
    }
}

TEST_CASE("flat packets: the prefilter passes few of the Cornell box's triangles to the double test",
          "[bvh]") {
    // A prefilter that passed everything (or only rejected by one of its two tests) would still return the
    // right hits; this keeps it honest. From inside the room a line meets about two surfaces, so about 2 of
    // the 22 triangles pass the edge-function test and the behind-the-origin test drops some of those; 3
    // leaves room for the block and for rays passing near edges.
    const Scene scene = cornellBox();
    const FlatTriangles flat(scene.triangles);
    constexpr int kPackets = 4000;
    double total = 0;
    for (int packet = 0; packet < kPackets; ++packet) {
        Ray rays[FlatTriangles::kPacketSize];
        for (int lane = 0; lane < FlatTriangles::kPacketSize; ++lane) {
            PathRng rng(400, 0, RngRole::Test,
                        static_cast<uint64_t>(packet) * FlatTriangles::kPacketSize + lane);
            rays[lane].origin = uniformBox(rng, {1, 1, 1}, {554, 554, 554});
            rays[lane].direction = uniformSphere(rng);
        }
        int candidates[FlatTriangles::kPacketSize];
        flat.countCandidates(rays, FlatTriangles::kPacketSize, candidates, false);
        for (int lane = 0; lane < FlatTriangles::kPacketSize; ++lane) {
            REQUIRE(candidates[lane] >= 0);  // every one of these rays is in the prefilter's range
            Hit hit;
            if (flat.intersect(rays[lane], hit)) REQUIRE(candidates[lane] >= 1);
            total += candidates[lane];
        }
    }
    const double mean = total / (kPackets * FlatTriangles::kPacketSize);
    INFO("candidates per ray " << mean << " of " << scene.triangles.size() << " triangles");
    CHECK(mean < 3);
    CHECK(mean > 0.5);
    // Shadow segments from the room's surfaces to the light, which hangs just below the ceiling: without the
    // test beyond tMax the ceiling behind the light is a candidate of nearly every one; with it, those whose
    // dominant axis is the vertical drop it, so the any-hit prefilter must pass clearly fewer (at most 0.8 of
    // the closest-hit prefilter's count, declared before it was measured).
    double closestTotal = 0, anyTotal = 0;
    for (int packet = 0; packet < kPackets; ++packet) {
        Ray rays[FlatTriangles::kPacketSize];
        for (int lane = 0; lane < FlatTriangles::kPacketSize; ++lane) {
            PathRng rng(401, 0, RngRole::Test,
                        static_cast<uint64_t>(packet) * FlatTriangles::kPacketSize + lane);
            Ray probe;
            probe.origin = uniformBox(rng, {1, 1, 1}, {554, 554, 554});
            probe.direction = uniformSphere(rng);
            Hit hit;
            rays[lane] = probe;
            if (!flat.intersect(probe, hit)) continue;
            const Triangle& triangle = scene.triangles[hit.triangle];
            Vec3 normal = geometricNormal(triangle);
            if (dot(normal, probe.direction) > 0) normal = -normal;
            rays[lane] = spawnRayTo(hitPoint(triangle, hit), normal, scene.light.position, hit.triangle);
        }
        int closestCandidates[FlatTriangles::kPacketSize], anyCandidates[FlatTriangles::kPacketSize];
        flat.countCandidates(rays, FlatTriangles::kPacketSize, closestCandidates, false);
        flat.countCandidates(rays, FlatTriangles::kPacketSize, anyCandidates, true);
        for (int lane = 0; lane < FlatTriangles::kPacketSize; ++lane) {
            REQUIRE(anyCandidates[lane] <= closestCandidates[lane]);
            closestTotal += closestCandidates[lane];
            anyTotal += anyCandidates[lane];
        }
    }
    INFO("shadow rays: candidates " << closestTotal / (kPackets * FlatTriangles::kPacketSize)
                                    << " closest-hit, " << anyTotal / (kPackets * FlatTriangles::kPacketSize)
                                    << " any-hit");
    CHECK(anyTotal <= 0.8 * closestTotal);
}

TEST_CASE("flat packets: rays and scenes out of the prefilter's range take the single-ray scan", "[bvh]") {
    // Each range check once, beside ordinary rays in the same packets: non-finite origins and directions,
    // |direction| outside [1e-15, 1e15], origins beyond 2^40 scene radii or 1e15 units away, and tMax of 0
    // or NaN (in range: the prefilter never looks at tMax).
    const double nan = std::numeric_limits<double>::quiet_NaN();
    constexpr double inf = std::numeric_limits<double>::infinity();
    for (const double scale : {1.0, 1e-20, 1e20}) {
        const Placement placement{scale, {0, 0, 0}};
        const Casters casters(placed(closedBox(2), placement));
        const Vec3 centre = place({0.5, 0.5, 0.5}, placement);
        std::vector<Ray> rays;
        std::vector<bool> inRange;
        auto add = [&](const Vec3& origin, const Vec3& direction, bool expected, double tMax) {
            Ray ray;
            ray.origin = origin;
            ray.direction = direction;
            ray.tMax = tMax;
            rays.push_back(ray);
            inRange.push_back(expected && scale == 1.0);  // scales 1e-20 and 1e20: the whole scene is out
        };
        for (int k = 0; k < 3; ++k) {
            add(centre, Vec3{0.3, -0.2, 1.0 + k} * scale, true, inf);
            add({nan, 0, 0}, {0, 0, 1}, false, inf);
            add(centre, {0, inf, 1}, false, inf);
            add(centre, {0, 0, 0}, false, inf);
            add(centre, {0, 0, 1e-16}, false, inf);
            add(centre, {1e16, 0, 1}, false, inf);
            add(centre + Vec3{0, 0, 1e13} * scale, Vec3{0, 0, -1e13} * scale, false,
                inf);  // 1e13 > 2^40 radii
            add(centre + Vec3{0, 2e15, 0} * scale, Vec3{0, -1, 0}, false, inf);
            add(centre, Vec3{1, 0.5, 0.25} * scale, true, 0.0);
            add(centre, Vec3{-1, 0.5, 0.25} * scale, true, nan);
        }
        for (size_t first = 0; first < rays.size(); first += FlatTriangles::kPacketSize) {
            const int count =
                static_cast<int>(std::min<size_t>(FlatTriangles::kPacketSize, rays.size() - first));
            int candidates[FlatTriangles::kPacketSize];
            casters.flat.countCandidates(rays.data() + first, count, candidates, true);
            for (int lane = 0; lane < count; ++lane) {
                INFO("scale " << scale << " ray " << first + lane);
                REQUIRE((candidates[lane] >= 0) == inRange[first + lane]);
            }
        }
        // A packet of them all for the flat scan alone (the BVHs need not agree on non-finite rays).
        for (const Ray& ray : rays) {
            casters.pending.push_back(ray);
            if (casters.pending.size() == packetSize(casters.packets)) requirePacketAgrees(casters);
        }
        requirePacketAgrees(casters);
    }
}

TEST_CASE("ray caster: arrays of rays give the single-ray hits for every kind and any count", "[bvh]") {
    // 40 triangles: one candidate mask; 200: four groups of 64 in order.
    for (uint32_t size : {40u, 200u}) {
        const std::vector<Triangle> triangles = randomSoup(size, size + 1);
        std::vector<Ray> rays(50);
        for (size_t i = 0; i < rays.size(); ++i) {
            PathRng rng(500, size, RngRole::Test, i);
            rays[i].origin = uniformBox(rng, {-1.5, -1.5, -1.5}, {1.5, 1.5, 1.5});
            rays[i].direction = uniformSphere(rng);
            if (i % 3 == 0) rays[i].tMax = 2 * rng.uniform();
            if (i % 4 == 0) rays[i].originTriangle = static_cast<uint32_t>(rng.uniform() * triangles.size());
        }
        // Automatic at 200 triangles: closest hits through the flat scan's prefilter, any hits through the
        // binary BVH, arrays through the flat packets.
        for (RayCasterKind kind : {RayCasterKind::Automatic, RayCasterKind::Flat, RayCasterKind::WideBvh,
                                   RayCasterKind::BinaryBvh}) {
            const RayCaster caster(triangles, kind);
            for (int count : {0, 1, 7, 15, 16, 17, 31, 32, 33, 50}) {
                const Hit untouched{-1, 12345, -1, -1};
                std::vector<Hit> hits(rays.size(), untouched);
                std::vector<uint8_t> found(rays.size(), 2), occluded(rays.size(), 2);
                caster.intersect(rays.data(), count, hits.data(), found.data());
                caster.occluded(rays.data(), count, occluded.data());
                for (size_t k = 0; k < rays.size(); ++k) {
                    INFO("kind " << static_cast<int>(kind) << " count " << count << " ray " << k);
                    if (k >= static_cast<size_t>(count)) {
                        // Past count nothing is written.
                        REQUIRE(found[k] == 2);
                        REQUIRE(occluded[k] == 2);
                        REQUIRE(hits[k].triangle == untouched.triangle);
                        continue;
                    }
                    Hit hit = untouched;
                    REQUIRE(found[k] == (caster.intersect(rays[k], hit) ? 1 : 0));
                    REQUIRE(hits[k].triangle == hit.triangle);
                    REQUIRE(hits[k].t == hit.t);
                    REQUIRE(hits[k].b1 == hit.b1);
                    REQUIRE(hits[k].b2 == hit.b2);
                    REQUIRE(occluded[k] == (caster.occluded(rays[k]) ? 1 : 0));
                }
            }
        }
    }
}

}  // namespace bdpm

namespace bdpm {

TEST_CASE("ray caster: each call's caster by the scene's size, at the crossovers", "[bvh]") {
    const std::vector<Triangle> soup = randomSoup(RayCaster::kBinaryAnyHitLimit + 1, 1);
    const auto kinds = [&](size_t count) {
        const RayCaster caster(std::vector<Triangle>(soup.begin(), soup.begin() + count));
        return std::vector<RayCasterKind>{caster.closestHitKind(), caster.anyHitKind(), caster.arrayKind()};
    };
    using K = RayCasterKind;
    if (simd::kVectorLanes >= 8) {
        // {closest hit, any hit, arrays} just below and above each limit.
        CHECK(kinds(0) == std::vector<K>{K::Flat, K::Flat, K::Flat});
        CHECK(kinds(RayCaster::kFlatAnyHitLimit) == std::vector<K>{K::Flat, K::Flat, K::Flat});
        CHECK(kinds(RayCaster::kFlatAnyHitLimit + 1) == std::vector<K>{K::Flat, K::BinaryBvh, K::Flat});
        CHECK(kinds(RayCaster::kFlatClosestHitLimit) == std::vector<K>{K::Flat, K::BinaryBvh, K::Flat});
        CHECK(kinds(RayCaster::kPacketFlatTriangleLimit) == std::vector<K>{K::Flat, K::BinaryBvh, K::Flat});
        CHECK(kinds(RayCaster::kFlatClosestHitLimit + 1) ==
              std::vector<K>{K::WideBvh, K::BinaryBvh, K::WideBvh});
        CHECK(kinds(RayCaster::kBinaryAnyHitLimit) == std::vector<K>{K::WideBvh, K::BinaryBvh, K::WideBvh});
        CHECK(kinds(RayCaster::kBinaryAnyHitLimit + 1) == std::vector<K>{K::WideBvh, K::WideBvh, K::WideBvh});
    } else {
        CHECK(kinds(RayCaster::kNarrowBinaryLimit) ==
              std::vector<K>{K::BinaryBvh, K::BinaryBvh, K::BinaryBvh});
        CHECK(kinds(RayCaster::kNarrowBinaryLimit + 1) == std::vector<K>{K::WideBvh, K::WideBvh, K::WideBvh});
    }
    // A kind asked for is used for every call.
    const std::vector<Triangle> some(soup.begin(), soup.begin() + 100);
    for (RayCasterKind kind : {K::Flat, K::WideBvh, K::BinaryBvh}) {
        const RayCaster caster(some, kind);
        CHECK(caster.closestHitKind() == kind);
        CHECK(caster.anyHitKind() == kind);
        CHECK(caster.arrayKind() == kind);
    }
    // An empty scene hits nothing whichever caster is used.
    for (RayCasterKind kind : {RayCasterKind::Flat, RayCasterKind::WideBvh, RayCasterKind::BinaryBvh}) {
        const RayCaster empty(std::vector<Triangle>{}, kind);
        Hit hit;
        CHECK_FALSE(empty.intersect(Ray{{0, 0, 0}, {0, 0, 1}}, hit));
        CHECK_FALSE(empty.occluded(Ray{{0, 0, 0}, {0, 0, 1}}));
    }
}

TEST_CASE("wide bvh: every node has 2 to 8 children and leaves cover each triangle once", "[bvh]") {
    const std::vector<Triangle> triangles = randomSoup(3000, 3000);
    const WideBvh wide(Bvh(triangles, WideBvh::kLeafOptions));
    std::vector<int> covered(triangles.size(), 0);
    std::vector<int> blockUses(wide.blocks().size(), 0);
    size_t interiorChildren = 0;
    for (const WideBvh::Node& node : wide.nodes()) {
        int children = 0;
        for (int c = 0; c < WideBvh::kWidth; ++c) {
            if (node.lower[0][c] > node.upper[0][c]) continue;  // empty slot
            ++children;
            if (node.count[c] == 0) {
                ++interiorChildren;
                REQUIRE(node.child[c] < wide.nodes().size());
            }
            for (uint32_t b = node.child[c]; node.count[c] > 0 && b < node.child[c] + node.count[c]; ++b) {
                REQUIRE(b < wide.blocks().size());
                ++blockUses[b];
                for (int64_t index : wide.blocks()[b].index)
                    if (index != std::numeric_limits<int64_t>::max()) ++covered[static_cast<size_t>(index)];
            }
        }
        CHECK(children >= 2);
    }
    // Every node but the root is some node's child: a tree; every block belongs to one leaf.
    CHECK(interiorChildren + 1 == wide.nodes().size());
    for (int uses : blockUses) REQUIRE(uses == 1);
    for (int count : covered) REQUIRE(count == 1);
}

}  // namespace bdpm
