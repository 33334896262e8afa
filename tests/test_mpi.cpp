// Many machines: the share of iterations each MPI rank renders, and (built with -DBDPM_MPI=ON) `mpirun -n K
// bdpm estimate` against one process, with checkpoints and a resume on another number of ranks.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "ref/distributed/ranks.h"
#include "ref/io/exr_io.h"
#include "ref/io/json.h"
#include "ref/statistics/variance_decomposition.h"
#include "tests/cli_test_support.h"

namespace {

using namespace bdpm;
using namespace bdpm::test;

#if BDPM_MPI
// mpirun on this machine: as many ranks as asked on 2 cores, and as root in a CI container.
std::string mpirun(int ranks) {
    return std::string(BDPM_MPIEXEC) + " -n " + std::to_string(ranks) +
           " --oversubscribe --allow-run-as-root " + quoted(kBinary);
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
    const int refused = std::system((mpirun(2) + " render " + scene + " --out " + quoted(folder.file("r")) +
                                     " > " + quoted(folder.file("refused.txt")) + " 2>&1")
                                        .c_str());
    CHECK(!(WIFEXITED(refused) && WEXITSTATUS(refused) == 0));
    CHECK(readText(folder.file("refused.txt")).find("only bdpm estimate splits") != std::string::npos);
}
#endif
