// Tests of the io module: EXR round trips and failures, a PNG decoded independently, strict JSON.
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>
#include <half.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <set>
#include <sstream>

#include "ref/core/error.h"
#include "ref/io/camera_ray_map.h"
#include "ref/io/coefficient_maps.h"
#include "ref/io/exr_io.h"
#include "ref/io/json.h"
#include "ref/io/optimal_rays_json.h"
#include "ref/io/png_writer.h"
#include "ref/io/run_outputs.h"
#include "ref/io/run_schema.h"

using bdpm::ExrImage;
using bdpm::InputError;
using bdpm::Json;
using bdpm::JsonParseError;

namespace {

namespace fs = std::filesystem;

// A fresh directory under /tmp, removed with its contents at the end of the test.
class ScratchDir {
public:
    ScratchDir() {
        char pattern[] = "/tmp/bdpm-test-io-XXXXXX";
        const char* made = ::mkdtemp(pattern);
        REQUIRE(made != nullptr);
        path_ = made;
    }
    ~ScratchDir() {
        std::error_code ignored;
        fs::remove_all(path_, ignored);
    }
    ScratchDir(const ScratchDir&) = delete;
    ScratchDir& operator=(const ScratchDir&) = delete;

    std::string file(const std::string& name) const { return (path_ / name).string(); }
    // Names of all entries, to check that no temporary survived.
    std::vector<std::string> entries() const {
        std::vector<std::string> names;
        for (const auto& entry : fs::directory_iterator(path_))
            names.push_back(entry.path().filename().string());
        std::sort(names.begin(), names.end());
        return names;
    }

private:
    fs::path path_;
};

bool hasTemporary(const std::vector<std::string>& names) {
    for (const auto& name : names) {
        if (name.find(".tmp") != std::string::npos) return true;
    }
    return false;
}

void writeText(const std::string& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary);
    out << text;
}

std::string readBytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream contents;
    contents << in.rdbuf();
    return contents.str();
}

uint64_t bitsOf(double value) {
    uint64_t bits = 0;
    std::memcpy(&bits, &value, sizeof(bits));
    return bits;
}

uint32_t bitsOf(float value) {
    uint32_t bits = 0;
    std::memcpy(&bits, &value, sizeof(bits));
    return bits;
}

// The message of the exception thrown by f, or "" when none is thrown.
template <typename Exception, typename F>
std::string messageOf(F&& f) {
    try {
        f();
    } catch (const Exception& error) {
        return error.what();
    }
    return "";
}

// ---------------------------------------------------------------- PNG decoder independent of the writer

// Bitwise CRC-32 (no table), straight from the definition in the PNG specification, Annex D.
uint32_t bitwiseCrc32(const std::string& bytes, size_t begin, size_t end) {
    uint32_t crc = 0xffffffffu;
    for (size_t i = begin; i < end; ++i) {
        crc ^= static_cast<uint8_t>(bytes[i]);
        for (int bit = 0; bit < 8; ++bit) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
    }
    return ~crc;
}

// Adler-32 from its closed form: A = 1 + sum d_i, B = sum_i (1 + d_1 + ... + d_i), both mod 65521.
uint32_t closedFormAdler32(const std::string& bytes) {
    uint64_t a = 1;
    uint64_t b = 0;
    const uint64_t n = bytes.size();
    for (uint64_t i = 0; i < n; ++i) {
        const uint64_t d = static_cast<uint8_t>(bytes[i]);
        a += d;
        b += (n - i) * d;
    }
    b += n;
    return static_cast<uint32_t>(((b % 65521) << 16) | (a % 65521));
}

uint32_t bigEndian32(const std::string& bytes, size_t at) {
    return (uint32_t(uint8_t(bytes[at])) << 24) | (uint32_t(uint8_t(bytes[at + 1])) << 16) |
           (uint32_t(uint8_t(bytes[at + 2])) << 8) | uint32_t(uint8_t(bytes[at + 3]));
}

struct DecodedPng {
    int width = 0;
    int height = 0;
    int channels = 0;
    int storedBlocks = 0;
    std::vector<uint8_t> pixels;
};

