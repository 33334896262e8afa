// Many machines: the share of iterations each MPI rank renders, a render's iterations taken out of one
// renderer and added in order to another's sums (the same bits), and (built with -DBDPM_MPI=ON) `mpirun -n K
// bdpm estimate`, `bdpm render` and `bdpm timing` against one process.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <set>
#include <string>
#include <vector>

#include "ref/distributed/message.h"
#include "ref/distributed/ranks.h"
#include "ref/io/exr_io.h"
#include "ref/io/json.h"
#include "ref/io/run_schema.h"
#include "ref/render/iteration_pixels.h"
#include "ref/render/render_set.h"
#include "ref/statistics/variance_decomposition.h"
#include "tests/child_process.h"
#include "tests/cli_test_support.h"
#include "tests/render_test_support.h"

namespace {

using namespace bdpm;
using namespace bdpm::test;

uint64_t bitsOf(double value) {
    uint64_t bits;
    std::memcpy(&bits, &value, sizeof bits);
    return bits;
}

// Every sum, count and statistic of two accumulators the same bits; the per-pixel timers only where asked
// (two renders time differently).
void requireSameBits(const PixelAccumulators& a, const PixelAccumulators& b, bool timers) {
    REQUIRE(a.pathLuminanceSum.size() == b.pathLuminanceSum.size());
    REQUIRE(a.batchEstimate.size() == b.batchEstimate.size());
    for (size_t p = 0; p < a.pathLuminanceSum.size(); ++p) {
        INFO("pixel " << p);
        REQUIRE(bitsOf(a.pathLuminanceSum[p]) == bitsOf(b.pathLuminanceSum[p]));
        REQUIRE(a.cameraPathCount[p] == b.cameraPathCount[p]);
        REQUIRE(a.iterationEstimate[p].count() == b.iterationEstimate[p].count());
        REQUIRE(bitsOf(a.iterationEstimate[p].mean()) == bitsOf(b.iterationEstimate[p].mean()));
        REQUIRE(bitsOf(a.iterationEstimate[p].sumSquaredDeviations()) ==
                bitsOf(b.iterationEstimate[p].sumSquaredDeviations()));
        if (timers) {
            REQUIRE(bitsOf(a.cameraSeconds[p]) == bitsOf(b.cameraSeconds[p]));
            REQUIRE(bitsOf(a.mergeSeconds[p]) == bitsOf(b.mergeSeconds[p]));
        }
    }
    const auto sameWeighted = [](const WeightedRunningStats& x, const WeightedRunningStats& y) {
        return x.count() == y.count() && bitsOf(x.weightSum()) == bitsOf(y.weightSum()) &&
               bitsOf(x.mean()) == bitsOf(y.mean()) &&
               bitsOf(x.sumWeightedSquaredDeviations()) == bitsOf(y.sumWeightedSquaredDeviations());
    };
    for (size_t p = 0; p < a.pathEstimate.size(); ++p)
        REQUIRE(sameWeighted(a.pathEstimate[p], b.pathEstimate[p]));
    for (size_t k = 0; k < a.batchEstimate.size(); ++k)
        REQUIRE(sameWeighted(a.batchEstimate[k], b.batchEstimate[k]));
}

#if BDPM_MPI
// mpirun on this machine: as many ranks as asked on 2 cores, and as root in a CI container.
std::string mpirun(int ranks) {
    return std::string(BDPM_MPIEXEC) + " -n " + std::to_string(ranks) +
           " --oversubscribe --allow-run-as-root " + quoted(kBinary);
}

// Runs `mpirun -n ranks bdpm ARGS` with stderr in folder/mpi-stderr.txt; the exit status (-1 if none).
int runMpi(int ranks, const std::string& args, const TempFolder& folder) {
    const int wait = std::system(
        (mpirun(ranks) + " " + args + " > /dev/null 2> " + quoted(folder.file("mpi-stderr.txt"))).c_str());
    return WIFEXITED(wait) ? WEXITSTATUS(wait) : -1;
}

// Every channel of two EXR files the same floats, bit for bit, but those named in `skipped`.
void requireSameChannels(const std::string& a, const std::string& b, const std::set<std::string>& skipped) {
    const ExrImage one = readExr(a), many = readExr(b);
    REQUIRE(one.width == many.width);
    REQUIRE(one.height == many.height);
    REQUIRE(one.channels.size() == many.channels.size());
    for (const auto& [name, values] : one.channels) {
        INFO(b << ": channel " << name);
        REQUIRE(many.has(name));
        if (skipped.count(name)) continue;
        const std::vector<float>& other = many.channels.at(name);
        REQUIRE(values.size() == other.size());
        CHECK(std::memcmp(values.data(), other.data(), values.size() * sizeof(float)) == 0);
    }
}

// A render split over ranks against one process's: render.exr (but the per-pixel timers, which are each
// run's own) and checkpoints.exr the same bits, render.json's means exactly the same doubles, and the same
// iterations in the same order with the same counts of rays, paths, queries and photons.
void requireSameRender(const std::string& a, const std::string& b) {
    requireSameChannels(a + "/render.exr", b + "/render.exr", {"t_C", "t_M"});
    requireSameChannels(a + "/checkpoints.exr", b + "/checkpoints.exr", {});
    const Json one = readJsonFile(a + "/render.json"), many = readJsonFile(b + "/render.json");
    for (const char* key : {"iterations_done", "mean_luminance", "mean_variance", "mean_camera_rays_used",
                            "region_mean_luminance", "region_mean_variance"}) {
        INFO(b << "/render.json: " << key);
        CHECK(one.at(key).dump() == many.at(key).dump());
    }
    const std::vector<Json>& records = one.at("iterations").items();
    const std::vector<Json>& split = many.at("iterations").items();
    REQUIRE(records.size() == split.size());
    for (size_t k = 0; k < records.size(); ++k)
        for (const char* key : {"iteration", "light_rays", "photons", "camera_paths", "camera_rays",
                                "shadow_rays", "queries", "photons_tested", "photons_found"}) {
            INFO(b << "/render.json: iteration " << k << " " << key);
            CHECK(records[k].at(key).dump() == split[k].at(key).dump());
        }
    const std::vector<Json>& checkpoints = one.at("checkpoints").items();
    REQUIRE(checkpoints.size() == many.at("checkpoints").size());
    for (size_t c = 0; c < checkpoints.size(); ++c)
        CHECK(checkpoints[c].at("iterations").integer() ==
              many.at("checkpoints").at(c).at("iterations").integer());
}

// The estimate's sums (coeffs.state, in double) equal the one-process ones to 1e-12 of each statistic's
// largest magnitude over the pixels: the ranks' running statistics are merged (Chan's update) where one
// process adds iteration by iteration, which rounds differently, a few units in the last place (1e-16) per
// operation over some tens of operations. The counts are exact.
void requireSameEstimate(const std::string& a, const std::string& b) {
    const VarianceAccumulator one = VarianceAccumulator::load(a + "/coeffs.state");
    const VarianceAccumulator many = VarianceAccumulator::load(b + "/coeffs.state");
    REQUIRE(one.iterationCount() == many.iterationCount());
    REQUIRE(one.width() == many.width());
    REQUIRE(one.height() == many.height());
    using Member = RunningStats PixelVarianceStats::*;
    const std::pair<const char*, Member> members[] = {{"luminance", &PixelVarianceStats::luminance},
                                                      {"V", &PixelVarianceStats::pairVariance},
                                                      {"B", &PixelVarianceStats::cameraTerm},
                                                      {"C", &PixelVarianceStats::lightTerm},
                                                      {"A_exact", &PixelVarianceStats::exactA}};
    for (const auto& [name, member] : members)
        for (const auto& [what, value] :
             {std::pair<const char*, double (RunningStats::*)() const>{"mean", &RunningStats::mean},
              {"M2", &RunningStats::sumSquaredDeviations}}) {
            double scale = 0, worst = 0;
            for (int y = 0; y < one.height(); ++y)
                for (int x = 0; x < one.width(); ++x) {
                    const RunningStats& p = one.pixel(x, y).*member;
                    const RunningStats& q = many.pixel(x, y).*member;
                    REQUIRE(p.count() == q.count());
                    scale = std::max(scale, std::abs((p.*value)()));
                    worst = std::max(worst, std::abs((p.*value)() - (q.*value)()));
                }
            INFO(name << " " << what << ": largest difference " << worst << " of " << scale);
            CHECK(worst <= 1e-12 * scale);
        }
}
#endif

}  // namespace

