// Direction sampling: the turn-based cosine and sine against a long double reference and against its
// selecting form, and the directions' moments; the random streams started from their keys.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <random>

#include "ref/core/rng.h"
#include "ref/core/sampling.h"
#include "tests/bit_compare.h"

namespace bdpm {
namespace {

// The reference in long double (x87's 64-bit mantissa on x86-64: error near 1e-19). The series' own
// roundings are 1-2 ulp (below 3.3e-16); a dropped or wrong term moves the result by 1e-15 (the last cosine
// term at pi/4) or more, a wrong quarter turn by 1.
constexpr double kTolerance = 4e-16;
constexpr long double kPiLong = 3.141592653589793238462643383279502884L;

void requireNearReference(double u) {
    const CosSin ours = cosSinOfTurn(u);
    const long double angle = 2 * kPiLong * static_cast<long double>(u);
    INFO("u = " << u);
    REQUIRE(std::fabs(static_cast<long double>(ours.cos) - std::cos(angle)) <= kTolerance);
    REQUIRE(std::fabs(static_cast<long double>(ours.sin) - std::sin(angle)) <= kTolerance);
    REQUIRE(std::fabs(ours.cos * ours.cos + ours.sin * ours.sin - 1) <= 2 * kTolerance);
}

// The turns both cos/sin tests take: the quarter and eighth turns (where the split changes quarter and the
// series reaches pi/4), next to them by one ulp, both ends, and 10^6 uniform u from the seed.
template <class Visit>
void forEachTestTurn(uint64_t seed, Visit&& visit) {
    for (int eighth = 0; eighth <= 8; ++eighth) {
        const double u = eighth / 8.0;
        visit(u);
        if (u > 0) visit(std::nextafter(u, 0.0));
        if (u < 1) visit(std::nextafter(u, 1.0));
    }
    std::mt19937_64 engine(seed);
    for (int k = 0; k < 1000000; ++k) visit(static_cast<double>(engine() >> 11) * 0x1.0p-53);
}

}  // namespace

TEST_CASE("sampling: cos and sin of a fraction of a turn agree with a long double reference", "[sampling]") {
    forEachTestTurn(11, requireNearReference);
    requireNearReference(0x1p-53);
    // Exact values where the quarter turns land.
    REQUIRE(cosSinOfTurn(0).cos == 1);
    REQUIRE(cosSinOfTurn(0).sin == 0);
    REQUIRE(cosSinOfTurn(0.25).cos == 0);
    REQUIRE(cosSinOfTurn(0.25).sin == 1);
    REQUIRE(cosSinOfTurn(0.5).cos == -1);
    REQUIRE(cosSinOfTurn(0.75).sin == -1);
}

TEST_CASE("sampling: sphere and cosine directions have their distributions' first and second moments",
          "[sampling]") {
    // 10^6 directions: each moment's standard error is at most sqrt(1/3 / 10^6) = 5.8e-4; 5 of them (2.9e-3)
    // leaves a chance below 10^-6 per moment of failing a right sampler, while directions confined to part
    // of the circle (a quarter turn lost in the split, a cosine and sine swapped in one quarter) move a mean
    // or the quadrant fraction by 0.1 or more.
    std::mt19937_64 engine(5);
    auto uniform = [&]() { return static_cast<double>(engine() >> 11) * 0x1.0p-53; };
    const int count = 1000000;
    const double tolerance = 5 * std::sqrt(1.0 / 3 / count);
    const Vec3 normal = normalize(Vec3(0.3, -0.5, 0.8));
    Vec3 sphereMean, sphereSquares, cosineMean;
    double cosineSquare = 0, cosineFirstQuadrant = 0;
    Vec3 tangent, bitangent;
    makeBasis(normal, tangent, bitangent);
    for (int k = 0; k < count; ++k) {
        const Vec3 s = sampleUniformSphere(uniform(), uniform());
        sphereMean += s / count;
        sphereSquares += Vec3(s.x * s.x, s.y * s.y, s.z * s.z) / count;
        const Vec3 c = sampleCosineHemisphere(normal, uniform(), uniform());
        cosineMean += c / count;
        cosineSquare += dot(c, normal) * dot(c, normal) / count;
        cosineFirstQuadrant += (dot(c, tangent) > 0 && dot(c, bitangent) > 0) ? 1.0 / count : 0.0;
    }
    // Uniform sphere: mean 0, E[x^2] = E[y^2] = E[z^2] = 1/3.
    for (int axis = 0; axis < 3; ++axis) {
        CHECK(std::fabs(sphereMean[axis]) <= tolerance);
        CHECK(std::fabs(sphereSquares[axis] - 1.0 / 3) <= tolerance);
    }
    // Cosine lobe about n: mean (2/3) n, E[cos^2] = 1/2, a quarter of the directions in each quadrant
    // around n.
    const Vec3 expectedMean = normal * (2.0 / 3);
    for (int axis = 0; axis < 3; ++axis) CHECK(std::fabs(cosineMean[axis] - expectedMean[axis]) <= tolerance);
    CHECK(std::fabs(cosineSquare - 0.5) <= tolerance);
    CHECK(std::fabs(cosineFirstQuadrant - 0.25) <= tolerance);
}

TEST_CASE("sampling: the selecting cos and sin of a turn equal the switching ones bit for bit",
          "[sampling]") {
    // The wavefront's bounce loop takes cosSinOfTurnSelected, the reference cosSinOfTurn: one value apart
    // would change the images.
    forEachTestTurn(12, [](double u) {
        const CosSin switched = cosSinOfTurn(u), selected = cosSinOfTurnSelected(u);
        INFO("u = " << u);
        REQUIRE(test::sameBits(switched.cos, selected.cos));
        REQUIRE(test::sameBits(switched.sin, selected.sin));
    });
}

}  // namespace bdpm

namespace bdpm {

TEST_CASE("rng: a stream started from its key in two steps draws the numbers of the stream built at once",
          "[sampling]") {
    // The light wavefront starts its paths from PathRng::keyOf(streamsPrefix(...), path) in lanes and
    // carries each on with fromKey(key, 2): the numbers must be those of PathRng(seed, iteration, role,
    // path).
    for (RngRole role : {RngRole::LightPath, RngRole::CameraPath})
        for (uint64_t path : {uint64_t(0), uint64_t(1), uint64_t(4097), uint64_t(1) << 40}) {
            PathRng whole(77, 3, role, path);
            const uint64_t key = PathRng::keyOf(PathRng::streamsPrefix(77, 3, role), path);
            REQUIRE(key == whole.key());
            const double first = whole.uniform(), second = whole.uniform();
            REQUIRE(first == PathRng::uniformOf(key, 0));
            REQUIRE(second == PathRng::uniformOf(key, 1));
            PathRng carried = PathRng::fromKey(key, 2);
            for (int k = 0; k < 5; ++k) REQUIRE(carried.uniform() == whole.uniform());
            REQUIRE(carried.dimension() == whole.dimension());
        }
    // A different prefix (another iteration) gives another stream.
    CHECK(PathRng::keyOf(PathRng::streamsPrefix(77, 4, RngRole::LightPath), 1) !=
          PathRng(77, 3, RngRole::LightPath, 1).key());
}

}  // namespace bdpm
