#include "fuzz/fuzz_targets.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>
#include <ImfTileDescriptionAttribute.h>
#include <ImfTiledOutputFile.h>
#include <half.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "ref/core/error.h"
#include "ref/io/coefficient_maps.h"
#include "ref/io/exr_io.h"
#include "ref/io/json.h"
#include "ref/io/timing_sums_json.h"
#include "ref/scene/scene_parser.h"
#include "ref/statistics/variance_decomposition.h"

namespace bdpm::fuzz {
namespace {

namespace fs = std::filesystem;

// A folder of this process for the files the seed writers make; removed at exit.
class ScratchFolder {
public:
    ScratchFolder() {
        char pattern[] = "/tmp/bdpm-fuzz-XXXXXX";
        if (::mkdtemp(pattern) == nullptr) throw std::runtime_error("fuzz: cannot create a scratch folder");
        path_ = pattern;
    }
    ~ScratchFolder() {
        std::error_code ignored;
        fs::remove_all(path_, ignored);
    }
    ScratchFolder(const ScratchFolder&) = delete;
    ScratchFolder& operator=(const ScratchFolder&) = delete;
    std::string file(const std::string& name) const { return (path_ / name).string(); }

private:
    fs::path path_;
};

const ScratchFolder& scratch() {
    static const ScratchFolder folder;
    return folder;
}

std::string readBytes(const std::string& path) {
    std::ifstream file(path, std::ios::binary);
    if (!file) throw std::runtime_error("fuzz: cannot read seed " + path);
    return std::string(std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>());
}

// ---------------------------------------------------------------- seeds

// The repository's scenes, the analytic sphere at subdivision 1 instead of 5: a mutant of the 20480-triangle
// sphere would cost milliseconds to parse, one of 80 triangles microseconds (mutations still raise it).
std::vector<std::string> sceneSeeds(const std::string& sourceDir) {
    std::vector<std::string> seeds;
    for (const char* name : {"cornell_paper.scene", "box_closed.scene", "sphere_analytic.scene"}) {
        std::string text = readBytes(sourceDir + "/scenes/" + name);
        const size_t sphere = text.find("\nsphere ");
        if (sphere != std::string::npos) {
            const size_t end = text.find('\n', sphere + 1);
            const size_t last = text.find_last_of("0123456789", end);
            text[last] = '1';
        }
        seeds.push_back(text);
    }
    return seeds;
}

TimingSums sampleTimingSums() {
    TimingSums sums;
    sums.tL = 2.5e-7;
    sums.Abar = 236.1;
    sums.Bbar = 0.335;
    sums.hatAtC = 1.25e-3;
    sums.hatAtM = 3.5e-9;
    sums.hatBtC = 4.75e-6;
    sums.hatBtM = 1.0e-11;
    return sums;
}

// timing.json's keys as `bdpm timing` writes them, pretty-printed and on one line.
std::vector<std::string> timingSeeds(const std::string&) {
    Json timing = Json::object();
    addTimingSums(timing, sampleTimingSums());
    addSmoothing(timing, SmoothingSettings{2, 1.5});
    timing["light_paths_low"] = 1000;
    return {timing.dump(), timing.dump(0)};
}

// Every JSON type, escapes, UTF-8 and numbers at the edges of double, as Json::dump writes them.
std::vector<std::string> jsonSeeds(const std::string& sourceDir) {
    Json document = Json::object();
    document["name"] = "caf\xc3\xa9 \"quoted\"\n\t\x01 \xf0\x9f\x98\x80";
    document["numbers"] =
        std::vector<double>{0.0, -0.0, 5e-324, 1.7976931348623157e308, -2.5e-7, 123456789012.0, 0.1};
    Json flags = Json::array();
    flags.push(true);
    flags.push(false);
    flags.push(nullptr);
    document["flags"] = flags;
    Json record = Json::object();
    record["T_L"] = 0.125;
    record["rays"] = int64_t{65536};
    Json records = Json::array();
    records.push(record);
    records.push(Json::array());
    records.push(Json::object());
    document["iterations"] = records;
    std::vector<std::string> seeds = timingSeeds(sourceDir);
    seeds.push_back(document.dump());
    seeds.push_back(document.dump(0));
    return seeds;
}

// A small image with the channels of a camera map and of coeffs.exr, as writeExr writes it.
ExrImage sampleImage(int width, int height, const std::vector<std::string>& channels) {
    ExrImage image;
    image.width = width;
    image.height = height;
    const int pixels = width * height;
    for (size_t c = 0; c < channels.size(); ++c) {
        std::vector<float>& values = image.channels[channels[c]];
        for (int p = 0; p < pixels; ++p) values.push_back(0.25f * static_cast<float>((p + 3 * c) % 7) + 0.5f);
    }
    if (image.has("object_id"))
        for (int p = 0; p < pixels; ++p) image.channels["object_id"][p] = static_cast<float>(p % 3 - 1);
    image.attributes["bdpm.command"] = "bdpm estimate scenes/cornell_paper.scene --out runs/estimate";
    image.attributes["bdpm.objects"] = "[\"floor\",\"walls\"]";
    return image;
}

std::string writtenExr(const ExrImage& image, const std::string& name) {
    const std::string path = scratch().file(name);
    writeExr(path, image);
    return readBytes(path);
}

// The same pixels through OpenEXR's other layouts, types and codecs, so that mutants reach their decoders.
std::string foreignExr(const std::string& name, Imf::Compression compression, Imf::PixelType type,
                       bool tiled) {
    const std::string path = scratch().file(name);
    const int width = 5, height = 4;
    const Imath::Box2i window(Imath::V2i(2, 1), Imath::V2i(2 + width - 1, 1 + height - 1));
    Imf::Header header(window, window);
    header.compression() = compression;
    header.channels().insert("N_C_real", Imf::Channel(type));
    std::vector<half> halves;
    std::vector<float> floats;
    std::vector<unsigned> counts;
    for (int p = 0; p < width * height; ++p) {
        halves.push_back(half(0.5f * static_cast<float>(p % 9)));
        floats.push_back(0.5f * static_cast<float>(p % 9));
        counts.push_back(static_cast<unsigned>(p % 9));
    }
    char* base = type == Imf::HALF   ? reinterpret_cast<char*>(halves.data())
                 : type == Imf::UINT ? reinterpret_cast<char*>(counts.data())
                                     : reinterpret_cast<char*>(floats.data());
    Imf::FrameBuffer frameBuffer;
    frameBuffer.insert("N_C_real", Imf::Slice::Make(type, base, window));
    if (tiled) {
        header.setTileDescription(Imf::TileDescription(2, 2, Imf::MIPMAP_LEVELS));
        Imf::TiledOutputFile file(path.c_str(), header);
        file.setFrameBuffer(frameBuffer);
        for (int level = 0; level < file.numLevels(); ++level)
            file.writeTiles(0, file.numXTiles(level) - 1, 0, file.numYTiles(level) - 1, level);
    } else {
        Imf::OutputFile file(path.c_str(), header);
        file.setFrameBuffer(frameBuffer);
        file.writePixels(height);
    }
    return readBytes(path);
}

std::vector<std::string> exrSeeds(const std::string&) {
    return {writtenExr(sampleImage(5, 3, {"N_C_real", "N_C_paper", "object_id"}), "map.exr"),
            foreignExr("piz.exr", Imf::PIZ_COMPRESSION, Imf::HALF, true),
            foreignExr("none.exr", Imf::NO_COMPRESSION, Imf::UINT, false),
            foreignExr("rle.exr", Imf::RLE_COMPRESSION, Imf::FLOAT, false),
            foreignExr("pxr24.exr", Imf::PXR24_COMPRESSION, Imf::FLOAT, false),
            foreignExr("b44.exr", Imf::B44_COMPRESSION, Imf::HALF, false),
            foreignExr("b44a.exr", Imf::B44A_COMPRESSION, Imf::HALF, false)};
}

const std::vector<std::string> kCoefficientChannels = {"V",        "B",        "C",        "A_exact",
                                                       "V_stderr", "B_stderr", "C_stderr", "object_id"};

std::vector<std::string> coefficientSeeds(const std::string&) {
    return {writtenExr(sampleImage(6, 4, kCoefficientChannels), "coeffs.exr")};
}

// coeffs.state of a small estimate: a few iterations of synthetic terms, some of them negative.
std::vector<std::string> varianceStateSeeds(const std::string&) {
    VarianceAccumulator accumulator(3, 2, 10, 4);
    for (int iteration = 0; iteration < 3; ++iteration) {
        for (int p = 0; p < 6; ++p) {
            VarianceTerms terms;
            terms.hasLuminance = true;
            terms.estimable = p != 5;
            terms.meanLuminance = 0.1 * (p + iteration);
            terms.pairVariance = 1.0 + p;
            terms.cameraTerm = 0.25 * (p - 2);
            terms.lightTerm = 0.5 - 0.125 * iteration;
            terms.exactA = terms.pairVariance - terms.cameraTerm - terms.lightTerm;
            accumulator.addPixel(p % 3, p / 3, terms);
        }
        accumulator.finishIteration();
    }
    const std::string path = scratch().file("coeffs.state");
    accumulator.save(path);
    return {readBytes(path)};
}

// ---------------------------------------------------------------- readers

void readScene(const std::string& bytes) { parseSceneText(bytes, "fuzz.scene"); }

void readJson(const std::string& bytes) { parseJsonText(bytes, "fuzz.json"); }

// What `bdpm optimize` reads of timing.json.
void readTiming(const std::string& bytes) {
    const Json timing = parseJsonText(bytes, "timing.json");
    timingSumsFromJson(timing, "timing.json");
    smoothingFromJson(timing, "timing.json");
}

void readExrFile(const std::string& bytes) { readExrBytes(bytes, "fuzz.exr"); }

// What `bdpm timing` and `bdpm optimize` read of coeffs.exr, with each smoothing the maps can get.
void readCoefficients(const std::string& bytes) {
    const ExrImage coeffs = readExrBytes(bytes, "coeffs.exr");
    smoothedCoefficient(coeffs, "A_exact", SmoothingSettings{0, 0.0}, "coeffs.exr");
    smoothedCoefficient(coeffs, "V", SmoothingSettings{1, 0.0}, "coeffs.exr");
    smoothedCoefficient(coeffs, "B", SmoothingSettings{1, 2.0}, "coeffs.exr");
    smoothedCoefficient(coeffs, "C", SmoothingSettings{2, 1.0}, "coeffs.exr");
}

void readVarianceState(const std::string& bytes) { VarianceAccumulator::fromBytes(bytes, "coeffs.state"); }

const std::vector<std::string> kNumberTokens = {
    "0",     "-0",    "1",         "-1",     "0.5",    "7",      "8",          "16384",      "16385",
    "1e308", "1e309", "-1e308",    "1e-308", "5e-324", "1e-400", "4294967296", "2147483648", "nan",
    "inf",   "-inf",  "0x1p-1074", "1e",     ".",      "-",      "+",          "00",         "1.5e+3"};

std::vector<std::string> withNumbers(std::vector<std::string> tokens) {
    tokens.insert(tokens.end(), kNumberTokens.begin(), kNumberTokens.end());
    return tokens;
}

const std::vector<std::string> kExrTokens = {std::string("\x76\x2f\x31\x01", 4),
                                             std::string("\x02\x00\x00\x00", 4),
                                             std::string("\x02\x02\x00\x00", 4),
                                             std::string("\x02\x10\x00\x00", 4),
                                             std::string("\xff\xff\xff\x7f", 4),
                                             std::string("\x00\x00\x00\x80", 4),
                                             std::string("\xff\xff\xff\xff", 4),
                                             std::string("\x00\x40\x00\x00", 4),
                                             std::string("\x00\x00\x00\x00", 4),
                                             std::string("channels\0chlist\0", 16),
                                             std::string("dataWindow\0box2i\0", 17),
                                             std::string("tiles\0tiledesc\0", 15),
                                             std::string("compression\0compression\0", 24),
                                             std::string("type\0string\0", 12),
                                             std::string(1, '\0')};

}  // namespace

const std::vector<FuzzTarget>& fuzzTargets() {
    // Allocation bounds: a few times the largest legitimate need of an input of maxInputBytes.
    static const std::vector<FuzzTarget> targets = {
        // One statement may build up to 20 4^7 = 327680 triangles (26 MB): allow a few such spheres.
        {"scene", "parseSceneText", readScene, sceneSeeds,
         withNumbers({"object", "albedo", "triangle", "quad", "box", "sphere", "light", "camera",
                      "resolution", "rotate_y", "#", "\n", "\r\n", "\t", " ", "floor", std::string(1, '\0')}),
         4096, uint64_t{256} << 20},
        {"json", "parseJsonText", readJson, jsonSeeds,
         withNumbers({"{",
                      "}",
                      "[",
                      "]",
                      ":",
                      ",",
                      "\"",
                      "\\",
                      "\\u",
                      "\\ud800",
                      "\\udc00",
                      "\\u0000",
                      "true",
                      "false",
                      "null",
                      "\xc3\xa9",
                      "\xed\xa0\x80",
                      "\xf4\x90\x80\x80",
                      "\xc0\xaf",
                      std::string(600, '['),
                      "\"t_L\"",
                      "\"smooth\""}),
         8192, uint64_t{16} << 20},
        {"timing", "parseJsonText, timingSumsFromJson, smoothingFromJson", readTiming, timingSeeds,
         withNumbers({"\"t_L\"", "\"Abar\"", "\"Bbar\"", "\"hat_A_tC\"", "\"hat_A_tM\"", "\"hat_B_tC\"",
                      "\"hat_B_tM\"", "\"smooth\"", "\"smooth_tolerance\"", "null", "true", "\"1\"", "[]",
                      "{}", ",", ":"}),
         4096, uint64_t{16} << 20},
        // The decoded image may reach readExr's floor of 64 MiB, and OpenEXRCore's buffers 4 times that.
        {"exr", "readExrBytes", readExrFile, exrSeeds, kExrTokens, 8192, uint64_t{512} << 20},
        {"coefficients", "readExrBytes, smoothedCoefficient", readCoefficients, coefficientSeeds, kExrTokens,
         8192, uint64_t{512} << 20},
        {"variance_state",
         "VarianceAccumulator::fromBytes",
         readVarianceState,
         varianceStateSeeds,
         {std::string("BDPMVBC\0", 8), std::string("\x01\x00\x00\x00", 4), std::string("\xff\xff\xff\xff", 4),
          std::string("\x00\x00\x10\x00", 4), std::string("\x00\x00\x00\x00\x00\x00\xf0\x7f", 8),
          std::string("\x00\x00\x00\x00\x00\x00\xf8\x7f", 8),
          std::string("\x00\x00\x00\x00\x00\x00\x40\x43", 8),
          std::string("\x00\x00\x00\x00\x00\x00\xf0\xbf", 8)},
         8192,
         uint64_t{64} << 20},
    };
    return targets;
}

const FuzzTarget& fuzzTarget(const std::string& name) {
    std::string known;
    for (const FuzzTarget& target : fuzzTargets()) {
        if (target.name == name) return target;
        known += (known.empty() ? "" : ", ") + target.name;
    }
    throw std::invalid_argument("no fuzz target '" + name + "' (known: " + known + ")");
}

}  // namespace bdpm::fuzz
