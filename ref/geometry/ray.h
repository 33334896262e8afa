// Rays and hit records shared by the BVH, the light paths, the camera paths and the path tracer.
#pragma once

#include <cstdint>
#include <limits>

#include "ref/core/vec3.h"

namespace bdpm {

constexpr uint32_t kNoTriangle = 0xffffffffu;

struct Ray {
    Vec3 origin;
    Vec3 direction;  // need not be unit length; t is measured in units of |direction|
    double tMax = std::numeric_limits<double>::infinity();
    // The triangle the ray leaves, never reported as a hit (a flat triangle cannot be re-entered).
    uint32_t originTriangle = kNoTriangle;
};

struct Hit {
    double t = std::numeric_limits<double>::infinity();
    uint32_t triangle = kNoTriangle;  // index into the input triangle array (Scene::triangles)
    double b1 = 0, b2 = 0;            // barycentrics of p1 and p2
    bool valid() const { return triangle != kNoTriangle; }
};

}  // namespace bdpm
