// The one reader of N_C(p) maps (`--camera-map`): optimal.exr, render.exr or any EXR with a ray channel.
#pragma once

#include <string>
#include <vector>

namespace bdpm {

// Channel `channel` of the EXR at path as N_C(p): the image must be width x height and every value finite
// and >= 0. Throws InputError naming the file, and the channel and pixel of a bad value.
std::vector<double> readCameraRayMap(const std::string& path, const std::string& channel, int width,
                                     int height);

}  // namespace bdpm
