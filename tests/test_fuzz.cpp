// Deterministic mutation fuzzing of every reader of outside input (fuzz/fuzz_targets.h): 10^5 mutants of the
// seeds per reader, each of which must end in success or a bdpm::InputError, within a time and an allocation
// bound. BDPM_FUZZ_INPUTS=N runs N per reader instead; a failing input is saved under the build folder.
#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include "fuzz/fuzz_targets.h"
#include "fuzz/mutator.h"
#include "ref/core/error.h"
#include "tests/allocation_probe.h"

#ifndef BDPM_SOURCE_DIR
#error "BDPM_SOURCE_DIR must name the repository root"
#endif
#ifndef BDPM_BINARY_DIR
#error "BDPM_BINARY_DIR must name the build folder"
#endif

namespace {

using bdpm::fuzz::FuzzTarget;

constexpr uint64_t kFuzzSeed = 20211;
constexpr uint64_t kDefaultInputs = 100000;
// One input is at most a few KB: any reader that needs more than a second for it has a pathology (the
// slowest legitimate input, a 7-subdivision icosphere, takes about 0.1 s), and one that runs for ten is hung.
// AddressSanitizer makes every input 2-5 times slower, more on a busy machine (an EXR mutant took 1.04 s
// under ASan beside another build), so the bound scales with it there.
#if defined(__SANITIZE_ADDRESS__)
constexpr double kMaxSecondsPerInput = 5.0;
#else
constexpr double kMaxSecondsPerInput = 1.0;
#endif
constexpr double kHangSeconds = 10.0;

uint64_t inputCount() {
    const char* text = std::getenv("BDPM_FUZZ_INPUTS");
    return text != nullptr ? std::strtoull(text, nullptr, 10) : kDefaultInputs;
}

std::string saveInput(const FuzzTarget& target, uint64_t index, const std::string& bytes) {
    const std::filesystem::path folder = std::filesystem::path(BDPM_BINARY_DIR) / "fuzz-failures";
    std::filesystem::create_directories(folder);
    const std::string path = (folder / (target.name + "-" + std::to_string(index))).string();
    std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    return path;
}

// Aborts the program, naming the input and where it was saved, when one input runs for kHangSeconds.
class HangWatchdog {
public:
    explicit HangWatchdog(const FuzzTarget& target) : target_(target), thread_([this] { watch(); }) {}
    ~HangWatchdog() {
        stop_ = true;
        thread_.join();
    }
    void start(uint64_t index, const std::string& input) {
        std::lock_guard<std::mutex> lock(mutex_);
        index_ = index;
        input_ = &input;
        started_ = std::chrono::steady_clock::now();
    }
    void finish() {
        std::lock_guard<std::mutex> lock(mutex_);
        input_ = nullptr;
    }

private:
    void watch() {
        while (!stop_) {
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
            std::lock_guard<std::mutex> lock(mutex_);
            if (input_ == nullptr) continue;
            const double seconds =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
            if (seconds < kHangSeconds) continue;
            std::fprintf(stderr, "fuzz %s: input %llu hangs (%.0f s), saved to %s\n", target_.name.c_str(),
                         static_cast<unsigned long long>(index_), seconds,
                         saveInput(target_, index_, *input_).c_str());
            std::abort();
        }
    }

