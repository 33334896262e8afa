// Tests of the scene format (scenes/README.md): the shipped scenes, the geometry generators and every error.
#include <unistd.h>

#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "ref/core/error.h"
#include "ref/scene/scene_builders.h"
#include "ref/scene/scene_parser.h"

#ifndef BDPM_SOURCE_DIR
#error "BDPM_SOURCE_DIR must name the repository root"
#endif

using Catch::Matchers::Contains;
using Catch::Matchers::Equals;
using Catch::Matchers::StartsWith;

namespace {

using namespace bdpm;

std::string scenePath(const std::string& name) { return std::string(BDPM_SOURCE_DIR) + "/scenes/" + name; }

size_t countTriangles(const Scene& scene, const std::string& objectName) {
    const int object = scene.objectIndex(objectName);
    size_t count = 0;
    for (const Triangle& t : scene.triangles) count += (static_cast<int>(t.objectIndex) == object);
    return count;
}

Bounds3 boundsOf(const std::vector<Triangle>& triangles) {
    Bounds3 bounds;
    for (const Triangle& t : triangles) {
        bounds.extend(t.p0);
        bounds.extend(t.p1);
        bounds.extend(t.p2);
    }
    return bounds;
}

Bounds3 objectBounds(const Scene& scene, const std::string& objectName) {
    const int object = scene.objectIndex(objectName);
    Bounds3 bounds;
    for (const Triangle& t : scene.triangles) {
        if (static_cast<int>(t.objectIndex) != object) continue;
        bounds.extend(t.p0);
        bounds.extend(t.p1);
        bounds.extend(t.p2);
    }
    return bounds;
}

// True when every edge is shared by exactly two triangles with bit-identical endpoints (no cracks to leak
// through).
bool isWatertight(const std::vector<Triangle>& triangles) {
    std::map<std::array<double, 6>, int> edgeUses;
    auto addEdge = [&](const Vec3& a, const Vec3& b) {
        const std::array<double, 3> pa{a.x, a.y, a.z}, pb{b.x, b.y, b.z};
        const auto& lo = pa < pb ? pa : pb;
        const auto& hi = pa < pb ? pb : pa;
        ++edgeUses[{lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]}];
    };
    for (const Triangle& t : triangles) {
        addEdge(t.p0, t.p1);
        addEdge(t.p1, t.p2);
        addEdge(t.p2, t.p0);
    }
    for (const auto& edge : edgeUses)
        if (edge.second != 2) return false;
    return true;
}

// Enclosed volume by the divergence theorem; positive when all normals (p1-p0)x(p2-p0) point outwards.
double signedVolume(const std::vector<Triangle>& triangles, const Vec3& reference) {
    double volume = 0;
    for (const Triangle& t : triangles)
        volume += dot(t.p0 - reference, cross(t.p1 - reference, t.p2 - reference));
    return volume / 6.0;
}

// A valid five-line scene; line N (1..5) is replaced by replacement, N = 6 appends it.
std::string sceneWithLine(int lineNumber, const std::string& replacement) {
    std::vector<std::string> lines = {"light 0 0 0 1", "camera 0 0 5  0 0 0  0 1 0  40", "resolution 4 4",
                                      "object a albedo 0.5", "triangle 0 0 0  1 0 0  0 1 0"};
    if (lineNumber == 6)
        lines.push_back(replacement);
    else
        lines[lineNumber - 1] = replacement;
    std::string text;
    for (const std::string& line : lines) text += line + "\n";
    return text;
}

Scene parseWithLine(int lineNumber, const std::string& replacement) {
    return parseSceneText(sceneWithLine(lineNumber, replacement), "t.scene");
}

}  // namespace