TEST_CASE("mpi: the ranks' shares of the iterations cover each exactly once, iteration i on rank i mod K",
          "[mpi]") {
    for (long long first : {0LL, 3LL, 17LL})
        for (long long end : {first, first + 1, first + 7, first + 64})
            for (int size = 1; size <= 5; ++size) {
                std::vector<int> owner(static_cast<size_t>(end - first), -1);
                for (int rank = 0; rank < size; ++rank) {
                    const IterationShare share = iterationShare(first, end, rank, size);
                    CHECK(share.stride == size);
                    for (long long k = 0; k < share.count; ++k) {
                        const long long i = share.first + k * share.stride;
                        REQUIRE(i >= first);
                        REQUIRE(i < end);
                        CHECK(owner[static_cast<size_t>(i - first)] == -1);
                        owner[static_cast<size_t>(i - first)] = rank;
                        CHECK(i % size == rank);
                    }
                }
                for (int rank : owner) CHECK(rank >= 0);
            }
    // Without mpirun a run has one rank, whatever the build.
    CHECK(Ranks::world().size() == 1);
    CHECK(Ranks::world().isRoot());
}

TEST_CASE("mpi: a render set's member renders iteration floor(rK/R) in rotation r, as it counts them",
          "[mpi]") {
    for (long long rotations : {1LL, 5LL, 16LL})
        for (long long iterations = 1; iterations <= rotations; ++iterations) {
            int done = 0;
            for (long long rotation = 0; rotation < rotations; ++rotation) {
                if (!rendersInRotation(rotation, rotations, iterations)) continue;
                CHECK(iterationInRotation(rotation, rotations, iterations) == done);
                ++done;
            }
            CHECK(done == iterations);
        }
}

