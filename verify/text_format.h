// printf-style formatting for the verifier's verdict lines and report (one place for both).
#pragma once

#include <string>

namespace bdpm::verify {

// The text printf would print (at most 1023 characters).
std::string fmt(const char* format, ...) __attribute__((format(printf, 1, 2)));

}  // namespace bdpm::verify
