#include "ref/scene/scene_builders.h"

#include <array>
#include <cmath>
#include <map>
#include <utility>

namespace bdpm {

namespace {

// Winds the triangle so that its normal (p1-p0)x(p2-p0) points away from inside (valid for convex shapes).
Triangle outwardTriangle(const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec3& inside,
                         uint32_t objectIndex) {
    const Vec3 normal = cross(p1 - p0, p2 - p0);
    const Vec3 centroid = (p0 + p1 + p2) / 3.0;
    if (dot(normal, centroid - inside) < 0) return Triangle{p0, p2, p1, objectIndex};
    return Triangle{p0, p1, p2, objectIndex};
}

}  // namespace

void appendQuad(std::vector<Triangle>& triangles, const Vec3& p0, const Vec3& p1, const Vec3& p2,
                const Vec3& p3, uint32_t objectIndex) {
    triangles.push_back(Triangle{p0, p1, p2, objectIndex});
    triangles.push_back(Triangle{p0, p2, p3, objectIndex});
}

void appendBox(std::vector<Triangle>& triangles, const Vec3& centre, const Vec3& size, double rotateYDegrees,
               uint32_t objectIndex) {
    const double angle = rotateYDegrees * kPi / 180.0;
    const double cosAngle = std::cos(angle), sinAngle = std::sin(angle);
    // Corner i has offset +size/2 on axis a when bit a of i is set, -size/2 otherwise.
    std::array<Vec3, 8> corners;
    for (int i = 0; i < 8; ++i) {
        const Vec3 local{(i & 1 ? 0.5 : -0.5) * size.x, (i & 2 ? 0.5 : -0.5) * size.y,
                         (i & 4 ? 0.5 : -0.5) * size.z};
        // Right-handed rotation about +y.
        corners[i] = centre + Vec3{local.x * cosAngle + local.z * sinAngle, local.y,
                                   -local.x * sinAngle + local.z * cosAngle};
    }
    // The six faces as corner indices in boundary order: -x, +x, -y, +y, -z, +z.
    static const int kFaces[6][4] = {{0, 2, 6, 4}, {1, 3, 7, 5}, {0, 1, 5, 4},
                                     {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 5, 7, 6}};
    for (const auto& face : kFaces) {
        const Vec3 &a = corners[face[0]], &b = corners[face[1]], &c = corners[face[2]], &d = corners[face[3]];
        triangles.push_back(outwardTriangle(a, b, c, centre, objectIndex));
        triangles.push_back(outwardTriangle(a, c, d, centre, objectIndex));
    }
}

void appendIcosphere(std::vector<Triangle>& triangles, const Vec3& centre, double radius, int subdivisions,
                     uint32_t objectIndex) {
    // Regular icosahedron: cyclic permutations of (0, +-1, +-phi), projected to the unit sphere.
    const double phi = 0.5 * (1.0 + std::sqrt(5.0));
    std::vector<Vec3> unitVertices = {{-1, phi, 0}, {1, phi, 0}, {-1, -phi, 0}, {1, -phi, 0},
                                      {0, -1, phi}, {0, 1, phi}, {0, -1, -phi}, {0, 1, -phi},
                                      {phi, 0, -1}, {phi, 0, 1}, {-phi, 0, -1}, {-phi, 0, 1}};
    for (Vec3& v : unitVertices) v = normalize(v);
    std::vector<std::array<uint32_t, 3>> faces = {
        {0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
        {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
        {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
    // Split every face into four; each edge midpoint is made once, so neighbouring faces share it exactly.
    for (int level = 0; level < subdivisions; ++level) {
        std::map<std::pair<uint32_t, uint32_t>, uint32_t> midpointOfEdge;
        auto midpoint = [&](uint32_t a, uint32_t b) {
            const std::pair<uint32_t, uint32_t> edge = a < b ? std::make_pair(a, b) : std::make_pair(b, a);
            const auto found = midpointOfEdge.find(edge);
            if (found != midpointOfEdge.end()) return found->second;
            unitVertices.push_back(normalize(unitVertices[a] + unitVertices[b]));
            const uint32_t index = static_cast<uint32_t>(unitVertices.size() - 1);
            midpointOfEdge.emplace(edge, index);
            return index;
        };
        std::vector<std::array<uint32_t, 3>> finer;
        finer.reserve(faces.size() * 4);
        for (const auto& f : faces) {
            const uint32_t ab = midpoint(f[0], f[1]), bc = midpoint(f[1], f[2]), ca = midpoint(f[2], f[0]);
            finer.push_back({f[0], ab, ca});
            finer.push_back({f[1], bc, ab});
            finer.push_back({f[2], ca, bc});
            finer.push_back({ab, bc, ca});
        }
        faces.swap(finer);
    }
    std::vector<Vec3> points;
    points.reserve(unitVertices.size());
    for (const Vec3& u : unitVertices) points.push_back(centre + u * radius);
    triangles.reserve(triangles.size() + faces.size());
    for (const auto& f : faces)
        triangles.push_back(outwardTriangle(points[f[0]], points[f[1]], points[f[2]], centre, objectIndex));
}

}  // namespace bdpm
