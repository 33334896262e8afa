// The bytes one MPI rank sends another: plain values and arrays copied as they are in memory. The ranks of
// one run are the same program on machines of one byte order, so nothing is converted; a reader that runs
// out of bytes throws, naming what it read.
#pragma once

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace bdpm {

class MessageWriter {
public:
    template <class T>
    void put(const T& value) {
        static_assert(std::is_trivially_copyable_v<T>, "a message holds plain values only");
        bytes_.append(reinterpret_cast<const char*>(&value), sizeof value);
    }
    // The length, then the values.
    template <class T>
    void putArray(const std::vector<T>& values) {
        static_assert(std::is_trivially_copyable_v<T>, "a message holds plain values only");
        put(static_cast<uint64_t>(values.size()));
        bytes_.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
    }
    const std::string& bytes() const { return bytes_; }

private:
    std::string bytes_;
};

class MessageReader {
public:
    // source names the message in errors (e.g. "the part of MPI rank 2").
    MessageReader(const std::string& bytes, std::string source) : bytes_(bytes), source_(std::move(source)) {}

    template <class T>
    T get() {
        static_assert(std::is_trivially_copyable_v<T>, "a message holds plain values only");
        T value;
        std::memcpy(&value, take(sizeof value), sizeof value);
        return value;
    }
    // An array of exactly `expected` values (what the reader knows it must be).
    template <class T>
    std::vector<T> getArray(size_t expected) {
        const uint64_t size = get<uint64_t>();
        if (size != expected)
            throw std::runtime_error(source_ + ": an array of " + std::to_string(size) +
                                     " values, expected " + std::to_string(expected));
        std::vector<T> values(expected);
        if (expected > 0) std::memcpy(values.data(), take(expected * sizeof(T)), expected * sizeof(T));
        return values;
    }
    bool atEnd() const { return offset_ == bytes_.size(); }

private:
    const char* take(size_t count) {
        if (count > bytes_.size() - offset_)
            throw std::runtime_error(source_ + ": the message ends after " + std::to_string(bytes_.size()) +
                                     " bytes");
        const char* at = bytes_.data() + offset_;
        offset_ += count;
        return at;
    }

    const std::string& bytes_;
    std::string source_;
    size_t offset_ = 0;
};

}  // namespace bdpm