TEST_CASE("scene: cornell_paper.scene is the paper's room", "[scene]") {
    const Scene scene = parseSceneFile(scenePath("cornell_paper.scene"));
    REQUIRE(scene.objects.size() == 4);
    CHECK(countTriangles(scene, "floor") == 2);
    CHECK(countTriangles(scene, "ceiling") == 2);
    CHECK(countTriangles(scene, "walls") == 6);
    CHECK(countTriangles(scene, "smallbox") == 12);
    CHECK(scene.triangles.size() == 22);
    for (const SceneObject& object : scene.objects) CHECK(object.albedo == 0.5);

    // The input coordinates are exact in binary, so the bounds are exact.
    const Bounds3 room = scene.bounds();
    CHECK(room.lower == Vec3(0, 0, 0));
    CHECK(room.upper == Vec3(555, 555, 555));
    CHECK(scene.sceneSize() == 555.0);
    CHECK(objectBounds(scene, "floor").upper.y == 0.0);
    CHECK(objectBounds(scene, "ceiling").lower.y == 555.0);
    // Every wall triangle lies in the back plane z = 555 or a side plane x = 0 or x = 555.
    for (const Triangle& t : scene.triangles) {
        if (static_cast<int>(t.objectIndex) != scene.objectIndex("walls")) continue;
        const bool back = t.p0.z == 555 && t.p1.z == 555 && t.p2.z == 555;
        const bool side0 = t.p0.x == 0 && t.p1.x == 0 && t.p2.x == 0;
        const bool side555 = t.p0.x == 555 && t.p1.x == 555 && t.p2.x == 555;
        CHECK((back || side0 || side555));
    }

    // The small box stands on the floor (its lowest point at y = 0) and lies inside the room.
    const Bounds3 box = objectBounds(scene, "smallbox");
    CHECK(box.lower.y == 0.0);
    CHECK(box.upper.y == Approx(165.0).margin(1e-12));
    CHECK(box.lower.x > 0);
    CHECK(box.upper.x < 555);
    CHECK(box.lower.z > 0);
    CHECK(box.upper.z < 555);
    // Closed form of the corner of largest x for a 165 cube turned -17 degrees about y through (185, 169):
    // x = 185 + 82.5 (cos 17 + sin 17), z = 169 - 82.5 (cos 17 - sin 17), i.e. (288.0, 114.2), the classic
    // data's corner (290, 114). Tolerance: double rounding at 555 scale (~1e-13) with margin.
    const double c = std::cos(17.0 * kPi / 180.0), s = std::sin(17.0 * kPi / 180.0);
    Vec3 maxXCorner{-1e300, 0, 0};
    for (const Triangle& t : scene.triangles)
        if (static_cast<int>(t.objectIndex) == scene.objectIndex("smallbox"))
            for (const Vec3& p : {t.p0, t.p1, t.p2})
                if (p.x > maxXCorner.x) maxXCorner = p;
    CHECK(maxXCorner.x == Approx(185 + 82.5 * (c + s)).margin(1e-9));
    CHECK(maxXCorner.z == Approx(169 - 82.5 * (c - s)).margin(1e-9));
    CHECK(std::fabs(maxXCorner.x - 290) < 2.5);
    CHECK(std::fabs(maxXCorner.z - 114) < 2.5);
    CHECK(signedVolume(std::vector<Triangle>(scene.triangles.end() - 12, scene.triangles.end()),
                       box.centre()) == Approx(165.0 * 165.0 * 165.0).epsilon(1e-12));

    // The light is 10 units below the centre of the ceiling.
    const Bounds3 ceiling = objectBounds(scene, "ceiling");
    CHECK(scene.light.position == ceiling.centre() - Vec3(0, 10, 0));
    CHECK(scene.light.position == Vec3(277.5, 545, 277.5));
    CHECK(scene.light.power == 1e6);

    CHECK(scene.camera.eye == Vec3(278, 273, -800));
    CHECK(scene.camera.lookAt == Vec3(278, 273, 0));
    CHECK(scene.camera.up == Vec3(0, 1, 0));
    CHECK(scene.camera.fovYDegrees == 39.3);
    CHECK(scene.camera.width == 256);
    CHECK(scene.camera.height == 256);
    CHECK(scene.pixelCount() == 65536);
    CHECK(scene.sourcePath == scenePath("cornell_paper.scene"));
}

