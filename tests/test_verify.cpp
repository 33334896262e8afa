// bdpm-verify fails when it should: synthetic run folders whose truth is known (tests/verify_fixture.h), then
// broken one claim at a time; each break must FAIL its claim and leave the others passing, and data too noisy
// to tell must leave every claim UNDECIDED, never PASS.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <map>
#include <regex>
#include <string>
#include <tuple>

#include "ref/core/error.h"
#include "ref/io/exr_io.h"
#include "ref/io/json.h"
#include "ref/io/run_schema.h"
#include "tests/cli_test_support.h"
#include "tests/verify_fixture.h"
#include "verify/claims.h"
#include "verify/layout.h"
#include "verify/report.h"
#include "verify/statistics.h"

namespace {

using bdpm::fixture::Member;
using bdpm::fixture::RadiusData;
using bdpm::fixture::Run;
using bdpm::fixture::RunOptions;
using bdpm::verify::Verdict;

std::string folder(const std::string& name) { return std::string(BDPM_BINARY_DIR) + "/test_verify_" + name; }

// Writes the run and judges it: claim id (with its radius) -> verdict.
std::map<std::string, Verdict> judge(const Run& run, const std::string& name) {
    const std::string out = folder(name);
    bdpm::fixture::writeRun(run, out);
    std::map<std::string, Verdict> verdicts;
    for (const bdpm::verify::ClaimResult& c : bdpm::verify::evaluateClaims(out).claims) {
        const std::string id = c.id + (c.where.empty() ? "" : " " + c.where);
        verdicts[id] = c.verdict;
        UNSCOPED_INFO(id << " " << bdpm::verify::verdictName(c.verdict) << ": " << c.statistic);
    }
    return verdicts;
}

// Every claim of the run is PASS but those in `failing` (FAIL) and `skipped` (SKIP). By default 1c (no light
// term), 6 (one radius) and 9c (a 32x32 image has 10 worst pixels, under 9c's 100) are skipped.
void requireVerdicts(const std::map<std::string, Verdict>& verdicts, const std::vector<std::string>& failing,
                     const std::vector<std::string>& skipped = {"1c R=0.0083", "6", "9c R=0.0083"}) {
    for (const auto& [id, verdict] : verdicts) {
        const bool fails = std::find(failing.begin(), failing.end(), id) != failing.end();
        const bool skips = std::find(skipped.begin(), skipped.end(), id) != skipped.end();
        INFO(id);
        CHECK(bdpm::verify::verdictName(verdict) == std::string(fails ? "FAIL" : skips ? "SKIP" : "PASS"));
    }
}

RadiusData& first(Run& run) { return run.radii.front(); }

double cpuOf(const Member& m) { return m.cpuLight + m.cpuCamera + m.cpuMerge; }

}  // namespace

TEST_CASE("verify: the consistent synthetic experiment passes every claim", "[verify]") {
    requireVerdicts(judge(bdpm::fixture::makeRun({}), "consistent"), {});
}

TEST_CASE("verify: with two radii and a light term, the small radius and C are judged and pass", "[verify]") {
    RunOptions options;
    options.twoRadii = true;
    options.lightTerm = true;
    requireVerdicts(judge(bdpm::fixture::makeRun(options), "two_radii"), {}, {"9c R=0.0083", "9c R=0.0015"});
}

TEST_CASE("verify: V 25 % too large in the prediction fails 1a alone", "[verify]") {
    // The independent estimate's V is what (D) predicts with; only the cells where V dominates (the ceiling)
    // move by the full 25 %.
    Run run = bdpm::fixture::makeRun({});
    for (size_t p = 0; p < first(run).V.size(); ++p)
        if (first(run).objectId[p] == 1) first(run).checkScale[p] = 1.25;
    requireVerdicts(judge(run, "break_1a"), {"1a R=0.0083"});
}

TEST_CASE("verify: B 20 % too large in the prediction fails 1b alone", "[verify]") {
    Run run = bdpm::fixture::makeRun({});
    for (size_t p = 0; p < first(run).V.size(); ++p)
        if (first(run).objectId[p] == 2 || first(run).objectId[p] == 0) first(run).checkScale[p] = 1.2;
    requireVerdicts(judge(run, "break_1b"), {"1b R=0.0083"});
}

TEST_CASE("verify: C twice too large where it matters fails 1c alone", "[verify]") {
    RunOptions options;
    options.lightTerm = true;
    Run run = bdpm::fixture::makeRun(options);
    for (double& s : first(run).checkLightTermScale) s = 2;
    requireVerdicts(judge(run, "break_1c"), {"1c R=0.0083"}, {"6", "9c R=0.0083"});
}

TEST_CASE("verify: a prediction wrong block by block but right on average fails 1d alone", "[verify]") {
    // A checkerboard of blocks of width/8 with the prediction 40 % high and 40 % low: region sums hardly
    // move.
    Run run = bdpm::fixture::makeRun({});
    const int size = run.options.size, side = size / 8;
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x)
            first(run).checkScale[y * size + x] = ((x / side + y / side) % 2) ? 1.4 : 0.6;
    requireVerdicts(judge(run, "break_1d"), {"1d R=0.0083"});
}