TEST_CASE("mpi: iterations taken out of their renderers and added in order are the bits of one renderer's",
          "[mpi][render]") {
    const Scene scene = loadScene("cornell_paper.scene", 20, 14);
    const SceneGeometry geometry(scene);
    ThreadPool pool(2);
    for (bool timed : {false, true}) {
        DYNAMIC_SECTION((timed ? "with" : "without") << " per-pixel timers") {
            // Fractional rounding: N_k(p) changes between iterations, so every weight and batch is exercised;
            // 70 iterations put two or more into each of the 32 batches.
            RenderSettings settings = uniformSettings(scene, 300, 1.4, 0.05, 1, 5);
            settings.rounding = RoundingRule::Fractional;
            settings.timePixels = timed;
            constexpr int kIterations = 70, kRanks = 3;
            BdpmRenderer one(geometry, settings, pool);
            std::vector<BdpmRenderer> ranks;
            for (int r = 0; r < kRanks; ++r) ranks.emplace_back(geometry, settings, pool);
            PixelAccumulators added, timers;
            added.reset(scene.pixelCount());
            timers.reset(scene.pixelCount());
            for (int k = 0; k < kIterations; ++k) {
                one.renderIteration(k);
                BdpmRenderer& rank = ranks[k % kRanks];
                rank.renderIteration(k);
                // Through a message, as between ranks.
                MessageWriter message;
                writeIterationPixels(message, takeIterationPixels(rank.mutableAccumulators(), k, timed));
                MessageReader reader(message.bytes(), "test");
                const IterationPixels part = readIterationPixels(reader, scene.pixelCount(), timed);
                CHECK(reader.atEnd());
                CHECK(part.iteration == k);
                addIterationPixels(added, part);
                // The taking leaves the renderer empty.
                PixelAccumulators empty;
                empty.reset(scene.pixelCount());
                requireSameBits(rank.accumulators(), empty, true);
                for (size_t p = 0; timed && p < part.cameraSeconds.size(); ++p)
                    timers.cameraSeconds[p] += part.cameraSeconds[p],
                        timers.mergeSeconds[p] += part.mergeSeconds[p];
            }
            requireSameBits(one.accumulators(), added, false);
            // The timers are the parts' own, added in order; with camera paths in every pixel, each has time.
            for (int p = 0; p < scene.pixelCount(); ++p) {
                CHECK(bitsOf(added.cameraSeconds[p]) == bitsOf(timers.cameraSeconds[p]));
                CHECK(bitsOf(added.mergeSeconds[p]) == bitsOf(timers.mergeSeconds[p]));
                CHECK((added.cameraSeconds[p] > 0) == timed);
            }
        }
    }

    // Accumulators holding two iterations are refused; a message cut short names its source.
    RenderSettings settings = uniformSettings(scene, 200, 1, 0.05, 1, 5);
    BdpmRenderer renderer(geometry, settings, pool);
    renderer.renderIteration(0);
    renderer.renderIteration(1);
    CHECK_THROWS_AS(takeIterationPixels(renderer.mutableAccumulators(), 1, false), std::logic_error);
    MessageWriter message;
    message.put(7);
    MessageReader reader(message.bytes(), "the iterations of MPI rank 1");
    CHECK_THROWS_WITH(readIterationPixels(reader, scene.pixelCount(), false),
                      Catch::Contains("the iterations of MPI rank 1"));
}

