// OpenEXR images with named single-precision channels; written atomically, read with bounded allocation.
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

// The largest image side readExr accepts: no scene renders more than 16384 x 16384 (scenes/README.md).
constexpr int kMaxExrSide = 16384;

// Writes every channel as FLOAT with ZIP compression, plus the string attributes, encoded in memory and
// written by writeFileAtomic (ref/io/json.h). Throws std::runtime_error("cannot write PATH: reason") on bad
// sizes or an I/O failure (a full disk included), leaving no temporary and an existing file as it was.
void writeExr(const std::string& path, const ExrImage& image);
// Reads every channel of a single-part scanline or tiled EXR (HALF, FLOAT and UINT converted to float; the
// data window gives width and height; level 0 of a mipmap) and every string attribute. Throws
// InputError("PATH: reason") on a missing, non-EXR, truncated or otherwise malformed file, a multi-part, deep
// or DWA-compressed file, a side above kMaxExrSide, and a file that would decode to more than max(64 MiB,
// 4096 times its size), the most deflate and HALF-to-FLOAT expand it: what a malformed file can make it
// allocate is bounded by its size.
ExrImage readExr(const std::string& path);
// The same for a file's bytes held in memory; name stands for the path in messages.
ExrImage readExrBytes(const std::string& bytes, const std::string& name);

}  // namespace bdpm
