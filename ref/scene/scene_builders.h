// Geometry generators behind the scene statements `quad`, `box` and `sphere`; inputs are assumed valid
// (the parser checks them). Shared corners are computed once so that closed shapes are watertight.
#pragma once

#include <cstdint>
#include <vector>

#include "ref/scene/scene.h"

namespace bdpm {

// Largest subdivision level accepted by `sphere` (20 * 4^7 = 327680 triangles).
constexpr int kMaxIcosphereSubdivisions = 7;

// Two triangles (p0, p1, p2) and (p0, p2, p3) of a planar quad given in boundary order.
void appendQuad(std::vector<Triangle>& triangles, const Vec3& p0, const Vec3& p1, const Vec3& p2,
                const Vec3& p3, uint32_t objectIndex);

// The 12 triangles of a box of full edge lengths size, rotated by rotateYDegrees about the vertical axis
// through centre (right-handed: +90 degrees takes +x to -z); normals (p1-p0)x(p2-p0) point outwards.
void appendBox(std::vector<Triangle>& triangles, const Vec3& centre, const Vec3& size, double rotateYDegrees,
               uint32_t objectIndex);

// Geodesic icosphere: 20 * 4^subdivisions triangles, every vertex at distance radius from centre,
// normals pointing outwards.
void appendIcosphere(std::vector<Triangle>& triangles, const Vec3& centre, double radius, int subdivisions,
                     uint32_t objectIndex);

}  // namespace bdpm