TEST_CASE("verify: the ceiling 2.5 times noisier at n_C = 50 fails 2a alone", "[verify]") {
    // In nc50 and its N_L variants alike, so that the wide optimum's ratios do not move.
    Run run = bdpm::fixture::makeRun({});
    for (const char* name : {"nc50", "nc50_nl_third", "nc50_nl_triple"}) {
        Member& m = first(run).member(name);
        for (size_t p = 0; p < m.variance.size(); ++p)
            if (first(run).objectId[p] == 1) m.variance[p] *= 2.5;
    }
    requireVerdicts(judge(run, "break_2a"), {"2a R=0.0083"});
}

TEST_CASE("verify: uniform rays labelled optimal fail 2b", "[verify]") {
    // The optimal member's noise made that of uniform rays (region means kept): 2b sees no gain.
    Run run = bdpm::fixture::makeRun({});
    Member& optimal = first(run).member("optimal");
    const Member& uniform = first(run).member("uniform");
    double optimalSum = 0, uniformSum = 0;
    for (size_t p = 0; p < optimal.variance.size(); ++p)
        optimalSum += optimal.variance[p], uniformSum += uniform.variance[p];
    for (size_t p = 0; p < optimal.variance.size(); ++p)
        optimal.variance[p] = uniform.variance[p] * optimalSum / uniformSum;
    // The noise of optimal no longer follows (D) with its rays: 1a, 1b, 1d and 2c read it too.
    const auto verdicts = judge(run, "break_2b");
    CHECK(verdicts.at("2b R=0.0083") == Verdict::Fail);
}

TEST_CASE("verify: pixels that rounding served as if it had not fail 2c", "[verify]") {
    // Where paper rounding raised N_C(p) above x < 3, the noise is set to what x rays would give.
    Run run = bdpm::fixture::makeRun({});
    RadiusData& d = first(run);
    Member& optimal = d.member("optimal");
    for (size_t p = 0; p < optimal.variance.size(); ++p) {
        const double x = optimal.target[p];
        if (x > 0 && x < 3 && optimal.used[p] > x) optimal.variance[p] *= optimal.used[p] / x;
    }
    // Claim 1 pools these pixels with the others of optimal's cells (2c is (D) restricted to them): 1a, the
    // ceiling's V-dominated cell, may move with them.
    const auto verdicts = judge(run, "break_2c");
    CHECK(verdicts.at("2c R=0.0083") == Verdict::Fail);
    for (const auto& [id, verdict] : verdicts)
        if (id != "2c R=0.0083" && id != "1a R=0.0083" && id != "1d R=0.0083")
            CHECK(verdict != Verdict::Fail);
}

TEST_CASE("verify: a reversed sweep and a flat sweep fail 3 alone", "[verify]") {
    for (const bool flat : {false, true}) {
        Run run = bdpm::fixture::makeRun({});
        RadiusData& d = first(run);
        // sigma(n_C) made to rise as (S) falls (reversed), or constant (flat), by scaling each member's
        // noise.
        const Member& last = d.member("nc50_frac");
        const double lastSigma = (last.cpuLight + last.cpuCamera + last.cpuMerge);
        for (const char* name : {"nc0.5_frac", "nc1_frac", "nc2_frac", "nc5_frac", "nc50_frac"}) {
            Member& m = d.member(name);
            double mean = 0, lastMean = 0;
            for (size_t p = 0; p < m.variance.size(); ++p)
                mean += m.variance[p], lastMean += last.variance[p];
            const double sigma = mean * (m.cpuLight + m.cpuCamera + m.cpuMerge);
            const double target = lastMean * lastSigma * (flat ? 1.0 : lastMean * lastSigma / sigma);
            bdpm::fixture::scaleVariance(m, target / sigma);
        }
        requireVerdicts(judge(run, flat ? "break_3_flat" : "break_3_reversed"), {"3 R=0.0083"});
    }
}

TEST_CASE("verify: sigma 40 % lower at 3 N_L* fails 4a (n_C = 5) and 4b (n_C = 50) alone", "[verify]") {
    for (const char* name : {"nc5_nl_triple", "nc50_nl_triple"}) {
        Run run = bdpm::fixture::makeRun({});
        bdpm::fixture::scaleTime(first(run).member(name), 0.6);
        const std::string id = std::string(name) == "nc5_nl_triple" ? "4a R=0.0083" : "4b R=0.0083";
        requireVerdicts(judge(run, std::string("break_") + name), {id});
    }
}

