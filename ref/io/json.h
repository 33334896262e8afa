// A small JSON value with a writer and a strict parser: summaries that scripts and the verifier read.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace bdpm {

// A syntax error of Json::parse: what() is "LINE:COLUMN: message" (both 1-based, column counted in bytes).
class JsonParseError : public std::runtime_error {
public:
    JsonParseError(int line, int column, const std::string& message);
    int line() const { return line_; }
    int column() const { return column_; }
    const std::string& message() const { return message_; }

private:
    int line_;
    int column_;
    std::string message_;
};

class Json {
public:
    enum class Type { Null, Bool, Number, String, Array, Object };

    Json() = default;
    Json(std::nullptr_t) {}
    Json(bool value) : type_(Type::Bool), bool_(value) {}
    Json(double value) : type_(Type::Number), number_(value) {}
    // Integers are kept exactly (a double holds only 53 bits): seeds, counts and N_L read back unchanged.
    template <class Integer,
              std::enable_if_t<std::is_integral_v<Integer> && !std::is_same_v<Integer, bool>, int> = 0>
    Json(Integer value)
        : type_(Type::Number),
          number_(static_cast<double>(value)),
          isInteger_(true),
          negative_(isNegative(value)),
          magnitude_(isNegative(value) ? uint64_t(0) - static_cast<uint64_t>(value)
                                       : static_cast<uint64_t>(value)) {}
    Json(const char* value) : type_(Type::String), string_(value) {}
    Json(std::string value) : type_(Type::String), string_(std::move(value)) {}
    Json(const std::vector<double>& values);

    static Json array();
    static Json object();

    Type type() const { return type_; }
    bool isNull() const { return type_ == Type::Null; }
    bool isNumber() const { return type_ == Type::Number; }
    bool isString() const { return type_ == Type::String; }
    bool isArray() const { return type_ == Type::Array; }
    bool isObject() const { return type_ == Type::Object; }

    // Typed access; throws std::runtime_error naming the expected type on a mismatch.
    // number() of an integer beyond 2^53 is its nearest double; integer() and unsignedInteger() are exact
    // and throw unless the value is a whole number in their range.
    double number() const;
    bool isInteger() const { return isInteger_; }
    int64_t integer() const;
    uint64_t unsignedInteger() const;
    bool boolean() const;
    const std::string& string() const;
    const std::vector<Json>& items() const;
    const std::map<std::string, Json>& members() const;

    // Object access: operator[] inserts (turning Null into an object); at() throws naming the missing key.
    // operator[] and push() throw std::runtime_error on a value of another type.
    Json& operator[](const std::string& key);
    const Json& at(const std::string& key) const;
    bool contains(const std::string& key) const;
    // Array access: push() turns Null into an array; at() throws on an index out of range.
    void push(Json value);
    const Json& at(size_t index) const;
    // Number of items of an array or members of an object; throws for other types.
    size_t size() const;

    // Integers are written with all their digits; other numbers with the shortest digits (at most 17) that
    // read back to the same double; NaN and infinity as null. Object keys are sorted. indent <= 0 writes one
    // line without spaces.
    std::string dump(int indent = 2) const;
    // Strict RFC 8259 (any value at the top level; invalid UTF-8, duplicate keys, numbers out of double
    // range and nesting deeper than 512 are rejected too). A number without fraction or exponent in
    // [-2^63, 2^64) is kept as an exact integer ("-0" stays the double -0). Throws JsonParseError at the
    // first error.
    static Json parse(const std::string& text);

private:
    template <class Integer>
    static bool isNegative(Integer value) {
        if constexpr (std::is_signed_v<Integer>)
            return value < 0;
        else
            return false;
    }
    void dumpTo(std::string& out, int indent, int depth) const;

    Type type_ = Type::Null;
    bool bool_ = false;
    double number_ = 0;
    bool isInteger_ = false;  // then the value is exactly (negative_ ? -1 : 1) * magnitude_
    bool negative_ = false;
    uint64_t magnitude_ = 0;
    std::string string_;
    std::vector<Json> items_;
    std::map<std::string, Json> members_;
};

// The value reached from root by path: object keys, or decimal indices into arrays (what `bdpm query`
// takes). Throws std::runtime_error naming the first step that does not exist.
const Json& jsonAtPath(const Json& root, const std::vector<std::string>& path);
// A value as a shell script reads it: a string's own characters, anything else as one-line JSON.
std::string jsonText(const Json& value);

// Parses JSON text read from sourceName; throws InputError "SOURCE:LINE:COLUMN: message" on a syntax error.
Json parseJsonText(const std::string& text, const std::string& sourceName);
// Reads and parses a JSON file; throws InputError "PATH:LINE:COLUMN: message" on a syntax error and
// "PATH: message" when the file cannot be read.
Json readJsonFile(const std::string& path);
// Writes bytes atomically: path + ".tmp-<pid>" in the same folder, fsync, then rename; the temporary is
// removed on failure and an existing file at path is left as it was. Throws std::runtime_error("cannot write
// PATH: reason"), also for a full disk (ENOSPC) and a file-size limit (EFBIG, SIGXFSZ held off meanwhile).
void writeFileAtomic(const std::string& path, const std::string& contents);
// Removes the temporaries writeFileAtomic left in dir when its process was killed: NAME.tmp-<pid> of a pid
// that no longer runs. What a process that has just locked dir for writing calls.
void removeStaleTemporaries(const std::string& dir);

}  // namespace bdpm
