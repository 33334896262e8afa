// libFuzzer entry point for one reader of outside input, named by the environment variable BDPM_FUZZ_TARGET
// (fuzz/fuzz_targets.h). An exception other than InputError escapes and ends the run as a crash, with the
// input saved by libFuzzer. `make fuzz` runs every target for a fixed time (fuzz/run_fuzzers.sh).
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "fuzz/fuzz_targets.h"
#include "ref/core/error.h"

namespace {
const bdpm::fuzz::FuzzTarget* target = nullptr;
}

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    const char* name = std::getenv("BDPM_FUZZ_TARGET");
    try {
        target = &bdpm::fuzz::fuzzTarget(name != nullptr ? name : "");
    } catch (const std::invalid_argument& error) {
        std::fprintf(stderr, "bdpm_fuzz: set BDPM_FUZZ_TARGET: %s\n", error.what());
        std::exit(2);
    }
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    try {
        target->read(std::string(reinterpret_cast<const char*>(data), size));
    } catch (const bdpm::InputError&) {
        // A named input error is the correct end of a malformed input.
    }
    return 0;
}
