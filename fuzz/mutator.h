// Deterministic mutation of seed inputs in the manner of libFuzzer's mutators (bit flips, byte and integer
// substitutions, insertions, deletions, duplicated ranges, dictionary tokens, splices of two seeds): every
// mutant is a pure function of (seed, index), so a failing input is reproduced from its index alone.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace bdpm::fuzz {

class Mutator {
public:
    // Throws std::invalid_argument without seeds.
    Mutator(std::vector<std::string> seeds, std::vector<std::string> dictionary, size_t maxBytes);

    // One of the seeds with 1 to 8 stacked mutations, at most maxBytes long.
    std::string mutant(uint64_t seed, uint64_t index) const;

private:
    std::vector<std::string> seeds_;
    std::vector<std::string> dictionary_;
    size_t maxBytes_;
};

}  // namespace bdpm::fuzz
