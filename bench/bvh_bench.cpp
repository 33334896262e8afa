// Ray-casting throughput on the same rays for every caster: the scalar binary BVH (the reference), the flat
// SIMD scan (single rays and 16-ray packets), the 8-wide BVH, and Embree 3's rtcIntersect1 / rtcIntersect16
// when it is installed; the Cornell box (diffuse closest-hit and shadow any-hit rays), a 10^6-triangle height
// field, and the flat / wide crossover on scenes of growing size.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <thread>
#include <vector>

#include "bench/bench.h"
#include "bench/embree_rays.h"
#include "ref/core/rng.h"
#include "ref/geometry/ray_caster.h"
#include "ref/scene/scene_builders.h"
#include "ref/scene/scene_parser.h"

namespace bdpm::bench {
namespace {

constexpr uint64_t kSeed = 20210927;
constexpr size_t kCornellRayCount = size_t(1) << 20;
constexpr int kHeightFieldVertices = 708;  // 2 * 707^2 = 999,698 triangles
constexpr size_t kMeshRayCount = size_t(1) << 18;
constexpr size_t kCrossoverRayCount = size_t(1) << 17;

Vec3 cosineDirection(const Vec3& n, double u0, double u1) {
    Vec3 tangent, bitangent;
    makeBasis(n, tangent, bitangent);
    const double r = std::sqrt(u0), phi = 2 * kPi * u1;
    return tangent * (r * std::cos(phi)) + bitangent * (r * std::sin(phi)) +
           n * std::sqrt(std::max(0.0, 1 - u0));
}

Vec3 uniformSphere(double u0, double u1) {
    const double z = 1 - 2 * u0, r = std::sqrt(std::max(0.0, 1 - z * z)), phi = 2 * kPi * u1;
    return {r * std::cos(phi), r * std::sin(phi), z};
}

// Diffuse bounce rays as in the light paths: a photon leaves the light, lands on a surface and scatters into
// the cosine lobe (origins on surfaces, incoherent directions); and, from where each of those lands, the
// shadow ray back to the light that a camera vertex casts.
void diffuseAndShadowRays(const std::vector<Triangle>& triangles, const Vec3& light, size_t count,
                          std::vector<Ray>& diffuse, std::vector<Ray>& shadow) {
    const Bvh bvh(triangles);
    auto surfaceRay = [&](const Ray& ray, Hit& hit, Vec3& point, Vec3& normal) {
        if (!bvh.intersect(ray, hit)) return false;
        const Triangle& triangle = triangles[hit.triangle];
        normal = geometricNormal(triangle);
        if (dot(normal, ray.direction) > 0) normal = -normal;
        point = hitPoint(triangle, hit);
        return true;
    };
    // Bounded, so a scene the light cannot see into gives few rays instead of a hang.
    for (uint64_t path = 0; diffuse.size() < count && path < 16 * count; ++path) {
        PathRng rng(kSeed, 0, RngRole::Test, path);
        Ray fromLight{light, uniformSphere(rng.uniform(), rng.uniform())};
        Hit hit;
        Vec3 point, normal;
        if (!surfaceRay(fromLight, hit, point, normal)) continue;
        const double u0 = rng.uniform(), u1 = rng.uniform();
        const Ray bounce = spawnRay(point, normal, cosineDirection(normal, u0, u1), hit.triangle);
        diffuse.push_back(bounce);
        Hit next;
        if (surfaceRay(bounce, next, point, normal))
            shadow.push_back(spawnRayTo(point, normal, light, next.triangle));
    }
}

// A noisy height field over [0, 1]^2 in x and z: rolling hills plus hashed per-vertex jitter.
std::vector<Triangle> heightField(int vertexCount) {
    const int n = vertexCount;
    std::vector<Vec3> vertices(static_cast<size_t>(n) * n);
    for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
            const double x = double(i) / (n - 1), z = double(j) / (n - 1);
            PathRng rng(kSeed, 1, RngRole::Test, static_cast<uint64_t>(i) * n + j);
            const double y = 0.05 * std::sin(13 * x) * std::cos(11 * z) + 0.002 * rng.uniform();
            vertices[static_cast<size_t>(i) * n + j] = {x, y, z};
        }
    }
    std::vector<Triangle> triangles;
    triangles.reserve(2 * static_cast<size_t>(n - 1) * (n - 1));
    for (int i = 0; i + 1 < n; ++i) {
        for (int j = 0; j + 1 < n; ++j) {
            const Vec3& a = vertices[static_cast<size_t>(i) * n + j];
            const Vec3& b = vertices[static_cast<size_t>(i + 1) * n + j];
            const Vec3& c = vertices[static_cast<size_t>(i + 1) * n + j + 1];
            const Vec3& d = vertices[static_cast<size_t>(i) * n + j + 1];
            triangles.push_back(Triangle{a, b, c, 0});
            triangles.push_back(Triangle{a, c, d, 0});
        }
    }
    return triangles;
}

