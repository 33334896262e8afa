// JSON value, writer and strict RFC 8259 parser; the atomic file writer shared by the io module.
#include "ref/io/json.h"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <system_error>

#include "ref/core/error.h"

namespace bdpm {

JsonParseError::JsonParseError(int line, int column, const std::string& message)
    : std::runtime_error(std::to_string(line) + ":" + std::to_string(column) + ": " + message),
      line_(line),
      column_(column),
      message_(message) {}

namespace {

const char* typeName(Json::Type type) {
    switch (type) {
        case Json::Type::Null:
            return "null";
        case Json::Type::Bool:
            return "a boolean";
        case Json::Type::Number:
            return "a number";
        case Json::Type::String:
            return "a string";
        case Json::Type::Array:
            return "an array";
        case Json::Type::Object:
            return "an object";
    }
    return "unknown";
}

[[noreturn]] void throwTypeMismatch(Json::Type actual, Json::Type expected) {
    throw std::runtime_error(std::string("JSON value is ") + typeName(actual) + ", expected " +
                             typeName(expected));
}

void appendNumber(std::string& out, double value) {
    if (!std::isfinite(value)) {
        out += "null";
        return;
    }
    // Shortest representation that reads back to the same double (never more than 17 digits).
    char buffer[32];
    const std::to_chars_result result = std::to_chars(buffer, buffer + sizeof(buffer), value);
    out.append(buffer, result.ptr);
}

void appendInteger(std::string& out, bool negative, uint64_t magnitude) {
    if (negative) out += '-';
    char buffer[24];
    const std::to_chars_result result = std::to_chars(buffer, buffer + sizeof(buffer), magnitude);
    out.append(buffer, result.ptr);
}

void appendString(std::string& out, const std::string& value) {
    static const char* const kHex = "0123456789abcdef";
    out += '"';
    for (const char c : value) {
        const unsigned char byte = static_cast<unsigned char>(c);
        switch (c) {
            case '"':
                out += "\\\"";
                break;
            case '\\':
                out += "\\\\";
                break;
            case '\b':
                out += "\\b";
                break;
            case '\f':
                out += "\\f";
                break;
            case '\n':
                out += "\\n";
                break;
            case '\r':
                out += "\\r";
                break;
            case '\t':
                out += "\\t";
                break;
            default:
                if (byte < 0x20) {
                    out += "\\u00";
                    out += kHex[byte >> 4];
                    out += kHex[byte & 0xf];
                } else {
                    out += c;
                }
        }
    }
    out += '"';
}

void appendNewline(std::string& out, int indent, int depth) {
    if (indent <= 0) return;
    out += '\n';
    out.append(static_cast<size_t>(indent) * static_cast<size_t>(depth), ' ');
}

void appendUtf8(std::string& out, uint32_t codePoint) {
    if (codePoint < 0x80) {
        out += static_cast<char>(codePoint);
    } else if (codePoint < 0x800) {
        out += static_cast<char>(0xc0 | (codePoint >> 6));
        out += static_cast<char>(0x80 | (codePoint & 0x3f));
    } else if (codePoint < 0x10000) {
        out += static_cast<char>(0xe0 | (codePoint >> 12));
        out += static_cast<char>(0x80 | ((codePoint >> 6) & 0x3f));
        out += static_cast<char>(0x80 | (codePoint & 0x3f));
    } else {
        out += static_cast<char>(0xf0 | (codePoint >> 18));
        out += static_cast<char>(0x80 | ((codePoint >> 12) & 0x3f));
        out += static_cast<char>(0x80 | ((codePoint >> 6) & 0x3f));
        out += static_cast<char>(0x80 | (codePoint & 0x3f));
    }
}

// Decimal exponent of the leading significant digit of a grammatical JSON number with a nonzero digit
// (1e3 -> 3, 0.05 -> -2); saturates instead of overflowing.
long long decimalOrder(const char* first, const char* last) {
    const char* p = first;
    if (*p == '-') ++p;
    long long order = 0;
    bool seenSignificant = false;
    bool inFraction = false;
    for (; p != last && *p != 'e' && *p != 'E'; ++p) {
        if (*p == '.') {
            inFraction = true;
            continue;
        }
        if (!seenSignificant && *p != '0') {
            seenSignificant = true;
            if (inFraction) --order;
        } else if (seenSignificant && !inFraction) {
            ++order;
        } else if (!seenSignificant && inFraction) {
            --order;
        }
    }
    if (p == last) return order;
    ++p;
    const bool negative = *p == '-';
    if (*p == '-' || *p == '+') ++p;
    long long exponent = 0;
    for (; p != last && exponent < 1000000000LL; ++p) exponent = exponent * 10 + (*p - '0');
    return order + (negative ? -exponent : exponent);
}

// Recursive-descent parser over the whole text; tracks the position for error messages.
class Parser {
public:
    explicit Parser(const std::string& text) : text_(text) {}

