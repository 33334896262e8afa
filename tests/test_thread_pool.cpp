// The thread pool: every job runs exactly once in both schedules, and with one thread in index order; a task
// runs once on every thread.
#include <atomic>
#include <catch2/catch.hpp>
#include <mutex>
#include <set>
#include <thread>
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

namespace {
thread_local int warmedAs = -1;  // the pool thread index that runOnEveryThread saw on this thread
}

TEST_CASE("thread pool: runOnEveryThread runs once on each thread, and later jobs find what it left there",
          "[render][threads]") {
    // What the renderer's per-thread reserves rely on: thread index t is one thread, and every one is warmed.
    for (int threads : {1, 2, 3, 5}) {
        ThreadPool pool(threads);
        std::vector<std::atomic<int>> runs(static_cast<size_t>(threads));
        std::mutex mutex;
        std::set<std::thread::id> seen;
        pool.runOnEveryThread([&](int thread) {
            runs[static_cast<size_t>(thread)].fetch_add(1);
            warmedAs = thread;
            std::lock_guard<std::mutex> lock(mutex);
            seen.insert(std::this_thread::get_id());
        });
        INFO(threads << " threads");
        for (const std::atomic<int>& count : runs) CHECK(count.load() == 1);
        CHECK(seen.size() == static_cast<size_t>(threads));
        std::atomic<bool> everyJobWarm{true};
        pool.runInBlocks(1000, [&](size_t, int thread) {
            if (warmedAs != thread) everyJobWarm = false;
        });
        pool.run(1000, [&](size_t, int thread) {
            if (warmedAs != thread) everyJobWarm = false;
        });
        CHECK(everyJobWarm);
    }
}