#if BDPM_MPI
TEST_CASE("mpi: mpirun -n 2 and -n 3 estimate what one process estimates, and resume across rank counts",
          "[mpi][cli]") {
    TempFolder folder;
    const std::string scene = smallCornell(folder);
    const std::string common =
        " --light-paths 500 --camera-paths 3 --radius 0.03 --threads 1 --seed 4 --checkpoint-every 0";
    requireSuccess(
        runBdpm("estimate " + scene + " --out " + folder.file("one") + " --iterations 9" + common, folder));
    for (int ranks : {2, 3}) {
        const std::string out = folder.file("ranks" + std::to_string(ranks));
        const int status = std::system((mpirun(ranks) + " estimate " + scene + " --out " + quoted(out) +
                                        " --iterations 9" + common + " > /dev/null 2>&1")
                                           .c_str());
        REQUIRE(WIFEXITED(status));
        REQUIRE(WEXITSTATUS(status) == 0);
        requireSameEstimate(folder.file("one"), out);
        const Json summary = readJsonFile(out + "/coeffs.json");
        CHECK(summary.at("ranks").integer() == ranks);
        CHECK(summary.at("iterations_done").integer() == 9);
        // Every iteration's record once, in order, though each rank rendered its own.
        const std::vector<Json>& records = summary.at("iterations").items();
        REQUIRE(records.size() == 9);
        for (size_t k = 0; k < records.size(); ++k) CHECK(records[k].at("iteration").integer() == int64_t(k));
    }

    // 4 iterations on 2 ranks saved at every checkpoint, then resumed up to 9 on 3 ranks.
    const std::string split = folder.file("split");
    const std::string checkpointed = " --light-paths 500 --camera-paths 3 --radius 0.03 --threads 1 --seed 4";
    REQUIRE(std::system((mpirun(2) + " estimate " + scene + " --out " + quoted(split) + " --iterations 4" +
                         checkpointed + " --checkpoint-every 2 > /dev/null 2>&1")
                            .c_str()) == 0);
    REQUIRE(std::system((mpirun(3) + " estimate " + scene + " --out " + quoted(split) +
                         " --iterations 9 --resume" + checkpointed + " --checkpoint-every 0 > /dev/null 2>&1")
                            .c_str()) == 0);
    requireSameEstimate(folder.file("one"), split);
    CHECK(readJsonFile(split + "/coeffs.json").at("iterations").size() == 9);

    // Any other command under mpirun is refused by name on every rank, not run K times into one folder.
    writeText(folder.file("set.json"), R"({"members": [{"name": "a"}]})");
    CHECK(runMpi(2,
                 "render-set " + scene + " --set " + quoted(folder.file("set.json")) + " --out " +
                     quoted(folder.file("r")),
                 folder) == 2);
    CHECK(readText(folder.file("mpi-stderr.txt")).find("only bdpm estimate and bdpm render split") !=
          std::string::npos);
}

