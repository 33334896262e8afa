// The watertight ray-triangle test [Woop, Benthin, Wald 2013] in double precision, shared by every ray caster
// (binary BVH, wide BVH, flat SIMD scan) so that all of them return bit-identical hits.
// Watertightness needs a * b - c * d rounded as written: every file that includes this is compiled without
// FMA contraction (-ffp-contract=off in CMakeLists.txt, and the pragmas below).
#pragma once

#include <cmath>
#include <type_traits>

#include "ref/geometry/ray.h"
#include "ref/scene/scene.h"

#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#endif

namespace bdpm::watertight {

template <int Axis>
inline double component(const Vec3& v) {
    if constexpr (Axis == 0)
        return v.x;
    else if constexpr (Axis == 1)
        return v.y;
    else
        return v.z;
}

// The axis of the largest |component|; the test's z axis.
inline int dominantAxis(const Vec3& d) {
    const double ax = std::fabs(d.x), ay = std::fabs(d.y), az = std::fabs(d.z);
    if (ax >= ay) return ax >= az ? 0 : 2;
    return ay >= az ? 1 : 2;
}

// Calls f(std::integral_constant<int, Kz>{}) with Kz the ray's dominant axis: the one switch from a run-time
// axis to the test's compile-time one, for every caster.
template <typename F>
inline auto withDominantAxis(const Vec3& direction, F&& f) {
    switch (dominantAxis(direction)) {
        case 0:
            return f(std::integral_constant<int, 0>{});
        case 1:
            return f(std::integral_constant<int, 1>{});
        default:
            return f(std::integral_constant<int, 2>{});
    }
}

// Per-ray constants of the test for dominant axis Kz: Woop et al.'s shear S_x, S_y, S_z.
struct ShearFrame {
    Vec3 origin;
    double shearX, shearY, shearZ;
};

template <int Kz>
inline ShearFrame makeShearFrame(const Ray& ray) {
    constexpr int kx = (Kz + 1) % 3, ky = (Kz + 2) % 3;
    ShearFrame frame;
    frame.origin = ray.origin;
    frame.shearZ = 1 / component<Kz>(ray.direction);
    frame.shearX = component<kx>(ray.direction) * frame.shearZ;
    frame.shearY = component<ky>(ray.direction) * frame.shearZ;
    return frame;
}

struct EdgeFunctions {
    double u, v, w, det, t;  // u, v, w weight p0, p1, p2; t = hit distance in units of |direction|
};

// The 2D edge functions of the sheared vertices a, b, c (translated to the ray origin): the ray passes
// inside when they share a sign (zeros, on an edge, count as inside). A shared edge gives the two triangles
// exactly opposite edge functions, so no ray slips between them. Two-sided, so kx and ky need not be
// swapped for a negative direction. Returns false outside or edge-on (det = 0).
inline bool edgeFunctions(double ax, double ay, double bx, double by, double cx, double cy,
                          EdgeFunctions& e) {
    e.u = cx * by - cy * bx;
    e.v = ax * cy - ay * cx;
    e.w = bx * ay - by * ax;
    if ((e.u < 0 || e.v < 0 || e.w < 0) && (e.u > 0 || e.v > 0 || e.w > 0)) return false;
    e.det = e.u + e.v + e.w;
    return e.det != 0;
}

// Distance of the hit from the edge functions and the translated vertices' Kz components.
inline double hitDistance(const ShearFrame& r, const EdgeFunctions& e, double aKz, double bKz, double cKz) {
    const double az = r.shearZ * aKz;
    const double bz = r.shearZ * bKz;
    const double cz = r.shearZ * cKz;
    return (e.u * az + e.v * bz + e.w * cz) / e.det;
}

// The whole test: translate, permute so the dominant axis is z, shear so the ray is the +z axis, decide by
// the edge functions' signs. True with e filled when the ray hits with t > 0 (tMax is the caller's).
template <int Kz>
inline bool hitTriangle(const ShearFrame& r, const Triangle& triangle, EdgeFunctions& e) {
    constexpr int kx = (Kz + 1) % 3, ky = (Kz + 2) % 3;
    const Vec3 a = triangle.p0 - r.origin, b = triangle.p1 - r.origin, c = triangle.p2 - r.origin;
    const double ax = component<kx>(a) - r.shearX * component<Kz>(a);
    const double ay = component<ky>(a) - r.shearY * component<Kz>(a);
    const double bx = component<kx>(b) - r.shearX * component<Kz>(b);
    const double by = component<ky>(b) - r.shearY * component<Kz>(b);
    const double cx = component<kx>(c) - r.shearX * component<Kz>(c);
    const double cy = component<ky>(c) - r.shearY * component<Kz>(c);
    if (!edgeFunctions(ax, ay, bx, by, cx, cy, e)) return false;
    e.t = hitDistance(r, e, component<Kz>(a), component<Kz>(b), component<Kz>(c));
    return e.t > 0;
}

// The hit record of a passing test: barycentrics of p1 and p2.
inline void fillHit(const EdgeFunctions& e, uint32_t triangle, Hit& hit) {
    hit.t = e.t;
    hit.triangle = triangle;
    const double inverseDet = 1 / e.det;
    hit.b1 = e.v * inverseDet;
    hit.b2 = e.w * inverseDet;
}

}  // namespace bdpm::watertight
