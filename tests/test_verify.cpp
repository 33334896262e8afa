// bdpm-verify fails when it should: run folders synthesised from the paper's formulas (a model renderer whose
// measured variance is (D) times small independent noise and whose times are (2)), then broken in known ways.
#include <sys/stat.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "ref/io/coefficient_maps.h"
#include "ref/io/exr_io.h"
#include "ref/io/json.h"
#include "ref/io/timing_sums_json.h"
#include "ref/optimiser/paper_formulas.h"

namespace {

constexpr int kSize = 32;  // 32x32 pixels: 256 blocks of 2x2 for the block errors
constexpr int kPixels = kSize * kSize;
const std::vector<double> kSweep = {5, 10, 20, 50};
const char* const kComparedRenders[] = {"render_optimal",  "render_nl_triple", "render_uniform",
                                        "render_nl_third", "render_nc5",       "render_nc10",
                                        "render_nc20",     "render_nc50"};

struct Model {
    std::vector<double> V, B, C, tC, tM;
    std::vector<float> objectId;
    bdpm::TimingSums sums;
};

// Two regions: walls (left half, low B) and ceiling (right half, high B and merge cost); lightScale raises V
// as a smaller radius does (fewer photons per query, more variance per merged pair).
Model makeModel(double lightScale) {
    Model m;
    for (int i = 0; i < kPixels; ++i) {
        const bool ceiling = (i % kSize) >= kSize / 2;
        const double wave = 1 + 0.2 * std::sin(0.3 * i);
        m.V.push_back(lightScale * (ceiling ? 400 : 200) * wave);
        m.B.push_back((ceiling ? 0.8 : 0.4) * wave);
        m.C.push_back(0.0);
        m.tC.push_back(2e-6);
        m.tM.push_back(ceiling ? 2e-9 : 1e-9);
        m.objectId.push_back(ceiling ? 1.0f : 0.0f);
    }
    m.sums.tL = 1e-6;
    for (int i = 0; i < kPixels; ++i) {
        m.sums.Abar += m.V[i] / kPixels;
        m.sums.Bbar += m.B[i] / kPixels;
        m.sums.hatAtC += m.V[i] * m.tC[i];
        m.sums.hatAtM += m.V[i] * m.tM[i];
        m.sums.hatBtC += m.B[i] * m.tC[i];
        m.sums.hatBtM += m.B[i] * m.tM[i];
    }
    return m;
}

void makeDir(const std::string& path) { mkdir(path.c_str(), 0755); }

bdpm::Json objectsJson() {
    bdpm::Json objects = bdpm::Json::array();
    objects.push("walls");
    objects.push("ceiling");
    return objects;
}

// A render of the model: N_C = max(1, round(target)), eight batch variances = (D) * (1 + 5 % uniform noise)
// and their mean, times from (2).
void writeRender(const std::string& dir, const Model& m, double lightPaths, const std::vector<double>& target,
                 unsigned seed, double varianceScale = 1.0) {
    makeDir(dir);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> noise(-0.05, 0.05);
    bdpm::ExrImage image;
    image.width = image.height = kSize;
    std::vector<float> mean(kPixels, 0.1f), variance(kPixels), used(kPixels), wanted(kPixels);
    std::vector<double> integer(kPixels);
    for (int i = 0; i < kPixels; ++i) {
        integer[i] = std::max(1.0, std::round(target[i]));
        used[i] = float(integer[i]);
        wanted[i] = float(target[i]);
    }
    // Eight independent batch estimates of the variance, as bdpm writes them, and their mean.
    std::vector<std::vector<float>> batches(8, std::vector<float>(kPixels));
    for (int i = 0; i < kPixels; ++i) {
        const double exact =
            varianceScale * bdpm::varianceExact(m.V[i], m.B[i], m.C[i], lightPaths, integer[i]);
        double sum = 0;
        for (std::vector<float>& batch : batches) {
            batch[i] = float(exact * (1 + noise(rng)));
            sum += batch[i];
        }
        variance[i] = float(sum / batches.size());
    }
    image.channels = {{"mean", mean},           {"variance", variance},
                      {"mean_stderr", mean},    {"N_C", used},
                      {"N_C_target", wanted},   {"iterations", std::vector<float>(kPixels, 64)},
                      {"object_id", m.objectId}};
    for (size_t batch = 0; batch < batches.size(); ++batch)
        image.channels["variance_batch" + std::to_string(batch)] = batches[batch];
    bdpm::writeExr(dir + "/render.exr", image);
    const bdpm::PartialTimes tau = bdpm::partialTimes(m.sums.tL, lightPaths, m.tC, m.tM, integer);
    bdpm::Json json = bdpm::Json::object();
    json["objects"] = objectsJson();
    json["parameters"]["light_paths"] = lightPaths;
    double meanUsed = 0;
    for (double n : integer) meanUsed += n / kPixels;
    json["mean_camera_rays_used"] = meanUsed;
    bdpm::Json iterations = bdpm::Json::array();
    for (int k = 0; k < 8; ++k) {
        const double jitter = 1 + 0.01 * (k % 2 ? 1 : -1);  // timer noise of 1 %
        bdpm::Json it = bdpm::Json::object();
        it["T_L"] = tau.light * jitter;
        it["T_C"] = tau.camera * jitter;
        it["T_M"] = tau.merge * jitter;
        it["wall"] = tau.total() * jitter;
        iterations.push(it);
    }
    json["iterations"] = iterations;
    bdpm::writeFileAtomic(dir + "/render.json", json.dump());
}

void writeOptimal(const std::string& dir, const Model& m, double meanRays) {
    makeDir(dir);
    const double lightPaths = bdpm::optimalLightPaths(m.sums, meanRays);
    const bdpm::CameraRayMap map = bdpm::cameraRayMap(m.V, m.B, std::round(lightPaths), meanRays);
    bdpm::ExrImage image;
    image.width = image.height = kSize;
    image.channels["N_C_real"] = std::vector<float>(map.rays.begin(), map.rays.end());
    image.channels["object_id"] = m.objectId;
    bdpm::writeExr(dir + "/optimal.exr", image);
    bdpm::Json json = bdpm::Json::object();
    json["n_C"] = meanRays;
    json["light_paths"] = std::round(lightPaths);
    json["light_paths_real"] = lightPaths;
    json["sigma_predicted"] = bdpm::sigmaMin(m.sums, meanRays);
    json["sigma_inf"] = bdpm::sigmaInf(m.sums);
    bdpm::writeFileAtomic(dir + "/optimal.json", json.dump());
}

std::vector<double> mapFor(const Model& m, double lightPaths, double meanRays) {
    return bdpm::cameraRayMap(m.V, m.B, lightPaths, meanRays).rays;
}

// One radius folder of a consistent experiment.
void writeRadius(const std::string& dir, const Model& m, unsigned seed) {
    makeDir(dir);
    for (const char* name : {"/estimate", "/estimate_check"}) {
        makeDir(dir + name);
        bdpm::ExrImage coeffs;
        coeffs.width = coeffs.height = kSize;
        auto f = [](const std::vector<double>& v, double scale) {
            std::vector<float> out;
            for (double x : v) out.push_back(float(x * scale));
            return out;
        };
        coeffs.channels = {{"V", f(m.V, 1)},           {"B", f(m.B, 1)},           {"C", f(m.C, 1)},
                           {"V_stderr", f(m.V, 0.01)}, {"B_stderr", f(m.B, 0.01)}, {"C_stderr", f(m.C, 0.01)},
                           {"object_id", m.objectId}};
        bdpm::writeExr(dir + name + "/coeffs.exr", coeffs);
    }
    makeDir(dir + "/timing");
    bdpm::Json timing = bdpm::Json::object();
    bdpm::addTimingSums(timing, m.sums);
    bdpm::addSmoothing(timing, bdpm::SmoothingSettings());
    bdpm::writeFileAtomic(dir + "/timing/timing.json", timing.dump());
    bdpm::ExrImage timingImage;
    timingImage.width = timingImage.height = kSize;
    timingImage.channels["t_C"] = std::vector<float>(m.tC.begin(), m.tC.end());
    timingImage.channels["t_M"] = std::vector<float>(m.tM.begin(), m.tM.end());
    bdpm::writeExr(dir + "/timing/timing.exr", timingImage);

    writeOptimal(dir + "/optimal", m, 5);
    const double lightPaths = std::round(bdpm::optimalLightPaths(m.sums, 5));
    writeRender(dir + "/render_optimal", m, lightPaths, mapFor(m, lightPaths, 5), seed + 1);
    writeRender(dir + "/render_uniform", m, lightPaths, std::vector<double>(kPixels, 5), seed + 2);
    writeRender(dir + "/render_nl_third", m, std::round(lightPaths / 3),
                mapFor(m, std::round(lightPaths / 3), 5), seed + 3);
    writeRender(dir + "/render_nl_triple", m, 3 * lightPaths, mapFor(m, 3 * lightPaths, 5), seed + 4);
    for (double n : kSweep) {
        const std::string tag = "nc" + std::to_string(int(n));
        writeOptimal(dir + "/opt_" + tag, m, n);
        const double nl = std::round(bdpm::optimalLightPaths(m.sums, n));
        writeRender(dir + "/render_" + tag, m, nl, mapFor(m, nl, n), seed + 10 + unsigned(n));
    }
    // The timing replicates of the time sums and of the compared renders: the same times (a machine that does
    // not drift).
    std::system(("cp -r '" + dir + "/timing' '" + dir + "/time_timing'").c_str());
    for (const char* name : kComparedRenders) {
        makeDir(dir + "/time_" + name);
        std::system(("cp '" + dir + "/" + name + "/render.json' '" + dir + "/time_" + name + "/'").c_str());
    }
}

std::string makeFolder(const std::string& name) {
    const std::string out = std::string(BDPM_BINARY_DIR) + "/test_verify_" + name;
    std::system(("rm -rf '" + out + "'").c_str());
    makeDir(out);
    writeRadius(out + "/R0.0083", makeModel(1), 10);
    writeRadius(out + "/R0.0015", makeModel(5), 100);
    bdpm::Json manifest = bdpm::Json::object();
    manifest["profile"] = "synthetic";
    manifest["scene"] = "synthetic";
    manifest["radii"] = bdpm::Json(std::vector<double>{0.0083, 0.0015});
    manifest["sweep"] = bdpm::Json(kSweep);
    bdpm::writeFileAtomic(out + "/profile.json", manifest.dump());
    return out;
}

struct Verdict {
    int status = -1;
    std::string output;
    bool failed(const std::string& claim) const { return output.find("FAIL  " + claim) != std::string::npos; }
    int failures() const {
        int count = 0;
        for (size_t at = output.find("FAIL  "); at != std::string::npos; at = output.find("FAIL  ", at + 1))
            ++count;
        return count;
    }
};

Verdict check(const std::string& folder) {
    Verdict v;
    FILE* pipe = popen(
        ("'" + std::string(BDPM_BINARY_DIR) + "/bdpm-verify' check '" + folder + "' 2>&1").c_str(), "r");
    REQUIRE(pipe != nullptr);
    char buffer[4096];
    while (fgets(buffer, sizeof buffer, pipe)) v.output += buffer;
    const int status = pclose(pipe);
    v.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return v;
}

void scaleVariance(const std::string& exrPath, double factor, bool makeNaN = false) {
    bdpm::ExrImage image = bdpm::readExr(exrPath);
    for (auto& [name, values] : image.channels)
        if (name.rfind("variance", 0) == 0)
            for (float& v : values) v = float(v * factor);
    if (makeNaN) image.channels.at("variance")[kPixels / 2 + 3] = NAN;
    bdpm::writeExr(exrPath, image);
}

// Multiplies every time of a render.json (a machine that ran that render faster or slower).
void scaleTimes(const std::string& jsonPath, double factor) {
    bdpm::Json json = bdpm::readJsonFile(jsonPath);
    bdpm::Json iterations = bdpm::Json::array();
    for (const bdpm::Json& it : json.at("iterations").items()) {
        bdpm::Json scaled = it;
        for (const char* key : {"T_L", "T_C", "T_M", "wall"}) scaled[key] = it.at(key).number() * factor;
        iterations.push(scaled);
    }
    json["iterations"] = iterations;
    bdpm::writeFileAtomic(jsonPath, json.dump());
}

}  // namespace

