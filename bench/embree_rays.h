// The benchmark's rays cast by Embree 3 (rtcIntersect1 / rtcIntersect16, rtcOccluded1 / rtcOccluded16), when
// CMake found libembree-dev (BDPM_WITH_EMBREE); otherwise available() is false and nothing is measured.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "ref/geometry/ray.h"
#include "ref/scene/scene.h"

namespace bdpm::bench {

class EmbreeScene {
public:
    explicit EmbreeScene(const std::vector<Triangle>& triangles);
    ~EmbreeScene();
    EmbreeScene(const EmbreeScene&) = delete;
    EmbreeScene& operator=(const EmbreeScene&) = delete;

    static bool available();
    // Casts rays[begin, end) one at a time (packet = 1) or 16 at a time; returns the number that hit.
    uint64_t intersect(const std::vector<Ray>& rays, int packet) const;
    uint64_t occluded(const std::vector<Ray>& rays, int packet) const;

private:
    struct State;
    std::unique_ptr<State> state_;
};

}  // namespace bdpm::bench