    const FuzzTarget& target_;
    std::mutex mutex_;
    uint64_t index_ = 0;
    const std::string* input_ = nullptr;
    std::chrono::steady_clock::time_point started_;
    std::atomic<bool> stop_{false};
    std::thread thread_;
};

void fuzzReader(const std::string& name) {
    const FuzzTarget& target = bdpm::fuzz::fuzzTarget(name);
    const std::vector<std::string> seeds = target.seeds(BDPM_SOURCE_DIR);
    // The seeds are valid inputs: a reader that refuses them would make every mutant a refusal.
    for (const std::string& seed : seeds) REQUIRE_NOTHROW(target.read(seed));
    const bdpm::fuzz::Mutator mutator(seeds, target.dictionary, target.maxInputBytes);
    HangWatchdog watchdog(target);

    const uint64_t count = inputCount();
    uint64_t accepted = 0, refused = 0, largestBytes = 0;
    double slowest = 0;
    for (uint64_t index = 0; index < count; ++index) {
        const std::string input = mutator.mutant(kFuzzSeed, index);
        std::string failure;
        watchdog.start(index, input);
        const auto start = std::chrono::steady_clock::now();
        uint64_t requested = 0;
        {
            const bdpm::test::AllocationProbe probe(target.allocationBound);
            try {
                target.read(input);
                ++accepted;
            } catch (const bdpm::InputError&) {
                ++refused;
            } catch (const std::exception& error) {
                failure = std::string("an exception that is not an InputError: ") + error.what();
            } catch (...) {
                failure = "an exception that is not a std::exception";
            }
            requested = probe.requestedBytes();
        }
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        watchdog.finish();
        if (failure.empty() && seconds > kMaxSecondsPerInput)
            failure = "took " + std::to_string(seconds) + " s";
        if (failure.empty() && bdpm::test::AllocationProbe::available() && requested > target.allocationBound)
            failure = "allocated " + std::to_string(requested) + " bytes, bound " +
                      std::to_string(target.allocationBound);
        if (!failure.empty())
            FAIL("fuzz " << target.name << " (" << target.reader << "): input " << index << " of seed "
                         << kFuzzSeed << " (" << input.size() << " bytes, saved to "
                         << saveInput(target, index, input) << "): " << failure);
        slowest = std::max(slowest, seconds);
        largestBytes = std::max(largestBytes, requested);
    }
    std::printf(
        "fuzz %s: %llu inputs, %llu read, %llu refused with InputError; slowest %.2g s, most allocated %s\n",
        target.name.c_str(), static_cast<unsigned long long>(count),
        static_cast<unsigned long long>(accepted), static_cast<unsigned long long>(refused), slowest,
        bdpm::test::AllocationProbe::available() ? (std::to_string(largestBytes) + " bytes").c_str()
                                                 : "not counted (AddressSanitizer)");
    // Mutants that all fail at the first byte, or all pass, would test nothing.
    CHECK(accepted > 0);
    CHECK(refused > 0);
}

}  // namespace

TEST_CASE("fuzz: the scene parser ends every mutant in a scene or an InputError", "[fuzz]") {
    fuzzReader("scene");
}

TEST_CASE("fuzz: the JSON parser ends every mutant in a value or an InputError", "[fuzz]") {
    fuzzReader("json");
}

TEST_CASE("fuzz: the timing.json reader ends every mutant in time sums or an InputError", "[fuzz]") {
    fuzzReader("timing");
}

TEST_CASE("fuzz: the EXR reader ends every mutant in an image or an InputError", "[fuzz]") {
    fuzzReader("exr");
}

TEST_CASE("fuzz: the coefficient-map reader ends every mutant in maps or an InputError", "[fuzz]") {
    fuzzReader("coefficients");
}

TEST_CASE("fuzz: the variance state reader ends every mutant in a state or an InputError", "[fuzz]") {
    fuzzReader("variance_state");
}

TEST_CASE("fuzz: the mutator is deterministic and stays within its length", "[fuzz]") {
    const bdpm::fuzz::Mutator mutator({"object a albedo 0.5\n", std::string(100, 'x')}, {"sphere"}, 64);
    bool changed = false;
    for (uint64_t index = 0; index < 1000; ++index) {
        const std::string mutant = mutator.mutant(7, index);
        CHECK(mutant == mutator.mutant(7, index));
        CHECK(mutant.size() <= 64);
        changed = changed || (mutant != "object a albedo 0.5\n" && mutant != std::string(100, 'x'));
    }
    CHECK(changed);
    // Another seed gives other mutants (two may coincide by chance, so count).
    int differing = 0;
    for (uint64_t index = 0; index < 100; ++index)
        differing += mutator.mutant(7, index) != mutator.mutant(8, index);
    CHECK(differing > 50);
}
