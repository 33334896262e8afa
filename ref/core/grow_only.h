// Buffers of a wavefront that are sized up and never shrunk, their element counts kept apart.
#pragma once

#include <vector>

namespace bdpm {

// Room for n elements: a buffer shrunk and grown again zeroes, or constructs, what it regrows, in every job
// (light CPU 1.039 at the speed settings without that, paper_notes.md section 8).
template <class T>
T* roomFor(std::vector<T>& buffer, size_t n) {
    if (buffer.size() < n) buffer.resize(n);
    return buffer.data();
}

}  // namespace bdpm
