// A photon: what a light path leaves at each surface hit.
#pragma once

#include <cstdint>

#include "ref/core/vec3.h"

namespace bdpm {

struct Photon {
    Vec3 position;
    Vec3 incidentDirection;       // unit direction of travel of the light arriving at position
    double power = 0;             // Phi of the light path (not divided by N_L)
    uint32_t lightPathIndex = 0;  // i in F(l_i, c_j)
    uint16_t generation = 1;      // 1 = first surface hit after the light
};

}  // namespace bdpm