TEST_CASE("the consistent synthetic experiment passes every claim", "[verify]") {
    const Verdict v = check(makeFolder("good"));
    INFO(v.output);
    CHECK(v.status == 0);
    CHECK(v.failures() == 0);
}

TEST_CASE("N_C(p) uniform but labelled optimal fails homogeneity and the baseline comparison", "[verify]") {
    const std::string out = makeFolder("uniform_as_optimal");
    const Model m = makeModel(1);
    const double lightPaths = std::round(bdpm::optimalLightPaths(m.sums, 5));
    writeRender(out + "/R0.0083/render_optimal", m, lightPaths, std::vector<double>(kPixels, 5), 11);
    const Verdict v = check(out);
    INFO(v.output);
    CHECK(v.status == 1);
    CHECK(v.failed("2 homogeneity"));
    CHECK(v.output.find("is not the map (5)") != std::string::npos);
    // The optimal render is now the baseline itself: its worst-pixel noise ratio is 1, not > 1.
    CHECK(v.failed("7 optimal beats uniform"));
    CHECK(!v.failed("1 prediction"));
    CHECK(!v.failed("3 monotone"));
    CHECK(!v.failed("5 timing model"));
}

TEST_CASE("merge time left out of the timing sums fails the timing model only", "[verify]") {
    const std::string out = makeFolder("no_merge_time");
    for (const char* folder : {"/R0.0083/timing", "/R0.0083/time_timing"}) {
        bdpm::Json timing = bdpm::readJsonFile(out + folder + "/timing.json");
        timing["hat_A_tM"] = 0.0;
        timing["hat_B_tM"] = 0.0;
        bdpm::writeFileAtomic(out + folder + "/timing.json", timing.dump());
    }
    const Verdict v = check(out);
    INFO(v.output);
    CHECK(v.status == 1);
    CHECK(v.failed("5 timing model"));
    CHECK(v.output.find("departs from (9)") != std::string::npos);
    CHECK(v.failures() == 1);
}