namespace {

// The factors claim 4 prints for its 3 N_L* member at n_C = 50: noise/(D) and time/(9') there and at N_L*.
struct PrintedFactors {
    double noise = NAN, noiseAtOptimum = NAN, time = NAN, timeAtOptimum = NAN;
};
PrintedFactors factorsAtTriple(const Run& run, const std::string& name) {
    const std::string out = folder(name);
    bdpm::fixture::writeRun(run, out);
    std::string statistic;
    for (const bdpm::verify::ClaimResult& c : bdpm::verify::evaluateClaims(out).claims)
        if (c.id == "4b") statistic = c.statistic;
    INFO(statistic);
    const std::regex entry(
        R"(N_L=[0-9.e+]+: sigma/sigma\* [0-9.]+, \(S'\) [0-9.]+ \(noise/\(D\) ([0-9.]+) vs )"
        R"(([0-9.]+), time/\(9'\) ([0-9.]+) vs ([0-9.]+)\))");
    PrintedFactors factors;
    // The second entry is the 3 N_L* member's.
    int entries = 0;
    for (auto it = std::sregex_iterator(statistic.begin(), statistic.end(), entry);
         it != std::sregex_iterator(); ++it, ++entries)
        factors = {std::stod((*it)[1]), std::stod((*it)[2]), std::stod((*it)[3]), std::stod((*it)[4])};
    REQUIRE(entries == 2);
    return factors;
}

}  // namespace

TEST_CASE("verify: claim 4 puts a departure of the time and of the noise in the factor it came from",
          "[verify]") {
    // The fixture's times are exact and its variances fixed by seed, so scaling one member's time or variance
    // scales its printed factor by the same amount. The tolerance 0.003 covers the two printed values'
    // rounding to 3 decimals (0.0005 each, over values near 0.6-1.5).
    const PrintedFactors consistent = factorsAtTriple(bdpm::fixture::makeRun({}), "factors_consistent");
    struct Departure {
        const char* name;
        bool ofTime;  // the time scaled, or else the variance
        double factor;
    };
    for (const Departure& departure :
         {Departure{"factors_time", true, 0.6}, Departure{"factors_noise", false, 1.5}}) {
        INFO(departure.name);
        Run run = bdpm::fixture::makeRun({});
        Member& triple = first(run).member("nc50_nl_triple");
        if (departure.ofTime)
            bdpm::fixture::scaleTime(triple, departure.factor);
        else
            bdpm::fixture::scaleVariance(triple, departure.factor);
        const PrintedFactors moved = factorsAtTriple(run, departure.name);
        const double ratio = departure.ofTime ? moved.time / consistent.time : moved.noise / consistent.noise;
        CHECK(std::fabs(ratio - departure.factor) <= 0.003);
        CHECK((departure.ofTime ? moved.noise == consistent.noise : moved.time == consistent.time));
        CHECK(moved.noiseAtOptimum == consistent.noiseAtOptimum);
        CHECK(moved.timeAtOptimum == consistent.timeAtOptimum);
    }
}

TEST_CASE("verify: an iteration 40 % slower than (9) at n_C = 20 fails 5a alone", "[verify]") {
    Run run = bdpm::fixture::makeRun({});
    bdpm::fixture::scaleTime(first(run).member("nc20"), 1.4);
    requireVerdicts(judge(run, "break_5a"), {"5a R=0.0083"});
}

TEST_CASE("verify: rounding that costs no time fails 5b alone", "[verify]") {
    // The fractional render as slow as the paper-rounded one, though it traces fewer rays.
    Run run = bdpm::fixture::makeRun({});
    Member& paper = first(run).member("nc0.5");
    Member& fractional = first(run).member("nc0.5_frac");
    bdpm::fixture::scaleTime(fractional,
                             (paper.cpuLight + paper.cpuCamera + paper.cpuMerge) /
                                 (fractional.cpuLight + fractional.cpuCamera + fractional.cpuMerge));
    requireVerdicts(judge(run, "break_5b"), {"5b R=0.0083"});
}

TEST_CASE("verify: rounding's time judged at the small n_C however dear the largest renders' work is",
          "[verify]") {
    // A machine whose caches no longer hold the largest render's photons: its camera and merge work costs
    // 20 % more per unit than the small renders' (twice the 9 % of the Cornell box's n_C = 50 render on
    // `make run` of 03c4bdf). (2) with counted work is linear, so no fit matches both ends. Fitted in
    // seconds, the n_C = 50 render (100 times the time of n_C = 0.5) sets the unit costs, the constant goes
    // negative and 5b's modelled ratio grows: beta 0.52 here at 10 %, 0.41 on that `make run`, FAIL here at
    // 20 %. Fitted in relative residuals, the small members keep their say and beta stays near 1.
    Run run = bdpm::fixture::makeRun({});
    Member& largest = first(run).member("nc50_frac");
    largest.cpuCamera *= 1.2;
    largest.cpuMerge *= 1.2;
    requireVerdicts(judge(run, "dear_large_5b"), {});
}

TEST_CASE("verify: (9) further off at n_C = 50 than at 0.5 fails 5c alone", "[verify]") {
    // n_C = 50 and its N_L variants 20 % slower (5a's band is 25 %; the ratios of 4b do not move), both
    // renders at n_C = 0.5 20 % faster (their ratio, which 5b judges, does not move): measured/(9) 1.13 at
    // n_C = 0.5 against 1.2 at 50.
    Run run = bdpm::fixture::makeRun({});
    for (const char* name : {"nc50", "nc50_nl_third", "nc50_nl_triple"})
        bdpm::fixture::scaleTime(first(run).member(name), 1.2);
    for (const char* name : {"nc0.5", "nc0.5_frac"})
        bdpm::fixture::scaleTime(first(run).member(name), 1 / 1.2);
    requireVerdicts(judge(run, "break_5c"), {"5c R=0.0083"});
}