// Decodes the subset of PNG the writer promises, REQUIRE-ing every structural property on the way.
DecodedPng decodeStoredPng(const std::string& png) {
    REQUIRE(png.size() >= 8);
    REQUIRE(png.compare(0, 8, std::string("\x89PNG\r\n\x1a\n", 8)) == 0);
    std::vector<std::string> types;
    std::string header;
    std::string zlib;
    size_t at = 8;
    while (at < png.size()) {
        REQUIRE(png.size() - at >= 12);
        const uint32_t length = bigEndian32(png, at);
        REQUIRE(png.size() - at >= 12 + size_t(length));
        const std::string type = png.substr(at + 4, 4);
        const std::string data = png.substr(at + 8, length);
        CHECK(bigEndian32(png, at + 8 + length) == bitwiseCrc32(png, at + 4, at + 8 + length));
        types.push_back(type);
        if (type == "IHDR") header = data;
        if (type == "IDAT") zlib += data;
        at += 12 + length;
    }
    REQUIRE(types.size() >= 3);
    CHECK(types.front() == "IHDR");
    CHECK(types.back() == "IEND");
    REQUIRE(header.size() == 13);

    DecodedPng decoded;
    decoded.width = static_cast<int>(bigEndian32(header, 0));
    decoded.height = static_cast<int>(bigEndian32(header, 4));
    CHECK(uint8_t(header[8]) == 8);  // bit depth
    const int colourType = uint8_t(header[9]);
    REQUIRE((colourType == 0 || colourType == 2));
    decoded.channels = colourType == 0 ? 1 : 3;
    CHECK(header.substr(10) == std::string(3, '\0'));

    // zlib header: deflate method, valid check bits, no preset dictionary.
    REQUIRE(zlib.size() >= 6);
    const uint8_t cmf = uint8_t(zlib[0]);
    const uint8_t flg = uint8_t(zlib[1]);
    CHECK((cmf & 0x0f) == 8);
    CHECK((cmf * 256 + flg) % 31 == 0);
    CHECK((flg & 0x20) == 0);
    std::string raw;
    size_t pos = 2;
    bool final = false;
    while (!final) {
        REQUIRE(zlib.size() - pos >= 5);
        const uint8_t blockHeader = uint8_t(zlib[pos]);
        final = (blockHeader & 1) != 0;
        REQUIRE(((blockHeader >> 1) & 3) == 0);  // stored block
        const uint32_t len = uint8_t(zlib[pos + 1]) | (uint32_t(uint8_t(zlib[pos + 2])) << 8);
        const uint32_t nlen = uint8_t(zlib[pos + 3]) | (uint32_t(uint8_t(zlib[pos + 4])) << 8);
        REQUIRE((len ^ nlen) == 0xffffu);
        REQUIRE(zlib.size() - pos - 5 >= len);
        raw += zlib.substr(pos + 5, len);
        pos += 5 + len;
        ++decoded.storedBlocks;
    }
    REQUIRE(zlib.size() - pos == 4);
    CHECK(bigEndian32(zlib, pos) == closedFormAdler32(raw));

    const size_t rowBytes = size_t(decoded.width) * size_t(decoded.channels);
    REQUIRE(raw.size() == (rowBytes + 1) * size_t(decoded.height));
    for (int y = 0; y < decoded.height; ++y) {
        const size_t rowStart = size_t(y) * (rowBytes + 1);
        REQUIRE(raw[rowStart] == '\0');  // filter None
        for (size_t i = 0; i < rowBytes; ++i) decoded.pixels.push_back(uint8_t(raw[rowStart + 1 + i]));
    }
    return decoded;
}

std::vector<uint8_t> patternPixels(size_t count) {
    std::vector<uint8_t> pixels(count);
    for (size_t i = 0; i < count; ++i) pixels[i] = uint8_t((i * 7919u + i / 251u) % 256u);
    return pixels;
}

ExrImage sampleImage() {
    ExrImage image;
    image.width = 5;
    image.height = 3;
    const std::vector<std::string> names = {"mean", "variance", "N_C", "V", "B", "C", "t_C"};
    for (size_t c = 0; c < names.size(); ++c) {
        std::vector<float>& values = image.channels[names[c]];
        for (int i = 0; i < image.width * image.height; ++i) {
            // Distinct per channel and pixel, and not representable in half precision.
            values.push_back(static_cast<float>((c + 1) * 1000.0 + i / 3.0));
        }
    }
    // Values at the edges of float: exactness must not depend on the magnitude.
    image.channels["mean"][0] = std::numeric_limits<float>::denorm_min();
    image.channels["mean"][1] = -0.0f;
    image.channels["mean"][2] = FLT_MAX;
    image.channels["mean"][3] = std::numeric_limits<float>::infinity();
    image.channels["mean"][4] = std::numeric_limits<float>::quiet_NaN();
    image.attributes["bdpm.command"] = "bdpm-render --scene \"scenes/box.json\" --spp 16";
    image.attributes["bdpm.note"] = "unicode \xc3\xa9 and newline\n";
    return image;
}

}  // namespace

// ---------------------------------------------------------------- EXR

TEST_CASE("io: EXR round trip keeps every channel bit-exact and the string attributes", "[io]") {
    ScratchDir dir;
    const std::string path = dir.file("image.exr");
    const ExrImage written = sampleImage();
    bdpm::writeExr(path, written);
    CHECK(dir.entries() == std::vector<std::string>{"image.exr"});

    const ExrImage read = bdpm::readExr(path);
    CHECK(read.width == written.width);
    CHECK(read.height == written.height);
    REQUIRE(read.channels.size() == written.channels.size());
    for (const auto& [name, values] : written.channels) {
        INFO("channel " << name);
        REQUIRE(read.has(name));
        const std::vector<float>& readValues = read.channel(name, path);
        REQUIRE(readValues.size() == values.size());
        // Bit patterns, so that -0, inf and NaN are compared exactly too.
        for (size_t i = 0; i < values.size(); ++i) CHECK(bitsOf(readValues[i]) == bitsOf(values[i]));
    }
    for (const auto& [name, value] : written.attributes) {
        REQUIRE(read.attributes.count(name) == 1);
        CHECK(read.attributes.at(name) == value);
    }

    // Overwriting an existing file also goes through the temporary.
    bdpm::writeExr(path, written);
    CHECK(dir.entries() == std::vector<std::string>{"image.exr"});
}

