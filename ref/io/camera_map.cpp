#include "ref/io/camera_map.h"

#include <cmath>

#include "ref/core/error.h"
#include "ref/io/exr_io.h"
#include "ref/io/run_schema.h"

namespace bdpm {

std::vector<double> readCameraRayMap(const std::string& path, int width, int height,
                                     CameraMapChannel preferred) {
    const ExrImage image = readExr(path);
    if (image.width != width || image.height != height)
        throw InputError(path, 0,
                         "N_C map is " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                             " but " + std::to_string(width) + "x" + std::to_string(height) + " is needed");
    const std::string first = preferred == CameraMapChannel::Real ? schema::kRaysReal : schema::kCameraPathsUsed;
    const std::string second = preferred == CameraMapChannel::Real ? schema::kCameraPathsUsed : schema::kRaysReal;
    const std::string channel = image.has(first) ? first : second;
    const std::vector<float>& values = image.channel(channel, path);
    std::vector<double> rays(values.begin(), values.end());
    for (size_t p = 0; p < rays.size(); ++p)
        if (!std::isfinite(rays[p]) || rays[p] < 0)
            throw InputError(path, 0,
                             "channel " + channel + " pixel (" + std::to_string(p % image.width) + ", " +
                                 std::to_string(p / image.width) + ") has invalid ray count " +
                                 std::to_string(rays[p]));
    return rays;
}

}  // namespace bdpm
