// `bdpm estimate` and `bdpm merge` as library functions (ref/statistics/coefficient_estimate.h): the loop,
// the outputs and their round trip through the files, resume and merge.
#include <catch2/catch.hpp>
#include <filesystem>
#include <set>
#include <string>

#include "ref/core/error.h"
#include "ref/io/run_schema.h"
#include "ref/render/render_json.h"
#include "ref/statistics/coefficient_estimate.h"
#include "ref/statistics/estimate_run.h"
#include "tests/cli_test_support.h"
#include "tests/render_test_support.h"

using namespace bdpm;
using namespace bdpm::test;
namespace schema = bdpm::run_schema;

namespace {

struct Setup {
    Scene scene = loadScene("box_closed.scene", 8, 6);
    SceneGeometry geometry{scene};
    ThreadPool pool{2};
};

// An estimate of `count` iterations after those in accumulator, saved only at the end.
void estimate(Setup& setup, VarianceAccumulator& accumulator, uint64_t seed, int count) {
    BdpmRenderer renderer(setup.geometry, uniformSettings(setup.scene, 60, 3, 0.08, 1, seed), setup.pool);
    RunMonitor quiet;
    SavedEstimate saved{accumulator, Json::object(), Json::array()};
    EstimatePlan plan;
    plan.firstIteration = accumulator.iterationCount();
    plan.requested = plan.firstIteration + count;
    plan.checkpoints = CheckpointSchedule::parse("0", "--checkpoint-every");
    int saves = 0;
    const long long done = runEstimate(renderer, setup.pool.threadCount(), saved, plan, quiet, Ranks::world(),
                                       [&](const SavedEstimate&, bool final, bool stopped) {
                                           CHECK(final);
                                           CHECK(!stopped);
                                           ++saves;
                                       });
    REQUIRE(done == count);
    REQUIRE(saves == 1);
    REQUIRE(saved.iterationRecords.size() == static_cast<size_t>(count));
    accumulator = saved.accumulator;
}

// Stops the run before iteration `stopAt` (counted from 0 in this run), as Ctrl-C would.
class StopAt : public RunMonitor {
public:
    explicit StopAt(long long stopAt) : stopAt_(stopAt) {}
    bool advance(long long done) override { return done < stopAt_; }

private:
    long long stopAt_;
};

Json parametersOf(const Setup& setup, uint64_t seed) {
    Json parameters =
        renderParametersJson(setup.scene, uniformSettings(setup.scene, 60, 3, 0.08, 1, seed), 2);
    parameters[schema::key::kCameraPathCount] = 3;
    return parameters;
}

std::vector<int> noObjects(const Scene& scene) { return std::vector<int>(scene.pixelCount(), 0); }

}  // namespace

TEST_CASE("estimate: continued iterations equal one run, and the outputs round-trip through the files",
          "[statistics][estimate]") {
    Setup setup;
    const int width = setup.scene.camera.width, height = setup.scene.camera.height;
    VarianceAccumulator whole(width, height, 60, 3), split(width, height, 60, 3);
    estimate(setup, whole, 4, 4);
    estimate(setup, split, 4, 2);
    estimate(setup, split, 4, 2);
    REQUIRE(split.iterationCount() == 4);
    // Iteration k has its own random numbers whatever came before: bit-identical statistics.
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            CHECK(split.pixel(x, y).cameraTerm.mean() == whole.pixel(x, y).cameraTerm.mean());
            CHECK(split.pixel(x, y).luminance.sumSquaredDeviations() ==
                  whole.pixel(x, y).luminance.sumSquaredDeviations());
        }

    const std::vector<int> objects = noObjects(setup.scene);
    const CoefficientOutputs outputs =
        coefficientOutputs(whole, setup.scene.objectNames(), objects, parametersOf(setup, 4), Json::array(),
                           whole.iterationCount(), false);
    TempFolder folder;
    writeCoefficientOutputs(folder.path(), whole, outputs);
    const ExrImage image = readExr(folder.path() + "/" + schema::file::kCoeffsExr);
    std::set<std::string> channels;
    for (const auto& entry : image.channels) channels.insert(entry.first);
    const std::vector<std::string> declared = schema::coefficientChannels();
    CHECK(channels == std::set<std::string>(declared.begin(), declared.end()));
    // Each channel holds the accumulator's statistic, rounded once to float.
    for (int p = 0; p < width * height; ++p) {
        const PixelVarianceStats& pixel = whole.pixel(p % width, p / width);
        REQUIRE(image.channels.at(schema::channel::kB)[p] == static_cast<float>(pixel.cameraTerm.mean()));
        REQUIRE(image.channels.at(schema::channel::standardError(schema::channel::kC))[p] ==
                static_cast<float>(pixel.lightTerm.standardError()));
        REQUIRE(image.channels.at(schema::channel::kVariance)[p] ==
                static_cast<float>(pixel.luminance.variance()));
        REQUIRE(image.channels.at(schema::channel::kIterations)[p] == 4.0f);
    }
    const Json summary = readJsonFile(folder.path() + "/" + schema::file::kCoeffsJson);
    double Vbar = 0;
    for (int p = 0; p < width * height; ++p) Vbar += whole.pixel(p % width, p / width).pairVariance.mean();
    CHECK(summary.at(schema::key::kVbar).number() == Approx(Vbar / (width * height)).epsilon(1e-14));
    CHECK(summary.at(schema::key::kIterationsDone).integer() == 4);
    CHECK(summary.at(schema::key::kRegionB).contains("room"));
    // The state file reloads to the same accumulator.
    const VarianceAccumulator reloaded =
        VarianceAccumulator::load(folder.path() + "/" + schema::file::kCoeffsState);
    CHECK(reloaded.pixel(3, 2).exactA.mean() == whole.pixel(3, 2).exactA.mean());
}

