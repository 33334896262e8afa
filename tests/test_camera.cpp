// Camera paths (ref/camera/): the pinhole's pixel footprint and the rule that decides which photons a camera
// vertex merges with.
#include <catch2/catch.hpp>
#include <cmath>

#include "ref/camera/camera_paths.h"
#include "ref/camera/pinhole.h"
#include "ref/core/rng.h"
#include "ref/core/sampling.h"

using namespace bdpm;

namespace {

// A camera looking along an oblique axis with a non-square image, so that no axis or aspect is special.
PinholeCamera testCamera() {
    PinholeCamera camera;
    camera.eye = {1, 2, 3};
    camera.lookAt = {2, 1.5, -4};
    camera.up = {0.1, 1, 0};
    camera.fovYDegrees = 50;
    camera.width = 12;
    camera.height = 8;
    return camera;
}

// The camera frame from its definition (independent of PinholeModel): forward, right, true up.
struct Frame {
    Vec3 forward, right, up;
    double tanHalfY, tanHalfX;
};

Frame frameOf(const PinholeCamera& camera) {
    Frame frame;
    frame.forward = normalize(camera.lookAt - camera.eye);
    frame.right = normalize(cross(frame.forward, camera.up));
    frame.up = cross(frame.right, frame.forward);
    frame.tanHalfY = std::tan(0.5 * camera.fovYDegrees * kPi / 180);
    frame.tanHalfX = frame.tanHalfY * camera.width / camera.height;
    return frame;
}

// Solid angle of the spherical triangle of unit vectors a, b, c (Van Oosterom and Strackee).
double triangleSolidAngle(const Vec3& a, const Vec3& b, const Vec3& c) {
    return 2 * std::atan2(std::fabs(dot(a, cross(b, c))), 1 + dot(a, b) + dot(b, c) + dot(c, a));
}

}  // namespace

TEST_CASE("camera: a pinhole ray through image point (x, y) crosses the image plane at that point",
          "[camera]") {
    const PinholeCamera camera = testCamera();
    const PinholeModel model(camera);
    const Frame frame = frameOf(camera);
    PathRng rng(1, 0, RngRole::Test, 0);
    for (int k = 0; k < 2000; ++k) {
        const double x = camera.width * rng.uniform(), y = camera.height * rng.uniform();
        const Ray ray = model.generateRay(x, y);
        REQUIRE(ray.origin == camera.eye);
        REQUIRE(std::fabs(length(ray.direction) - 1) < 1e-14);
        // The plane at distance 1 along the axis: x from -tan(fovX/2) (left) to +, y from +tan(fovY/2) (top).
        const Vec3 onPlane = ray.direction / dot(ray.direction, frame.forward);
        REQUIRE(dot(onPlane, frame.right) ==
                Approx((2 * x / camera.width - 1) * frame.tanHalfX).margin(1e-13));
        REQUIRE(dot(onPlane, frame.up) == Approx((1 - 2 * y / camera.height) * frame.tanHalfY).margin(1e-13));
    }
}

TEST_CASE("camera: the jittered rays of a pixel cover exactly its solid angle, and the pixels tile the view",
          "[camera]") {
    const PinholeCamera camera = testCamera();
    const PinholeModel model(camera);
    const Frame frame = frameOf(camera);
    const auto corner = [&](int x, int y) { return model.generateRay(x, y).direction; };
    // The pixels' solid angles, from their corner rays, add up to the whole field of view: a rectangle of
    // half-angles a, b on the plane subtends 4 asin(sin a sin b), so no direction is left out or counted
    // twice. Neighbouring pixels share their corner rays exactly (same x or y passed).
    double total = 0;
    for (int py = 0; py < camera.height; ++py)
        for (int px = 0; px < camera.width; ++px) {
            const Vec3 a = corner(px, py), b = corner(px + 1, py), c = corner(px + 1, py + 1),
                       d = corner(px, py + 1);
            total += triangleSolidAngle(a, b, c) + triangleSolidAngle(a, c, d);
        }
    const double field =
        4 * std::asin(std::sin(std::atan(frame.tanHalfX)) * std::sin(std::atan(frame.tanHalfY)));
    CHECK(total == Approx(field).epsilon(1e-12));

    // A jittered ray (px + u, py + v), u, v in [0, 1), lies inside the pixel's cone: on the inner side of
    // the four planes through the eye and consecutive corners.
    PathRng rng(2, 0, RngRole::Test, 0);
    for (const auto& [px, py] : {std::make_pair(0, 0), std::make_pair(5, 3), std::make_pair(11, 7)}) {
        const Vec3 corners[4] = {corner(px, py), corner(px + 1, py), corner(px + 1, py + 1),
                                 corner(px, py + 1)};
        const Vec3 centre = model.generateRay(px + 0.5, py + 0.5).direction;
        for (int k = 0; k < 500; ++k) {
            const Vec3 direction = model.generateRay(px + rng.uniform(), py + rng.uniform()).direction;
            for (int edge = 0; edge < 4; ++edge) {
                const Vec3 normal = cross(corners[edge], corners[(edge + 1) % 4]);
                // Same side as the pixel centre; 1e-15 admits rounding on the edge itself.
                REQUIRE(dot(direction, normal) * dot(centre, normal) >= -1e-15);
            }
        }
    }
}

TEST_CASE("camera: the BDD vertex rule counts every light transport path exactly once", "[camera]") {
    // A camera path x_1 .. x_{BDD+1} meets a photon of generation g at vertex k: the transport path then
    // has k + g - 1 surface vertices. For every length n, exactly one (k, g) with k <= BDD + 1 may merge,
    // or a bounce of the transport would be counted twice or never.
    for (int diffuseDepth = 0; diffuseDepth <= 5; ++diffuseDepth)
        for (int bounces = 1; bounces <= 20; ++bounces) {
            int counted = 0;
            for (int vertex = 1; vertex <= diffuseDepth + 1; ++vertex) {
                const int generation = bounces - vertex + 1;
                if (generation >= 1 && mergesWithGeneration(vertex, diffuseDepth, generation)) ++counted;
            }
            INFO("BDD " << diffuseDepth << ", " << bounces << " surface vertices");
            REQUIRE(counted == 1);
        }
    // The rule itself: the last vertex takes every generation, the earlier ones only direct light.
    CHECK(mergesWithGeneration(2, 1, 7));
    CHECK(mergesWithGeneration(1, 1, 1));
    CHECK_FALSE(mergesWithGeneration(1, 1, 2));
    CHECK(mergesWithGeneration(1, 0, 3));
    CHECK_FALSE(mergesWithGeneration(2, 3, 2));
}