    Json parseDocument() {
        skipWhitespace();
        if (atEnd()) fail("empty input, expected a JSON value");
        Json value = parseValue(0);
        skipWhitespace();
        if (!atEnd()) fail(std::string("unexpected ") + describe(peek()) + " after the JSON value");
        return value;
    }

private:
    static constexpr int kMaxDepth = 512;

    bool atEnd() const { return pos_ >= text_.size(); }
    char peek() const { return text_[pos_]; }

    // Line and column (1-based, bytes) of an offset.
    [[noreturn]] void failAt(size_t offset, const std::string& message) const {
        int line = 1;
        int column = 1;
        for (size_t i = 0; i < offset && i < text_.size(); ++i) {
            if (text_[i] == '\n') {
                ++line;
                column = 1;
            } else {
                ++column;
            }
        }
        throw JsonParseError(line, column, message);
    }
    [[noreturn]] void fail(const std::string& message) const { failAt(pos_, message); }

    static std::string describe(char c) {
        const unsigned char byte = static_cast<unsigned char>(c);
        if (byte >= 0x20 && byte < 0x7f) return std::string("'") + c + "'";
        char buffer[16];
        std::snprintf(buffer, sizeof(buffer), "byte 0x%02x", byte);
        return buffer;
    }

    void skipWhitespace() {
        while (!atEnd() && (peek() == ' ' || peek() == '\t' || peek() == '\n' || peek() == '\r')) ++pos_;
    }

    void expectLiteral(const char* literal, size_t start) {
        const size_t length = std::strlen(literal);
        if (text_.compare(pos_, length, literal) != 0)
            failAt(start, "invalid literal, expected '" + std::string(literal) + "'");
        pos_ += length;
    }

    Json parseValue(int depth) {
        if (depth >= kMaxDepth) fail("nesting deeper than " + std::to_string(kMaxDepth));
        if (atEnd()) fail("unexpected end of input, expected a JSON value");
        const char c = peek();
        const size_t start = pos_;
        switch (c) {
            case '{':
                return parseObject(depth);
            case '[':
                return parseArray(depth);
            case '"':
                return Json(parseString());
            case 't':
                expectLiteral("true", start);
                return Json(true);
            case 'f':
                expectLiteral("false", start);
                return Json(false);
            case 'n':
                expectLiteral("null", start);
                return Json();
            default:
                if (c == '-' || (c >= '0' && c <= '9')) return parseNumber();
                fail(std::string("unexpected ") + describe(c) + ", expected a JSON value");
        }
    }

    Json parseObject(int depth) {
        ++pos_;  // '{'
        Json object = Json::object();
        skipWhitespace();
        if (!atEnd() && peek() == '}') {
            ++pos_;
            return object;
        }
        for (;;) {
            skipWhitespace();
            if (atEnd()) fail("unexpected end of input inside an object");
            if (peek() != '"') {
                fail(peek() == '}' ? "trailing comma in an object"
                                   : "unexpected " + describe(peek()) + ", expected a quoted key");
            }
            const size_t keyStart = pos_;
            std::string key = parseString();
            if (object.contains(key)) failAt(keyStart, "duplicate key \"" + key + "\"");
            skipWhitespace();
            if (atEnd() || peek() != ':')
                fail(atEnd() ? "unexpected end of input, expected ':'"
                             : "unexpected " + describe(peek()) + ", expected ':'");
            ++pos_;
            skipWhitespace();
            object[key] = parseValue(depth + 1);
            skipWhitespace();
            if (atEnd()) fail("unexpected end of input inside an object, expected ',' or '}'");
            if (peek() == '}') {
                ++pos_;
                return object;
            }
            if (peek() != ',') fail("unexpected " + describe(peek()) + ", expected ',' or '}'");
            ++pos_;
        }
    }