TEST_CASE("io: readExr converts HALF and UINT channels and uses the data window size", "[io]") {
    ScratchDir dir;
    const std::string path = dir.file("foreign.exr");
    // A data window that does not start at the origin: 4 x 2 pixels at (10, 20).
    const Imath::Box2i dataWindow(Imath::V2i(10, 20), Imath::V2i(13, 21));
    std::vector<half> halves;
    std::vector<uint32_t> counts;
    std::vector<float> floats;
    for (int i = 0; i < 8; ++i) {
        halves.push_back(half(0.25f * static_cast<float>(i) - 0.5f));  // exact in half
        counts.push_back(static_cast<uint32_t>(i * 1000 + 7));         // exact in float (< 2^24)
        floats.push_back(1.0f / static_cast<float>(i + 1));
    }
    {
        Imf::Header header(dataWindow, dataWindow);
        header.channels().insert("R", Imf::Channel(Imf::HALF));
        header.channels().insert("count", Imf::Channel(Imf::UINT));
        header.channels().insert("Z", Imf::Channel(Imf::FLOAT));
        Imf::FrameBuffer frameBuffer;
        frameBuffer.insert("R", Imf::Slice::Make(Imf::HALF, halves.data(), dataWindow));
        frameBuffer.insert("count", Imf::Slice::Make(Imf::UINT, counts.data(), dataWindow));
        frameBuffer.insert("Z", Imf::Slice::Make(Imf::FLOAT, floats.data(), dataWindow));
        Imf::OutputFile file(path.c_str(), header);
        file.setFrameBuffer(frameBuffer);
        file.writePixels(2);
    }
    const ExrImage image = bdpm::readExr(path);
    CHECK(image.width == 4);
    CHECK(image.height == 2);
    REQUIRE(image.channels.size() == 3);
    for (size_t i = 0; i < 8; ++i) {
        CHECK(image.channel("R", path)[i] == static_cast<float>(halves[i]));
        CHECK(image.channel("count", path)[i] == static_cast<float>(counts[i]));
        CHECK(image.channel("Z", path)[i] == floats[i]);
    }
}

TEST_CASE("io: readExr rejects missing, non-EXR and truncated files naming the path", "[io]") {
    ScratchDir dir;
    SECTION("missing") {
        const std::string path = dir.file("missing.exr");
        const std::string message = messageOf<InputError>([&] { bdpm::readExr(path); });
        CHECK(message.find(path) == 0);
    }
    SECTION("garbage") {
        const std::string path = dir.file("garbage.exr");
        writeText(path, "this is not an image at all\n");
        const std::string message = messageOf<InputError>([&] { bdpm::readExr(path); });
        CHECK(message.find(path) == 0);
        CHECK(message.find("not an OpenEXR file") != std::string::npos);
    }
    SECTION("empty") {
        const std::string path = dir.file("empty.exr");
        writeText(path, "");
        CHECK(messageOf<InputError>([&] { bdpm::readExr(path); }).find(path) == 0);
    }
    SECTION("directory") {
        const std::string path = dir.file("folder.exr");
        fs::create_directory(path);
        CHECK(messageOf<InputError>([&] { bdpm::readExr(path); }).find(path) == 0);
    }
    SECTION("truncated at several lengths") {
        const std::string full = dir.file("full.exr");
        ExrImage image = sampleImage();
        // Enough rows for several ZIP chunks (16 scanlines each), so truncation can hit pixel data.
        image.height = 64;
        for (auto& entry : image.channels) {
            entry.second.resize(static_cast<size_t>(image.width * image.height));
            for (size_t i = 0; i < entry.second.size(); ++i) entry.second[i] = static_cast<float>(i) * 0.37f;
        }
        bdpm::writeExr(full, image);
        const std::string bytes = readBytes(full);
        for (const double fraction : {0.1, 0.5, 0.9, 0.99}) {
            const std::string path = dir.file("truncated.exr");
            writeText(path,
                      bytes.substr(0, static_cast<size_t>(fraction * static_cast<double>(bytes.size()))));
            INFO("kept " << fraction << " of " << bytes.size() << " bytes");
            CHECK(messageOf<InputError>([&] { bdpm::readExr(path); }).find(path) == 0);
        }
    }
}

TEST_CASE("io: ExrImage::channel names the path, the channel and the available ones", "[io]") {
    ExrImage image;
    image.width = 1;
    image.height = 1;
    image.channels["b"] = {1.0f};
    image.channels["a"] = {2.0f};
    image.channels["c"] = {3.0f};
    CHECK(image.channel("a", "x.exr")[0] == 2.0f);
    CHECK(messageOf<InputError>([&] { image.channel("mean", "x.exr"); }) ==
          "x.exr: no channel 'mean' (has: a, b, c)");
}

TEST_CASE("io: writeExr failures throw naming the path and leave no file behind", "[io]") {
    ScratchDir dir;
    const ExrImage image = sampleImage();
    SECTION("folder is a regular file") {
        writeText(dir.file("plain"), "x");
        const std::string path = dir.file("plain/image.exr");
        const std::string message = messageOf<std::runtime_error>([&] { bdpm::writeExr(path, image); });
        CHECK(message.find("cannot write " + path + ": ") == 0);
        CHECK(dir.entries() == std::vector<std::string>{"plain"});
    }
    SECTION("folder does not exist") {
        const std::string path = dir.file("absent/image.exr");
        CHECK(messageOf<std::runtime_error>([&] {
                  bdpm::writeExr(path, image);
              }).find("cannot write " + path) == 0);
        CHECK(dir.entries().empty());
    }
    SECTION("target is a directory: the rename fails after the temporary was written") {
        const std::string path = dir.file("taken");
        fs::create_directory(path);
        writeText(dir.file("taken/keep"), "x");
        CHECK(messageOf<std::runtime_error>([&] {
                  bdpm::writeExr(path, image);
              }).find("cannot write " + path) == 0);
        CHECK(dir.entries() == std::vector<std::string>{"taken"});
    }
    SECTION("channel of the wrong size") {
        ExrImage broken = image;
        broken.channels["V"].pop_back();
        const std::string path = dir.file("broken.exr");
        const std::string message = messageOf<std::runtime_error>([&] { bdpm::writeExr(path, broken); });
        CHECK(message.find("cannot write " + path) == 0);
        CHECK(message.find("'V'") != std::string::npos);
        CHECK(dir.entries().empty());
    }
    SECTION("attribute clashing with a standard attribute of another type") {
        ExrImage broken = image;
        broken.attributes["compression"] = "zip";
        const std::string path = dir.file("clash.exr");
        CHECK(messageOf<std::runtime_error>([&] {
                  bdpm::writeExr(path, broken);
              }).find("cannot write " + path) == 0);
        CHECK(dir.entries().empty());
    }
}

