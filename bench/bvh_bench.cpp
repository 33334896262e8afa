// Ray-casting throughput of the BVH: incoherent diffuse rays in the Cornell box on 1 and 2 threads, and the
// speed-up over the linear scan on the Cornell box and on a generated mesh of about 10^6 triangles.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <thread>
#include <vector>

#include "bench/bench.h"
#include "ref/core/rng.h"
#include "ref/geometry/bvh.h"
#include "ref/scene/scene_parser.h"

namespace bdpm::bench {
namespace {

constexpr uint64_t kSeed = 20210927;
constexpr size_t kCornellRayCount = size_t(1) << 21;
constexpr size_t kCornellLinearRayCount = size_t(1) << 18;
constexpr int kHeightFieldVertices = 708;  // 2 * 707^2 = 999,698 triangles
constexpr size_t kMeshBvhRayCount = size_t(1) << 18;
constexpr size_t kMeshLinearRayCount = 200;
constexpr double kTargetTwoThreadRaysPerSecond = 14e6;
constexpr double kTargetMeshSpeedup = 100;

// Cosine-distributed direction about the unit normal n.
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

// Diffuse bounce rays: a photon leaves the light, lands on a surface, and scatters into the cosine lobe on
// the side it came from (origins on surfaces, incoherent directions, as in the light and camera paths).
std::vector<Ray> diffuseRays(const Scene& scene, const Bvh& bvh, size_t count) {
    std::vector<Ray> rays;
    rays.reserve(count);
    // Bounded, so a scene the light cannot see into gives few rays instead of a hang.
    for (uint64_t path = 0; rays.size() < count && path < 16 * count; ++path) {
        PathRng rng(kSeed, 0, RngRole::Test, path);
        Ray fromLight;
        fromLight.origin = scene.light.position;
        fromLight.direction = uniformSphere(rng.uniform(), rng.uniform());
        Hit hit;
        if (!bvh.intersect(fromLight, hit)) continue;
        const Triangle& triangle = scene.triangles[hit.triangle];
        Vec3 normal = geometricNormal(triangle);
        if (dot(normal, fromLight.direction) > 0) normal = -normal;
        const double u0 = rng.uniform(), u1 = rng.uniform();
        rays.push_back(
            spawnRay(hitPoint(triangle, hit), normal, cosineDirection(normal, u0, u1), hit.triangle));
    }
    return rays;
}

template <class Cast>
uint64_t castRange(const std::vector<Ray>& rays, size_t begin, size_t end, const Cast& cast) {
    uint64_t hits = 0;
    Hit hit;
    for (size_t i = begin; i < end; ++i) hits += cast(rays[i], hit) ? 1 : 0;
    return hits;
}

struct Throughput {
    double raysPerSecond = 0;
    double coresUsed = 0;  // process CPU time over wall time: below threadCount when others load the machine
};

// One pass over rays on threadCount threads, each taking a contiguous slice.
template <class Cast>
Throughput measure(const std::vector<Ray>& rays, int threadCount, const Cast& cast, uint64_t& hits) {
    std::vector<uint64_t> threadHits(threadCount, 0);
    const std::clock_t cpuStart = std::clock();
    const auto start = std::chrono::steady_clock::now();
    std::vector<std::thread> threads;
    for (int t = 0; t < threadCount; ++t) {
        const size_t begin = rays.size() * t / threadCount, end = rays.size() * (t + 1) / threadCount;
        threads.emplace_back([&, t, begin, end] { threadHits[t] = castRange(rays, begin, end, cast); });
    }
    for (std::thread& thread : threads) thread.join();
    const double seconds = secondsSince(start);
    const double cpuSeconds = double(std::clock() - cpuStart) / CLOCKS_PER_SEC;
    hits = 0;
    for (uint64_t h : threadHits) hits += h;
    return {rays.size() / seconds, cpuSeconds / seconds};
}

template <class Cast>
Throughput medianThroughput(const std::vector<Ray>& rays, int threadCount, int runs, const Cast& cast,
                            uint64_t& hits) {
    std::vector<double> rates, cores;
    for (int run = 0; run < runs; ++run) {
        const Throughput t = measure(rays, threadCount, cast, hits);
        rates.push_back(t.raysPerSecond);
        cores.push_back(t.coresUsed);
    }
    return {median(rates), median(cores)};
}

template <class Cast>
double medianRaysPerSecond(const std::vector<Ray>& rays, int threadCount, int runs, const Cast& cast,
                           uint64_t& hits) {
    return medianThroughput(rays, threadCount, runs, cast, hits).raysPerSecond;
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

const char* verdict(bool pass) { return pass ? "PASS" : "FAIL"; }

}  // namespace

void benchBvh(const BenchContext& context) {
    const int runs = std::max(1, context.runs);
    const Scene scene = parseSceneFile(context.sourceDir + "/scenes/cornell_paper.scene");
    const Bvh cornell(scene.triangles);
    const std::vector<Ray> rays = diffuseRays(scene, cornell, kCornellRayCount);
    if (rays.size() < kCornellLinearRayCount) {
        std::printf("bvh: only %zu diffuse rays: the light sees too little of the scene\n", rays.size());
        return;
    }
    const std::vector<Ray> linearRays(rays.begin(), rays.begin() + kCornellLinearRayCount);
    auto bvhCast = [&](const Ray& ray, Hit& hit) { return cornell.intersect(ray, hit); };
    auto linearCast = [&](const Ray& ray, Hit& hit) { return intersectLinear(scene.triangles, ray, hit); };

    uint64_t hits = 0;
    std::printf("bvh: Cornell box, %zu triangles, %zu nodes, %zu diffuse rays, medians of %d runs\n",
                scene.triangles.size(), cornell.nodes().size(), rays.size(), runs);
    const Throughput one = medianThroughput(rays, 1, runs, bvhCast, hits);
    const double oneThread = one.raysPerSecond;
    std::printf("bvh: closest hit, 1 thread:  %.2f Mrays/s (%.1f %% of rays hit; %.2f cores used)\n",
                oneThread * 1e-6, 100.0 * hits / rays.size(), one.coresUsed);
    const Throughput two = medianThroughput(rays, 2, runs, bvhCast, hits);
    const double twoThreads = two.raysPerSecond;
    std::printf("bvh: closest hit, 2 threads: %.2f Mrays/s (%.2f cores used; %.2f Mrays/s per core used)\n",
                twoThreads * 1e-6, two.coresUsed, twoThreads * 1e-6 / std::max(two.coresUsed, 1e-9));
    auto occludedCast = [&](const Ray& ray, Hit&) { return cornell.occluded(ray); };
    const double anyHit = medianRaysPerSecond(rays, 1, runs, occludedCast, hits);
    std::printf("bvh: any hit, 1 thread:      %.2f Mrays/s\n", anyHit * 1e-6);

    const double bvhSubset = medianRaysPerSecond(linearRays, 1, runs, bvhCast, hits);
    const double linearSubset = medianRaysPerSecond(linearRays, 1, runs, linearCast, hits);
    const double cornellSpeedup = bvhSubset / linearSubset;
    std::printf("bvh: Cornell box, linear scan %.2f Mrays/s, BVH / linear = %.2f\n", linearSubset * 1e-6,
                cornellSpeedup);

    const std::vector<Triangle> mesh = heightField(kHeightFieldVertices);
    const auto buildStart = std::chrono::steady_clock::now();
    const Bvh meshBvh(mesh);
    const double buildSeconds = secondsSince(buildStart);
    const std::vector<Ray> meshRays = heightFieldRays(kMeshBvhRayCount);
    const std::vector<Ray> meshLinearRays(meshRays.begin(), meshRays.begin() + kMeshLinearRayCount);
    auto meshBvhCast = [&](const Ray& ray, Hit& hit) { return meshBvh.intersect(ray, hit); };
    auto meshLinearCast = [&](const Ray& ray, Hit& hit) { return intersectLinear(mesh, ray, hit); };
    const double meshBvhRate = medianRaysPerSecond(meshRays, 1, runs, meshBvhCast, hits);
    const double meshLinearRate = medianRaysPerSecond(meshLinearRays, 1, runs, meshLinearCast, hits);
    const double meshSpeedup = meshBvhRate / meshLinearRate;
    std::printf(
        "bvh: height field, %zu triangles (build %.2f s): BVH %.2f Mrays/s, linear %.1f rays/s, "
        "BVH / linear = %.0f\n",
        mesh.size(), buildSeconds, meshBvhRate * 1e-6, meshLinearRate, meshSpeedup);

    std::printf("target: >= 14 Mrays/s on 2 threads: %s (%.2f Mrays/s; the machine may be shared)\n",
                verdict(twoThreads >= kTargetTwoThreadRaysPerSecond), twoThreads * 1e-6);
    std::printf("target: >= 7 Mrays/s on 1 thread: %s (%.2f Mrays/s)\n",
                verdict(oneThread >= kTargetTwoThreadRaysPerSecond / 2), oneThread * 1e-6);
    std::printf("target: BVH not slower than the linear scan on the Cornell box: %s (x%.2f)\n",
                verdict(cornellSpeedup >= 1), cornellSpeedup);
    std::printf("target: BVH >= 100x the linear scan on ~10^6 triangles: %s (x%.0f)\n",
                verdict(meshSpeedup >= kTargetMeshSpeedup), meshSpeedup);
}

}  // namespace bdpm::bench