TEST_CASE("verify: a smaller radius that needs fewer light paths fails 6", "[verify]") {
    RunOptions options;
    options.twoRadii = true;
    Run run = bdpm::fixture::makeRun(options);
    // The small radius's timing runs at N_L,high ten times faster in their merge phase: hat(B t_M) grows
    // relatively at the large radius, and N_L* of the small one falls below.
    for (const char* name : {"timing_A", "timing_A_low", "timing_A_few"})
        bdpm::fixture::scaleTime(run.radii[1].member(name), 0.1);
    const auto verdicts = judge(run, "break_6");
    CHECK(verdicts.at("6") == Verdict::Fail);
}

TEST_CASE("verify: uniform rays four times faster fail 7 alone", "[verify]") {
    Run run = bdpm::fixture::makeRun({});
    bdpm::fixture::scaleTime(first(run).member("uniform"), 0.25);
    requireVerdicts(judge(run, "break_7"), {"7 R=0.0083"});
}

TEST_CASE("verify: noise that grows less homogeneous with n_C fails 8a alone", "[verify]") {
    // A checkerboard of blocks 3x noisier and 10x quieter at n_C = 50 and its variants alike (so the regions
    // and the N_L ratios keep theirs).
    Run run = bdpm::fixture::makeRun({});
    const int size = run.options.size, side = size / 16;
    for (const char* name : {"nc50", "nc50_nl_third", "nc50_nl_triple"}) {
        Member& m = first(run).member(name);
        for (int y = 0; y < size; ++y)
            for (int x = 0; x < size; ++x)
                m.variance[y * size + x] *= ((x / side + y / side) % 2) ? 3.0 : 0.1;
    }
    requireVerdicts(judge(run, "break_8a"), {"8a R=0.0083"});
}

TEST_CASE("verify: a small box noisier than the walls fails 8b alone", "[verify]") {
    // At n_C = 50 only; the small box is a minority region of 2a and outside 4b's pixels (N_C(p) < 3).
    Run run = bdpm::fixture::makeRun({});
    Member& m = first(run).member("nc50");
    for (size_t p = 0; p < m.variance.size(); ++p)
        if (first(run).objectId[p] == 3) m.variance[p] *= 4;
    requireVerdicts(judge(run, "break_8b"), {"8b R=0.0083"});
}

TEST_CASE("verify: beyond the paper, each objective that loses on its own measure fails 9a, 9b, 9c alone",
          "[verify]") {
    // rms twice slower: it no longer reaches the RMS target first; likewise relative; rms twice faster: it
    // beats the paper's rays on the worst pixels too.
    const std::vector<std::tuple<const char*, double, const char*>> breaks = {
        {"rms", 2.0, "9a R=0.0083"}, {"relative", 3.0, "9b R=0.0083"}, {"rms", 0.5, "9c R=0.0083"}};
    // 9c needs 100 worst pixels: a 112x112 image (125).
    RunOptions large;
    large.size = 112;
    for (const auto& [name, factor, id] : breaks) {
        Run run = bdpm::fixture::makeRun(id[1] == 'c' ? large : RunOptions{});
        bdpm::fixture::scaleTime(first(run).member(name), factor);
        requireVerdicts(judge(run, std::string("break_") + id[0] + id[1]), {id},
                        id[1] == 'c' ? std::vector<std::string>{"1c R=0.0083", "6"}
                                     : std::vector<std::string>{"1c R=0.0083", "6", "9c R=0.0083"});
    }
    // Unbroken and large enough, 9c passes; on a 32x32 image (10 worst pixels) it is skipped.
    CHECK(judge(bdpm::fixture::makeRun(large), "large").at("9c R=0.0083") == Verdict::Pass);
    CHECK(judge(bdpm::fixture::makeRun({}), "small").at("9c R=0.0083") == Verdict::Skip);
}