    Json parseArray(int depth) {
        ++pos_;  // '['
        Json array = Json::array();
        skipWhitespace();
        if (!atEnd() && peek() == ']') {
            ++pos_;
            return array;
        }
        for (;;) {
            skipWhitespace();
            if (!atEnd() && peek() == ']') fail("trailing comma in an array");
            array.push(parseValue(depth + 1));
            skipWhitespace();
            if (atEnd()) fail("unexpected end of input inside an array, expected ',' or ']'");
            if (peek() == ']') {
                ++pos_;
                return array;
            }
            if (peek() != ',') fail("unexpected " + describe(peek()) + ", expected ',' or ']'");
            ++pos_;
        }
    }

    uint32_t parseHex4() {
        if (text_.size() - pos_ < 4) fail("truncated \\u escape");
        uint32_t value = 0;
        for (int i = 0; i < 4; ++i) {
            const char c = text_[pos_ + static_cast<size_t>(i)];
            uint32_t digit = 0;
            if (c >= '0' && c <= '9')
                digit = static_cast<uint32_t>(c - '0');
            else if (c >= 'a' && c <= 'f')
                digit = static_cast<uint32_t>(c - 'a' + 10);
            else if (c >= 'A' && c <= 'F')
                digit = static_cast<uint32_t>(c - 'A' + 10);
            else
                failAt(pos_ + static_cast<size_t>(i),
                       "invalid hex digit " + describe(c) + " in a \\u escape");
            value = value * 16 + digit;
        }
        pos_ += 4;
        return value;
    }

    // One raw UTF-8 sequence starting at pos_ (RFC 3629: no overlongs, no surrogates, <= U+10FFFF).
    void copyUtf8Sequence(std::string& out) {
        const unsigned char lead = static_cast<unsigned char>(text_[pos_]);
        size_t length = 0;
        uint32_t minimum = 0;
        uint32_t codePoint = 0;
        if (lead >= 0xc2 && lead <= 0xdf) {
            length = 2;
            minimum = 0x80;
            codePoint = lead & 0x1fu;
        } else if (lead >= 0xe0 && lead <= 0xef) {
            length = 3;
            minimum = 0x800;
            codePoint = lead & 0x0fu;
        } else if (lead >= 0xf0 && lead <= 0xf4) {
            length = 4;
            minimum = 0x10000;
            codePoint = lead & 0x07u;
        } else
            fail("invalid UTF-8 " + describe(static_cast<char>(lead)));
        if (text_.size() - pos_ < length) fail("truncated UTF-8 sequence");
        for (size_t i = 1; i < length; ++i) {
            const unsigned char next = static_cast<unsigned char>(text_[pos_ + i]);
            if ((next & 0xc0) != 0x80) fail("invalid UTF-8 sequence");
            codePoint = (codePoint << 6) | (next & 0x3fu);
        }
        if (codePoint < minimum || codePoint > 0x10ffff || (codePoint >= 0xd800 && codePoint <= 0xdfff)) {
            fail("invalid UTF-8 sequence");
        }
        out.append(text_, pos_, length);
        pos_ += length;
    }

    std::string parseString() {
        const size_t start = pos_;
        ++pos_;  // opening quote
        std::string out;
        for (;;) {
            if (atEnd()) failAt(start, "unterminated string");
            const char c = peek();
            const unsigned char byte = static_cast<unsigned char>(c);
            if (c == '"') {
                ++pos_;
                return out;
            }
            if (byte < 0x20) fail("unescaped control character " + describe(c) + " in a string");
            if (byte >= 0x80) {
                copyUtf8Sequence(out);
                continue;
            }
            if (c != '\\') {
                out += c;
                ++pos_;
                continue;
            }
            const size_t escapeStart = pos_;
            ++pos_;
            if (atEnd()) failAt(start, "unterminated string");
            const char escape = peek();
            ++pos_;
            switch (escape) {
                case '"':
                    out += '"';
                    break;
                case '\\':
                    out += '\\';
                    break;
                case '/':
                    out += '/';
                    break;
                case 'b':
                    out += '\b';
                    break;
                case 'f':
                    out += '\f';
                    break;
                case 'n':
                    out += '\n';
                    break;
                case 'r':
                    out += '\r';
                    break;
                case 't':
                    out += '\t';
                    break;
                case 'u': {
                    uint32_t codePoint = parseHex4();
                    if (codePoint >= 0xdc00 && codePoint <= 0xdfff)
                        failAt(escapeStart, "lone low surrogate in a \\u escape");
                    if (codePoint >= 0xd800 && codePoint <= 0xdbff) {
                        // [RFC 8259 Sec. 7] a high surrogate must be followed by an escaped low surrogate.
                        if (text_.compare(pos_, 2, "\\u") != 0)
                            failAt(escapeStart, "lone high surrogate in a \\u escape");
                        pos_ += 2;
                        const uint32_t low = parseHex4();
                        if (low < 0xdc00 || low > 0xdfff)
                            failAt(escapeStart, "high surrogate not followed by a low surrogate");
                        codePoint = 0x10000 + ((codePoint - 0xd800) << 10) + (low - 0xdc00);
                    }
                    appendUtf8(out, codePoint);
                    break;
                }
                default:
                    failAt(escapeStart, "invalid escape '\\" + std::string(1, escape) + "'");
            }
        }
    }