// Rays from random points above the field towards random points of its base, at all slopes.
std::vector<Ray> heightFieldRays(size_t count) {
    std::vector<Ray> rays(count);
    for (size_t i = 0; i < count; ++i) {
        PathRng rng(kSeed, 2, RngRole::Test, i);
        rays[i].origin = {rng.uniform(), 0.1 + rng.uniform(), rng.uniform()};
        const Vec3 target{rng.uniform(), -0.1, rng.uniform()};
        rays[i].direction = target - rays[i].origin;
    }
    return rays;
}

// Each triangle split into four at its edge midpoints, `levels` times: the same scene with 4^levels as many
// triangles.
std::vector<Triangle> subdivided(std::vector<Triangle> triangles, int levels) {
    for (int level = 0; level < levels; ++level) {
        std::vector<Triangle> finer;
        for (const Triangle& t : triangles) {
            const Vec3 a = (t.p0 + t.p1) * 0.5, b = (t.p1 + t.p2) * 0.5, c = (t.p2 + t.p0) * 0.5;
            finer.push_back({t.p0, a, c, t.objectIndex});
            finer.push_back({a, t.p1, b, t.objectIndex});
            finer.push_back({c, b, t.p2, t.objectIndex});
            finer.push_back({a, b, c, t.objectIndex});
        }
        triangles.swap(finer);
    }
    return triangles;
}

// The scene subdivided to about `count` triangles (at least its own): the level below subdivided whole, then
// its first triangles split into four each until the count is reached (within 2).
std::vector<Triangle> subdividedTo(const std::vector<Triangle>& triangles, size_t count) {
    int levels = 0;
    while (triangles.size() << (2 * (levels + 1)) <= count) ++levels;
    const std::vector<Triangle> coarse = subdivided(triangles, levels);
    const size_t split = std::min(coarse.size(), (std::max(count, coarse.size()) - coarse.size()) / 3);
    std::vector<Triangle> result =
        subdivided(std::vector<Triangle>(coarse.begin(), coarse.begin() + split), 1);
    result.insert(result.end(), coarse.begin() + split, coarse.end());
    return result;
}

// A caster under test: casts all rays on one thread, returns the number that hit.
struct Contender {
    const char* name;
    std::function<uint64_t(const std::vector<Ray>&)> cast;
};

// Rays/s of each contender, medians of `runs`; the contenders run back to back within each run, so their
// ratios (to contenders[reference]) are measured side by side and their median is printed too.
std::vector<double> compare(const char* title, const std::vector<Ray>& rays,
                            const std::vector<Contender>& contenders, int reference, int runs) {
    std::vector<std::vector<double>> rates(contenders.size()), ratios(contenders.size());
    std::vector<uint64_t> hits(contenders.size());
    runOnCpu0([&] {
        for (int run = 0; run < runs; ++run) {
            std::vector<double> rate(contenders.size());
            for (size_t c = 0; c < contenders.size(); ++c) {
                const auto start = std::chrono::steady_clock::now();
                hits[c] = contenders[c].cast(rays);
                rate[c] = rays.size() / secondsSince(start);
                rates[c].push_back(rate[c]);
            }
            for (size_t c = 0; c < contenders.size(); ++c) ratios[c].push_back(rate[c] / rate[reference]);
        }
    });
    std::printf("%s (%zu rays, 1 thread):\n", title, rays.size());
    std::vector<double> medianRatios;
    for (size_t c = 0; c < contenders.size(); ++c) {
        medianRatios.push_back(median(ratios[c]));
        std::printf("  %-28s %8.2f Mrays/s  x%-6.2f vs %-16s (%.1f %% hit)\n", contenders[c].name,
                    median(rates[c]) * 1e-6, medianRatios.back(), contenders[reference].name,
                    100.0 * hits[c] / rays.size());
    }
    return medianRatios;
}

