// PNG encoding with stored (uncompressed) deflate blocks, tone mapping and false colour for previews.
#include "ref/io/png_writer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "ref/io/json.h"

namespace bdpm {

namespace {

// Table of the reflected CRC-32 polynomial 0xedb88320 (ISO 3309, as PNG specifies).
const std::array<uint32_t, 256>& crcTable() {
    static const std::array<uint32_t, 256> table = [] {
        std::array<uint32_t, 256> entries{};
        for (uint32_t n = 0; n < 256; ++n) {
            uint32_t c = n;
            for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xedb88320u ^ (c >> 1) : c >> 1;
            entries[n] = c;
        }
        return entries;
    }();
    return table;
}

uint32_t crc32(const std::string& bytes, size_t begin, size_t end) {
    const auto& table = crcTable();
    uint32_t c = 0xffffffffu;
    for (size_t i = begin; i < end; ++i) c = table[(c ^ static_cast<uint8_t>(bytes[i])) & 0xffu] ^ (c >> 8);
    return c ^ 0xffffffffu;
}

// Adler-32 of the uncompressed zlib payload (RFC 1950).
uint32_t adler32(const std::string& bytes) {
    constexpr uint32_t kModulus = 65521;
    uint32_t a = 1;
    uint32_t b = 0;
    for (const char c : bytes) {
        a = (a + static_cast<uint8_t>(c)) % kModulus;
        b = (b + a) % kModulus;
    }
    return (b << 16) | a;
}

void appendBigEndian32(std::string& out, uint32_t value) {
    out += static_cast<char>(value >> 24);
    out += static_cast<char>((value >> 16) & 0xffu);
    out += static_cast<char>((value >> 8) & 0xffu);
    out += static_cast<char>(value & 0xffu);
}

// Length, type, data, then the CRC over type and data.
void appendChunk(std::string& png, const char type[4], const std::string& data) {
    appendBigEndian32(png, static_cast<uint32_t>(data.size()));
    const size_t typeStart = png.size();
    png.append(type, 4);
    png += data;
    appendBigEndian32(png, crc32(png, typeStart, png.size()));
}

// zlib stream (RFC 1950) of stored deflate blocks (RFC 1951 Sec. 3.2.4), at most 65535 bytes each.
std::string zlibStored(const std::string& raw) {
    constexpr size_t kMaxBlock = 65535;
    std::string out;
    out += static_cast<char>(0x78);  // CMF: deflate, 32 KiB window
    out += static_cast<char>(0x01);  // FLG: no dictionary, fastest; (0x78 * 256 + 0x01) % 31 == 0
    size_t offset = 0;
    do {
        const size_t length = std::min(kMaxBlock, raw.size() - offset);
        const bool final = offset + length == raw.size();
        out += static_cast<char>(final ? 1 : 0);  // BFINAL, BTYPE = 00; the rest of the byte is padding
        out += static_cast<char>(length & 0xffu);
        out += static_cast<char>(length >> 8);
        out += static_cast<char>(~length & 0xffu);
        out += static_cast<char>((~length >> 8) & 0xffu);
        out.append(raw, offset, length);
        offset += length;
    } while (offset < raw.size());
    appendBigEndian32(out, adler32(raw));
    return out;
}

double srgbEncode(double linear) {
    return linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1.0 / 2.4) - 0.055;
}

uint8_t toByte(double unit) { return static_cast<uint8_t>(std::lround(std::clamp(unit, 0.0, 1.0) * 255.0)); }

}  // namespace

