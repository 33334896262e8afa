// Primary rays of the pinhole camera; pixel (0, 0) is top-left, y grows downwards in the image.
#pragma once

#include <cmath>

#include "ref/geometry/ray.h"
#include "ref/scene/scene.h"

namespace bdpm {

class PinholeModel {
public:
    explicit PinholeModel(const PinholeCamera& camera)
        : eye_(camera.eye), width_(camera.width), height_(camera.height) {
        forward_ = normalize(camera.lookAt - camera.eye);
        right_ = normalize(cross(forward_, camera.up));
        up_ = cross(right_, forward_);
        const double halfHeight = std::tan(0.5 * camera.fovYDegrees * kPi / 180.0);
        up_ *= halfHeight;
        right_ *= halfHeight * static_cast<double>(width_) / static_cast<double>(height_);
    }

    // Ray through the image point (x, y) in pixel units, e.g. (px + u, py + v) for a jittered sample.
    Ray generateRay(double x, double y) const {
        Ray ray;
        ray.origin = eye_;
        ray.direction = directionThrough(x, y);
        return ray;
    }
    // Its unit direction; the origin is the eye.
    Vec3 directionThrough(double x, double y) const {
        const double ndcX = 2.0 * x / width_ - 1.0;
        const double ndcY = 1.0 - 2.0 * y / height_;
        return normalize(forward_ + right_ * ndcX + up_ * ndcY);
    }
    const Vec3& eye() const { return eye_; }

private:
    Vec3 eye_, forward_, right_, up_;
    int width_, height_;
};

}  // namespace bdpm