// ---------------------------------------------------------------- PNG

TEST_CASE("io: PNG decodes to the written pixels with valid CRCs, stored blocks and Adler-32", "[io]") {
    ScratchDir dir;
    struct Case {
        int width, height, channels, expectedBlocks;
    };
    // (width * channels + 1) * height raw bytes: 9, exactly 65535 (one full block), 65536 (one byte
    // more: a second block), and about 3 blocks of RGB.
    const Case cases[] = {{4, 3, 1, 1}, {254, 257, 1, 1}, {255, 256, 1, 2}, {150, 400, 3, 3}};
    for (const Case& c : cases) {
        INFO(c.width << "x" << c.height << "x" << c.channels);
        const std::string path = dir.file("image.png");
        const std::vector<uint8_t> pixels =
            patternPixels(size_t(c.width) * size_t(c.height) * size_t(c.channels));
        bdpm::writePng(path, c.width, c.height, c.channels, pixels);
        const DecodedPng decoded = decodeStoredPng(readBytes(path));
        CHECK(decoded.width == c.width);
        CHECK(decoded.height == c.height);
        CHECK(decoded.channels == c.channels);
        CHECK(decoded.storedBlocks == c.expectedBlocks);
        CHECK(decoded.pixels == pixels);
        CHECK(dir.entries() == std::vector<std::string>{"image.png"});
    }
}

TEST_CASE("io: the PNG test decoder's CRC-32 and Adler-32 match published check values", "[io]") {
    // Check values of "123456789" for CRC-32/ISO-HDLC and Adler-32; they validate the decoder itself.
    CHECK(bitwiseCrc32("123456789", 0, 9) == 0xcbf43926u);
    CHECK(closedFormAdler32("123456789") == 0x091e01deu);
    CHECK(closedFormAdler32("") == 1u);
}

TEST_CASE("io: writePng rejects bad arguments and unwritable paths without leaving files", "[io]") {
    ScratchDir dir;
    const std::vector<uint8_t> pixels(12, 7);
    CHECK_THROWS_AS(bdpm::writePng(dir.file("a.png"), 0, 3, 1, {}), std::runtime_error);
    CHECK_THROWS_AS(bdpm::writePng(dir.file("a.png"), 2, 2, 2, pixels), std::runtime_error);
    CHECK_THROWS_AS(bdpm::writePng(dir.file("a.png"), 2, 2, 1, pixels), std::runtime_error);
    writeText(dir.file("plain"), "x");
    const std::string path = dir.file("plain/a.png");
    CHECK(messageOf<std::runtime_error>([&] {
              bdpm::writePng(path, 2, 2, 3, pixels);
          }).find("cannot write " + path) == 0);
    CHECK(dir.entries() == std::vector<std::string>{"plain"});
}

TEST_CASE("io: toneMapPreview maps the 99th percentile to white through the sRGB curve", "[io]") {
    // Closed form: sRGB encoding of min(value / p99, 1), rounded to 8 bits.
    auto expected = [](double linear) {
        linear = std::min(std::max(linear, 0.0), 1.0);
        const double encoded =
            linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1 / 2.4) - 0.055;
        return static_cast<uint8_t>(std::lround(encoded * 255));
    };
    SECTION("ramp 1..100: the nearest-rank 99th percentile is 99") {
        std::vector<float> values;
        for (int i = 1; i <= 100; ++i) values.push_back(static_cast<float>(i));
        const std::vector<uint8_t> gray = bdpm::toneMapPreview(values);
        REQUIRE(gray.size() == 100);
        // Same arithmetic as the closed form (value times 1/99), so bytes must match exactly.
        for (int i = 1; i <= 100; ++i) CHECK(gray[size_t(i - 1)] == expected(i * (1.0 / 99.0)));
        CHECK(gray[98] == 255);
        CHECK(gray[99] == 255);
        // Anchors of the closed form itself: 18% gray is sRGB byte 118 (#767676), and the linear toe.
        CHECK(expected(0.18) == 118);
        CHECK(expected(0.0031308) == 10);
    }
    SECTION("one outlier among many does not darken the image") {
        std::vector<float> values(1000, 2.0f);
        values[17] = 1e9f;
        const std::vector<uint8_t> gray = bdpm::toneMapPreview(values);
        CHECK(gray[0] == 255);
        CHECK(gray[17] == 255);
    }
    SECTION("non-finite, negative and zero values") {
        const float nan = std::numeric_limits<float>::quiet_NaN();
        const float inf = std::numeric_limits<float>::infinity();
        const std::vector<uint8_t> gray = bdpm::toneMapPreview({1.0f, nan, inf, -inf, -3.0f, 0.0f});
        CHECK(gray == std::vector<uint8_t>{255, 0, 255, 0, 0, 0});
    }
    SECTION("all zero, all non-finite and empty images") {
        CHECK(bdpm::toneMapPreview({0.0f, 0.0f, 0.0f}) == std::vector<uint8_t>{0, 0, 0});
        const float inf = std::numeric_limits<float>::infinity();
        CHECK(bdpm::toneMapPreview({inf, std::nanf("")}) == std::vector<uint8_t>{0, 0});
        CHECK(bdpm::toneMapPreview({}).empty());
    }
}

