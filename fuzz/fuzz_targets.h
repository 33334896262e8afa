// The readers of outside input as fuzz targets: bytes in, success or bdpm::InputError out; never a crash, a
// hang or an allocation without bound. The mutation fuzz test (tests/test_fuzz.cpp) and the libFuzzer program
// (fuzz/libfuzzer_target.cpp, `make fuzz`) drive the same list.
//
// Adding a reader (e.g. the verifier's run-folder reader once it is a library): append a FuzzTarget to the
// list in fuzz_targets.cpp with seeds written by the code, and one TEST_CASE in tests/test_fuzz.cpp. A reader
// of a folder writes the parts of one input (in a framing of its choosing) as files of a scratch folder
// first.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace bdpm::fuzz {

struct FuzzTarget {
    std::string name;    // "scene", "json", ...: the libFuzzer program's BDPM_FUZZ_TARGET
    std::string reader;  // the functions it drives, for messages
    // Reads the bytes as the program does; may throw InputError and nothing else.
    std::function<void(const std::string& bytes)> read;
    // Valid inputs to mutate: the repository's files (under sourceDir) and files written by the code.
    std::function<std::vector<std::string>(const std::string& sourceDir)> seeds;
    // Tokens the mutator inserts: keywords, separators, numbers at the edges of their ranges.
    std::vector<std::string> dictionary;
    size_t maxInputBytes = 0;      // mutants are cut to this length
    uint64_t allocationBound = 0;  // bytes one input may request from operator new in total
};

const std::vector<FuzzTarget>& fuzzTargets();
// Throws std::invalid_argument naming the known targets when there is no target of that name.
const FuzzTarget& fuzzTarget(const std::string& name);

}  // namespace bdpm::fuzz
