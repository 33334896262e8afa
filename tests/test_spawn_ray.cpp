// Ray spawning's rounding helpers: the adjacent doubles against std::nextafter, and the selecting forms the
// wavefront's bounce loop vectorises against the branching reference, bit for bit.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "ref/geometry/spawn_ray.h"
#include "tests/bit_compare.h"

namespace bdpm {
namespace {

using test::sameBits;

// Zeros of both signs, the smallest subnormal and normal, 1, the largest double and the infinities (with
// their negatives), a NaN, and ordinary values.
std::vector<double> edgeValues() {
    constexpr double kInfinity = std::numeric_limits<double>::infinity();
    std::vector<double> values = {0.0,
                                  std::numeric_limits<double>::denorm_min(),
                                  std::numeric_limits<double>::min(),
                                  1.0,
                                  0.1,
                                  1e300,
                                  std::numeric_limits<double>::max(),
                                  kInfinity};
    const size_t positives = values.size();
    for (size_t k = 0; k < positives; ++k) values.push_back(-values[k]);
    values.push_back(std::numeric_limits<double>::quiet_NaN());
    return values;
}

}  // namespace

TEST_CASE("spawn: nextUp and nextDown are std::nextafter towards +-inf, and their selecting forms agree",
          "[spawn]") {
    constexpr double kInfinity = std::numeric_limits<double>::infinity();
    for (double v : edgeValues()) {
        INFO("v = " << v);
        REQUIRE(sameBits(spawn::nextUp(v), spawn::nextUpSelected(v)));
        REQUIRE(sameBits(spawn::nextDown(v), spawn::nextDownSelected(v)));
        if (std::isnan(v)) {
            REQUIRE(std::isnan(spawn::nextUp(v)));
            REQUIRE(std::isnan(spawn::nextDown(v)));
            continue;
        }
        // nextafter(+-0, +inf) is the smallest subnormal whatever the zero's sign; the infinities stay.
        REQUIRE(spawn::nextUp(v) == std::nextafter(v, kInfinity));
        REQUIRE(spawn::nextDown(v) == std::nextafter(v, -kInfinity));
    }
}

TEST_CASE("spawn: the selecting offsetRayOrigin equals the branching one bit for bit", "[spawn]") {
    // Random points at scales from 1e-6 to 1e6, random and axis-aligned normals (offset components that are
    // exactly 0), directions on both sides, and the Cornell box's own normals.
    std::mt19937_64 engine(31);
    std::uniform_real_distribution<double> symmetric(-1.0, 1.0);
    const auto randomUnit = [&] {
        const Vec3 v{symmetric(engine), symmetric(engine), symmetric(engine)};
        return normalize(v);
    };
    const Vec3 axes[] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (int k = 0; k < 200000; ++k) {
        const double scale = std::pow(10.0, static_cast<double>(k % 13) - 6.0);
        const Vec3 point = Vec3{symmetric(engine), symmetric(engine), symmetric(engine)} * scale;
        const Vec3 normal = k % 3 == 0 ? axes[k % 6] : randomUnit();
        const Vec3 direction = randomUnit();
        const Vec3 branching = spawn::offsetRayOrigin(point, normal, direction);
        const Vec3 selected = spawn::offsetRayOriginSelected(point, normal, direction);
        INFO("k = " << k);
        REQUIRE(sameBits(branching.x, selected.x));
        REQUIRE(sameBits(branching.y, selected.y));
        REQUIRE(sameBits(branching.z, selected.z));
        // The origin leaves the point on the direction's side (a sanity check of the reference itself).
        REQUIRE(dot(branching - point, normal) * dot(direction, normal) >= 0);
    }
}

}  // namespace bdpm
