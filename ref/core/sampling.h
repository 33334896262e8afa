// Direction sampling for the point light and for Lambert scattering.
#pragma once

#include <cmath>

#include "ref/core/vec3.h"

namespace bdpm {

// Uniform direction on the unit sphere; pdfW = 1 / (4 pi).
inline Vec3 sampleUniformSphere(double u0, double u1) {
    const double z = 1.0 - 2.0 * u0;
    const double radial = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = 2.0 * kPi * u1;
    return {radial * std::cos(phi), radial * std::sin(phi), z};
}

// Cosine-distributed direction about the unit normal; pdfW = cos(theta) / pi, so a Lambert
// bounce multiplies the throughput by exactly the albedo.
inline Vec3 sampleCosineHemisphere(const Vec3& normal, double u0, double u1) {
    const double radial = std::sqrt(u0);
    const double phi = 2.0 * kPi * u1;
    const double cosTheta = std::sqrt(std::max(0.0, 1.0 - u0));
    Vec3 tangent, bitangent;
    makeBasis(normal, tangent, bitangent);
    return tangent * (radial * std::cos(phi)) + bitangent * (radial * std::sin(phi)) + normal * cosTheta;
}

}  // namespace bdpm
