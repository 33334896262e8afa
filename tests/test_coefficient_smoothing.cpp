// The coefficient smoothing stays inside objects and only averages.
#include <catch2/catch.hpp>

#include "ref/core/error.h"
#include "ref/optimiser/coefficient_smoothing.h"

using namespace bdpm;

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
    CHECK(smoothWithinObjects(values, objects, width, height, 0) == values);
    const std::vector<double> smoothed = smoothWithinObjects(values, objects, width, height, 1);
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
    CHECK_THROWS_AS(smoothWithinObjects(values, objects, width, height + 1, 1), InputError);
    CHECK_THROWS_AS(smoothWithinObjects(values, objects, width, height, -1), InputError);
}