    Json parseNumber() {
        const size_t start = pos_;
        auto isDigit = [this] { return !atEnd() && peek() >= '0' && peek() <= '9'; };
        if (peek() == '-') ++pos_;
        if (!isDigit()) fail("expected a digit");
        if (peek() == '0') {
            ++pos_;
            if (isDigit()) failAt(start, "leading zeros are not allowed in numbers");
        } else {
            while (isDigit()) ++pos_;
        }
        const size_t integerEnd = pos_;
        if (!atEnd() && peek() == '.') {
            ++pos_;
            if (!isDigit()) fail("expected a digit after the decimal point");
            while (isDigit()) ++pos_;
        }
        if (!atEnd() && (peek() == 'e' || peek() == 'E')) {
            ++pos_;
            if (!atEnd() && (peek() == '+' || peek() == '-')) ++pos_;
            if (!isDigit()) fail("expected a digit in the exponent");
            while (isDigit()) ++pos_;
        }
        const char* first = text_.data() + start;
        const char* last = text_.data() + pos_;
        // A whole number in [-2^63, 2^64) stays exact; "-0" is left to the double, whose sign it keeps.
        if (integerEnd == pos_) {
            const bool negative = *first == '-';
            uint64_t magnitude = 0;
            const std::from_chars_result digits =
                std::from_chars(first + (negative ? 1 : 0), last, magnitude);
            const bool fits = digits.ec == std::errc() && (!negative || magnitude <= (uint64_t(1) << 63));
            if (fits && !(negative && magnitude == 0)) {
                if (!negative) return Json(magnitude);
                return Json(magnitude == (uint64_t(1) << 63) ? std::numeric_limits<int64_t>::min()
                                                             : -static_cast<int64_t>(magnitude));
            }
        }
        // from_chars is locale-independent and correctly rounded.
        double value = 0;
        const std::from_chars_result result = std::from_chars(first, last, value);
        if (result.ec == std::errc::result_out_of_range) {
            // Too small for a subnormal reads as a signed zero; too large for a double is an error.
            if (decimalOrder(first, last) > 0)
                failAt(start, "number " + std::string(first, last) + " is out of double range");
            value = *first == '-' ? -0.0 : 0.0;
        } else if (result.ec != std::errc() || result.ptr != last) {
            failAt(start, "invalid number " + std::string(first, last));
        }
        return Json(value);
    }

