#include "ref/io/camera_ray_map.h"

#include <cmath>

#include "ref/core/error.h"
#include "ref/io/exr_io.h"

namespace bdpm {

std::vector<double> readCameraRayMap(const std::string& path, const std::string& channel, int width,
                                     int height) {
    const ExrImage image = readExr(path);
    image.requireSize(width, height, "the scene", path);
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