TEST_CASE("a sweep in which sigma rises with n_C fails monotone only", "[verify]") {
    const std::string out = makeFolder("rising_sweep");
    scaleVariance(out + "/R0.0083/render_nc50/render.exr", 4.0);
    const Verdict v = check(out);
    INFO(v.output);
    CHECK(v.status == 1);
    CHECK(v.failed("3 monotone"));
    CHECK(v.output.find("rises with n_C") != std::string::npos);
    CHECK(v.failures() == 1);
}

TEST_CASE("sigma a third lower at 3 N_L* fails the wide optimum only", "[verify]") {
    // The optimum misplaced: three times the light paths give clearly less noise in the same time. The
    // renders keep the model's time, so the time scatter is the timers' 1 % and cannot excuse it.
    const std::string out = makeFolder("misplaced_optimum");
    scaleVariance(out + "/R0.0083/render_nl_triple/render.exr", 0.6);
    const Verdict v = check(out);
    INFO(v.output);
    CHECK(v.status == 1);
    CHECK(v.failed("4 wide optimum"));
    CHECK(v.output.find("below sigma at N_L* beyond errors") != std::string::npos);
    CHECK(v.failures() == 1);
}

TEST_CASE("a render timed during a burst of speed is corrected by its replicate and widens the errors",
          "[verify]") {
    // render_nl_triple ran twice as fast as the machine's usual speed, its replicate did not: alone, its
    // sigma would seem a third lower than at N_L*, a misplaced optimum. The geometric mean of the two times
    // halves the error (log 2 / 2), and the scatter of the log ratios over the 8 compared renders (half of
    // their standard deviation, 0.12) enters the errors of claims 3, 4 and 7. (Claim 7's margin in this
    // model, a ratio of 1.27, is within such errors, and is not asserted.)
    const std::string out = makeFolder("speed_burst");
    scaleTimes(out + "/R0.0083/render_nl_triple/render.json", 0.5);
    const Verdict v = check(out);
    INFO(v.output);
    CHECK(v.output.find("time scatter 0.12") != std::string::npos);
    for (const char* claim :
         {"1 prediction", "2 homogeneity", "3 monotone", "4 wide optimum", "5 timing model"})
        CHECK(!v.failed(claim));
}

