#include "ref/light/light_paths.h"

#include <limits>
#include <utility>

#include "ref/core/grow_only.h"
#include "ref/core/rng.h"
#include "ref/core/sampling.h"
#include "ref/geometry/spawn_ray.h"

namespace bdpm {
namespace {

// A light path between two bounces: its random stream (PathRng::fromKey(key, dimension)) carries on where the
// last bounce left it. Plain numbers, so that each is written in place (traceLightPathsAsWavefront).
struct ActiveLightPath {
    uint64_t key, dimension;
    uint32_t pathIndex;
};

// The per-thread buffers of the wavefront, kept across calls so that steady iterations allocate nothing.
struct LightWavefront {
    std::vector<ActiveLightPath> active, surviving;
    std::vector<Ray> rays, survivingRays;
    std::vector<SurfacePoint> surfaces;
    std::vector<uint8_t> found;
    // Generation-major, the call's photons first: every path's first photon, then the second...
    std::vector<Photon> photonsByGeneration;
    std::vector<uint32_t> photonOffset;  // per path of the call: where its photons go, then a cursor
    std::vector<uint32_t> pathOrder;     // photonsByGeneration's indices in path order
    // One generation's hits, structure of arrays, for the bounce loop: each hit's ray index, stream, albedo,
    // point and normal in; survival and next ray out.
    std::vector<uint32_t> hitRay;
    std::vector<uint64_t> key, dimension;
    std::vector<double> albedo, px, py, pz, nx, ny, nz, ox, oy, oz, dx, dy, dz;
    std::vector<uint8_t> survives;
};

thread_local LightWavefront wavefront;

// The first ray of a light path: emitted isotropically from the point light.
Ray emittedRay(const PointLight& light, PathRng& rng) {
    const double u0 = rng.uniform(), u1 = rng.uniform();
    Ray ray;
    ray.origin = light.position;
    ray.direction = sampleUniformSphere(u0, u1);
    return ray;
}

// The photon a light path leaves at a hit: the full power of the path.
void leavePhoton(const PointLight& light, const SurfacePoint& surface, const Ray& ray, uint32_t pathIndex,
                 int generation, Photon& photon) {
    photon.position = surface.position;
    photon.incidentDirection = ray.direction;
    photon.power = light.power;
    photon.lightPathIndex = pathIndex;
    photon.generation = static_cast<uint16_t>(generation);
}

// The random numbers a hit draws: roulette, then the bounce's two.
constexpr uint64_t kRandomNumbersPerHit = 3;
// How many photons ahead the stores into a chunk ask for its lines (a line per photon). On 2 threads 32
// against 16: light CPU 1.026, wall 1.016; 64 read the same as 32 (paper_notes.md section 8).
constexpr size_t kPhotonStoresAhead = 32;

// Asks for the line kPhotonStoresAhead photons past the chunk's end, for writing. The chunk's lines were last
// read by the other core's part of the grid build, and a store to one waits for it to come back (about 130
// ns, paper_notes.md section 8) unless it was asked for ahead.
inline void askForChunkLinesAhead(const std::vector<Photon>& photons) {
    const uintptr_t ahead =
        reinterpret_cast<uintptr_t>(photons.data() + photons.size()) + kPhotonStoresAhead * sizeof(Photon);
    if (ahead < reinterpret_cast<uintptr_t>(photons.data() + photons.capacity()))
        __builtin_prefetch(reinterpret_cast<const void*>(ahead), 1);
}

// What a light path does at a hit: leaves a photon, then survives Russian roulette with the albedo and
// bounces cosine-distributed into `next`; false when it ends.
bool photonAndBounce(const PointLight& light, const SurfacePoint& surface, const Ray& ray, uint32_t pathIndex,
                     int generation, PathRng& rng, Photon& photon, Ray& next) {
    leavePhoton(light, surface, ray, pathIndex, generation, photon);
    const double survive = rng.uniform();
    const double v0 = rng.uniform(), v1 = rng.uniform();
    if (survive >= surface.albedo) return false;
    next = diffuseBounce(surface, v0, v1);
    return true;
}

// Russian roulette and the bounce of `count` hits, one lane each, from arrays that alias nothing (the loop
// vectorises, with the selecting forms of the cos/sin and the rounding away): the numbers and the values of
// photonAndBounce, so the same bits.
void bounceLanes(size_t count, const uint64_t* __restrict key, const uint64_t* __restrict dimension,
                 const double* __restrict albedo, const double* __restrict px, const double* __restrict py,
                 const double* __restrict pz, const double* __restrict nx, const double* __restrict ny,
                 const double* __restrict nz, uint8_t* __restrict survives, double* __restrict ox,
                 double* __restrict oy, double* __restrict oz, double* __restrict dx, double* __restrict dy,
                 double* __restrict dz) {
    for (size_t m = 0; m < count; ++m) {
        const double survive = PathRng::uniformOf(key[m], dimension[m]);
        Vec3 origin, direction;
        diffuseBounceLane(key[m], dimension[m] + 1, {px[m], py[m], pz[m]}, {nx[m], ny[m], nz[m]}, origin,
                          direction);
        survives[m] = survive < albedo[m];
        ox[m] = origin.x, oy[m] = origin.y, oz[m] = origin.z;
        dx[m] = direction.x, dy[m] = direction.y, dz[m] = direction.z;
    }
}

// The emission of paths firstPath .. firstPath + count - 1, one lane each: each path's key and the direction
// of emittedRay from its first two numbers (the selecting form of the cos/sin, so the loop vectorises; the
// same values).
void emitLanes(size_t count, uint64_t prefix, uint32_t firstPath, uint64_t* __restrict key,
               double* __restrict dx, double* __restrict dy, double* __restrict dz) {
    for (size_t m = 0; m < count; ++m) {
        key[m] = PathRng::keyOf(prefix, firstPath + m);
        const double u0 = PathRng::uniformOf(key[m], 0), u1 = PathRng::uniformOf(key[m], 1);
        const Vec3 direction = uniformSphereDirection(u0, cosSinOfTurnSelected(u1));
        dx[m] = direction.x, dy[m] = direction.y, dz[m] = direction.z;
    }
}

// emittedRay draws this many numbers.
constexpr uint64_t kRandomNumbersPerEmission = 2;

}  // namespace

void traceLightPaths(const SceneGeometry& geometry, uint64_t seed, uint64_t iteration, uint32_t firstPath,
                     uint32_t pathCount, std::vector<Photon>& photons, LightTraceCounters& counters) {
    const PointLight& light = geometry.scene().light;
    for (uint32_t pathIndex = firstPath; pathIndex < firstPath + pathCount; ++pathIndex) {
        PathRng rng(seed, iteration, RngRole::LightPath, pathIndex);
        Ray ray = emittedRay(light, rng);
        for (int generation = 1; generation <= kMaxLightPathDepth; ++generation) {
            ++counters.rays;
            SurfacePoint surface;
            if (!geometry.intersect(ray, surface)) break;
            Photon photon;
            Ray next;
            const bool survives =
                photonAndBounce(light, surface, ray, pathIndex, generation, rng, photon, next);
            askForChunkLinesAhead(photons);
            photons.push_back(photon);
            ++counters.photons;
            if (!survives) break;
            ray = next;
        }
    }
}

void reserveLightWavefront(uint32_t pathCount, size_t photonCount) {
    LightWavefront& w = wavefront;
    // Every buffer of one generation holds at most a ray per path; the photons of all generations at once.
    for (auto* paths : {&w.active, &w.surviving}) roomFor(*paths, pathCount);
    for (auto* rays : {&w.rays, &w.survivingRays}) roomFor(*rays, pathCount);
    roomFor(w.surfaces, pathCount);
    roomFor(w.found, pathCount);
    roomFor(w.hitRay, pathCount);
    for (auto* lanes : {&w.key, &w.dimension}) roomFor(*lanes, pathCount);
    for (auto* lanes :
         {&w.albedo, &w.px, &w.py, &w.pz, &w.nx, &w.ny, &w.nz, &w.ox, &w.oy, &w.oz, &w.dx, &w.dy, &w.dz})
        roomFor(*lanes, pathCount);
    roomFor(w.survives, pathCount);
    w.photonOffset.reserve(size_t(pathCount) + 1);
    roomFor(w.photonsByGeneration, photonCount);
    w.pathOrder.reserve(photonCount);
}

void traceLightPathsAsWavefront(const SceneGeometry& geometry, uint64_t seed, uint64_t iteration,
                                uint32_t firstPath, uint32_t pathCount, std::vector<Photon>& photons,
                                LightTraceCounters& counters) {
    const PointLight& light = geometry.scene().light;
    LightWavefront& w = wavefront;
    size_t photonTotal = 0;  // in w.photonsByGeneration
    w.photonOffset.assign(pathCount + 1, 0);
    // Emit every path isotropically from the point light: emittedRay's numbers and direction, in lanes.
    emitLanes(pathCount, PathRng::streamsPrefix(seed, iteration, RngRole::LightPath), firstPath,
              roomFor(w.key, pathCount), roomFor(w.dx, pathCount), roomFor(w.dy, pathCount),
              roomFor(w.dz, pathCount));
    // The records are written where they are kept: one built on the stack and copied as a whole is read back
    // by a 64-byte load that cannot be forwarded from its narrower stores (a stall on every record).
    roomFor(w.active, pathCount);
    roomFor(w.rays, pathCount);
    for (uint32_t k = 0; k < pathCount; ++k) {
        ActiveLightPath& path = w.active[k];
        path.key = w.key[k];
        path.dimension = kRandomNumbersPerEmission;
        path.pathIndex = firstPath + k;
        Ray& ray = w.rays[k];
        ray.origin = light.position;
        ray.direction = {w.dx[k], w.dy[k], w.dz[k]};
        ray.tMax = std::numeric_limits<double>::infinity();
        ray.originTriangle = kNoTriangle;
    }
    // One bounce of every surviving path at a time, the rays cast in packets (a wavefront): the first
    // activeCount paths of w.active and rays of w.rays.
    size_t activeCount = pathCount;
    for (int generation = 1; generation <= kMaxLightPathDepth && activeCount > 0; ++generation) {
        const int count = static_cast<int>(activeCount);
        counters.rays += static_cast<uint64_t>(count);
        geometry.intersect(w.rays.data(), count, roomFor(w.surfaces, activeCount),
                           roomFor(w.found, activeCount));
        // Each hit leaves its photon and is listed for the bounce. Through pointers held here: the buffers'
        // own ends live in thread-local storage, which the loop's stores might change, and were read again at
        // every hit.
        const uint8_t* found = w.found.data();
        const SurfacePoint* surfaces = w.surfaces.data();
        const ActiveLightPath* active = w.active.data();
        const Ray* rays = w.rays.data();
        uint32_t* hitRay = roomFor(w.hitRay, activeCount);
        Photon* generationPhotons = roomFor(w.photonsByGeneration, photonTotal + activeCount) + photonTotal;
        uint32_t* photonsOfPath = w.photonOffset.data() + 1;
        size_t hits = 0;
        for (size_t k = 0; k < activeCount; ++k) {
            if (!found[k]) continue;
            leavePhoton(light, surfaces[k], rays[k], active[k].pathIndex, generation,
                        generationPhotons[hits]);
            ++photonsOfPath[active[k].pathIndex - firstPath];
            hitRay[hits++] = static_cast<uint32_t>(k);
        }
        photonTotal += hits;
        counters.photons += hits;
        for (auto* lanes : {&w.key, &w.dimension}) roomFor(*lanes, hits);
        for (auto* lanes :
             {&w.albedo, &w.px, &w.py, &w.pz, &w.nx, &w.ny, &w.nz, &w.ox, &w.oy, &w.oz, &w.dx, &w.dy, &w.dz})
            roomFor(*lanes, hits);
        roomFor(w.survives, hits);
        for (size_t m = 0; m < hits; ++m) {
            const SurfacePoint& surface = w.surfaces[w.hitRay[m]];
            const ActiveLightPath& path = w.active[w.hitRay[m]];
            w.key[m] = path.key;
            w.dimension[m] = path.dimension;
            w.albedo[m] = surface.albedo;
            w.px[m] = surface.position.x, w.py[m] = surface.position.y, w.pz[m] = surface.position.z;
            w.nx[m] = surface.frontNormal.x, w.ny[m] = surface.frontNormal.y, w.nz[m] = surface.frontNormal.z;
        }
        // Russian roulette and the bounce of every hit, together.
        bounceLanes(hits, w.key.data(), w.dimension.data(), w.albedo.data(), w.px.data(), w.py.data(),
                    w.pz.data(), w.nx.data(), w.ny.data(), w.nz.data(), w.survives.data(), w.ox.data(),
                    w.oy.data(), w.oz.data(), w.dx.data(), w.dy.data(), w.dz.data());
        // The survivors carry on, in hit order: every hit is written, and the next slot taken only where the
        // roulette let it survive (a branch on the roulette's outcome mispredicts).
        roomFor(w.surviving, hits);
        roomFor(w.survivingRays, hits);
        size_t survivors = 0;
        for (size_t m = 0; m < hits; ++m) {
            ActiveLightPath& path = w.surviving[survivors];
            path = w.active[w.hitRay[m]];
            path.dimension += kRandomNumbersPerHit;
            Ray& next = w.survivingRays[survivors];
            next.origin = {w.ox[m], w.oy[m], w.oz[m]};
            next.direction = {w.dx[m], w.dy[m], w.dz[m]};
            next.tMax = std::numeric_limits<double>::infinity();
            next.originTriangle = w.surfaces[w.hitRay[m]].triangle;
            survivors += w.survives[m];
        }
        activeCount = survivors;
        std::swap(w.active, w.surviving);
        std::swap(w.rays, w.survivingRays);
    }
    // Back to path order: a path's photons are its generations 1, 2, ... in turn, after the photons of the
    // paths before it (the prefix sum of the counts). The order is built as indices first, so that the
    // photons are copied once, appended without being constructed before.
    for (uint32_t path = 0; path < pathCount; ++path) w.photonOffset[path + 1] += w.photonOffset[path];
    w.pathOrder.resize(photonTotal);
    for (uint32_t k = 0; k < photonTotal; ++k)
        w.pathOrder[w.photonOffset[w.photonsByGeneration[k].lightPathIndex - firstPath]++] = k;
    for (uint32_t k : w.pathOrder) {
        askForChunkLinesAhead(photons);
        photons.push_back(w.photonsByGeneration[k]);
    }
}

}  // namespace bdpm
