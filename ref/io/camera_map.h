// The one reader of camera-ray maps N_C(p) (optimal.exr, a render's render.exr, any --camera-map).
#pragma once

#include <string>
#include <vector>

namespace bdpm {

// Which channel to read: the real N_C(p) that a renderer rounds (N_C_real), or the camera paths a render
// used per iteration (N_C). The other channel is read when the preferred one is absent.
enum class CameraMapChannel { Real, Used };

// Reads the map and checks it: width x height pixels, every value finite and >= 0. Throws InputError naming
// the file, the channel and the pixel.
std::vector<double> readCameraRayMap(const std::string& path, int width, int height,
                                     CameraMapChannel preferred);

}  // namespace bdpm