TEST_CASE("scene: sphere_analytic.scene is a closed icosphere around light and camera", "[scene]") {
    const Scene scene = parseSceneFile(scenePath("sphere_analytic.scene"));
    REQUIRE(scene.objects.size() == 1);
    CHECK(scene.objects[0].name == "sphere");
    CHECK(scene.objects[0].albedo == 0.5);
    CHECK(scene.triangles.size() == 20u * 1024u);  // 20 * 4^5
    // Vertices are normalised then scaled: 1e-14 allows a few ulps of rounding.
    for (const Triangle& t : scene.triangles)
        for (const Vec3& p : {t.p0, t.p1, t.p2}) REQUIRE(std::fabs(length(p) - 1.0) < 1e-14);
    CHECK(isWatertight(scene.triangles));
    CHECK(scene.light.position == Vec3(0, 0, 0));
    CHECK(scene.light.power == 1.0);
    CHECK(scene.camera.eye == Vec3(0, 0, 0));
    CHECK(scene.camera.width == 32);
    CHECK(scene.camera.height == 32);
    // The comment's claim: the tessellation has about 0.03 % less area than the sphere (inscribed: less, not
    // more).
    double area = 0;
    for (const Triangle& t : scene.triangles) area += 0.5 * length(cross(t.p1 - t.p0, t.p2 - t.p0));
    CHECK(area < 4 * kPi);
    CHECK(area > 4 * kPi * (1 - 5e-4));
}

TEST_CASE("scene: box_closed.scene is a closed room with light and camera inside", "[scene]") {
    const Scene scene = parseSceneFile(scenePath("box_closed.scene"));
    CHECK(countTriangles(scene, "room") == 12);
    CHECK(countTriangles(scene, "block") == 12);
    const Bounds3 room = objectBounds(scene, "room");
    CHECK(room.lower == Vec3(0, 0, 0));
    CHECK(room.upper == Vec3(4, 3, 5));
    std::vector<Triangle> roomTriangles, blockTriangles;
    for (const Triangle& t : scene.triangles)
        (static_cast<int>(t.objectIndex) == scene.objectIndex("room") ? roomTriangles : blockTriangles)
            .push_back(t);
    CHECK(isWatertight(roomTriangles));
    CHECK(isWatertight(blockTriangles));
    // The room's quads are wound inwards (negative volume), the block's box outwards; both enclose their
    // volume.
    CHECK(signedVolume(roomTriangles, room.centre()) == Approx(-60.0).epsilon(1e-12));
    CHECK(signedVolume(blockTriangles, Vec3(2.6, 0.5, 3.2)) == Approx(1.0).epsilon(1e-12));
    const Bounds3 block = objectBounds(scene, "block");
    CHECK(block.lower.y == 0.0);
    for (const Vec3& p : {scene.light.position, scene.camera.eye}) {
        for (int axis = 0; axis < 3; ++axis) {
            CHECK(p[axis] > room.lower[axis]);
            CHECK(p[axis] < room.upper[axis]);
        }
        CHECK(p.y > block.upper.y);
    }
}

TEST_CASE("scene: generators make watertight outward shapes of the stated size", "[scene]") {
    const Vec3 centre{1e5, -3, 0.25};
    for (int subdivisions = 0; subdivisions <= 3; ++subdivisions) {
        std::vector<Triangle> sphere;
        appendIcosphere(sphere, centre, 2.5, subdivisions, 7);
        CHECK(sphere.size() == static_cast<size_t>(20 << (2 * subdivisions)));
        CHECK(isWatertight(sphere));
        for (const Triangle& t : sphere) {
            CHECK(t.objectIndex == 7);
            CHECK(dot(cross(t.p1 - t.p0, t.p2 - t.p0), (t.p0 + t.p1 + t.p2) / 3.0 - centre) > 0);
            // 1e-10 relative: coordinates near 1e5 carry ~1e-11 of rounding.
            for (const Vec3& p : {t.p0, t.p1, t.p2}) CHECK(std::fabs(length(p - centre) - 2.5) < 2.5e-10);
        }
    }
    for (const double degrees : {0.0, -17.0, 45.0, 90.0}) {
        std::vector<Triangle> box;
        appendBox(box, centre, Vec3(1, 2, 3), degrees, 0);
        CHECK(box.size() == 12);
        CHECK(isWatertight(box));
        // Outward normals give +volume; 1e-9 covers rounding of coordinates near 1e5.
        CHECK(signedVolume(box, centre) == Approx(6.0).epsilon(1e-9));
        CHECK(boundsOf(box).extent().y == Approx(2.0).epsilon(1e-9));
    }
    // A 90 degree turn swaps the x and z extents (the turn's sign is checked on the Cornell block's corner).
    std::vector<Triangle> turned;
    appendBox(turned, Vec3(0, 0, 0), Vec3(1, 2, 3), 90.0, 0);
    const Bounds3 bounds = boundsOf(turned);
    CHECK(bounds.extent().x == Approx(3.0).epsilon(1e-12));
    CHECK(bounds.extent().z == Approx(1.0).epsilon(1e-12));
}