namespace {

double sumOf(const std::vector<double>& values) {
    double sum = 0;
    for (double v : values) sum += v;
    return sum;
}

// Multiplies the variance of the pixels of `region` (-1: all) in the named members.
void scaleRegion(RadiusData& d, const std::vector<std::string>& names, int region, double factor) {
    for (const std::string& name : names) {
        Member& m = d.member(name);
        for (size_t p = 0; p < m.variance.size(); ++p)
            if (region < 0 || static_cast<int>(d.objectId[p]) == region) m.variance[p] *= factor;
    }
}

// Multiplies the variance of the cells (member, region) where V (or B) is at least half of (D).
void scaleDominated(RadiusData& d, const std::vector<std::string>& names, bool byV, double factor) {
    for (const std::string& name : names) {
        Member& m = d.member(name);
        for (int region = 0; region < 4; ++region) {
            double v = 0, b = 0;
            for (size_t p = 0; p < m.variance.size(); ++p)
                if (static_cast<int>(d.objectId[p]) == region)
                    v += d.V[p] / (m.lightPaths * m.used[p]),
                        b += (1 - 1 / m.lightPaths) * d.B[p] / m.used[p];
            if ((byV ? v : b) < 0.5 * (v + b)) continue;
            for (size_t p = 0; p < m.variance.size(); ++p)
                if (static_cast<int>(d.objectId[p]) == region) m.variance[p] *= factor;
        }
    }
}

// Each claim with its truth put on the edge of its band: whatever the noise, the data cannot show it inside
// (PASS) or outside (FAIL), so the verdict must be UNDECIDED.
struct EdgeCase {
    const char* id;
    RunOptions options;
    std::function<void(Run&)> toEdge;
};

std::vector<EdgeCase> edgeCases() {
    // Noise well above the fixture's own departures from the edges (the rounding inside its maps), so that
    // only the edge itself decides.
    RunOptions plain;
    plain.batchNoise = 1.0;
    plain.timeNoise = 0.1;
    RunOptions lightTerm = plain, sameRadii = plain, noisyTime = plain;
    lightTerm.lightTerm = true;
    sameRadii.twoRadii = true;
    // 5b at n_C = 0.5 measures a 30 % time ratio: the times' noise must swamp the counted-work model's 1.4 %
    // departure from the fixture's (2') (beta 0.986 unbroken).
    noisyTime.timeNoise = 0.5;
    // 9c: 100 worst pixels need 112x112; with the batches' noise small the worst pixels chosen are the
    // truth's, so the edge is where the truth's worst 1 % are equal, and the times' noise makes the standard
    // error.
    RunOptions large = noisyTime;
    large.size = 112;
    large.batchNoise = 0.02;
    const std::vector<std::string> claim1 = {"optimal",       "uniform", "nc5_nl_third",
                                             "nc5_nl_triple", "nc10",    "nc20"};
    return {
        // The ceiling is every V-dominated cell of the fixture; the floor, walls and small box the
        // B-dominated.
        {"1a R=0.0083", plain, [claim1](Run& r) { scaleDominated(first(r), claim1, true, 1.1); }},
        {"1b R=0.0083", plain, [claim1](Run& r) { scaleDominated(first(r), claim1, false, 1.1); }},
        {"1c R=0.0083", lightTerm,
         [](Run& r) {
             for (const char* name :
                  {"optimal", "uniform", "nc5_nl_third", "nc5_nl_triple", "nc10", "nc20"}) {
                 Member& m = first(r).member(name);
                 for (size_t p = 0; p < m.variance.size(); ++p)
                     if (first(r).C[p] > 0) m.variance[p] *= 1.1;
             }
         }},
        {"1d R=0.0083", plain,
         [](Run& r) {
             // Blocks of width/8 alternately 20 % above and below the prediction: mean square error 0.04.
             const int size = r.options.size, side = size / 8;
             Member& m = first(r).member("optimal");
             for (int y = 0; y < size; ++y)
                 for (int x = 0; x < size; ++x)
                     m.variance[y * size + x] *= ((x / side + y / side) % 2) ? 1.2 : 0.8;
         }},
        {"2a R=0.0083", plain,
         [](Run& r) {
             scaleRegion(first(r), {"nc50", "nc50_nl_third", "nc50_nl_triple"}, 1, 2.25);
         }},
        {"2b R=0.0083", plain,
         [](Run& r) {
             // log sigma of optimal = 0.85 log sigma of uniform: H in the ratio 0.85 exactly.
             Member& optimal = first(r).member("optimal");
             const Member& uniform = first(r).member("uniform");
             for (size_t p = 0; p < optimal.variance.size(); ++p)
                 optimal.variance[p] = std::pow(uniform.variance[p], 0.85);
         }},
        {"2c R=0.0083", plain,
         [](Run& r) {
             // The pixels rounding raised get the noise whose log departure is half the implied one.
             RadiusData& d = first(r);
             Member& m = d.member("optimal");
             double atReal = 0, atInteger = 0;
             for (size_t p = 0; p < m.variance.size(); ++p)
                 if (m.target[p] > 0 && m.target[p] < 3 && m.used[p] > m.target[p]) {
                     atInteger += m.variance[p];
                     atReal += d.V[p] / (m.lightPaths * m.target[p]) +
                               (1 - 1 / m.lightPaths) * d.B[p] / m.target[p];
                 }
             for (size_t p = 0; p < m.variance.size(); ++p)
                 if (m.target[p] > 0 && m.target[p] < 3 && m.used[p] > m.target[p])
                     m.variance[p] *= std::sqrt(atReal / atInteger);
         }},
        {"3 R=0.0083", plain,
         [](Run& r) {
             // Each member's sigma moved to the square root of its (S') ratio: slope 0.5.
             RadiusData& d = first(r);
             const Member& last = d.member("nc50_frac");
             const double lastSigma = sumOf(last.variance) * cpuOf(last);
             for (const char* name : {"nc0.5_frac", "nc1_frac", "nc2_frac", "nc5_frac"}) {
                 Member& m = d.member(name);
                 bdpm::fixture::scaleVariance(m, std::pow(sumOf(m.variance) * cpuOf(m) / lastSigma, -0.5));
             }
         }},
        {"4a R=0.0083", plain,
         [](Run& r) { bdpm::fixture::scaleTime(first(r).member("nc5_nl_triple"), 1.1); }},
        {"4b R=0.0083", plain,
         [](Run& r) { bdpm::fixture::scaleTime(first(r).member("nc50_nl_triple"), 1.1); }},
        {"5a R=0.0083", plain, [](Run& r) { bdpm::fixture::scaleTime(first(r).member("nc20"), 1.25); }},
        {"5b R=0.0083", noisyTime,
         [](Run& r) {
             // The fractional render's time moved so that the measured log ratio is half the modelled one.
             Member& paper = first(r).member("nc0.5");
             Member& fractional = first(r).member("nc0.5_frac");
             bdpm::fixture::scaleTime(fractional, std::sqrt(cpuOf(paper) / cpuOf(fractional)));
         }},
        {"5c R=0.0083", plain,
         [](Run& r) {
             // n_C = 50 as far above (9') as n_C = 0.5 is: the rounding excess of the paper's render at 0.5.
             const double excess = cpuOf(first(r).member("nc0.5")) / cpuOf(first(r).member("nc0.5_frac"));
             for (const char* name : {"nc50", "nc50_nl_third", "nc50_nl_triple"})
                 bdpm::fixture::scaleTime(first(r).member(name), excess);
         }},
        // Two radii with the same scene: N_L* the same at both.
        {"6", sameRadii, [](Run& r) { r.radii[1] = r.radii[0], r.radii[1].radius = 0.0015; }},
        {"7 R=0.0083", plain,
         [](Run& r) {
             // Uniform rays as fast as makes their worst region's sigma equal to the optimal's.
             RadiusData& d = first(r);
             const Member& optimal = d.member("optimal");
             Member& uniform = d.member("uniform");
             double worstOptimal = 0, worstUniform = 0;
             for (int region = 0; region < 4; ++region) {
                 double o = 0, u = 0, n = 0;
                 for (size_t p = 0; p < optimal.variance.size(); ++p)
                     if (static_cast<int>(d.objectId[p]) == region)
                         o += optimal.variance[p], u += uniform.variance[p], n += 1;
                 worstOptimal = std::max(worstOptimal, o / n * cpuOf(optimal));
                 worstUniform = std::max(worstUniform, u / n * cpuOf(uniform));
             }
             bdpm::fixture::scaleTime(uniform, worstOptimal / worstUniform);
         }},
        {"9a R=0.0083", plain,
         [](Run& r) {
             // rms exactly as fast as the paper's rays in mean sigma.
             const Member& optimal = first(r).member("optimal");
             Member& rms = first(r).member("rms");
             bdpm::fixture::scaleTime(
                 rms, sumOf(optimal.variance) * cpuOf(optimal) / (sumOf(rms.variance) * cpuOf(rms)));
         }},
        {"9b R=0.0083", plain,
         [](Run& r) {
             // relative exactly as fast as the paper's rays in mean variance over the squared brightness.
             RadiusData& d = first(r);
             double mean = 0;
             for (double l : d.luminance) mean += l / d.luminance.size();
             auto relative = [&](const Member& m) {
                 double sum = 0;
                 for (size_t p = 0; p < m.variance.size(); ++p)
                     sum += m.variance[p] / std::pow(std::max(d.luminance[p], 0.05 * mean), 2);
                 return sum * cpuOf(m);
             };
             Member& chosen = d.member("relative");
             bdpm::fixture::scaleTime(chosen, relative(d.member("optimal")) / relative(chosen));
         }},
        {"9c R=0.0083", large,
         [](Run& r) {
             // rms as fast as the paper's rays on the mean variance of the worst 1 % of the pixels.
             RadiusData& d = first(r);
             auto worst = [&](const Member& m) {
                 std::vector<double> v = m.variance;
                 const size_t k = std::max<size_t>(1, v.size() / 100);
                 std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k - 1), v.end(),
                                  std::greater<>());
                 double sum = 0;
                 for (size_t i = 0; i < k; ++i) sum += v[i];
                 return sum / k * cpuOf(m);
             };
             Member& rms = d.member("rms");
             bdpm::fixture::scaleTime(rms, worst(d.member("optimal")) / worst(rms));
         }},
        {"8a R=0.0083", plain,
         [](Run& r) {
             // The noise of n_C = 50 as inhomogeneous as that of n_C = 5.
             RadiusData& d = first(r);
             d.member("nc50").variance = d.member("nc5").variance;
         }},
        {"8b R=0.0083", plain,
         [](Run& r) {
             // At n_C = 50 the small box as noisy as the walls.
             RadiusData& d = first(r);
             Member& m = d.member("nc50");
             double box = 0, boxes = 0, walls = 0, wallPixels = 0;
             for (size_t p = 0; p < m.variance.size(); ++p) {
                 if (d.objectId[p] == 3) box += m.variance[p], boxes += 1;
                 if (d.objectId[p] == 2) walls += m.variance[p], wallPixels += 1;
             }
             for (size_t p = 0; p < m.variance.size(); ++p)
                 if (d.objectId[p] == 3) m.variance[p] *= (walls / wallPixels) / (box / boxes);
         }},
    };
}

}  // namespace