TEST_CASE("io: falseColour follows viridis and clamps", "[io]") {
    // Published viridis colours: #440154 at 0, #21918c at 0.5, #fde725 at 1.
    const std::vector<uint8_t> rgb =
        bdpm::falseColour({10.0f, 15.0f, 20.0f, -100.0f, 1e30f, std::nanf(""), 10.625f}, 10.0, 20.0);
    REQUIRE(rgb.size() == 21);
    auto colour = [&](size_t i) {
        return std::vector<uint8_t>(rgb.begin() + long(3 * i), rgb.begin() + long(3 * i + 3));
    };
    CHECK(colour(0) == std::vector<uint8_t>{0x44, 0x01, 0x54});
    CHECK(colour(1) == std::vector<uint8_t>{0x21, 0x91, 0x8c});
    CHECK(colour(2) == std::vector<uint8_t>{0xfd, 0xe7, 0x25});
    CHECK(colour(3) == colour(0));
    CHECK(colour(4) == colour(2));
    CHECK(colour(5) == std::vector<uint8_t>{0, 0, 0});
    // t = 1/16 lies halfway between the first two control points (0.267004, 0.004874, 0.329415) and
    // (0.282623, 0.140926, 0.457517): bytes round((a + b) / 2 * 255).
    CHECK(colour(6) == std::vector<uint8_t>{70, 19, 100});
    // An empty range splits at the bound.
    CHECK(bdpm::falseColour({1.0f, 2.0f}, 1.0, 1.0) ==
          std::vector<uint8_t>{0x44, 0x01, 0x54, 0xfd, 0xe7, 0x25});
}

// ---------------------------------------------------------------- JSON

TEST_CASE("io: JSON numbers round-trip bit-exactly", "[io]") {
    std::vector<double> values = {0.1,
                                  1e-300,
                                  1e300,
                                  -0.0,
                                  0.0,
                                  9007199254740993.0,  // 2^53 + 1 rounds to 2^53
                                  9007199254740991.0,  // 2^53 - 1
                                  9007199254740994.0,  // 2^53 + 2
                                  1.0 / 3.0,
                                  -2.5,
                                  123456789012345678.0,
                                  DBL_MAX,
                                  -DBL_MAX,
                                  DBL_MIN,
                                  std::numeric_limits<double>::denorm_min(),
                                  std::nextafter(1.0, 2.0),
                                  std::nextafter(0.1, 1.0),
                                  3.141592653589793};
    // Random bit patterns cover all exponents; the seed is fixed.
    std::mt19937_64 random(20210927);
    while (values.size() < 20000) {
        const uint64_t bits = random();
        double value = 0;
        std::memcpy(&value, &bits, sizeof(value));
        if (std::isfinite(value)) values.push_back(value);
    }
    const Json parsed = Json::parse(Json(values).dump());
    REQUIRE(parsed.size() == values.size());
    for (size_t i = 0; i < values.size(); ++i) {
        INFO(Json(values[i]).dump());
        CHECK(bitsOf(parsed.at(i).number()) == bitsOf(values[i]));
    }
    CHECK(Json(0.1).dump() == "0.1");
    CHECK(Json(-0.0).dump() == "-0");
    CHECK(Json(int64_t(9007199254740991)).dump() == "9007199254740991");
    CHECK(Json(std::nan("")).dump() == "null");
    CHECK(Json(-std::numeric_limits<double>::infinity()).dump() == "null");
    // Underflow reads as a signed zero; overflow is an error.
    CHECK(bitsOf(Json::parse("-1e-400").number()) == bitsOf(-0.0));
    CHECK(bitsOf(Json::parse("0.0000001e-330").number()) == bitsOf(0.0));
    CHECK(Json::parse("1E+2").number() == 100.0);
    CHECK_THROWS_AS(Json::parse("1e400"), JsonParseError);
    CHECK_THROWS_AS(Json::parse("-12345678901234567890e300"), JsonParseError);
}

TEST_CASE("io: JSON integers are exact to 64 bits", "[io]") {
    // A double holds 53 bits: 2^53 + 1 through a double would read back as 2^53.
    const int64_t aboveDouble = (int64_t(1) << 53) + 1;
    CHECK(Json(aboveDouble).dump() == "9007199254740993");
    CHECK(Json::parse("9007199254740993").integer() == aboveDouble);
    CHECK(Json::parse(Json(aboveDouble).dump()).integer() == aboveDouble);
    // The ends of both ranges, written and read back.
    const int64_t lowest = std::numeric_limits<int64_t>::min(), highest = std::numeric_limits<int64_t>::max();
    const uint64_t highestUnsigned = std::numeric_limits<uint64_t>::max();
    CHECK(Json(lowest).dump() == "-9223372036854775808");
    CHECK(Json(highest).dump() == "9223372036854775807");
    CHECK(Json(highestUnsigned).dump() == "18446744073709551615");
    CHECK(Json::parse(Json(lowest).dump()).integer() == lowest);
    CHECK(Json::parse(Json(highest).dump()).integer() == highest);
    CHECK(Json::parse(Json(highestUnsigned).dump()).unsignedInteger() == highestUnsigned);
    // Every integer type is an exact integer; random 64-bit values of both signs round-trip (fixed seed).
    CHECK(Json(int(-5)).dump() == "-5");
    CHECK(Json(static_cast<unsigned char>(200)).integer() == 200);
    CHECK(Json(7LL).isInteger());
    CHECK(!Json(7.0).isInteger());
    std::mt19937_64 random(12);
    for (int k = 0; k < 10000; ++k) {
        const uint64_t bits = random();
        int64_t asSigned = 0;
        std::memcpy(&asSigned, &bits, sizeof(asSigned));
        REQUIRE(Json::parse(Json(bits).dump()).unsignedInteger() == bits);
        REQUIRE(Json::parse(Json(asSigned).dump()).integer() == asSigned);
    }
    // number() of a large integer is its nearest double.
    CHECK(Json(aboveDouble).number() == 9007199254740992.0);
    // A whole double converts exactly; a fraction, a value out of range or a negative unsigned throws.
    CHECK(Json(3.0).integer() == 3);
    CHECK(Json::parse("1e3").integer() == 1000);
    CHECK(Json::parse("-0").integer() == 0);
    CHECK(bitsOf(Json::parse("-0").number()) == bitsOf(-0.0));
    CHECK_THROWS_AS(Json(2.5).integer(), std::runtime_error);
    CHECK_THROWS_AS(Json(1e300).integer(), std::runtime_error);
    CHECK_THROWS_AS(Json::parse("9223372036854775808").integer(), std::runtime_error);
    CHECK_THROWS_AS(Json(int64_t(-1)).unsignedInteger(), std::runtime_error);
    CHECK_THROWS_AS(Json("7").integer(), std::runtime_error);
    // Beyond 2^64 the digits are a double again (as before), not an error.
    const Json huge = Json::parse("18446744073709551616");
    CHECK(!huge.isInteger());
    CHECK(huge.number() == 0x1p64);
    CHECK_THROWS_AS(huge.unsignedInteger(), std::runtime_error);
}

