// Direction sampling for the point light and for Lambert scattering.
#pragma once

#include <cmath>

#include "ref/core/vec3.h"

namespace bdpm {

struct CosSin {
    double cos, sin;
};

namespace detail {
// The quarter turns q nearest to u (u >= 0) and the cosine and sine of the remainder 2 pi u - q pi / 2, in
// [-pi/4, pi/4], by Taylor series to degree 16 and 15 (truncation below 5e-17 at pi/4).
inline void turnInQuarters(double u, int& quarter, double& cosA, double& sinA) {
    // (-1)^k / (2k + 1)! and (-1)^k / (2k)!, k = 0..7 and 0..8.
    constexpr double kSine[] = {1.0,          -1.0 / 6,        1.0 / 120,          -1.0 / 5040,
                                1.0 / 362880, -1.0 / 39916800, 1.0 / 6227020800.0, -1.0 / 1307674368000.0};
    constexpr double kCosine[] = {1.0,
                                  -1.0 / 2,
                                  1.0 / 24,
                                  -1.0 / 720,
                                  1.0 / 40320,
                                  -1.0 / 3628800,
                                  1.0 / 479001600.0,
                                  -1.0 / 87178291200.0,
                                  1.0 / 20922789888000.0};
    const double quarters = 4.0 * u;                                   // exact
    const int q = static_cast<int>(quarters + 0.5);                    // nearest quarter turn, u >= 0
    const double a = (quarters - static_cast<double>(q)) * (kPi / 2);  // in [-pi/4, pi/4]
    const double a2 = a * a;
    // Horner's rule in a^2.
    sinA = kSine[7];
    cosA = kCosine[8];
    for (int k = 6; k >= 0; --k) sinA = sinA * a2 + kSine[k];
    for (int k = 7; k >= 0; --k) cosA = cosA * a2 + kCosine[k];
    sinA *= a;
    quarter = q & 3;
}
}  // namespace detail

// cos and sin of the angle 2 pi u for u in [0, 1], a fraction of a turn, without the library's call (which
// took 6.5 % of a render): u splits exactly into whole quarter turns q and a remainder x in [-1/8, 1/8] of a
// turn, whose cosine and sine are Taylor series; the quarter turns only swap and negate. Within 4e-16 of
// cos(2 pi u), sin(2 pi u) (tested against long double), and the same bits on every machine, which the
// library does not promise.
inline CosSin cosSinOfTurn(double u) {
    int quarter;
    double cosA, sinA;
    detail::turnInQuarters(u, quarter, cosA, sinA);
    switch (quarter) {
        case 0:
            return {cosA, sinA};
        case 1:
            return {-sinA, cosA};
        case 2:
            return {-cosA, -sinA};
        default:
            return {sinA, -cosA};
    }
}

// The same values, the quarter applied by selection instead of a switch: for loops over many paths, which
// then vectorise (a switch in scalar code is faster).
inline CosSin cosSinOfTurnSelected(double u) {
    int quarter;
    double cosA, sinA;
    detail::turnInQuarters(u, quarter, cosA, sinA);
    const bool swap = (quarter & 1) != 0;
    const double cosSwapped = swap ? sinA : cosA, sinSwapped = swap ? cosA : sinA;
    return {quarter == 1 || quarter == 2 ? -cosSwapped : cosSwapped, quarter >= 2 ? -sinSwapped : sinSwapped};
}

// The uniform direction on the unit sphere from u0 and phi = (cos, sin)(2 pi u1).
inline Vec3 uniformSphereDirection(double u0, const CosSin& phi) {
    const double z = 1.0 - 2.0 * u0;
    const double radial = std::sqrt(std::max(0.0, 1.0 - z * z));
    return {radial * phi.cos, radial * phi.sin, z};
}

// Uniform direction on the unit sphere; pdfW = 1 / (4 pi).
inline Vec3 sampleUniformSphere(double u0, double u1) { return uniformSphereDirection(u0, cosSinOfTurn(u1)); }

// The cosine-distributed direction about the unit normal from u0 and phi = (cos, sin)(2 pi u1).
inline Vec3 cosineHemisphereDirection(const Vec3& normal, double u0, const CosSin& phi) {
    const double radial = std::sqrt(u0);
    const double cosTheta = std::sqrt(std::max(0.0, 1.0 - u0));
    Vec3 tangent, bitangent;
    makeBasis(normal, tangent, bitangent);
    return tangent * (radial * phi.cos) + bitangent * (radial * phi.sin) + normal * cosTheta;
}

// Cosine-distributed direction about the unit normal; pdfW = cos(theta) / pi, so a Lambert
// bounce multiplies the throughput by exactly the albedo.
inline Vec3 sampleCosineHemisphere(const Vec3& normal, double u0, double u1) {
    return cosineHemisphereDirection(normal, u0, cosSinOfTurn(u1));
}

}  // namespace bdpm
