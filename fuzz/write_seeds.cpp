// bdpm_fuzz_seeds SOURCE_DIR OUT_DIR: the libFuzzer corpus and dictionary of every target,
// OUT_DIR/NAME/seed-K and OUT_DIR/NAME.dict, and one line "NAME MAX_INPUT_BYTES ALLOCATION_BOUND_MB" per
// target on stdout for fuzz/run_fuzzers.sh.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "fuzz/fuzz_targets.h"

namespace {

// A token in libFuzzer's dictionary syntax: quoted, with every byte that is not plain printable as \xNN.
std::string dictionaryEntry(const std::string& token) {
    std::string entry = "\"";
    for (const char c : token) {
        const unsigned char byte = static_cast<unsigned char>(c);
        if (byte >= 0x20 && byte < 0x7f && c != '"' && c != '\\') {
            entry += c;
        } else {
            char escaped[5];
            std::snprintf(escaped, sizeof escaped, "\\x%02x", byte);
            entry += escaped;
        }
    }
    return entry + "\"";
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: bdpm_fuzz_seeds SOURCE_DIR OUT_DIR\n");
        return 2;
    }
    const std::filesystem::path out = argv[2];
    for (const bdpm::fuzz::FuzzTarget& target : bdpm::fuzz::fuzzTargets()) {
        const std::filesystem::path corpus = out / target.name;
        std::filesystem::create_directories(corpus);
        const std::vector<std::string> seeds = target.seeds(argv[1]);
        for (size_t k = 0; k < seeds.size(); ++k)
            std::ofstream(corpus / ("seed-" + std::to_string(k)), std::ios::binary) << seeds[k];
        std::ofstream dictionary(out / (target.name + ".dict"));
        for (const std::string& token : target.dictionary)
            if (!token.empty()) dictionary << dictionaryEntry(token) << "\n";
        std::printf("%s %zu %llu\n", target.name.c_str(), target.maxInputBytes,
                    static_cast<unsigned long long>(target.allocationBound >> 20));
    }
    return 0;
}