    const std::string& text_;
    size_t pos_ = 0;
};

// A write beyond the file-size limit (RLIMIT_FSIZE, `ulimit -f`) raises SIGXFSZ, whose default action kills
// the process and leaves the temporary behind. Blocked in this thread while writing, the write fails with
// EFBIG instead, a named error; the signal it left pending is taken back before the old mask returns.
class FileSizeSignalBlock {
public:
    FileSizeSignalBlock() {
        sigemptyset(&signal_);
        sigaddset(&signal_, SIGXFSZ);
        pthread_sigmask(SIG_BLOCK, &signal_, &previous_);
    }
    ~FileSizeSignalBlock() {
        if (!sigismember(&previous_, SIGXFSZ)) {
            const timespec now{0, 0};
            while (sigtimedwait(&signal_, nullptr, &now) == SIGXFSZ) {
            }
        }
        pthread_sigmask(SIG_SETMASK, &previous_, nullptr);
    }
    FileSizeSignalBlock(const FileSizeSignalBlock&) = delete;
    FileSizeSignalBlock& operator=(const FileSizeSignalBlock&) = delete;

private:
    sigset_t signal_;
    sigset_t previous_;
};

[[noreturn]] void failAtomicWrite(const std::string& path, const std::string& temporary,
                                  const std::string& reason) {
    std::remove(temporary.c_str());
    throw std::runtime_error("cannot write " + path + ": " + reason);
}

}  // namespace

Json::Json(const std::vector<double>& values) : type_(Type::Array) {
    items_.reserve(values.size());
    for (const double value : values) items_.emplace_back(value);
}

Json Json::array() {
    Json value;
    value.type_ = Type::Array;
    return value;
}

Json Json::object() {
    Json value;
    value.type_ = Type::Object;
    return value;
}

double Json::number() const {
    if (type_ != Type::Number) throwTypeMismatch(type_, Type::Number);
    return number_;
}

int64_t Json::integer() const {
    if (type_ != Type::Number) throwTypeMismatch(type_, Type::Number);
    if (isInteger_) {
        if (negative_ ? magnitude_ > (uint64_t(1) << 63) : magnitude_ >= (uint64_t(1) << 63))
            throw std::runtime_error("JSON number " + dump(0) + " is outside the 64-bit signed range");
        return negative_ ? static_cast<int64_t>(uint64_t(0) - magnitude_) : static_cast<int64_t>(magnitude_);
    }
    // A double is exact here when it is whole and inside [-2^63, 2^63).
    if (number_ != std::floor(number_) || !(number_ >= -0x1p63 && number_ < 0x1p63))
        throw std::runtime_error("JSON number " + dump(0) + " is not a 64-bit signed integer");
    return static_cast<int64_t>(number_);
}

uint64_t Json::unsignedInteger() const {
    if (type_ != Type::Number) throwTypeMismatch(type_, Type::Number);
    if (isInteger_) {
        if (negative_ && magnitude_ != 0) throw std::runtime_error("JSON number " + dump(0) + " is negative");
        return magnitude_;
    }
    if (number_ != std::floor(number_) || !(number_ >= 0 && number_ < 0x1p64))
        throw std::runtime_error("JSON number " + dump(0) + " is not a 64-bit unsigned integer");
    return static_cast<uint64_t>(number_);
}

bool Json::boolean() const {
    if (type_ != Type::Bool) throwTypeMismatch(type_, Type::Bool);
    return bool_;
}

const std::string& Json::string() const {
    if (type_ != Type::String) throwTypeMismatch(type_, Type::String);
    return string_;
}

const std::vector<Json>& Json::items() const {
    if (type_ != Type::Array) throwTypeMismatch(type_, Type::Array);
    return items_;
}

const std::map<std::string, Json>& Json::members() const {
    if (type_ != Type::Object) throwTypeMismatch(type_, Type::Object);
    return members_;
}

Json& Json::operator[](const std::string& key) {
    if (type_ == Type::Null) type_ = Type::Object;
    if (type_ != Type::Object) throwTypeMismatch(type_, Type::Object);
    return members_[key];
}

const Json& Json::at(const std::string& key) const {
    const auto found = members().find(key);
    if (found == members_.end()) throw std::runtime_error("JSON object has no key \"" + key + "\"");
    return found->second;
}

bool Json::contains(const std::string& key) const {
    return type_ == Type::Object && members_.count(key) != 0;
}

void Json::push(Json value) {
    if (type_ == Type::Null) type_ = Type::Array;
    if (type_ != Type::Array) throwTypeMismatch(type_, Type::Array);
    items_.push_back(std::move(value));
}

const Json& Json::at(size_t index) const {
    if (index >= items().size()) {
        throw std::runtime_error("JSON array index " + std::to_string(index) + " out of range (size " +
                                 std::to_string(items_.size()) + ")");
    }
    return items_[index];
}

size_t Json::size() const {
    if (type_ == Type::Array) return items_.size();
    if (type_ == Type::Object) return members_.size();
    throw std::runtime_error(std::string("JSON value is ") + typeName(type_) +
                             ", expected an array or an object");
}

std::string Json::dump(int indent) const {
    std::string out;
    dumpTo(out, indent, 0);
    return out;
}

void Json::dumpTo(std::string& out, int indent, int depth) const {
    switch (type_) {
        case Type::Null:
            out += "null";
            break;
        case Type::Bool:
            out += bool_ ? "true" : "false";
            break;
        case Type::Number:
            if (isInteger_)
                appendInteger(out, negative_, magnitude_);
            else
                appendNumber(out, number_);
            break;
        case Type::String:
            appendString(out, string_);
            break;
        case Type::Array: {
            if (items_.empty()) {
                out += "[]";
                break;
            }
            out += '[';
            for (size_t i = 0; i < items_.size(); ++i) {
                if (i > 0) out += ',';
                appendNewline(out, indent, depth + 1);
                items_[i].dumpTo(out, indent, depth + 1);
            }
            appendNewline(out, indent, depth);
            out += ']';
            break;
        }
        case Type::Object: {
            if (members_.empty()) {
                out += "{}";
                break;
            }
            out += '{';
            bool first = true;
            for (const auto& [key, value] : members_) {
                if (!first) out += ',';
                first = false;
                appendNewline(out, indent, depth + 1);
                appendString(out, key);
                out += indent > 0 ? ": " : ":";
                value.dumpTo(out, indent, depth + 1);
            }
            appendNewline(out, indent, depth);
            out += '}';
            break;
        }
    }
}

Json Json::parse(const std::string& text) { return Parser(text).parseDocument(); }

const Json& jsonAtPath(const Json& root, const std::vector<std::string>& path) {
    const Json* value = &root;
    std::string reached;
    for (const std::string& step : path) {
        const std::string where = reached.empty() ? "the top level" : "'" + reached + "'";
        if (value->isObject()) {
            if (!value->contains(step)) throw std::runtime_error("no key '" + step + "' in " + where);
            value = &value->at(step);
        } else if (value->isArray()) {
            size_t index = 0;
            const std::from_chars_result parsed =
                std::from_chars(step.data(), step.data() + step.size(), index);
            if (parsed.ec != std::errc() || parsed.ptr != step.data() + step.size() || index >= value->size())
                throw std::runtime_error("no index '" + step + "' in the array " + where + " of " +
                                         std::to_string(value->size()) + " items");
            value = &value->at(index);
        } else {
            throw std::runtime_error("'" + step + "' asked of " + where + ", which is " +
                                     typeName(value->type()));
        }
        reached += (reached.empty() ? "" : ".") + step;
    }
    return *value;
}

std::string jsonText(const Json& value) { return value.isString() ? value.string() : value.dump(0); }

Json readJsonFile(const std::string& path) {
    std::ifstream file(path, std::ios::binary);
    if (!file) throw InputError(path, 0, std::string("cannot open: ") + std::strerror(errno));
    std::ostringstream contents;
    contents << file.rdbuf();
    if (file.bad()) throw InputError(path, 0, "read error");
    return parseJsonText(contents.str(), path);
}

Json parseJsonText(const std::string& text, const std::string& sourceName) {
    try {
        return Json::parse(text);
    } catch (const JsonParseError& error) {
        throw InputError(sourceName + ":" + std::to_string(error.line()) + ":" +
                         std::to_string(error.column()) + ": " + error.message());
    }
}

namespace {

constexpr char kTemporaryMark[] = ".tmp-";

}  // namespace

void removeStaleTemporaries(const std::string& dir) {
    std::error_code error;
    for (const std::filesystem::directory_entry& entry : std::filesystem::directory_iterator(dir, error)) {
        const std::string name = entry.path().filename().string();
        const size_t mark = name.rfind(kTemporaryMark);
        if (mark == std::string::npos || mark == 0) continue;
        const std::string pid = name.substr(mark + std::strlen(kTemporaryMark));
        if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos || pid.size() > 9)
            continue;
        const pid_t owner = static_cast<pid_t>(std::stol(pid));
        if (owner == ::getpid() || ::kill(owner, 0) == 0 || errno != ESRCH) continue;
        std::filesystem::remove(entry.path(), error);
    }
}