TEST_CASE("scene: format details (comments, CRLF, quads, selecting an object again)", "[scene]") {
    const std::string text =
        "# whole-line comment\r\n"
        "\r\n"
        "  light 1 1 1  2.5   # trailing comment\r\n"
        "camera\t0 0 5  0 0 0  0 1 0  40\r\n"
        "resolution 8 6\r\n"
        "object a albedo 0\r\n"
        "quad 0 0 0  1 0 0  1 1 0  0 1 0\r\n"
        "object b albedo 0.25\r\n"
        "triangle 0 0 1  1 0 1  0 1 1\r\n"
        "object a albedo 0\r\n"
        "triangle -.5 +2 1e-1  1 2 0.1  0 3 0.1\r\n";
    const Scene scene = parseSceneText(text, "details.scene");
    CHECK(scene.sourcePath == "details.scene");
    REQUIRE(scene.objects.size() == 2);
    CHECK(scene.objects[0].albedo == 0.0);
    CHECK(scene.objects[1].albedo == 0.25);
    REQUIRE(scene.triangles.size() == 4);
    // quad P0 P1 P2 P3 -> (P0, P1, P2) and (P0, P2, P3).
    CHECK(scene.triangles[0].p2 == Vec3(1, 1, 0));
    CHECK(scene.triangles[1].p0 == Vec3(0, 0, 0));
    CHECK(scene.triangles[1].p1 == Vec3(1, 1, 0));
    CHECK(scene.triangles[1].p2 == Vec3(0, 1, 0));
    CHECK(scene.triangles[2].objectIndex == 1);
    CHECK(scene.triangles[3].objectIndex == 0);
    CHECK(scene.triangles[3].p0 == Vec3(-0.5, 2, 0.1));
    CHECK(scene.light.power == 2.5);
    CHECK(scene.camera.width == 8);
    CHECK(scene.camera.height == 6);
    // A tiny triangle far from the origin is not degenerate: the test is relative to its own size.
    CHECK_NOTHROW(parseWithLine(5, "triangle 1e5 1e5 1e5  100000.000001 1e5 1e5  1e5 100000.000001 1e5"));
}