TEST_CASE("mpi: mpirun -n 2 and -n 3 render the bits of one process, checkpoint images included",
          "[mpi][cli]") {
    TempFolder folder;
    const std::string scene = smallCornell(folder);
    // 9 iterations: checkpoints after 1, 2, 4, 8 and 9, inside the ranks' rounds and at a partial last one;
    // with per-pixel timers, so that their sums travel too.
    const std::string common =
        " --iterations 9 --light-paths 500 --camera-paths 2 --radius 0.03 --threads 1 --seed 4 --time-pixels";
    requireSuccess(runBdpm("render " + scene + " --out " + folder.file("one") + common, folder));
    for (int ranks : {2, 3}) {
        const std::string out = folder.file("ranks" + std::to_string(ranks));
        REQUIRE(runMpi(ranks, "render " + scene + " --out " + quoted(out) + common, folder) == 0);
        requireSameRender(folder.file("one"), out);
        const Json summary = readJsonFile(out + "/render.json");
        CHECK(summary.at("ranks").integer() == ranks);
        CHECK(summary.at("interrupted").boolean() == false);
        // Progress and outputs from rank 0 alone: one line naming the split, one "wrote".
        const std::string err = readText(folder.file("mpi-stderr.txt"));
        CHECK(err.find(std::to_string(ranks) + " MPI ranks, iteration i on rank i mod") != std::string::npos);
        CHECK(err.find("render: wrote") == err.rfind("render: wrote"));
    }
}

TEST_CASE("mpi: an error under mpirun ends every rank with the one-process status and message",
          "[mpi][cli]") {
    TempFolder folder;
    const std::string scene = smallCornell(folder);
    // On every rank (an option), and on rank 0 alone (the output folder, which only rank 0 makes).
    const RunResult one = runBdpm("render " + scene + " --out " + folder.file("o") + " --radius -1", folder);
    CHECK(one.status == 2);
    CHECK(runMpi(2, "render " + scene + " --out " + quoted(folder.file("o")) + " --radius -1", folder) == 2);
    CHECK(readText(folder.file("mpi-stderr.txt")).find(one.err) != std::string::npos);
    writeText(folder.file("file"), "not a folder");
    CHECK(runMpi(3, "render " + scene + " --out " + quoted(folder.file("file") + "/out") + " --iterations 1",
                 folder) == 2);
    CHECK(readText(folder.file("mpi-stderr.txt")).find("cannot create output folder") != std::string::npos);
}

TEST_CASE("mpi: Ctrl-C on mpirun stops every rank after one round; what is written is a one-process render",
          "[mpi][cli]") {
    TempFolder folder;
    const std::string scene = smallCornell(folder);
    const std::vector<std::string> options = {
        "--light-paths", "500", "--camera-paths", "2", "--radius", "0.03", "--threads", "1", "--seed", "6"};
    // SIGINT, which mpirun passes on as SIGTERM (then SIGKILL a second later: these rounds take
    // milliseconds), and SIGUSR1, which it forwards as it is.
    for (int signal : {SIGINT, SIGUSR1}) {
        DYNAMIC_SECTION("signal " << signal) {
            const std::string out = folder.file("stopped");
            std::vector<std::string> argv = {
                BDPM_MPIEXEC,   "-n",     "2",   "--oversubscribe", "--allow-run-as-root",
                kBinary,        "render", scene, "--out",           out,
                "--iterations", "1000000"};
            argv.insert(argv.end(), options.begin(), options.end());
            ChildProcess run(argv);
            REQUIRE(run.waitForText(" iterations, ", 60));
            run.kill(signal);
            const ChildProcess::Exit exit = run.wait();
            INFO("stderr: " << run.err());
            REQUIRE(exit.exited);
            // After Ctrl-C mpirun exits with a status of its own (1 in Open MPI 4.1); after SIGUSR1 the
            // ranks' 130 comes through.
            CHECK(exit.status != 0);
            if (signal == SIGUSR1) CHECK(exit.status == 130);
            const Json summary = readJsonFile(out + "/render.json");
            CHECK(summary.at("interrupted").boolean() == true);
            const int64_t done = summary.at("iterations_done").integer();
            CHECK(done >= 1);
            CHECK(done < 1000000);
            CHECK(done % 2 == 0);  // whole rounds of 2
            // The same bits as one process that rendered as many iterations.
            std::string words;
            for (const std::string& option : options) words += " " + option;
            requireSuccess(runBdpm("render " + scene + " --out " + folder.file("one") + " --iterations " +
                                       std::to_string(done) + words,
                                   folder));
            requireSameRender(folder.file("one"), out);
        }
    }
}

