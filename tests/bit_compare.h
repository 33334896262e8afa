// Bit-for-bit comparison for the tests that require one code path to reproduce another exactly.
#pragma once

#include <cstring>

namespace bdpm::test {

// The same object representation: +0 and -0 differ, and a NaN equals only the same NaN.
template <class T>
bool sameBits(const T& a, const T& b) {
    return std::memcmp(&a, &b, sizeof(T)) == 0;
}

}  // namespace bdpm::test
