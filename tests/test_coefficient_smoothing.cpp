// The coefficient smoothing stays inside objects, only averages, and with a tolerance keeps what the
// estimate resolves.
#include <catch2/catch.hpp>
#include <cmath>

#include "ref/core/error.h"
#include "ref/io/coefficient_maps.h"
#include "ref/optimiser/coefficient_smoothing.h"

using namespace bdpm;

namespace {

SmoothingSettings box(int radius) {
    SmoothingSettings settings;
    settings.radius = radius;
    return settings;
}

SmoothingSettings withTolerance(int radius, double tolerance) {
    SmoothingSettings settings;
    settings.radius = radius;
    settings.errorTolerance = tolerance;
    return settings;
}

}  // namespace

TEST_CASE("smoothing: a box filter within each object, identity at radius 0", "[optimiser][smoothing]") {
    // 6x4 image: object 0 on the left half, object 1 on the right, one pixel that sees nothing.
    const int width = 6, height = 4;
    std::vector<int> objects(width * height);
    std::vector<double> values(width * height);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            objects[y * width + x] = x < 3 ? 0 : 1;
            values[y * width + x] = x < 3 ? 1.0 + y : 100.0;
        }
    objects[0] = -1;
    values[0] = -7;
    CHECK(smoothWithinObjects(values, {}, objects, width, height, box(0)) == values);
    const std::vector<double> smoothed = smoothWithinObjects(values, {}, objects, width, height, box(1));
    // Object 1 is constant: it stays exactly 100 (nothing from object 0 leaks in across the boundary).
    for (int y = 0; y < height; ++y)
        for (int x = 3; x < width; ++x) CHECK(smoothed[y * width + x] == 100.0);
    // The unseen pixel keeps its value and is never averaged into its neighbours.
    CHECK(smoothed[0] == -7);
    // Pixel (1, 1) of object 0: its 3x3 window without (0, 0) has rows y = 0, 1, 2 (values 1, 2, 3): 8
    // pixels.
    CHECK(smoothed[1 * width + 1] == Approx((2 * 1.0 + 3 * 2.0 + 3 * 3.0) / 8).epsilon(1e-15));
    // Pixel (2, 3) at the bottom edge next to the boundary: x = 1, 2 and y = 2, 3.
    CHECK(smoothed[3 * width + 2] == Approx((3.0 + 3.0 + 4.0 + 4.0) / 4).epsilon(1e-15));
    CHECK_THROWS_AS(smoothWithinObjects(values, {}, objects, width, height + 1, box(1)), InputError);
    CHECK_THROWS_AS(smoothWithinObjects(values, {}, objects, width, height, box(-1)), InputError);
}

TEST_CASE("smoothing with a tolerance: a resolved peak survives, noise is averaged",
          "[optimiser][smoothing]") {
    // One object, 9x9: a flat level of 1 with standard error 0.5 (noise), and at the centre a peak of 100
    // with standard error 1 (resolved: 99 apart, far beyond 2 combined errors of hypot(1, 0.5) = 1.12).
    const int width = 9, height = 9, centre = 4 * width + 4;
    std::vector<int> objects(width * height, 0);
    std::vector<double> values(width * height, 1.0), errors(width * height, 0.5);
    values[centre] = 100;
    errors[centre] = 1;
    // Alternate 0.5 and 1.5 on the level so the mean of any window shows whether it was averaged.
    for (int p = 0; p < width * height; ++p)
        if (p != centre) values[p] = (p % 2) ? 1.5 : 0.5;
    const std::vector<double> boxed = smoothWithinObjects(values, errors, objects, width, height, box(2));
    const std::vector<double> kept =
        smoothWithinObjects(values, errors, objects, width, height, withTolerance(2, 2));
    // The box filter spreads the peak over its 5x5 window; the tolerant filter leaves it alone.
    CHECK(boxed[centre] < 6);
    CHECK(boxed[centre + 1] > 4);
    CHECK(kept[centre] == 100);
    // A neighbour of the peak averages the level only: its 24 admitted pixels (the peak excluded) of which
    // the 0.5/1.5 pattern leaves a mean within 1/24 of 1.
    CHECK(std::fabs(kept[centre + 1] - 1.0) <= 1.0 / 24 + 1e-12);
    // Far from the peak the two filters agree exactly (every level pixel is within 2 combined errors).
    CHECK(kept[0] == boxed[0]);
    CHECK(kept[width * height - 1] == boxed[width * height - 1]);
    // Tolerance 0 is the plain box filter.
    CHECK(smoothWithinObjects(values, errors, objects, width, height, withTolerance(2, 0)) == boxed);
}