namespace {

// At the edge a claim PASSes with probability 5 % by design (its 90 % interval inside the band) and FAILs
// with probability alpha: over three noise seeds it must be UNDECIDED at least twice and never FAIL. The edge
// cases with index = part mod 3, so that CTest runs the three parts side by side.
void checkEdgeCases(size_t part) {
    const std::vector<EdgeCase> cases = edgeCases();
    for (size_t k = part; k < cases.size(); k += 3) {
        const EdgeCase& edge = cases[k];
        int undecided = 0;
        for (unsigned seed : {1u, 2u, 3u}) {
            Run run = bdpm::fixture::makeRun(edge.options);
            run.options.seed = seed;
            edge.toEdge(run);
            std::string name = std::string("edge_") + edge.id;
            std::replace(name.begin(), name.end(), ' ', '_');
            const Verdict verdict = judge(run, name).at(edge.id);
            INFO(edge.id << " seed " << seed);
            CHECK(verdict != Verdict::Fail);
            undecided += verdict == Verdict::Undecided;
        }
        INFO(edge.id);
        CHECK(undecided >= 2);
    }
}

}  // namespace

TEST_CASE("verify: every claim with its truth on the edge of its band is undecided, never failed (1 of 3)",
          "[verify][edge]") {
    checkEdgeCases(0);
}
TEST_CASE("verify: every claim with its truth on the edge of its band is undecided, never failed (2 of 3)",
          "[verify][edge]") {
    checkEdgeCases(1);
}
TEST_CASE("verify: every claim with its truth on the edge of its band is undecided, never failed (3 of 3)",
          "[verify][edge]") {
    checkEdgeCases(2);
}