void writeFileAtomic(const std::string& path, const std::string& contents) {
    // The temporary lives in the target's folder so that rename() cannot cross file systems.
    const std::string temporary = path + kTemporaryMark + std::to_string(static_cast<long>(::getpid()));
    const FileSizeSignalBlock blockFileSizeSignal;
    const int file = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    if (file < 0) failAtomicWrite(path, temporary, std::strerror(errno));
    for (size_t written = 0; written < contents.size();) {
        const ssize_t count = ::write(file, contents.data() + written, contents.size() - written);
        if (count < 0 && errno == EINTR) continue;
        if (count <= 0) {
            const int writeErrno = count < 0 ? errno : EIO;
            ::close(file);
            failAtomicWrite(path, temporary, std::strerror(writeErrno));
        }
        written += static_cast<size_t>(count);
    }
    // A file system may accept the writes and report a full disk only when the data reaches it: fsync
    // before the rename, so that a renamed output is complete.
    if (::fsync(file) != 0) {
        const int syncErrno = errno;
        ::close(file);
        failAtomicWrite(path, temporary, std::strerror(syncErrno));
    }
    if (::close(file) != 0) failAtomicWrite(path, temporary, std::strerror(errno));
    if (std::rename(temporary.c_str(), path.c_str()) != 0)
        failAtomicWrite(path, temporary, std::strerror(errno));
}

}  // namespace bdpm
