// Minimal PNG writer (8-bit gray or RGB, stored deflate blocks): no library needed for previews.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace bdpm {

// channels is 1 (gray) or 3 (RGB); pixels are row-major, row 0 at the top. Atomic (temporary + rename).
// Throws std::runtime_error("cannot write PATH: reason") on bad arguments or an I/O failure.
void writePng(const std::string& path, int width, int height, int channels,
              const std::vector<uint8_t>& pixels);

// Gray preview of a luminance image: exposure so that the 99th percentile (nearest rank) of the finite
// positive values maps to 1, clamp, then sRGB encoding; one byte per value. NaN and values <= 0 are black;
// an image without finite positive values is all black.
std::vector<uint8_t> toneMapPreview(const std::vector<float>& luminance);
// False-colour map (viridis, 9 control points) of values in [lower, upper], clamped; 3 bytes (RGB) per value.
// NaN is black. When upper <= lower, values <= lower take the first colour and the others the last.
std::vector<uint8_t> falseColour(const std::vector<float>& values, double lower, double upper);

}  // namespace bdpm