TEST_CASE("verify: check's status is 0 for PASS and SKIP, 1 with a FAIL, 3 with UNDECIDED but no FAIL",
          "[verify]") {
    bdpm::verify::CheckResult result;
    result.claims.resize(2);
    result.claims[0].verdict = Verdict::Pass;
    result.claims[1].verdict = Verdict::Skip;
    CHECK(bdpm::verify::checkStatus(result) == 0);
    result.claims[1].verdict = Verdict::Undecided;
    CHECK(bdpm::verify::checkStatus(result) == 3);
    result.claims[0].verdict = Verdict::Fail;
    CHECK(bdpm::verify::checkStatus(result) == 1);
}

TEST_CASE("verify: a render that is not what its role says is an input error naming it", "[verify]") {
    // N_L of one member changed (as a folder swapped with another would show).
    Run run = bdpm::fixture::makeRun({});
    const std::string out = folder("role");
    bdpm::fixture::writeRun(run, out);
    const std::string json = bdpm::verify::radiusFolder(out, 0.0083) + "/renders/nc5/render.json";
    bdpm::Json render = bdpm::readJsonFile(json);
    render["parameters"]["light_paths"] = 12345;
    bdpm::writeFileAtomic(json, render.dump());
    CHECK_THROWS_WITH(bdpm::verify::evaluateClaims(out),
                      Catch::Contains("nc5/render.json") && Catch::Contains("N_L"));
}

TEST_CASE("verify: folders swapped end for end are an input error", "[verify]") {
    Run run = bdpm::fixture::makeRun({});
    const std::string out = folder("swapped");
    bdpm::fixture::writeRun(run, out);
    const std::string renders = bdpm::verify::radiusFolder(out, 0.0083) + "/renders/";
    REQUIRE(std::rename((renders + "nc5").c_str(), (renders + "tmp").c_str()) == 0);
    REQUIRE(std::rename((renders + "nc50").c_str(), (renders + "nc5").c_str()) == 0);
    REQUIRE(std::rename((renders + "tmp").c_str(), (renders + "nc50").c_str()) == 0);
    CHECK_THROWS_AS(bdpm::verify::evaluateClaims(out), bdpm::InputError);
}

TEST_CASE("verify: a missing file and a NaN are input errors naming the file", "[verify]") {
    Run run = bdpm::fixture::makeRun({});
    const std::string out = folder("missing");
    bdpm::fixture::writeRun(run, out);
    const std::string exr = bdpm::verify::radiusFolder(out, 0.0083) + "/renders/uniform/render.exr";
    bdpm::ExrImage image = bdpm::readExr(exr);
    image.channels.at(bdpm::run_schema::channel::varianceBatch(3))[17] = NAN;
    bdpm::writeExr(exr, image);
    CHECK_THROWS_WITH(bdpm::verify::evaluateClaims(out), Catch::Contains("uniform/render.exr") &&
                                                             Catch::Contains("variance_batch3") &&
                                                             Catch::Contains("(17, 0)"));
    std::remove(exr.c_str());
    CHECK_THROWS_WITH(bdpm::verify::evaluateClaims(out),
                      Catch::Contains("uniform/render.exr") && Catch::Contains("missing"));
}