TEST_CASE("estimate run: saves every K iterations and at the end, a stopped run saved as stopped",
          "[statistics][estimate]") {
    Setup setup;
    BdpmRenderer renderer(setup.geometry, uniformSettings(setup.scene, 60, 3, 0.08, 1, 9), setup.pool);
    const int width = setup.scene.camera.width, height = setup.scene.camera.height;
    SavedEstimate estimate{VarianceAccumulator(width, height, 60, 3), Json::object(), Json::array()};
    EstimatePlan plan;
    plan.firstIteration = 0;
    plan.requested = 10;
    plan.checkpoints = CheckpointSchedule::parse("2", "--checkpoint-every");
    StopAt monitor(5);  // iterations 0-4, then stopped
    std::vector<long long> savedCounts;
    std::vector<bool> finals, stops;
    const long long done = runEstimate(
        renderer, setup.pool.threadCount(), estimate, plan, monitor, Ranks::world(),
        [&](const SavedEstimate& saved, bool final, bool stopped) {
            savedCounts.push_back(saved.accumulator.iterationCount());
            finals.push_back(final);
            stops.push_back(stopped);
            CHECK(saved.iterationRecords.size() == static_cast<size_t>(saved.accumulator.iterationCount()));
        });
    CHECK(done == 5);
    CHECK(savedCounts == std::vector<long long>{2, 4, 5});
    CHECK(finals == std::vector<bool>{false, false, true});
    CHECK(stops == std::vector<bool>{false, false, true});
}

TEST_CASE("estimate: resume and merge accept only the same estimate, and merge each seed once",
          "[statistics][estimate]") {
    Setup setup;
    const int width = setup.scene.camera.width, height = setup.scene.camera.height;
    const std::vector<int> objects = noObjects(setup.scene);
    TempFolder seed1, seed2;
    for (const auto& [dir, seed] :
         {std::make_pair(seed1.path(), uint64_t(1)), std::make_pair(seed2.path(), uint64_t(2))}) {
        VarianceAccumulator accumulator(width, height, 60, 3);
        estimate(setup, accumulator, seed, 2);
        const Json records = Json(std::vector<double>{1.0, 2.0});
        writeCoefficientOutputs(dir, accumulator,
                                coefficientOutputs(accumulator, setup.scene.objectNames(), objects,
                                                   parametersOf(setup, seed), records, 2, false));
    }

    const SavedEstimate resumed = estimateToResume(seed1.path(), parametersOf(setup, 1));
    CHECK(resumed.accumulator.iterationCount() == 2);
    CHECK(resumed.iterationRecords.size() == 2);
    CHECK_THROWS_WITH(estimateToResume(seed1.path(), parametersOf(setup, 2)), Catch::Contains("--seed"));
    Json otherRadius = parametersOf(setup, 1);
    otherRadius[schema::key::kRadiusFraction] = 0.1;
    CHECK_THROWS_WITH(estimateToResume(seed1.path(), otherRadius), Catch::Contains("radius_fraction"));

    const SavedEstimate merged = mergeEstimates({seed1.path(), seed2.path()});
    CHECK(merged.accumulator.iterationCount() == 4);
    CHECK(merged.iterationRecords.size() == 4);
    CHECK(merged.parameters.at(schema::key::kSeed).dump(0) == "[1,2]");
    CHECK_THROWS_WITH(mergeEstimates({seed1.path(), seed1.path()}), Catch::Contains("already merged"));
    CHECK_THROWS_AS(mergeEstimates({seed1.path()}), InputError);

    Json expected = parametersOf(setup, 1), actual = expected;
    actual[schema::key::kDirectLight] = "shadow";  // uniformSettings keeps RenderSettings' photons
    CHECK_NOTHROW(checkSameEstimate(expected, expected, "x"));
    CHECK_THROWS_WITH(checkSameEstimate(expected, actual, "x.json"),
                      Catch::Contains("x.json") && Catch::Contains("'direct'"));
}
