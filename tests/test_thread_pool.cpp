// The thread pool: every job runs exactly once in both schedules, and with one thread in index order.
#include <atomic>
#include <catch2/catch.hpp>
#include <vector>

#include "ref/render/thread_pool.h"

using namespace bdpm;

TEST_CASE("thread pool: run and runInBlocks run every job once, on a valid thread", "[render][threads]") {
    for (int threads : {1, 2, 3, 5})
        for (size_t jobs : {size_t{0}, size_t{1}, size_t{2}, size_t{7}, size_t{64}, size_t{1001}})
            for (bool inBlocks : {false, true}) {
                ThreadPool pool(threads);
                std::vector<std::atomic<int>> runs(jobs);
                std::atomic<bool> threadInRange{true};
                const auto job = [&](size_t index, int thread) {
                    runs[index].fetch_add(1);
                    if (thread < 0 || thread >= threads) threadInRange = false;
                };
                // Twice, so that the cursors of one call do not leak into the next.
                for (int call = 0; call < 2; ++call)
                    inBlocks ? pool.runInBlocks(jobs, job) : pool.run(jobs, job);
                INFO(threads << " threads, " << jobs << " jobs, in blocks " << inBlocks);
                CHECK(threadInRange);
                for (size_t k = 0; k < jobs; ++k) REQUIRE(runs[k].load() == 2);
            }
}

TEST_CASE("thread pool: one thread runs the jobs in index order in both schedules", "[render][threads]") {
    ThreadPool pool(1);
    for (bool inBlocks : {false, true}) {
        std::vector<size_t> order;
        const auto job = [&](size_t index, int) { order.push_back(index); };
        inBlocks ? pool.runInBlocks(10, job) : pool.run(10, job);
        for (size_t k = 0; k < order.size(); ++k) REQUIRE(order[k] == k);
        CHECK(order.size() == 10);
    }
}