TEST_CASE("smoothing with a tolerance: zero errors average only equal values, bad settings are refused",
          "[optimiser][smoothing]") {
    const int width = 4, height = 1;
    const std::vector<int> objects(width, 0);
    const std::vector<double> values = {2, 2, 3, 3}, zero(width, 0.0);
    const std::vector<double> smoothed =
        smoothWithinObjects(values, zero, objects, width, height, withTolerance(3, 2));
    CHECK(smoothed == values);
    CHECK_THROWS_AS(smoothWithinObjects(values, {}, objects, width, height, withTolerance(1, 2)), InputError);
    CHECK_THROWS_AS(smoothWithinObjects(values, zero, objects, width, height, withTolerance(1, -1)),
                    InputError);
    CHECK_THROWS_AS(smoothWithinObjects(values, zero, objects, width, height, withTolerance(1, NAN)),
                    InputError);
    CHECK_THROWS_AS(smoothWithinObjects(values, zero, objects, width, height, withTolerance(1, INFINITY)),
                    InputError);
}

TEST_CASE("smoothing settings and smoothed maps read from files: round trip and named errors",
          "[optimiser][smoothing][io]") {
    SmoothingSettings settings = withTolerance(2, 1.5);
    Json timing = Json::object();
    addSmoothing(timing, settings);
    const SmoothingSettings back = smoothingFromJson(timing, "t.json");
    CHECK(back.radius == 2);
    CHECK(back.errorTolerance == 1.5);
    Json missing = Json::object();
    missing["smooth"] = 2;
    CHECK_THROWS_WITH(smoothingFromJson(missing, "t.json"), Catch::Contains("t.json"));
    Json negative = timing;
    negative["smooth_tolerance"] = -1.0;
    CHECK_THROWS_WITH(smoothingFromJson(negative, "t.json"), Catch::Contains("smooth_tolerance"));
    Json fractional = timing;
    fractional["smooth"] = 1.5;
    CHECK_THROWS_AS(smoothingFromJson(fractional, "t.json"), InputError);

    // A 3x1 map: the tolerant filter reads B_stderr; a NaN is named with its pixel.
    ExrImage coeffs;
    coeffs.width = 3;
    coeffs.height = 1;
    coeffs.channels["B"] = {1, 1, 50};
    coeffs.channels["B_stderr"] = {0.5, 0.5, 0.5};
    coeffs.channels["object_id"] = {0, 0, 0};
    const std::vector<double> smoothed = smoothedCoefficient(coeffs, "B", withTolerance(1, 2), "c.exr");
    CHECK(smoothed == std::vector<double>{1, 1, 50});
    coeffs.channels.erase("B_stderr");
    CHECK_THROWS_WITH(smoothedCoefficient(coeffs, "B", withTolerance(1, 2), "c.exr"),
                      Catch::Contains("B_stderr"));
    CHECK(smoothedCoefficient(coeffs, "B", box(1), "c.exr") == std::vector<double>{1, 52.0 / 3, 25.5});
    coeffs.channels["B"][1] = NAN;
    CHECK_THROWS_WITH(smoothedCoefficient(coeffs, "B", box(0), "c.exr"), Catch::Contains("pixel 1"));
}