void writePng(const std::string& path, int width, int height, int channels,
              const std::vector<uint8_t>& pixels) {
    if (width <= 0 || height <= 0) {
        throw std::runtime_error("cannot write " + path + ": invalid size " + std::to_string(width) + "x" +
                                 std::to_string(height));
    }
    if (channels != 1 && channels != 3) {
        throw std::runtime_error("cannot write " + path + ": " + std::to_string(channels) +
                                 " channels (expected 1 or 3)");
    }
    const size_t rowBytes = static_cast<size_t>(width) * static_cast<size_t>(channels);
    if (pixels.size() != rowBytes * static_cast<size_t>(height)) {
        throw std::runtime_error("cannot write " + path + ": " + std::to_string(pixels.size()) +
                                 " bytes for " + std::to_string(width) + "x" + std::to_string(height) + "x" +
                                 std::to_string(channels));
    }

    // Each scanline is preceded by filter type 0 (None).
    std::string raw;
    raw.reserve((rowBytes + 1) * static_cast<size_t>(height));
    for (int y = 0; y < height; ++y) {
        raw += '\0';
        const auto rowStart = pixels.begin() + static_cast<std::ptrdiff_t>(rowBytes * static_cast<size_t>(y));
        raw.append(rowStart, rowStart + static_cast<std::ptrdiff_t>(rowBytes));
    }

    std::string header;
    appendBigEndian32(header, static_cast<uint32_t>(width));
    appendBigEndian32(header, static_cast<uint32_t>(height));
    header += static_cast<char>(8);                      // bit depth
    header += static_cast<char>(channels == 1 ? 0 : 2);  // colour type: gray or RGB
    header += '\0';                                      // compression: deflate
    header += '\0';                                      // filter method 0
    header += '\0';                                      // no interlace

    std::string png("\x89PNG\r\n\x1a\n", 8);
    appendChunk(png, "IHDR", header);
    appendChunk(png, "IDAT", zlibStored(raw));
    appendChunk(png, "IEND", std::string());
    writeFileAtomic(path, png);
}

std::vector<uint8_t> toneMapPreview(const std::vector<float>& luminance) {
    // Exposure from the 99th percentile (nearest rank) of the finite positive values.
    std::vector<float> positive;
    positive.reserve(luminance.size());
    for (const float value : luminance) {
        if (std::isfinite(value) && value > 0) positive.push_back(value);
    }
    double scale = 0;
    if (!positive.empty()) {
        const size_t rank = static_cast<size_t>(std::ceil(0.99 * static_cast<double>(positive.size()))) - 1;
        std::nth_element(positive.begin(), positive.begin() + static_cast<std::ptrdiff_t>(rank),
                         positive.end());
        scale = 1.0 / static_cast<double>(positive[rank]);
    }
    std::vector<uint8_t> gray(luminance.size());
    for (size_t i = 0; i < luminance.size(); ++i) {
        // NaN and negative values are black; +inf saturates like any value above the percentile.
        const double exposed = static_cast<double>(luminance[i]) * scale;
        gray[i] = toByte(srgbEncode(exposed > 0 ? std::min(exposed, 1.0) : 0.0));
    }
    return gray;
}

std::vector<uint8_t> falseColour(const std::vector<float>& values, double lower, double upper) {
    // Matplotlib's viridis sampled at t = 0, 1/8, ..., 1; linear interpolation in between.
    static constexpr double kViridis[9][3] = {
        {0.267004, 0.004874, 0.329415}, {0.282623, 0.140926, 0.457517}, {0.229739, 0.322361, 0.545706},
        {0.172719, 0.448791, 0.557885}, {0.127568, 0.566949, 0.550556}, {0.157851, 0.683765, 0.501686},
        {0.369214, 0.788888, 0.382914}, {0.678489, 0.863742, 0.189503}, {0.993248, 0.906157, 0.143936},
    };
    std::vector<uint8_t> rgb(values.size() * 3, 0);
    for (size_t i = 0; i < values.size(); ++i) {
        const double value = values[i];
        if (std::isnan(value)) continue;  // black marks undefined values
        // An empty range splits the values into those at or below it and those above it.
        const double t = upper > lower ? std::clamp((value - lower) / (upper - lower), 0.0, 1.0)
                                       : (value > lower ? 1.0 : 0.0);
        const double position = t * 8.0;
        const int segment = std::min(static_cast<int>(position), 7);
        const double fraction = position - segment;
        for (int c = 0; c < 3; ++c) {
            const double colour =
                kViridis[segment][c] + fraction * (kViridis[segment + 1][c] - kViridis[segment][c]);
            rgb[3 * i + static_cast<size_t>(c)] = toByte(colour);
        }
    }
    return rgb;
}

}  // namespace bdpm
