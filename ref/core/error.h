// Errors in user input: they carry the file, the line and the offending value, and map to exit status 2.
#pragma once

#include <stdexcept>
#include <string>

namespace bdpm {

class InputError : public std::runtime_error {
public:
    // "FILE:LINE: MESSAGE" when a line is known, "FILE: MESSAGE" otherwise.
    InputError(const std::string& file, int line, const std::string& message)
        : std::runtime_error(format(file, line, message)) {}
    explicit InputError(const std::string& message) : std::runtime_error(message) {}

private:
    static std::string format(const std::string& file, int line, const std::string& message) {
        std::string text = file;
        if (line > 0) text += ":" + std::to_string(line);
        return text + ": " + message;
    }
};

constexpr int kExitInputError = 2;

}  // namespace bdpm