TEST_CASE("io: JSON nested structures round-trip and pretty-print with indent 2", "[io]") {
    Json document;
    document["name"] = "box";
    document["empty"] = Json::object();
    document["list"] = Json::array();
    document["flag"] = true;
    document["nothing"] = nullptr;
    Json point;
    point["x"] = 1.5;
    point["counts"] = Json(std::vector<double>{1, 2, 3});
    document["points"].push(point);
    document["points"].push(Json::array());
    document["points"].push(Json(std::vector<double>{}));

    for (const int indent : {2, 0}) {
        const Json parsed = Json::parse(document.dump(indent));
        CHECK(parsed.dump() == document.dump());
        CHECK(parsed.at("points").at(0).at("counts").at(2).number() == 3.0);
        CHECK(parsed.at("flag").boolean());
        CHECK(parsed.at("nothing").isNull());
        CHECK(parsed.at("empty").size() == 0);
    }
    Json small;
    small["b"] = Json::object();
    small["a"] = Json(std::vector<double>{1, 2.5});
    CHECK(small.dump() == "{\n  \"a\": [\n    1,\n    2.5\n  ],\n  \"b\": {}\n}");
    CHECK(small.dump(0) == "{\"a\":[1,2.5],\"b\":{}}");
    CHECK(Json::parse(" \t\r\n[ 1 , { \"k\" : [ ] } ]\n ").dump(0) == "[1,{\"k\":[]}]");
}

TEST_CASE("io: JSON strings escape control characters and decode \\u escapes to UTF-8", "[io]") {
    std::string everything;
    for (int c = 1; c < 128; ++c) everything += static_cast<char>(c);
    everything += std::string(1, '\0');
    everything += "\xc3\xa9\xe2\x82\xac\xf0\x9f\x98\x80";  // U+00E9, U+20AC, U+1F600
    const std::string dumped = Json(everything).dump();
    CHECK(dumped.find("\\u0001") != std::string::npos);
    CHECK(dumped.find("\\u001f") != std::string::npos);
    CHECK(dumped.find("\\u0000") != std::string::npos);
    CHECK(dumped.find("\\n") != std::string::npos);
    CHECK(dumped.find("\\\"") != std::string::npos);
    CHECK(dumped.find("\\\\") != std::string::npos);
    CHECK(Json::parse(dumped).string() == everything);

    CHECK(Json::parse(R"("\u00e9\u20AC\ud83d\ude00")").string() == "\xc3\xa9\xe2\x82\xac\xf0\x9f\x98\x80");
    CHECK(Json::parse(R"("\/\b\f\n\r\t\"\\")").string() == "/\b\f\n\r\t\"\\");
    CHECK(Json::parse(R"("a\u0000b")").string() == std::string("a\0b", 3));
    CHECK(Json::parse("\"\xf4\x8f\xbf\xbf\"").string() == "\xf4\x8f\xbf\xbf");  // U+10FFFF raw
}

TEST_CASE("io: malformed JSON throws with the line and column of the error", "[io]") {
    struct Case {
        const char* what;
        std::string text;
        const char* position;
    };
    const Case cases[] = {
        {"empty input", "", "1:1"},
        {"whitespace only", "  \n ", "2:2"},
        {"trailing comma in array", "[1,2,]", "1:6"},
        {"trailing comma in object", "{\"a\":1,}", "1:8"},
        {"unquoted key", "{a:1}", "1:2"},
        {"single-quoted string", "['a']", "1:2"},
        {"missing colon", "{\"a\" 1}", "1:6"},
        {"missing comma", "[1 2]", "1:4"},
        {"unclosed array", "[1,", "1:4"},
        {"unclosed object", "{\"a\":1", "1:7"},
        {"bad escape", "\"a\\x\"", "1:3"},
        {"bad hex in \\u", "\"\\u12G4\"", "1:6"},
        {"truncated \\u", "\"\\u12", "1:4"},
        {"lone high surrogate", "\"\\ud800\"", "1:2"},
        {"high surrogate then non-low", "\"\\ud800\\u0041\"", "1:2"},
        {"lone low surrogate", "\"x\\udc00\"", "1:3"},
        {"leading zero", "01", "1:1"},
        {"leading zero negative", "[-012]", "1:2"},
        {"plus sign", "+1", "1:1"},
        {"bare decimal point", ".5", "1:1"},
        {"no fraction digits", "1.", "1:3"},
        {"no exponent digits", "1e+", "1:4"},
        {"minus alone", "-", "1:2"},
        {"NaN literal", "NaN", "1:1"},
        {"Infinity literal", "-Infinity", "1:2"},
        {"misspelt literal", "{\n  \"a\": 1,\n  \"b\": tru\n}", "3:8"},
        {"trailing garbage", "{} x", "1:4"},
        {"two values", "1 2", "1:3"},
        {"comment", "// c\n1", "1:1"},
        {"unterminated string", "\"abc", "1:1"},
        {"raw control character", "\"a\tb\"", "1:3"},
        {"raw newline in a string", "[\n\"a\nb\"]", "2:3"},
        {"invalid UTF-8 byte", "\"\xff\"", "1:2"},
        {"overlong UTF-8", "\"\xc0\xaf\"", "1:2"},
        {"UTF-8 surrogate", "\"\xed\xa0\x80\"", "1:2"},
        {"truncated UTF-8", "\"\xe2\x82", "1:2"},
        {"duplicate key", "{\"a\":1,\"a\":2}", "1:8"},
        {"deep nesting", std::string(600, '['), "1:513"},
    };
    for (const Case& c : cases) {
        INFO(c.what << ": " << c.text);
        try {
            Json::parse(c.text);
            FAIL("no exception");
        } catch (const JsonParseError& error) {
            const std::string message = error.what();
            CHECK(message.substr(0, message.find(": ")) == c.position);
            CHECK(message.size() > std::strlen(c.position) + 2);
        }
    }
}

