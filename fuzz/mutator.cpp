#include "fuzz/mutator.h"

#include <algorithm>
#include <stdexcept>

#include "ref/core/rng.h"

namespace bdpm::fuzz {
namespace {

// A counter-based stream of 64-bit values.
class Bits {
public:
    explicit Bits(uint64_t key) : key_(key) {}
    uint64_t next() { return mix64(key_ ^ mix64(++counter_)); }
    // Uniform in [0, n) for n > 0 (the modulo bias of 64-bit values is irrelevant here).
    size_t below(size_t n) { return static_cast<size_t>(next() % n); }

private:
    uint64_t key_;
    uint64_t counter_ = 0;
};

// Bytes that end or break fields: terminators, signs, digits, the edges of signed and unsigned bytes.
constexpr unsigned char kInterestingBytes[] = {0x00, 0x01, 0x7f, 0x80, 0xff, ' ', '\n',
                                               '"',  '-',  '.',  'e',  '0',  '9'};
// Little-endian integers at the edges of 16-, 32- and 64-bit fields.
constexpr uint64_t kInterestingIntegers[] = {0,          1,          0xff,       0x100,      0x7fff,
                                             0x8000,     0xffff,     0x10000,    0x7fffffff, 0x80000000,
                                             0xffffffff, 1ULL << 32, 1ULL << 53, ~0ULL >> 1, ~0ULL};

void overwriteInteger(std::string& bytes, size_t at, uint64_t value, size_t width) {
    for (size_t k = 0; k < width && at + k < bytes.size(); ++k)
        bytes[at + k] = static_cast<char>((value >> (8 * k)) & 0xff);
}

void mutateOnce(std::string& bytes, const std::vector<std::string>& seeds,
                const std::vector<std::string>& dictionary, Bits& bits) {
    const size_t size = bytes.size();
    const size_t at = size == 0 ? 0 : bits.below(size);
    // A range of 1 to 16 bytes, sometimes up to a quarter of the input.
    const size_t length =
        std::max<size_t>(1, bits.below(4) == 0 ? bits.below(size / 4 + 1) : bits.below(16) + 1);
    switch (bits.below(12)) {
        case 0:
            if (size > 0) bytes[at] = static_cast<char>(bytes[at] ^ (1 << bits.below(8)));
            break;
        case 1:
            if (size > 0) bytes[at] = static_cast<char>(bits.next());
            break;
        case 2:
            if (size > 0)
                bytes[at] = static_cast<char>(kInterestingBytes[bits.below(std::size(kInterestingBytes))]);
            break;
        case 3:
            if (size > 0) bytes[at] = static_cast<char>(bytes[at] + static_cast<int>(bits.below(33)) - 16);
            break;
        case 4: {
            std::string inserted;
            for (size_t k = 0; k < std::min<size_t>(length, 8); ++k)
                inserted += static_cast<char>(bits.next());
            bytes.insert(at, inserted);
            break;
        }
        case 5:
            bytes.erase(at, length);
            break;
        case 6:
            if (size > 0) bytes.insert(bits.below(size + 1), bytes.substr(at, length));
            break;
        case 7:
            if (!dictionary.empty())
                bytes.insert(size == 0 ? 0 : bits.below(size + 1), dictionary[bits.below(dictionary.size())]);
            break;
        case 8:
            if (!dictionary.empty()) {
                const std::string& token = dictionary[bits.below(dictionary.size())];
                bytes.replace(at, std::min(token.size(), size - std::min(at, size)), token);
            }
            break;
        case 9:
            overwriteInteger(bytes, at, kInterestingIntegers[bits.below(std::size(kInterestingIntegers))],
                             size_t{2} << bits.below(3));
            break;
        case 10: {
            // Splice: this input up to a point, another seed from a point on.
            const std::string& other = seeds[bits.below(seeds.size())];
            if (!other.empty()) bytes = bytes.substr(0, at) + other.substr(bits.below(other.size()));
            break;
        }
        case 11:
            bytes.resize(at);
            break;
    }
}

}  // namespace

Mutator::Mutator(std::vector<std::string> seeds, std::vector<std::string> dictionary, size_t maxBytes)
    : seeds_(std::move(seeds)), dictionary_(std::move(dictionary)), maxBytes_(maxBytes) {
    if (seeds_.empty()) throw std::invalid_argument("Mutator: no seeds");
}

std::string Mutator::mutant(uint64_t seed, uint64_t index) const {
    Bits bits(mix64(mix64(seed) ^ index));
    std::string bytes = seeds_[bits.below(seeds_.size())];
    const size_t mutations = 1 + bits.below(8);
    for (size_t k = 0; k < mutations; ++k) {
        mutateOnce(bytes, seeds_, dictionary_, bits);
        if (bytes.size() > maxBytes_) bytes.resize(maxBytes_);
    }
    return bytes;
}

}  // namespace bdpm::fuzz
