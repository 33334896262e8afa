// A render set written as JSON, for `bdpm render-set`:
//   {"members": [{"name": "optimal", "light_paths": 1299, "camera_map": "opt/optimal.exr",
//                 "rounding": "paper", "seed": 7}, {"name": "uniform", "camera_paths": 5}, ...]}
// Every field but "name" is optional and defaults to the command line's value; "camera_map" (channel
// N_C_real) and "camera_paths" exclude each other; "iterations" is the member's K; "time_pixels":
// true adds the per-pixel timers. defaultCameraMap names the file the defaults' rays came from ("" if none).
#pragma once

#include <string>
#include <vector>

#include "ref/render/render_set.h"
#include "ref/scene/scene.h"

namespace bdpm {

// Throws InputError naming the file, the member and the value on anything malformed.
std::vector<RenderSetMember> readRenderSetFile(const std::string& path, const Scene& scene,
                                               const RenderSettings& defaults, int defaultIterations,
                                               const std::string& defaultCameraMap);

}  // namespace bdpm