TEST_CASE("io: JSON typed access throws on type mismatches and missing keys", "[io]") {
    const Json parsed = Json::parse(R"({"n": 1, "s": "x", "a": [true]})");
    CHECK(parsed.at("n").number() == 1.0);
    CHECK(parsed.at("s").string() == "x");
    CHECK(parsed.at("a").at(0).boolean());
    CHECK(parsed.contains("n"));
    CHECK_FALSE(parsed.contains("m"));
    CHECK_FALSE(Json(1.0).contains("m"));
    CHECK(messageOf<std::runtime_error>([&] { parsed.at("n").string(); }).find("expected a string") !=
          std::string::npos);
    CHECK(messageOf<std::runtime_error>([&] { parsed.at("m"); }).find("\"m\"") != std::string::npos);
    CHECK_THROWS_AS(parsed.at("a").at(1), std::runtime_error);
    CHECK_THROWS_AS(parsed.at("n").size(), std::runtime_error);
    Json array = Json::array();
    CHECK_THROWS_AS(array["key"], std::runtime_error);
    Json object = Json::object();
    CHECK_THROWS_AS(object.push(1), std::runtime_error);
}

TEST_CASE("io: readJsonFile and writeFileAtomic name the file on failure", "[io]") {
    ScratchDir dir;
    const std::string good = dir.file("good.json");
    bdpm::writeFileAtomic(good, "{\"spp\": 16}\n");
    CHECK(bdpm::readJsonFile(good).at("spp").number() == 16.0);
    bdpm::writeFileAtomic(good, "{\"spp\": 32}\n");
    CHECK(bdpm::readJsonFile(good).at("spp").number() == 32.0);
    CHECK(dir.entries() == std::vector<std::string>{"good.json"});

    const std::string bad = dir.file("bad.json");
    writeText(bad, "{\n  \"a\": 1,\n  \"b\": tru\n}");
    CHECK(messageOf<InputError>([&] { bdpm::readJsonFile(bad); }).find(bad + ":3:8: ") == 0);
    const std::string missing = dir.file("missing.json");
    CHECK(messageOf<InputError>([&] { bdpm::readJsonFile(missing); }).find(missing + ": ") == 0);

    writeText(dir.file("plain"), "x");
    const std::string underFile = dir.file("plain/out.json");
    CHECK(messageOf<std::runtime_error>([&] {
              bdpm::writeFileAtomic(underFile, "{}");
          }).find("cannot write " + underFile + ": ") == 0);
    const std::string absent = dir.file("absent/out.json");
    CHECK_THROWS_AS(bdpm::writeFileAtomic(absent, "{}"), std::runtime_error);
    const std::string taken = dir.file("taken");
    fs::create_directory(taken);
    writeText(dir.file("taken/keep"), "x");
    CHECK_THROWS_AS(bdpm::writeFileAtomic(taken, "{}"), std::runtime_error);
    const std::vector<std::string> names = dir.entries();
    CHECK_FALSE(hasTemporary(names));
    CHECK(names == std::vector<std::string>{"bad.json", "good.json", "plain", "taken"});
}

TEST_CASE("io: jsonAtPath walks keys and array indices and names the missing step", "[io]") {
    const Json document = Json::parse(R"({"a": {"list": [10, {"name": "x"}]}, "n": 2159})");
    CHECK(bdpm::jsonText(bdpm::jsonAtPath(document, {"n"})) == "2159");
    CHECK(bdpm::jsonText(bdpm::jsonAtPath(document, {"a", "list", "1", "name"})) == "x");
    CHECK(bdpm::jsonText(bdpm::jsonAtPath(document, {"a", "list"})) == R"([10,{"name":"x"}])");
    CHECK(&bdpm::jsonAtPath(document, {}) == &document);
    CHECK(messageOf<std::runtime_error>([&] {
              bdpm::jsonAtPath(document, {"a", "lost"});
          }) == "no key 'lost' in 'a'");
    CHECK(messageOf<std::runtime_error>([&] {
              bdpm::jsonAtPath(document, {"a", "list", "2"});
          }) == "no index '2' in the array 'a.list' of 2 items");
    CHECK_THROWS_AS(bdpm::jsonAtPath(document, {"a", "list", "-1"}), std::runtime_error);
    CHECK(messageOf<std::runtime_error>([&] {
              bdpm::jsonAtPath(document, {"n", "x"});
          }) == "'x' asked of 'n', which is a number");
}