TEST_CASE("mpi: mpirun bdpm timing measures every rank's machine and says so", "[mpi][cli]") {
    TempFolder folder;
    const std::string scene = smallCornell(folder);
    const std::string common = " --light-paths 500 --radius 0.03 --threads 1";
    requireSuccess(runBdpm("estimate " + scene + " --out " + folder.file("e") +
                               " --iterations 4 --camera-paths 3 --checkpoint-every 0" + common,
                           folder));
    const std::string out = folder.file("t");
    REQUIRE(runMpi(2,
                   "timing " + scene + " --coeffs " + quoted(folder.file("e") + "/coeffs.exr") + " --out " +
                       quoted(out) + " --iterations 2" + common,
                   folder) == 0);
    char host[256] = {};
    REQUIRE(::gethostname(host, sizeof host - 1) == 0);
    const std::string err = readText(folder.file("mpi-stderr.txt"));
    INFO("stderr: " << err);
    // No combined timing.json: each rank's own, whose times belong to its machine.
    CHECK(!std::filesystem::exists(out + "/timing.json"));
    const Json index = readJsonFile(out + "/timing_ranks.json");
    CHECK(index.at("ranks").integer() == 2);
    CHECK(index.at("note").string().find("measured per rank") != std::string::npos);
    REQUIRE(index.at("per_rank").size() == 2);
    for (int rank = 0; rank < 2; ++rank) {
        INFO("rank " << rank);
        const std::string dir = out + "/rank" + std::to_string(rank);
        const Json timing = readJsonFile(dir + "/timing.json");
        std::vector<std::string> keys = run_schema::timingJsonKeys();
        keys.push_back("measured_on");
        CHECK(timing.members().size() == keys.size());
        for (const std::string& key : keys) CHECK(timing.contains(key));
        const Json& on = timing.at("measured_on");
        CHECK(on.at("host").string() == host);
        CHECK(on.at("rank").integer() == rank);
        CHECK(on.at("ranks").integer() == 2);
        CHECK(on.at("note").string().find("measured per rank") != std::string::npos);
        CHECK(std::filesystem::exists(dir + "/timing.exr"));
        const Json& entry = index.at("per_rank").at(static_cast<size_t>(rank));
        CHECK(entry.at("rank").integer() == rank);
        CHECK(entry.at("host").string() == host);
        CHECK(entry.at("folder").string() == "rank" + std::to_string(rank));
        CHECK(entry.at("t_L").dump() == timing.at("t_L").dump());
        CHECK(err.find("measured per rank: rank " + std::to_string(rank) + " on " + host) !=
              std::string::npos);
        // Each rank's timing.json is one the optimiser takes.
        requireSuccess(runBdpm("optimize --coeffs " + quoted(folder.file("e") + "/coeffs.exr") +
                                   " --timing " + quoted(dir + "/timing.json") + " --eps 0.5 --out " +
                                   quoted(folder.file("o" + std::to_string(rank))),
                               folder));
    }
}
#endif
