// OpenEXR images with named single-precision channels; written to a temporary name, then renamed.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace bdpm {

struct ExrImage {
    int width = 0;
    int height = 0;
    // Channel name -> width * height values, row-major, row 0 at the top.
    std::map<std::string, std::vector<float>> channels;
    // String attributes stored in the header (e.g. "bdpm.command").
    std::map<std::string, std::string> attributes;

    bool has(const std::string& name) const { return channels.count(name) != 0; }
    // Throws InputError naming path and channel when the channel is missing.
    const std::vector<float>& channel(const std::string& name, const std::string& path) const;
    // Throws InputError "PATH: image is WxH but EXPECTEDFROM is WxH" unless the image is width x height.
    void requireSize(int expectedWidth, int expectedHeight, const std::string& expectedFrom,
                     const std::string& path) const;
};

// Writes every channel as FLOAT with ZIP compression, plus the string attributes, to PATH.tmp-<pid> in the
// same folder, then renames it to path. Throws std::runtime_error("cannot write PATH: reason") on bad sizes
// or an I/O failure, after removing the temporary.
void writeExr(const std::string& path, const ExrImage& image);
// Reads every channel of a scanline or tiled EXR (HALF, FLOAT and UINT converted to float; the data window
// gives width and height) and every string attribute. Throws InputError("PATH: reason") on a missing,
// non-EXR, truncated or otherwise malformed file.
ExrImage readExr(const std::string& path);

}  // namespace bdpm
