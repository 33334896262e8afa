// The EXR reader on OpenEXRCore: every layout and codec OpenEXR writes, reading from memory as from a file,
// and the refusal of headers whose pixels the file cannot hold (before anything is allocated for them).
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfTileDescriptionAttribute.h>
#include <ImfTiledOutputFile.h>
#include <half.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "ref/core/error.h"
#include "ref/io/exr_io.h"
#include "tests/allocation_probe.h"

namespace {

namespace fs = std::filesystem;
using bdpm::ExrImage;
using bdpm::InputError;

class Scratch {
public:
    Scratch() {
        char pattern[] = "/tmp/bdpm-test-exr-XXXXXX";
        REQUIRE(::mkdtemp(pattern) != nullptr);
        path_ = pattern;
    }
    ~Scratch() {
        std::error_code ignored;
        fs::remove_all(path_, ignored);
    }
    Scratch(const Scratch&) = delete;
    Scratch& operator=(const Scratch&) = delete;
    std::string file(const std::string& name) const { return (path_ / name).string(); }

private:
    fs::path path_;
};

std::string readBytes(const std::string& path) {
    std::ifstream file(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>());
}

void writeBytes(const std::string& path, const std::string& bytes) {
    std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

constexpr int kWidth = 7, kHeight = 5;

// Pixel p's value: small integers and halves, exact in HALF, so that lossless codecs return them exactly.
float valueAt(int p) { return 0.5f * static_cast<float>(p % 11) - 1.0f; }

// One HALF channel "H" and one FLOAT channel "F" over a data window at (3, 2), written by OpenEXR itself.
void writeForeign(const std::string& path, Imf::Compression compression, bool tiled) {
    const Imath::Box2i window(Imath::V2i(3, 2), Imath::V2i(3 + kWidth - 1, 2 + kHeight - 1));
    Imf::Header header(window, window);
    header.compression() = compression;
    header.channels().insert("H", Imf::Channel(Imf::HALF));
    header.channels().insert("F", Imf::Channel(Imf::FLOAT));
    std::vector<half> halves;
    std::vector<float> floats;
    for (int p = 0; p < kWidth * kHeight; ++p) {
        halves.push_back(half(valueAt(p)));
        floats.push_back(valueAt(p) * 3.0f);
    }
    Imf::FrameBuffer frameBuffer;
    frameBuffer.insert("H", Imf::Slice::Make(Imf::HALF, halves.data(), window));
    frameBuffer.insert("F", Imf::Slice::Make(Imf::FLOAT, floats.data(), window));
    if (tiled) {
        header.setTileDescription(Imf::TileDescription(3, 2, Imf::MIPMAP_LEVELS));
        Imf::TiledOutputFile file(path.c_str(), header);
        file.setFrameBuffer(frameBuffer);
        for (int level = 0; level < file.numLevels(); ++level)
            file.writeTiles(0, file.numXTiles(level) - 1, 0, file.numYTiles(level) - 1, level);
    } else {
        Imf::OutputFile file(path.c_str(), header);
        file.setFrameBuffer(frameBuffer);
        file.writePixels(kHeight);
    }
}

// One channel as OpenEXR's C++ library decodes it to FLOAT (level 0 of a tiled file).
std::vector<float> decodedByImf(const std::string& path, const char* channel) {
    Imf::InputFile file(path.c_str());
    const Imath::Box2i window = file.header().dataWindow();
    std::vector<float> values(static_cast<size_t>(kWidth * kHeight));
    Imf::FrameBuffer frameBuffer;
    frameBuffer.insert(channel, Imf::Slice::Make(Imf::FLOAT, values.data(), window));
    file.setFrameBuffer(frameBuffer);
    file.readPixels(window.min.y, window.max.y);
    return values;
}

}  // namespace

TEST_CASE("io: readExr reads scanline and tiled files of every codec, from a file and from memory", "[io]") {
    Scratch scratch;
    struct Case {
        const char* name;
        Imf::Compression compression;
        bool tiled;
        bool lossless;
    };
    for (const Case& c :
         {Case{"none", Imf::NO_COMPRESSION, false, true}, Case{"rle", Imf::RLE_COMPRESSION, false, true},
          Case{"zips", Imf::ZIPS_COMPRESSION, false, true}, Case{"zip", Imf::ZIP_COMPRESSION, false, true},
          Case{"piz", Imf::PIZ_COMPRESSION, false, true}, Case{"pxr24", Imf::PXR24_COMPRESSION, false, false},
          Case{"b44", Imf::B44_COMPRESSION, false, false}, Case{"b44a", Imf::B44A_COMPRESSION, false, false},
          Case{"tiled zip mipmap", Imf::ZIP_COMPRESSION, true, true},
          Case{"tiled piz mipmap", Imf::PIZ_COMPRESSION, true, true}}) {
        INFO(c.name);
        const std::string path = scratch.file("image.exr");
        writeForeign(path, c.compression, c.tiled);
        const ExrImage image = bdpm::readExr(path);
        REQUIRE(image.width == kWidth);
        REQUIRE(image.height == kHeight);
        REQUIRE(image.channels.size() == 2);
        const std::vector<float>& H = image.channel("H", path);
        const std::vector<float>& F = image.channel("F", path);
        // OpenEXR's own C++ decoder is the reference, bit for bit (B44, B44A and PXR24 are lossy by design).
        const std::vector<float> referenceH = decodedByImf(path, "H"), referenceF = decodedByImf(path, "F");
        for (int p = 0; p < kWidth * kHeight; ++p) {
            REQUIRE(std::memcmp(&H[p], &referenceH[p], 4) == 0);
            REQUIRE(std::memcmp(&F[p], &referenceF[p], 4) == 0);
            if (c.lossless) {
                REQUIRE(H[p] == valueAt(p));
                REQUIRE(F[p] == valueAt(p) * 3.0f);
            }
        }
        const ExrImage fromMemory = bdpm::readExrBytes(readBytes(path), "memory.exr");
        CHECK(fromMemory.channels == image.channels);
    }
}

TEST_CASE("io: readExr refuses DWA compression, which OpenEXRCore 3.1 cannot decode, with a named error",
          "[io]") {
    Scratch scratch;
    for (const Imf::Compression compression : {Imf::DWAA_COMPRESSION, Imf::DWAB_COMPRESSION}) {
        const std::string path = scratch.file("dwa.exr");
        writeForeign(path, compression, false);
        CHECK_THROWS_WITH(bdpm::readExr(path),
                          Catch::StartsWith(path + ": DWAA and DWAB compression are not supported"));
    }
}

TEST_CASE("io: readExr refuses headers whose pixels the file cannot hold, before allocating them", "[io]") {
    Scratch scratch;
    const std::string path = scratch.file("small.exr");
    ExrImage image;
    image.width = 4;
    image.height = 4;
    for (const char* name : {"V", "B", "C"}) image.channels[name].assign(16, 1.0f);
    bdpm::writeExr(path, image);
    std::string bytes = readBytes(path);
    // The data window's box2i value (min x, min y, max x, max y as int32) follows its name and type.
    const std::string key("dataWindow\0box2i\0", 17);
    const size_t at = bytes.find(key);
    REQUIRE(at != std::string::npos);
    const size_t box = at + key.size() + 4;
    auto setMax = [&](int32_t maxX, int32_t maxY) {
        std::string patched = bytes;
        std::memcpy(&patched[box + 8], &maxX, 4);
        std::memcpy(&patched[box + 12], &maxY, 4);
        return patched;
    };
    SECTION("16384 x 16384 pixels of 3 channels (3 GiB) in a file of a few hundred bytes") {
        const std::string patched = setMax(16383, 16383);
        uint64_t allocated = 0;
        std::string message;
        {
            const bdpm::test::AllocationProbe probe(uint64_t{1} << 30);
            try {
                bdpm::readExrBytes(patched, "lie.exr");
            } catch (const InputError& error) {
                message = error.what();
            }
            allocated = probe.requestedBytes();
        }
        CHECK(message.find("lie.exr: malformed OpenEXR file") == 0);
        CHECK(message.find("cannot hold 3 channels of 16384 x 16384 pixels") != std::string::npos);
        if (bdpm::test::AllocationProbe::available()) CHECK(allocated < (uint64_t{1} << 20));
        // The same from a file names the path.
        writeBytes(path, patched);
        CHECK_THROWS_WITH(bdpm::readExr(path), Catch::StartsWith(path + ": malformed OpenEXR file"));
    }
    SECTION("a side above kMaxExrSide") {
        CHECK_THROWS_WITH(bdpm::readExrBytes(setMax(bdpm::kMaxExrSide, 3), "wide.exr"),
                          Catch::StartsWith("wide.exr: cannot read OpenEXR file"));
    }
    SECTION("an inverted data window") {
        CHECK_THROWS_AS(bdpm::readExrBytes(setMax(-5, 3), "inverted.exr"), InputError);
    }
}