TEST_CASE("io: readCameraRayMap reads the named channel and rejects bad maps naming file and pixel", "[io]") {
    ScratchDir dir;
    ExrImage image;
    image.width = 3;
    image.height = 2;
    image.channels["N_C_real"] = {0.0f, 1.5f, 2.0f, 3.0f, 4.0f, 5.25f};
    image.channels["N_C"] = {1, 2, 2, 3, 4, 5};
    const std::string path = dir.file("map.exr");
    bdpm::writeExr(path, image);
    // The channel is the caller's choice: no fallback from one to the other.
    CHECK(bdpm::readCameraRayMap(path, "N_C_real", 3, 2) == std::vector<double>{0, 1.5, 2, 3, 4, 5.25});
    CHECK(bdpm::readCameraRayMap(path, "N_C", 3, 2) == std::vector<double>{1, 2, 2, 3, 4, 5});
    CHECK(messageOf<InputError>([&] {
              bdpm::readCameraRayMap(path, "N_C_paper", 3, 2);
          }).find(path + ": no channel 'N_C_paper'") == 0);
    CHECK(messageOf<InputError>([&] { bdpm::readCameraRayMap(path, "N_C", 2, 3); }) ==
          path + ": image is 3x2 but the scene is 2x3");
    for (const float bad :
         {-1.0f, std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
        image.channels["N_C"][4] = bad;
        bdpm::writeExr(path, image);
        const std::string message = messageOf<InputError>([&] { bdpm::readCameraRayMap(path, "N_C", 3, 2); });
        INFO(message);
        CHECK(message.find(path + ": channel N_C pixel (1, 1) has invalid ray count") == 0);
    }
}

TEST_CASE("io: coefficientMaps takes A by its definition and names a bad one", "[io]") {
    ExrImage coeffs;
    coeffs.width = 2;
    coeffs.height = 1;
    coeffs.channels = {
        {"V", {4, 6}}, {"A_exact", {1, 2}}, {"B", {2, 3}}, {"C", {1, 1}}, {"object_id", {0, 0}}};
    const bdpm::SmoothingSettings perPixel;
    CHECK(bdpm::coefficientMaps(coeffs, "paper", perPixel, "c.exr").A == std::vector<double>{4, 6});
    const bdpm::CoefficientMaps exact = bdpm::coefficientMaps(coeffs, "exact", perPixel, "c.exr");
    CHECK(exact.A == std::vector<double>{1, 2});
    CHECK(exact.B == std::vector<double>{2, 3});
    CHECK(exact.C == std::vector<double>{1, 1});
    CHECK(messageOf<InputError>([&] { bdpm::coefficientMaps(coeffs, "both", perPixel, "c.exr"); }) ==
          "c.exr: A definition 'both': expected paper or exact");
    coeffs.channels.erase("C");
    CHECK_THROWS_AS(bdpm::coefficientMaps(coeffs, "paper", perPixel, "c.exr"), InputError);
}

TEST_CASE("io: region means, region labels and the three files of a run", "[io]") {
    const std::vector<std::string> names = {"floor", "wall", "unseen"};
    const Json means = bdpm::regionMeans(names, {0, 1, 1, -1}, {1.0, 2.0, 4.0, 100.0});
    CHECK(means.dump(0) == R"({"floor":1,"wall":3})");
    CHECK(bdpm::imageMean({1.0, 2.0, 6.0}) == 3.0);
    CHECK(bdpm::imageMean({}) == 0.0);

    ScratchDir dir;
    ExrImage image;
    image.width = 2;
    image.height = 2;
    bdpm::addChannel(image, "mean", {0.5, 1.0, 0.25, 0.0});
    Json summary = Json::object();
    bdpm::addRegionLabels(image, summary, names, {0, 1, 1, -1});
    bdpm::writeRunOutputs(dir.file(""), "x.exr", "x.png", "x.json", image, "mean", summary);
    CHECK(dir.entries() == std::vector<std::string>{"x.exr", "x.json", "x.png"});
    const ExrImage back = bdpm::readExr(dir.file("x.exr"));
    CHECK(back.channels.at("object_id") == std::vector<float>{0, 1, 1, -1});
    CHECK(back.attributes.at("bdpm.objects") == R"(["floor","wall","unseen"])");
    CHECK(bdpm::readJsonFile(dir.file("x.json")).at("objects").size() == 3);
}

TEST_CASE("io: addOptimalRays writes every result key of optimal.json, N_L as an exact integer", "[io]") {
    bdpm::OptimalRays rays;
    rays.lightPathCount = (uint64_t(1) << 53) + 1;
    rays.meanCameraRays = 5;
    Json summary = Json::object();
    bdpm::addOptimalRays(summary, rays, {1.0, 2.0});
    namespace key = bdpm::run_schema::key;
    std::set<std::string> expected;
    for (const std::string& name : bdpm::run_schema::optimalJsonKeys()) expected.insert(name);
    // What the command adds itself: its inputs, and the objective's choice and predictions
    // (addObjectivePredictions).
    for (const char* name :
         {key::kCommand, key::kCoeffs, key::kTiming, key::kEps, key::kCameraRaysMin, key::kCameraRaysMax,
          key::kADefinition, key::kSmooth, key::kSmoothTolerance, key::kTimingMaps, key::kObjective,
          key::kRelativeFloor, key::kVarianceModel, key::kPredicted})
        expected.erase(name);
    std::set<std::string> written;
    for (const auto& entry : summary.members()) written.insert(entry.first);
    CHECK(written == expected);
    CHECK(Json::parse(summary.dump()).at(key::kLightPaths).unsignedInteger() == rays.lightPathCount);
    CHECK(summary.at(key::kMeanCameraRaysPaperRounding).number() == 1.5);
    rays.lightTermKept = true;
    bdpm::addOptimalRays(summary, rays, {1.0});
    CHECK(summary.at(key::kExactVariant).size() == 5);
}