template <class Caster>
Contender closestHit(const char* name, const Caster& caster) {
    return {name, [&caster](const std::vector<Ray>& rays) {
                uint64_t hits = 0;
                Hit hit;
                for (const Ray& ray : rays) hits += caster.intersect(ray, hit) ? 1 : 0;
                return hits;
            }};
}

template <class Caster>
Contender anyHit(const char* name, const Caster& caster) {
    return {name, [&caster](const std::vector<Ray>& rays) {
                uint64_t hits = 0;
                for (const Ray& ray : rays) hits += caster.occluded(ray) ? 1 : 0;
                return hits;
            }};
}

// The flat scan's packets: the rays in order, 16 at a time, as a wavefront would hand them over.
Contender closestHitPackets(const char* name, const FlatTriangles& flat) {
    return {name, [&flat](const std::vector<Ray>& rays) {
                uint64_t hits = 0;
                Hit hit[FlatTriangles::kPacketSize];
                uint8_t found[FlatTriangles::kPacketSize];
                for (size_t first = 0; first < rays.size(); first += FlatTriangles::kPacketSize) {
                    const int count =
                        static_cast<int>(std::min<size_t>(FlatTriangles::kPacketSize, rays.size() - first));
                    flat.intersectPacket(rays.data() + first, count, hit, found);
                    for (int k = 0; k < count; ++k) hits += found[k];
                }
                return hits;
            }};
}

Contender anyHitPackets(const char* name, const FlatTriangles& flat) {
    return {name, [&flat](const std::vector<Ray>& rays) {
                uint64_t hits = 0;
                uint8_t occluded[FlatTriangles::kPacketSize];
                for (size_t first = 0; first < rays.size(); first += FlatTriangles::kPacketSize) {
                    const int count =
                        static_cast<int>(std::min<size_t>(FlatTriangles::kPacketSize, rays.size() - first));
                    flat.occludedPacket(rays.data() + first, count, occluded);
                    for (int k = 0; k < count; ++k) hits += occluded[k];
                }
                return hits;
            }};
}

// A RayCaster's arrays of rays, in groups of 2048 as the wavefront casts them (RayCaster::arrayKind decides
// how).
Contender closestHitArrays(const char* name, const RayCaster& caster) {
    return {name, [&caster](const std::vector<Ray>& rays) {
                constexpr size_t kGroup = 2048;
                uint64_t hits = 0;
                std::vector<Hit> hit(kGroup);
                std::vector<uint8_t> found(kGroup);
                for (size_t first = 0; first < rays.size(); first += kGroup) {
                    const int count = static_cast<int>(std::min(kGroup, rays.size() - first));
                    caster.intersect(rays.data() + first, count, hit.data(), found.data());
                    for (int k = 0; k < count; ++k) hits += found[k];
                }
                return hits;
            }};
}

// The triangles the packets' float prefilter (anyHit: the any-hit packets') passes to the double test, per
// ray on average (rays out of its range, which take the single-ray scan, count as all of them).
double candidatesPerRay(const FlatTriangles& flat, const std::vector<Ray>& rays, size_t triangleCount,
                        bool anyHit) {
    double total = 0;
    int candidates[FlatTriangles::kPacketSize];
    for (size_t first = 0; first < rays.size(); first += FlatTriangles::kPacketSize) {
        const int count = static_cast<int>(std::min<size_t>(FlatTriangles::kPacketSize, rays.size() - first));
        flat.countCandidates(rays.data() + first, count, candidates, anyHit);
        for (int k = 0; k < count; ++k)
            total += candidates[k] >= 0 ? candidates[k] : static_cast<double>(triangleCount);
    }
    return rays.empty() ? 0 : total / rays.size();
}

const char* verdict(bool pass) { return pass ? "PASS" : "FAIL"; }

