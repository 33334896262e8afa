// The run-folder schema (ref/io/run_schema.h) against what the commands really write: every EXR has exactly
// the schema's channels and every summary the schema's keys, so that a reader (the next command, a
// script, bdpm-verify) that uses the schema finds what it asks for.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "ref/io/exr_io.h"
#include "ref/io/json.h"
#include "ref/io/run_schema.h"
#include "ref/optimiser/ray_rounding.h"
#include "ref/render/render_json.h"
#include "tests/cli_test_support.h"
#include "tests/render_test_support.h"

using namespace bdpm;
using namespace bdpm::test;
namespace schema = bdpm::run_schema;

namespace {

std::set<std::string> asSet(const std::vector<std::string>& names) { return {names.begin(), names.end()}; }

std::set<std::string> channelsOf(const std::string& path) {
    std::set<std::string> names;
    for (const auto& entry : readExr(path).channels) names.insert(entry.first);
    return names;
}

std::set<std::string> keysOf(const Json& object) {
    std::set<std::string> names;
    for (const auto& entry : object.members()) names.insert(entry.first);
    return names;
}

void requireSameNames(const std::set<std::string>& written, const std::vector<std::string>& declared,
                      const std::string& what) {
    INFO(what);
    for (const std::string& name : declared) {
        INFO("declared but not written: " << name);
        CHECK(written.count(name) == 1);
    }
    for (const std::string& name : written) {
        INFO("written but not declared: " << name);
        CHECK(asSet(declared).count(name) == 1);
    }
}

}  // namespace

TEST_CASE("schema: every output of the pipeline has exactly the schema's channels and keys",
          "[schema][cli]") {
    TempFolder folder;
    const std::string scene = smallCornell(folder);
    const std::string common = " --radius 0.03 --threads 2";
    const auto path = [&](const std::string& dir, const char* name) { return folder.file(dir) + "/" + name; };
    requireSuccess(runBdpm("estimate " + scene + " --out " + folder.file("e") +
                               " --iterations 4 --light-paths 500 --camera-paths 3" + common,
                           folder));
    requireSuccess(runBdpm("timing " + scene + " --coeffs " + path("e", schema::file::kCoeffsExr) +
                               " --out " + folder.file("t") + " --iterations 1 --light-paths 500" + common,
                           folder));
    requireSuccess(runBdpm("optimize --coeffs " + path("e", schema::file::kCoeffsExr) + " --timing " +
                               path("t", schema::file::kTimingJson) + " --exact --out " + folder.file("o"),
                           folder));
    requireSuccess(runBdpm("render " + scene + " --out " + folder.file("r") + " --camera-map " +
                               path("o", schema::file::kOptimalExr) + " --iterations 2 --light-paths 300" +
                               common,
                           folder));
    requireSuccess(runBdpm("render " + scene + " --out " + folder.file("rt") +
                               " --iterations 2 --light-paths 300 --time-pixels" + common,
                           folder));
    requireSuccess(runBdpm("predict --coeffs " + path("e", schema::file::kCoeffsExr) + " --out " +
                               folder.file("p") + " --light-paths 300 --camera-map " +
                               path("r", schema::file::kRenderExr),
                           folder));
    requireSuccess(
        runBdpm("reference " + scene + " --out " + folder.file("ref") + " --samples 1 --threads 2", folder));

    requireSameNames(channelsOf(path("r", schema::file::kRenderExr)), schema::renderChannels(false),
                     "render.exr");
    requireSameNames(channelsOf(path("rt", schema::file::kRenderExr)), schema::renderChannels(true),
                     "render.exr with --time-pixels");
    requireSameNames(channelsOf(path("ref", schema::file::kReferenceExr)), schema::referenceChannels(),
                     "reference.exr");
    requireSameNames(channelsOf(path("e", schema::file::kCoeffsExr)), schema::coefficientChannels(),
                     "coeffs.exr");
    requireSameNames(channelsOf(path("p", schema::file::kPredictedExr)), schema::predictedChannels(),
                     "predicted.exr");
    requireSameNames(channelsOf(path("t", schema::file::kTimingExr)), schema::timingChannels(), "timing.exr");
    requireSameNames(channelsOf(path("o", schema::file::kOptimalExr)), schema::optimalChannels(),
                     "optimal.exr");

    const Json render = readJsonFile(path("r", schema::file::kRenderJson));
    requireSameNames(keysOf(render), schema::renderJsonKeys(), "render.json");
    requireSameNames(keysOf(render.at(schema::key::kParameters)), schema::runParameterKeys(),
                     "render.json parameters");
    for (const Json& record : render.at(schema::key::kIterationRecords).items())
        requireSameNames(keysOf(record), schema::iterationRecordKeys(), "render.json iteration record");
    requireSameNames(keysOf(readJsonFile(path("ref", schema::file::kReferenceJson))),
                     schema::referenceJsonKeys(), "reference.json");
    const Json coeffs = readJsonFile(path("e", schema::file::kCoeffsJson));
    requireSameNames(keysOf(coeffs), schema::coefficientJsonKeys(), "coeffs.json");
    std::vector<std::string> estimateParameters = schema::runParameterKeys();
    estimateParameters.push_back(schema::key::kCameraPathCount);
    requireSameNames(keysOf(coeffs.at(schema::key::kParameters)), estimateParameters,
                     "coeffs.json parameters");
    requireSameNames(keysOf(readJsonFile(path("t", schema::file::kTimingJson))), schema::timingJsonKeys(),
                     "timing.json");
    // --exact adds the one optional block.
    std::vector<std::string> optimalKeys = schema::optimalJsonKeys();
    optimalKeys.push_back(schema::key::kExactVariant);
    const Json optimal = readJsonFile(path("o", schema::file::kOptimalJson));
    requireSameNames(keysOf(optimal), optimalKeys, "optimal.json");
    // Integers are exact in the summaries: N_L is written as an integer and read back as one.
    CHECK(optimal.at(schema::key::kLightPaths).isInteger());
    CHECK(render.at(schema::key::kParameters).at(schema::key::kLightPaths).integer() == 300);
    CHECK(schema::file::kCoeffsState == std::string("coeffs.state"));
}

