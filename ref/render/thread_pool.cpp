#include "ref/render/thread_pool.h"

#include <algorithm>

namespace bdpm {

ThreadPool::ThreadPool(int threadCount)
    : threadCount_(std::max(1, threadCount)), blockNext_(static_cast<size_t>(threadCount_)) {
    for (int t = 1; t < threadCount_; ++t) workers_.emplace_back([this, t] { workerLoop(t); });
}

ThreadPool::~ThreadPool() {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        stopping_ = true;
    }
    wake_.notify_all();
    for (std::thread& worker : workers_) worker.join();
}

int ThreadPool::hardwareThreads() { return std::max(1u, std::thread::hardware_concurrency()); }

void ThreadPool::drainJobs(int threadIndex) {
    if (schedule_ == Schedule::OncePerThread) {
        (*job_)(static_cast<size_t>(threadIndex), threadIndex);
        return;
    }
    if (schedule_ == Schedule::InBlocks) {
        // The thread's own block first, then the others' leftovers; each job is taken once, by fetch_add.
        const size_t threads = static_cast<size_t>(threadCount_);
        for (size_t k = 0; k < threads; ++k) {
            const size_t block = (static_cast<size_t>(threadIndex) + k) % threads;
            const size_t end = (block + 1) * jobCount_ / threads;
            for (size_t jobIndex = blockNext_[block].next.fetch_add(1); jobIndex < end;
                 jobIndex = blockNext_[block].next.fetch_add(1))
                (*job_)(jobIndex, threadIndex);
        }
        return;
    }
    for (size_t jobIndex = nextJob_.fetch_add(1); jobIndex < jobCount_; jobIndex = nextJob_.fetch_add(1))
        (*job_)(jobIndex, threadIndex);
}

void ThreadPool::run(size_t jobCount, const std::function<void(size_t, int)>& job) {
    start(jobCount, job, Schedule::Shared);
}

void ThreadPool::runInBlocks(size_t jobCount, const std::function<void(size_t, int)>& job) {
    start(jobCount, job, Schedule::InBlocks);
}

void ThreadPool::runOnEveryThread(const std::function<void(int)>& task) {
    start(
        static_cast<size_t>(threadCount_), [&task](size_t, int thread) { task(thread); },
        Schedule::OncePerThread);
}

void ThreadPool::start(size_t jobCount, const std::function<void(size_t, int)>& job, Schedule schedule) {
    if (jobCount == 0) return;
    {
        std::lock_guard<std::mutex> lock(mutex_);
        job_ = &job;
        jobCount_ = jobCount;
        nextJob_ = 0;
        schedule_ = schedule;
        for (size_t block = 0; block < blockNext_.size(); ++block)
            blockNext_[block].next = block * jobCount / blockNext_.size();
        busyWorkers_ = static_cast<int>(workers_.size());
        ++generation_;
    }
    wake_.notify_all();
    drainJobs(0);
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return busyWorkers_ == 0; });
    job_ = nullptr;
}

void ThreadPool::workerLoop(int threadIndex) {
    uint64_t seenGeneration = 0;
    for (;;) {
        {
            std::unique_lock<std::mutex> lock(mutex_);
            wake_.wait(lock, [&] { return stopping_ || generation_ != seenGeneration; });
            if (stopping_) return;
            seenGeneration = generation_;
        }
        drainJobs(threadIndex);
        {
            std::lock_guard<std::mutex> lock(mutex_);
            --busyWorkers_;
        }
        done_.notify_one();
    }
}

}  // namespace bdpm
