// Robust ray spawning at a surface hit (pbrt-v4's OffsetRayOrigin): the hit point from its barycentrics, and
// rays leaving it pushed past the point's rounding error. Inline: every light and camera bounce calls them.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "ref/geometry/ray.h"
#include "ref/scene/scene.h"

namespace bdpm {

namespace spawn {
// Bound on the rounding error of a computed surface point: 16 u = 8 ulps of its largest |coordinate|.
constexpr double kPointRelativeError = 16 * (std::numeric_limits<double>::epsilon() * 0.5);
// Relative shortfall of a shadow segment, so a target lying on a surface is not occluded by that surface.
constexpr double kShadowEpsilon = 1e-6;

// std::nextafter(v, +-inf) without the library call (pbrt's NextFloatUp / NextFloatDown): the adjacent
// double.
inline double nextUp(double v) {
    if (std::isinf(v) && v > 0) return v;
    if (v == 0) v = 0;  // -0 -> +0
    uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    bits = v >= 0 ? bits + 1 : bits - 1;
    std::memcpy(&v, &bits, sizeof v);
    return v;
}

inline double nextDown(double v) {
    if (std::isinf(v) && v < 0) return v;
    if (v == 0) v = -0.0;  // +0 -> -0
    uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    bits = v > 0 ? bits - 1 : bits + 1;
    std::memcpy(&v, &bits, sizeof v);
    return v;
}

// The same values by selection instead of branches, for loops over many paths, which then vectorise (the
// branches are faster in scalar code, where they predict well).
inline double nextUpSelected(double v) {
    uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    bits = v == 0 ? 0 : bits;  // -0 -> +0
    uint64_t next = v >= 0 ? bits + 1 : bits - 1;
    next = v == std::numeric_limits<double>::infinity() ? bits : next;
    double up;
    std::memcpy(&up, &next, sizeof up);
    return up;
}

inline double nextDownSelected(double v) {
    uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    bits = v == 0 ? uint64_t(1) << 63 : bits;  // +0 -> -0
    uint64_t next = v > 0 ? bits - 1 : bits + 1;
    next = v == -std::numeric_limits<double>::infinity() ? bits : next;
    double down;
    std::memcpy(&down, &next, sizeof down);
    return down;
}

inline double pointErrorBound(const Vec3& point) {
    return kPointRelativeError * maxComponent(absolute(point));
}

// The point pushed along the normal, to the side of direction, by its error bound, before rounding away.
inline void pushedPoint(const Vec3& point, const Vec3& normal, const Vec3& direction, Vec3& offset,
                        Vec3& sum) {
    const double error = pointErrorBound(point);
    const double distance = error * (std::fabs(normal.x) + std::fabs(normal.y) + std::fabs(normal.z));
    offset = normal * distance;
    if (dot(direction, normal) < 0) offset = -offset;
    sum = point + offset;
}

// Push the point along the normal, to the side of direction, past its error box.
inline Vec3 offsetRayOrigin(const Vec3& point, const Vec3& normal, const Vec3& direction) {
    Vec3 offset, origin;
    pushedPoint(point, normal, direction, offset, origin);
    // Round away from the point so that rounding the sum cannot undo the offset.
    for (int axis = 0; axis < 3; ++axis) {
        if (offset[axis] > 0)
            origin[axis] = nextUp(origin[axis]);
        else if (offset[axis] < 0)
            origin[axis] = nextDown(origin[axis]);
    }
    return origin;
}

// The same point by selection, for loops that vectorise.
inline Vec3 offsetRayOriginSelected(const Vec3& point, const Vec3& normal, const Vec3& direction) {
    Vec3 offset, sum;
    pushedPoint(point, normal, direction, offset, sum);
    const auto away = [](double value, double offsetPart) {
        const double up = nextUpSelected(value), down = nextDownSelected(value);
        return offsetPart > 0 ? up : (offsetPart < 0 ? down : value);
    };
    return {away(sum.x, offset.x), away(sum.y, offset.y), away(sum.z, offset.z)};
}
}  // namespace spawn

// Geometric frame of a hit: the point, in edge form (far from the origin the edges are exact and only the
// final sum rounds a large coordinate).
inline Vec3 hitPoint(const Triangle& triangle, const Hit& hit) {
    return triangle.p0 + (triangle.p1 - triangle.p0) * hit.b1 + (triangle.p2 - triangle.p0) * hit.b2;
}

// A ray leaving a surface point: the origin is pushed off the plane along the normal, on the side of
// direction, by a bound on the rounding error of the point (so it works far from the origin).
inline Ray spawnRay(const Vec3& point, const Vec3& normal, const Vec3& direction, uint32_t originTriangle) {
    Ray ray;
    ray.origin = spawn::offsetRayOrigin(point, normal, direction);
    ray.direction = direction;
    ray.originTriangle = originTriangle;
    return ray;
}

// A segment from a surface point towards a target point (for shadow rays), stopping short of it.
inline Ray spawnRayTo(const Vec3& point, const Vec3& normal, const Vec3& target, uint32_t originTriangle) {
    Ray ray;
    ray.origin = spawn::offsetRayOrigin(point, normal, target - point);
    ray.direction = target - ray.origin;
    // Stop short by a relative margin plus the target's own rounding error, in units of the segment.
    ray.tMax = 1 - (spawn::kShadowEpsilon + 4 * spawn::pointErrorBound(target) / length(ray.direction));
    ray.originTriangle = originTriangle;
    return ray;
}

}  // namespace bdpm
