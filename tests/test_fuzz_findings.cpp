// One test per bug the fuzzers found in the readers, each on the smallest input that showed it.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>

#include "ref/core/error.h"
#include "ref/io/coefficient_maps.h"
#include "ref/io/exr_io.h"
#include "tests/allocation_probe.h"

namespace {

using bdpm::ExrImage;
using bdpm::InputError;

// What writeExr writes for a small image, as bytes.
std::string writtenBytes(const ExrImage& image) {
    const std::string path = (std::filesystem::temp_directory_path() /
                              ("bdpm-test-findings-" + std::to_string(::getpid()) + ".exr"))
                                 .string();
    bdpm::writeExr(path, image);
    std::ifstream file(path, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
    std::filesystem::remove(path);
    return bytes;
}

ExrImage coefficientImage(float objectId) {
    ExrImage image;
    image.width = 3;
    image.height = 2;
    for (const char* name : {"V", "B", "C"}) image.channels[name].assign(6, 1.0f);
    image.channels["object_id"] = {0, 0, 1, 1, -1, 0};
    image.channels["object_id"][3] = objectId;
    return image;
}

}  // namespace

TEST_CASE("fuzz finding: an EXR attribute claiming more bytes than the file holds is refused unallocated",
          "[fuzz]") {
    // Found by the mutation fuzzer (exr, input 44): OpenEXR's C++ header reader allocated an attribute's
    // claimed size (1.8 GB) before reading it from a 551-byte file.
    ExrImage image = coefficientImage(0);
    image.attributes["bdpm.command"] = "bdpm estimate";
    std::string bytes = writtenBytes(image);
    const std::string key("bdpm.command\0string\0", 20);
    const size_t at = bytes.find(key);
    REQUIRE(at != std::string::npos);
    const int32_t claimed = 0x7fffffff;
    std::memcpy(&bytes[at + key.size()], &claimed, 4);
    uint64_t allocated = 0;
    {
        const bdpm::test::AllocationProbe probe(uint64_t{1} << 30);
        CHECK_THROWS_AS(bdpm::readExrBytes(bytes, "claim.exr"), InputError);
        allocated = probe.requestedBytes();
    }
    if (bdpm::test::AllocationProbe::available()) CHECK(allocated < (uint64_t{1} << 20));
}

TEST_CASE("fuzz finding: an object_id that is not an object index is an InputError, not an int overflow",
          "[fuzz]") {
    // Found by libFuzzer (coefficients, UBSan float-cast-overflow): object_id 3.2e9 was converted to int.
    for (const float bad : {3.21284e9f, std::numeric_limits<float>::quiet_NaN(), 0.5f, -2.0f,
                            std::numeric_limits<float>::infinity()}) {
        INFO("object_id " << bad);
        const ExrImage coeffs = bdpm::readExrBytes(writtenBytes(coefficientImage(bad)), "coeffs.exr");
        CHECK_THROWS_WITH(
            bdpm::smoothedCoefficient(coeffs, "V", bdpm::SmoothingSettings{1, 0.0}, "coeffs.exr"),
            Catch::StartsWith("coeffs.exr: channel object_id: value") && Catch::Contains("pixel 3"));
        // Without smoothing the ids are not used.
        CHECK(bdpm::smoothedCoefficient(coeffs, "V", bdpm::SmoothingSettings{0, 0.0}, "coeffs.exr").size() ==
              6);
    }
}