TEST_CASE("scene: malformed statements name file, line and value", "[scene]") {
    CHECK_NOTHROW(parseWithLine(6, ""));
    REQUIRE_THROWS_AS(parseWithLine(6, "qaud 0 0 0"), InputError);
    REQUIRE_THROWS_WITH(parseWithLine(6, "qaud 0 0 0"), Equals("t.scene:6: unknown keyword 'qaud'"));
    REQUIRE_THROWS_WITH(parseWithLine(5, "triangle 0 0 0 1 0 0 0 1"),
                        Equals("t.scene:5: triangle: expected 9 values (P0 P1 P2, 3 numbers each), got 8"));
    REQUIRE_THROWS_WITH(parseWithLine(6, "quad 0 0 0 1 0 0 1 1 0 0 1 0 7"),
                        StartsWith("t.scene:6: quad: expected 12") && Contains("got 13"));
    REQUIRE_THROWS_WITH(parseWithLine(6, "box 0 0 0 1 1 1 rotate_y"),
                        StartsWith("t.scene:6: box: expected 6 or 8") && Contains("got 7"));
    REQUIRE_THROWS_WITH(parseWithLine(6, "sphere 0 0 0 1"),
                        StartsWith("t.scene:6: sphere: expected 5") && Contains("got 4"));
    REQUIRE_THROWS_WITH(parseWithLine(1, "light 0 0 0"),
                        StartsWith("t.scene:1: light: expected 4") && Contains("got 3"));
    REQUIRE_THROWS_WITH(parseWithLine(2, "camera 0 0 5 0 0 0 0 1 0"),
                        StartsWith("t.scene:2: camera: expected 10") && Contains("got 9"));
    REQUIRE_THROWS_WITH(parseWithLine(3, "resolution 4"),
                        StartsWith("t.scene:3: resolution: expected 2") && Contains("got 1"));
    REQUIRE_THROWS_WITH(parseWithLine(4, "object a albedo"),
                        StartsWith("t.scene:4: object: expected 3") && Contains("got 2"));
}

TEST_CASE("scene: bad numbers name file, line and token", "[scene]") {
    REQUIRE_THROWS_WITH(parseWithLine(5, "triangle 0 0 0  1 0 x  0 1 0"),
                        Equals("t.scene:5: triangle: value 6 'x' is not a number"));
    REQUIRE_THROWS_WITH(parseWithLine(5, "triangle 0 0 0  1 0 0  0 1.5abc 0"),
                        Equals("t.scene:5: triangle: value 8 '1.5abc' is not a number"));
    REQUIRE_THROWS_WITH(parseWithLine(5, "triangle 0 0 nan  1 0 0  0 1 0"),
                        Equals("t.scene:5: triangle: value 3 'nan' is not finite"));
    REQUIRE_THROWS_WITH(parseWithLine(1, "light 0 0 0 inf"),
                        Equals("t.scene:1: light: value 4 'inf' is not finite"));
    REQUIRE_THROWS_WITH(parseWithLine(1, "light 0 1e999 0 1"),
                        Equals("t.scene:1: light: value 2 '1e999' is not finite"));
    REQUIRE_THROWS_WITH(parseWithLine(2, "camera 0 0 5 0 0 0 0 1 0 -inf"),
                        Contains("t.scene:2: camera: value 10 '-inf' is not finite"));
    REQUIRE_THROWS_WITH(parseWithLine(4, "object a albedo NaN"),
                        Contains("t.scene:4: object: value 3 'NaN' is not finite"));
}