TEST_CASE("verify: the three verdicts and their power", "[verify]") {
    using bdpm::verify::Band;
    using bdpm::verify::decide;
    const Band band{-0.1, 0.1};
    // Well inside: PASS; well outside: FAIL; at the edge: UNDECIDED.
    CHECK(decide({0.0, 0.01, 31}, band, 0.001).verdict == Verdict::Pass);
    CHECK(decide({0.3, 0.01, 31}, band, 0.001).verdict == Verdict::Fail);
    CHECK(decide({-0.3, 0.01, 31}, band, 0.001).verdict == Verdict::Fail);
    CHECK(decide({0.1, 0.01, 31}, band, 0.001).verdict == Verdict::Undecided);
    // Noise too large for the band: UNDECIDED even at the centre.
    CHECK(decide({0.0, 0.2, 31}, band, 0.001).verdict == Verdict::Undecided);
    // Power: a truth beyond the band by (t + 1.28) s fails with 90 % probability.
    const bdpm::verify::Decision d = decide({0.0, 0.01, 31}, band, 0.001);
    CHECK(d.detectableBeyond == Approx((d.failT + 1.2815515655446004) * 0.01));
    CHECK(d.failT == Approx(3.63).epsilon(0.02));  // Student t, 31 dof, two-sided 1e-3
}

TEST_CASE("verify: the jackknife standard error of a mean is the standard error", "[verify]") {
    // 32 values 0..31: the leave-one-out means, and the jackknife gives s / sqrt(n) exactly for a mean.
    bdpm::verify::Replicated mean;
    std::vector<double> values;
    for (int k = 0; k < 32; ++k) values.push_back(k * k % 7);
    double total = 0;
    for (double v : values) total += v;
    mean.value = total / 32;
    for (double v : values) mean.leaveOut.push_back((total - v) / 31);
    CHECK(mean.standardError() == Approx(bdpm::verify::summarise(values).stderrOfMean).epsilon(1e-12));
}

TEST_CASE("verify: runs checked together pool every claim's cells: the mean, its se over sqrt 2, one rule",
          "[verify]") {
    // Two runs of the consistent experiment with different noise seeds, each judged alone and then pooled.
    std::vector<std::string> outs;
    std::vector<bdpm::verify::CheckResult> alone;
    for (unsigned seed : {1u, 2u}) {
        RunOptions options;
        options.seed = seed;
        outs.push_back(folder("pool_" + std::to_string(seed)));
        bdpm::fixture::writeRun(bdpm::fixture::makeRun(options), outs.back());
        alone.push_back(bdpm::verify::evaluateClaims(outs.back()));
    }
    const bdpm::verify::CheckResult pooled = bdpm::verify::evaluateClaims(outs);
    REQUIRE(pooled.claims.size() == alone[0].claims.size());
    CHECK(pooled.subClaims == alone[0].subClaims);
    std::map<std::string, Verdict> verdicts;
    for (size_t c = 0; c < pooled.claims.size(); ++c) {
        const bdpm::verify::ClaimResult &p = pooled.claims[c], &a = alone[0].claims[c],
                                        &b = alone[1].claims[c];
        const std::string id = p.id + (p.where.empty() ? "" : " " + p.where);
        INFO(id << ": " << p.statistic);
        verdicts[id] = p.verdict;
        // The claims decided on one cell: the pooled cell is the mean of the runs' and its se theirs over
        // sqrt 2 (equal se's); arithmetic on doubles, so 1e-12.
        const bool oneCell = id.rfind("3 ", 0) == 0 || id.rfind("2b ", 0) == 0 || id.rfind("7 ", 0) == 0 ||
                             id.rfind("8a ", 0) == 0 || id.rfind("5b ", 0) == 0 || id.rfind("5c ", 0) == 0;
        if (!oneCell) continue;
        CHECK(p.estimate.value == Approx(0.5 * (a.estimate.value + b.estimate.value)).epsilon(1e-12));
        CHECK(p.estimate.standardError ==
              Approx(0.5 * std::hypot(a.estimate.standardError, b.estimate.standardError)).epsilon(1e-12));
        CHECK(p.statistic.find("2 runs pooled") == 0);
    }
    // Both runs pass every claim they judge, and so does the pool; the skips stay skips.
    requireVerdicts(verdicts, {});
    // The report of the two shows the pooled verdicts and says which runs it pooled.
    bdpm::verify::writeReport(outs);
    const std::string html = bdpm::test::readText(outs[0] + "/report.html");
    CHECK(html.find("runs of seed 2") != std::string::npos);
    CHECK(html.find("2 runs pooled") != std::string::npos);

    // Runs that are not one experiment with independent seeds are input errors naming the second run.
    bdpm::fixture::writeRun(bdpm::fixture::makeRun(RunOptions{}), folder("pool_same_seed"));
    CHECK_THROWS_WITH(
        bdpm::verify::evaluateClaims(std::vector<std::string>{outs[0], folder("pool_same_seed")}),
        Catch::Contains("pool_same_seed/profile.json") && Catch::Contains("seed 1"));
    RunOptions twoRadii;
    twoRadii.twoRadii = true;
    twoRadii.seed = 3;
    bdpm::fixture::writeRun(bdpm::fixture::makeRun(twoRadii), folder("pool_other"));
    CHECK_THROWS_AS(bdpm::verify::evaluateClaims(std::vector<std::string>{outs[0], folder("pool_other")}),
                    bdpm::InputError);
}