TEST_CASE("a missing timing replicate is an input error naming the file", "[verify]") {
    const std::string out = makeFolder("missing_replicate");
    std::remove((out + "/R0.0015/time_render_nc20/render.json").c_str());
    const Verdict v = check(out);
    INFO(v.output);
    CHECK(v.status == 2);
    CHECK(v.output.find("time_render_nc20/render.json: missing file") != std::string::npos);
}

TEST_CASE("a sweep with fewer than 3 rays in every pixel cannot show monotone and fails it", "[verify]") {
    const std::string out = makeFolder("no_pixels_to_judge");
    const std::string path = out + "/R0.0083/render_nc5/render.exr";
    bdpm::ExrImage image = bdpm::readExr(path);
    for (float& rays : image.channels.at("N_C")) rays = 2;
    bdpm::writeExr(path, image);
    const Verdict v = check(out);
    INFO(v.output);
    CHECK(v.status == 1);
    CHECK(v.failed("3 monotone"));
    CHECK(v.output.find("cannot be judged: R=0.0083: fewer than 16 pixels") != std::string::npos);
}

TEST_CASE("a variance map scaled by 2 against its prediction fails prediction only", "[verify]") {
    const std::string out = makeFolder("variance_times_two");
    scaleVariance(out + "/R0.0015/render_uniform/render.exr", 2.0);
    const Verdict v = check(out);
    INFO(v.output);
    CHECK(v.status == 1);
    CHECK(v.failed("1 prediction"));
    CHECK(v.output.find("differs from its prediction") != std::string::npos);
    CHECK(v.failures() == 1);
}

TEST_CASE("a missing file is an input error naming the file", "[verify]") {
    const std::string out = makeFolder("missing_file");
    std::remove((out + "/R0.0083/render_nl_third/render.json").c_str());
    const Verdict v = check(out);
    INFO(v.output);
    CHECK(v.status == 2);
    CHECK(v.output.find("render_nl_third/render.json: missing file") != std::string::npos);
}

TEST_CASE("a NaN in a map is an input error naming the file and pixel", "[verify]") {
    const std::string out = makeFolder("nan_in_map");
    scaleVariance(out + "/R0.0083/render_optimal/render.exr", 1.0, true);
    const Verdict v = check(out);
    INFO(v.output);
    CHECK(v.status == 2);
    CHECK(v.output.find(
              "render_optimal/render.exr: channel variance has a non-finite value at pixel (3, 16)") !=
          std::string::npos);
}