TEST_CASE("schema: channel name helpers", "[schema]") {
    CHECK(schema::channel::varianceBatch(0) == "variance_batch0");
    CHECK(schema::channel::varianceBatch(schema::kVarianceBatches - 1) ==
          "variance_batch" + std::to_string(schema::kVarianceBatches - 1));
    CHECK(schema::channel::standardError("B") == "B_stderr");
    // The batch channels are all in render.exr, and t_C, t_M only with per-pixel timers.
    const std::vector<std::string> plain = schema::renderChannels(false),
                                   timed = schema::renderChannels(true);
    CHECK(std::count_if(plain.begin(), plain.end(), [](const std::string& name) {
              return name.rfind("variance_batch", 0) == 0;
          }) == schema::kVarianceBatches);
    CHECK(timed.size() == plain.size() + 2);
    CHECK(std::find(plain.begin(), plain.end(), schema::channel::kCameraTime) == plain.end());
}

TEST_CASE("schema: the renderer's records, parameters and option names", "[schema]") {
    for (const DirectLight light : {DirectLight::NextEvent, DirectLight::Photons}) {
        DirectLight back = DirectLight::Photons;
        REQUIRE(directLightFromName(directLightName(light), back));
        CHECK(back == light);
    }
    CHECK(std::string(directLightName(DirectLight::NextEvent)) == "shadow");
    for (const RoundingRule rule :
         {RoundingRule::Paper, RoundingRule::Fractional, RoundingRule::Stochastic}) {
        RoundingRule back = RoundingRule::Paper;
        REQUIRE(roundingFromName(roundingName(rule), back));
        CHECK(back == rule);
    }
    DirectLight unchanged = DirectLight::NextEvent;
    CHECK_FALSE(directLightFromName("sun", unchanged));
    RoundingRule rule = RoundingRule::Paper;
    CHECK_FALSE(roundingFromName("up", rule));

    IterationRecord record;
    record.iteration = 7;
    record.photonsFound = (uint64_t(1) << 60) + 1;
    const Json records = iterationRecordsJson({record});
    requireSameNames(keysOf(records.at(0)), schema::iterationRecordKeys(), "iteration record");
    CHECK(Json::parse(records.dump()).at(0).at(schema::key::kPhotonsFound).unsignedInteger() ==
          record.photonsFound);

    const Scene scene = loadScene("box_closed.scene", 8, 6);
    const Json parameters = renderParametersJson(scene, uniformSettings(scene, 123, 2, 0.01, 1, 5), 2);
    std::vector<std::string> declared = schema::runParameterKeys();
    declared.erase(std::find(declared.begin(), declared.end(), schema::key::kOptions));
    requireSameNames(keysOf(parameters), declared, "run parameters");
    CHECK(parameters.at(schema::key::kRadius).number() == 0.01 * scene.sceneSize());
    CHECK(parameters.at(schema::key::kMeanCameraRaysTarget).number() == 2);
}

TEST_CASE("schema: every variance batch holds K/32 iterations within one", "[schema]") {
    std::vector<int> held(schema::kVarianceBatches, 0);
    for (int k = 0; k < 5000; ++k) {
        const int batch = schema::varianceBatchOf(k);
        REQUIRE(batch >= 0);
        REQUIRE(batch < schema::kVarianceBatches);
        ++held[batch];
        const auto [fewest, most] = std::minmax_element(held.begin(), held.end());
        INFO("after " << k + 1 << " iterations");
        REQUIRE(*most - *fewest <= 1);
    }
}

TEST_CASE("schema: a fractionally allocated pixel's camera paths fall on the variance batches at random",
          "[schema]") {
    // The per-pixel counts of fractional allocation (a Beatty sequence in k) over the ci profile's 10144
    // iterations of nc0.5_frac, for fractional parts that lie near multiples of the golden ratio (0.2918 ~
    // frac(-6 phi): with the old batch floor(32 frac(k phi)) its pixel had no path in 15 of the 32 batches)
    // and others. The paths per batch are then at most as spread as multinomial with equal cells, whose
    // chi-square on 31 degrees of freedom exceeds 75 with probability about 2e-5 (13 fractions x 4 pixels,
    // each with its own phase: family rate 1e-3). The old assignment put 0 to 317 paths in a batch.
    const int iterations = 10144;
    for (double fraction :
         {0.05, 0.1, 0.2361, 0.2918, 0.3, 0.382, 0.4721, 0.5, 0.618, 0.7082, 0.75, 0.9, 1.382})
        for (uint64_t pixel : {3u, 17u, 1390u, 4000u}) {
            std::vector<double> paths(schema::kVarianceBatches, 0.0);
            double total = 0;
            for (int k = 0; k < iterations; ++k) {
                const double count = fractionalAllocation(fraction, 1004, k, pixel);
                paths[schema::varianceBatchOf(k)] += count - std::floor(fraction);
                total += count - std::floor(fraction);
            }
            double chiSquare = 0;
            const double expected = total / schema::kVarianceBatches;
            for (double n : paths) chiSquare += (n - expected) * (n - expected) / expected;
            INFO("fraction " << fraction << " pixel " << pixel << ": paths per batch "
                             << *std::min_element(paths.begin(), paths.end()) << " .. "
                             << *std::max_element(paths.begin(), paths.end()));
            CHECK(chiSquare < 75);
        }
}