// Two threads casting halves of the rays with the given caster: rays/s.
template <class Caster>
double twoThreadRate(const Caster& caster, const std::vector<Ray>& rays, int runs) {
    std::vector<double> rates;
    for (int run = 0; run < runs; ++run) {
        const auto start = std::chrono::steady_clock::now();
        std::vector<std::thread> threads;
        for (int t = 0; t < 2; ++t)
            threads.emplace_back([&, t] {
                Hit hit;
                for (size_t i = rays.size() * t / 2; i < rays.size() * (t + 1) / 2; ++i)
                    caster.intersect(rays[i], hit);
            });
        for (std::thread& thread : threads) thread.join();
        rates.push_back(rays.size() / secondsSince(start));
    }
    return median(rates);
}

}  // namespace

void benchBvh(const BenchContext& context) {
    const int runs = std::max(1, context.runs);
    const Scene scene = parseSceneFile(context.sourceDir + "/scenes/cornell_paper.scene");
    std::vector<Ray> diffuse, shadow;
    diffuseAndShadowRays(scene.triangles, scene.light.position, kCornellRayCount, diffuse, shadow);
    const Bvh binary(scene.triangles);
    const FlatTriangles flat(scene.triangles);
    const WideBvh wide(Bvh(scene.triangles, WideBvh::kLeafOptions));
    const RayCaster automatic(scene.triangles);
    const bool withEmbree = EmbreeScene::available();
    const auto kindName = [](RayCasterKind kind) {
        return kind == RayCasterKind::Flat ? "flat scan"
                                           : (kind == RayCasterKind::WideBvh ? "wide BVH" : "binary BVH");
    };
    std::printf(
        "== Ray casting: Cornell box, %zu triangles (the scene uses the %s for closest hits, the %s for any "
        "hits), medians of %d runs ==\n",
        scene.triangles.size(), kindName(automatic.closestHitKind()), kindName(automatic.anyHitKind()), runs);
    if (!withEmbree)
        std::printf("(Embree 3 not installed: no comparison with it; apt-get install libembree-dev)\n");
    const EmbreeScene embree(scene.triangles);
    auto embreeContenders = [&](bool closest) {
        std::vector<Contender> list;
        if (!withEmbree) return list;
        list.push_back({closest ? "Embree rtcIntersect1" : "Embree rtcOccluded1",
                        [&, closest](const std::vector<Ray>& rays) {
                            return closest ? embree.intersect(rays, 1) : embree.occluded(rays, 1);
                        }});
        list.push_back({closest ? "Embree rtcIntersect16" : "Embree rtcOccluded16",
                        [&, closest](const std::vector<Ray>& rays) {
                            return closest ? embree.intersect(rays, 16) : embree.occluded(rays, 16);
                        }});
        return list;
    };
    std::vector<Contender> closest = embreeContenders(true);
    closest.push_back(closestHit("flat SIMD scan", flat));
    closest.push_back(closestHitPackets("flat scan, 16-ray packets", flat));
    closest.push_back(closestHit("8-wide BVH", wide));
    closest.push_back(closestHit("binary BVH (scalar reference)", binary));
    const std::vector<double> diffuseRatios = compare("diffuse rays, closest hit", diffuse, closest, 0, runs);
    std::vector<Contender> any = embreeContenders(false);
    any.push_back(anyHit("flat SIMD scan", flat));
    any.push_back(anyHitPackets("flat scan, 16-ray packets", flat));
    any.push_back(anyHit("8-wide BVH", wide));
    any.push_back(anyHit("binary BVH (scalar reference)", binary));
    const std::vector<double> shadowRatios = compare("shadow rays, any hit", shadow, any, 0, runs);
    std::printf("packet prefilter: %.2f candidates per diffuse ray, %.2f per shadow ray, of %zu triangles\n",
                candidatesPerRay(flat, diffuse, scene.triangles.size(), false),
                candidatesPerRay(flat, shadow, scene.triangles.size(), true), scene.triangles.size());
    const double twoThreads = twoThreadRate(automatic, diffuse, runs);
    std::printf("diffuse rays, closest hit, 2 threads, the scene's caster: %.2f Mrays/s\n",
                twoThreads * 1e-6);

    const std::vector<Triangle> mesh = heightField(kHeightFieldVertices);
    const auto buildStart = std::chrono::steady_clock::now();
    const Bvh meshBinary(mesh);
    const WideBvh meshWide(Bvh(mesh, WideBvh::kLeafOptions));
    const double buildSeconds = secondsSince(buildStart);
    const std::vector<Ray> meshRays = heightFieldRays(kMeshRayCount);
    std::printf("\n== Ray casting: height field, %zu triangles (binary + wide build %.2f s) ==\n",
                mesh.size(), buildSeconds);
    const EmbreeScene meshEmbree(mesh);
    std::vector<Contender> meshContenders;
    if (withEmbree) {
        meshContenders.push_back(
            {"Embree rtcIntersect1", [&](const std::vector<Ray>& r) { return meshEmbree.intersect(r, 1); }});
        meshContenders.push_back({"Embree rtcIntersect16",
                                  [&](const std::vector<Ray>& r) { return meshEmbree.intersect(r, 16); }});
    }
    meshContenders.push_back(closestHit("8-wide BVH", meshWide));
    meshContenders.push_back(closestHit("binary BVH (scalar reference)", meshBinary));
    const std::vector<double> meshRatios =
        compare("rays onto the field, closest hit", meshRays, meshContenders, 0, runs);

    // The crossovers: the Cornell box subdivided; the BVHs and the flat scan's single rays and packets (which
    // the wavefront casts) against the wide BVH, and what the scene's RayCaster does with arrays of rays.
    std::printf("\n== Ray caster crossovers: the Cornell box subdivided, diffuse rays ==\n");
    for (size_t count : {22, 64, 128, 256, 384, 512, 880}) {
        const std::vector<Triangle> triangles = subdividedTo(scene.triangles, count);
        std::vector<Ray> rays, shadowRays;
        diffuseAndShadowRays(triangles, scene.light.position, kCrossoverRayCount, rays, shadowRays);
        const FlatTriangles flatN(triangles);
        const WideBvh wideN(Bvh(triangles, WideBvh::kLeafOptions));
        const Bvh binaryN(triangles);
        const RayCaster automaticN(triangles);
        char title[96];
        std::snprintf(title, sizeof title, "%zu triangles", triangles.size());
        compare(title, rays,
                {closestHit("8-wide BVH", wideN), closestHit("binary BVH", binaryN),
                 closestHit("flat SIMD scan", flatN), closestHitPackets("flat scan, 16-ray packets", flatN),
                 closestHit("RayCaster, single rays", automaticN),
                 closestHitArrays("RayCaster, arrays of rays", automaticN)},
                0, runs);
        std::snprintf(title, sizeof title, "%zu triangles, shadow rays", triangles.size());
        compare(title, shadowRays,
                {anyHit("8-wide BVH", wideN), anyHit("binary BVH", binaryN), anyHit("flat SIMD scan", flatN),
                 anyHit("RayCaster, single rays", automaticN)},
                0, runs);
    }
    std::printf(
        "the scenes use, for single rays, the flat scan up to %zu triangles for closest hits and up to %zu "
        "for "
        "any hits, the binary BVH for any hits up to %zu, and for arrays of rays the packets up to %zu "
        "(RayCaster::kFlatClosestHitLimit, kFlatAnyHitLimit, kBinaryAnyHitLimit, kPacketFlatTriangleLimit)\n",
        RayCaster::kFlatClosestHitLimit, RayCaster::kFlatAnyHitLimit, RayCaster::kBinaryAnyHitLimit,
        RayCaster::kPacketFlatTriangleLimit);

    if (withEmbree) {
        // Index 2 is the flat scan, the Cornell box's caster, 3 its packets; index 2 of the mesh list is the
        // wide BVH.
        std::printf("target: Cornell box diffuse rays >= 4x rtcIntersect1: %s (x%.2f; packets x%.2f)\n",
                    verdict(diffuseRatios[2] >= 4), diffuseRatios[2], diffuseRatios[3]);
        std::printf("target: Cornell box shadow rays >= 4x rtcOccluded1: %s (x%.2f; packets x%.2f)\n",
                    verdict(shadowRatios[2] >= 4), shadowRatios[2], shadowRatios[3]);
        std::printf("target: 10^6 triangles within 2x of rtcIntersect1: %s (x%.2f)\n",
                    verdict(meshRatios[2] >= 0.5), meshRatios[2]);
    }
}

}  // namespace bdpm::bench