TEST_CASE("scene: out-of-range values name file, line and value", "[scene]") {
    REQUIRE_THROWS_WITH(parseWithLine(6, "box 0 0 0  1 -2 1"),
                        Equals("t.scene:6: box: size '-2' must be > 0"));
    REQUIRE_THROWS_WITH(parseWithLine(6, "box 0 0 0  0 1 1  rotate_y 5"),
                        Equals("t.scene:6: box: size '0' must be > 0"));
    REQUIRE_THROWS_WITH(parseWithLine(6, "box 0 0 0  1 1 1  rot 30"),
                        Equals("t.scene:6: box: expected 'rotate_y' as value 7, got 'rot'"));
    REQUIRE_THROWS_WITH(parseWithLine(6, "sphere 0 0 0  0 2"),
                        Equals("t.scene:6: sphere: radius '0' must be > 0"));
    REQUIRE_THROWS_WITH(parseWithLine(6, "sphere 0 0 0  -1 2"),
                        Equals("t.scene:6: sphere: radius '-1' must be > 0"));
    REQUIRE_THROWS_WITH(parseWithLine(6, "sphere 0 0 0  1 2.5"),
                        Equals("t.scene:6: sphere: subdivisions '2.5' must be an integer in 0..7"));
    REQUIRE_THROWS_WITH(parseWithLine(6, "sphere 0 0 0  1 8"),
                        Contains("t.scene:6: sphere: subdivisions '8'"));
    REQUIRE_THROWS_WITH(parseWithLine(6, "sphere 0 0 0  1 -1"),
                        Contains("t.scene:6: sphere: subdivisions '-1'"));
    REQUIRE_THROWS_WITH(parseWithLine(1, "light 0 0 0 0"), Equals("t.scene:1: light: power '0' must be > 0"));
    REQUIRE_THROWS_WITH(parseWithLine(1, "light 0 0 0 -5"),
                        Equals("t.scene:1: light: power '-5' must be > 0"));
    REQUIRE_THROWS_WITH(parseWithLine(3, "resolution 0 4"),
                        Equals("t.scene:3: resolution: width '0' must be an integer in 1..16384"));
    REQUIRE_THROWS_WITH(parseWithLine(3, "resolution 4 -1"), Contains("t.scene:3: resolution: height '-1'"));
    REQUIRE_THROWS_WITH(parseWithLine(3, "resolution 4.5 4"), Contains("t.scene:3: resolution: width '4.5'"));
    REQUIRE_THROWS_WITH(parseWithLine(4, "object a albedo 1"),
                        Equals("t.scene:4: object: albedo '1' must be in [0, 1)"));
    REQUIRE_THROWS_WITH(parseWithLine(4, "object a albedo -0.1"),
                        Contains("t.scene:4: object: albedo '-0.1'"));
    REQUIRE_THROWS_WITH(parseWithLine(4, "object a albedo 1.5"), Contains("t.scene:4: object: albedo '1.5'"));
    REQUIRE_THROWS_WITH(parseWithLine(4, "object a rho 0.5"),
                        Equals("t.scene:4: object: expected 'albedo' after the name, got 'rho'"));
    REQUIRE_THROWS_WITH(parseWithLine(4, "object a$b albedo 0.5"),
                        StartsWith("t.scene:4: object: name 'a$b'"));
    REQUIRE_THROWS_WITH(parseWithLine(6, "object a albedo 0.3"),
                        Equals("t.scene:6: object: 'a' selected again with albedo '0.3', but line 4 gave it "
                               "albedo 0.5"));
}

TEST_CASE("scene: bad geometry names file, line and points", "[scene]") {
    REQUIRE_THROWS_WITH(parseWithLine(5, "triangle 0 0 0  1 1 1  2 2 2"),
                        Equals("t.scene:5: triangle: degenerate (zero area) (0 0 0) (1 1 1) (2 2 2)"));
    REQUIRE_THROWS_WITH(parseWithLine(5, "triangle 0 0 0  1 0 0  1 0 0"),
                        StartsWith("t.scene:5: triangle: degenerate"));
    REQUIRE_THROWS_WITH(
        parseWithLine(6, "quad 0 0 0  1 0 0  1 1 0  0 1 0.5"),
        Equals("t.scene:6: quad: not planar, P3 (0 1 0.5) is 0.5 from the plane of P0 P1 P2"));
    REQUIRE_THROWS_WITH(parseWithLine(6, "quad 0 0 0  1 0 0  0 1 0  1 1 0"),
                        StartsWith("t.scene:6: quad: points not in boundary order") && Contains("(1 1 0)"));
    REQUIRE_THROWS_WITH(parseWithLine(6, "quad 0 0 0  1 0 0  2 0 0  3 0 0"),
                        StartsWith("t.scene:6: quad: degenerate") && Contains("(3 0 0)"));
    // Planar to within the tolerance (1e-9 of the size, below the 1e-6 limit) is accepted.
    CHECK_NOTHROW(parseWithLine(6, "quad 0 0 0  1 0 0  1 1 0  0 1 1e-9"));
}

