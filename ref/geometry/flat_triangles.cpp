// The flat scan: edge functions of kLanes triangles per step, then the hit distance for the few that pass.
#include "ref/geometry/flat_triangles.h"

#include "ref/geometry/watertight.h"

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize("fp-contract=off")
#endif

namespace bdpm {

using namespace watertight;

FlatTriangles::FlatTriangles(const std::vector<Triangle>& triangles) : triangleCount_(triangles.size()) {
    blocks_.resize((triangles.size() + kLanes - 1) / kLanes);
    for (size_t index = 0; index < blocks_.size() * kLanes; ++index) {
        // Padding: a point triangle at the first vertex of the last triangle has det = 0 for every ray.
        const Triangle& source = triangles[std::min(index, triangles.size() - 1)];
        const Vec3 vertices[3] = {source.p0, index < triangles.size() ? source.p1 : source.p0,
                                  index < triangles.size() ? source.p2 : source.p0};
        Block& block = blocks_[index / kLanes];
        for (int vertex = 0; vertex < 3; ++vertex)
            for (int axis = 0; axis < 3; ++axis)
                block.coordinate[vertex][axis][index % kLanes] = vertices[vertex][axis];
    }
}

template <int Kz, bool AnyHit>
bool FlatTriangles::scan(const Ray& ray, Hit& hit) const {
    constexpr int kx = (Kz + 1) % 3, ky = (Kz + 2) % 3;
    const ShearFrame frame = makeShearFrame<Kz>(ray);
    const double ox = component<kx>(ray.origin), oy = component<ky>(ray.origin),
                 oz = component<Kz>(ray.origin);
    const double sx = frame.shearX, sy = frame.shearY;
    double bestT = ray.tMax;
    EdgeFunctions best{};
    uint32_t bestIndex = kNoTriangle;
    for (size_t blockIndex = 0; blockIndex < blocks_.size(); ++blockIndex) {
        const Block& block = blocks_[blockIndex];
        // Step 1, all lanes at once: the sheared vertices and the signs of the edge functions.
        double u[kLanes], v[kLanes], w[kLanes];
        bool inside[kLanes];
        for (int lane = 0; lane < kLanes; ++lane) {
            const double az = block.coordinate[0][Kz][lane] - oz;
            const double bz = block.coordinate[1][Kz][lane] - oz;
            const double cz = block.coordinate[2][Kz][lane] - oz;
            const double ax = (block.coordinate[0][kx][lane] - ox) - sx * az;
            const double ay = (block.coordinate[0][ky][lane] - oy) - sy * az;
            const double bx = (block.coordinate[1][kx][lane] - ox) - sx * bz;
            const double by = (block.coordinate[1][ky][lane] - oy) - sy * bz;
            const double cx = (block.coordinate[2][kx][lane] - ox) - sx * cz;
            const double cy = (block.coordinate[2][ky][lane] - oy) - sy * cz;
            u[lane] = cx * by - cy * bx;
            v[lane] = ax * cy - ay * cx;
            w[lane] = bx * ay - by * ax;
            const bool negative = (u[lane] < 0) | (v[lane] < 0) | (w[lane] < 0);
            const bool positive = (u[lane] > 0) | (v[lane] > 0) | (w[lane] > 0);
            inside[lane] = !(negative & positive) & (u[lane] + v[lane] + w[lane] != 0);
        }
        // Step 2, lane by lane for the few inside: the distance, as the scalar test computes it.
        for (int lane = 0; lane < kLanes; ++lane) {
            if (!inside[lane]) continue;
            const uint32_t index = static_cast<uint32_t>(blockIndex * kLanes + lane);
            if (index == ray.originTriangle) continue;
            EdgeFunctions e{u[lane], v[lane], w[lane], u[lane] + v[lane] + w[lane], 0};
            e.t = hitDistance(frame, e, block.coordinate[0][Kz][lane] - oz,
                              block.coordinate[1][Kz][lane] - oz, block.coordinate[2][Kz][lane] - oz);
            // Strictly closer: scanning in index order, the lowest index wins among equal t.
            if (!(e.t > 0) || !(e.t < bestT)) continue;
            if constexpr (AnyHit) return true;
            bestT = e.t;
            best = e;
            bestIndex = index;
        }
    }
    if (bestIndex == kNoTriangle) return false;
    fillHit(best, bestIndex, hit);
    return true;
}

bool FlatTriangles::intersect(const Ray& ray, Hit& hit) const {
    if (blocks_.empty()) return false;
    switch (dominantAxis(ray.direction)) {
        case 0:
            return scan<0, false>(ray, hit);
        case 1:
            return scan<1, false>(ray, hit);
        default:
            return scan<2, false>(ray, hit);
    }
}

bool FlatTriangles::occluded(const Ray& ray) const {
    if (blocks_.empty()) return false;
    Hit unused;
    switch (dominantAxis(ray.direction)) {
        case 0:
            return scan<0, true>(ray, unused);
        case 1:
            return scan<1, true>(ray, unused);
        default:
            return scan<2, true>(ray, unused);
    }
}

}  // namespace bdpm