TEST_CASE("scene: duplicate, missing and misplaced statements", "[scene]") {
    REQUIRE_THROWS_WITH(parseWithLine(6, "light 1 1 1 1"),
                        Equals("t.scene:6: light: duplicate 'light' (first at line 1)"));
    REQUIRE_THROWS_WITH(parseWithLine(6, "camera 0 0 5  0 0 0  0 1 0  40"),
                        Equals("t.scene:6: camera: duplicate 'camera' (first at line 2)"));
    REQUIRE_THROWS_WITH(parseWithLine(6, "resolution 2 2"),
                        Equals("t.scene:6: resolution: duplicate 'resolution' (first at line 3)"));
    REQUIRE_THROWS_WITH(parseWithLine(1, "# no light"), Equals("t.scene: no light"));
    REQUIRE_THROWS_WITH(parseWithLine(2, ""), Equals("t.scene: no camera"));
    REQUIRE_THROWS_WITH(parseWithLine(3, ""), Equals("t.scene: no resolution"));
    REQUIRE_THROWS_WITH(parseWithLine(5, ""),
                        Equals("t.scene: empty scene (no triangle, quad, box or sphere)"));
    REQUIRE_THROWS_WITH(parseSceneText("", "t.scene"),
                        Equals("t.scene: empty scene (no triangle, quad, box or sphere)"));
    REQUIRE_THROWS_WITH(parseWithLine(6, "object b albedo 0.5"),
                        Equals("t.scene:6: object 'b' has no geometry"));
    for (const std::string statement : {"triangle 0 0 0  1 0 0  0 1 0", "quad 0 0 0  1 0 0  1 1 0  0 1 0",
                                        "box 0 0 0  1 1 1", "sphere 0 0 0  1 1"}) {
        const std::string keyword = statement.substr(0, statement.find(' '));
        REQUIRE_THROWS_WITH(parseWithLine(4, statement),
                            Equals("t.scene:4: " + keyword + ": geometry before any 'object' line"));
    }
}

TEST_CASE("scene: bad cameras name file, line and vectors", "[scene]") {
    REQUIRE_THROWS_WITH(parseWithLine(2, "camera 1 2 3  1 2 3  0 1 0  40"),
                        Equals("t.scene:2: camera: eye equals lookAt (1 2 3)"));
    REQUIRE_THROWS_WITH(parseWithLine(2, "camera 0 0 5  0 0 0  0 0 1  40"),
                        Equals("t.scene:2: camera: up (0 0 1) is parallel to the view direction"));
    REQUIRE_THROWS_WITH(parseWithLine(2, "camera 0 0 5  0 0 0  0 0 -2  40"),
                        Contains("t.scene:2: camera: up (0 0 -2) is parallel"));
    REQUIRE_THROWS_WITH(parseWithLine(2, "camera 0 0 5  0 0 0  0 0 0  40"),
                        Equals("t.scene:2: camera: up (0 0 0) is the zero vector"));
    REQUIRE_THROWS_WITH(parseWithLine(2, "camera 0 0 5  0 0 0  0 1 0  180"),
                        Equals("t.scene:2: camera: fovY '180' must be in (0, 180) degrees"));
    REQUIRE_THROWS_WITH(parseWithLine(2, "camera 0 0 5  0 0 0  0 1 0  0"),
                        Contains("t.scene:2: camera: fovY '0'"));
    // Up need not be perpendicular to the view, only not parallel.
    CHECK_NOTHROW(parseWithLine(2, "camera 0 0 5  0 0 0  0 1 1  40"));
}

TEST_CASE("scene: files that cannot be read, and errors from a file", "[scene]") {
    REQUIRE_THROWS_WITH(parseSceneFile("/nonexistent-dir/x.scene"),
                        StartsWith("/nonexistent-dir/x.scene: cannot open"));
    const std::string directory = std::string(BDPM_SOURCE_DIR) + "/scenes";
    REQUIRE_THROWS_WITH(parseSceneFile(directory), StartsWith(directory + ": cannot open"));
    const std::string path = "/tmp/bdpm_test_scene_parser_" + std::to_string(getpid()) + ".scene";
    {
        std::ofstream out(path);
        out << sceneWithLine(6, "box 0 0 0  1 1 1  rotate_y 1e400");
    }
    REQUIRE_THROWS_WITH(parseSceneFile(path), Equals(path + ":6: box: value 8 '1e400' is not finite"));
    std::remove(path.c_str());
}
