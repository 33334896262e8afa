#include "ref/cli/arguments.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>

#include "ref/core/error.h"

namespace bdpm::cli {
namespace {

InputError optionError(const std::string& name, const std::string& value, const std::string& what) {
    return InputError("command line: --" + name + " '" + value + "': " + what);
}

}  // namespace

Arguments::Arguments(std::string command, std::string usage, std::vector<OptionSpec> options)
    : command_(std::move(command)), usage_(std::move(usage)), options_(std::move(options)) {}

const OptionSpec* Arguments::find(const std::string& name) const {
    for (const OptionSpec& option : options_)
        if (option.name == name) return &option;
    return nullptr;
}

void Arguments::parse(const std::vector<std::string>& args) {
    for (size_t k = 0; k < args.size(); ++k) {
        const std::string& word = args[k];
        if (word == "--help" || word == "-h") {
            helpRequested_ = true;
            continue;
        }
        if (word.rfind("--", 0) != 0) {
            positional_.push_back(word);
            continue;
        }
        const std::string name = word.substr(2);
        const OptionSpec* option = find(name);
        if (!option)
            throw InputError("command line: unknown option '" + word + "' for 'bdpm " + command_ + "'");
        if (option->isFlag) {
            values_[name] = "1";
            continue;
        }
        if (k + 1 >= args.size()) throw InputError("command line: option '" + word + "' needs a value");
        values_[name] = args[++k];
    }
}

bool Arguments::parseOrPrintHelp(const std::vector<std::string>& args) {
    parse(args);
    if (helpRequested_) std::cout << helpText();
    return !helpRequested_;
}

void Arguments::require(const std::vector<std::string>& names) const {
    for (const std::string& name : names)
        if (!given(name)) throw InputError("command line: bdpm " + command_ + " needs --" + name);
}

void Arguments::requireSceneAndOut() const {
    if (positional_.size() != 1)
        throw InputError("command line: bdpm " + command_ + " needs exactly one SCENE");
    require({"out"});
}

std::string Arguments::helpText() const {
    std::ostringstream out;
    out << "usage: " << usage_ << "\n\noptions:\n";
    for (const OptionSpec& option : options_) {
        std::string left = "  --" + option.name + (option.isFlag ? "" : " VALUE");
        left.resize(std::max<size_t>(left.size() + 1, 26), ' ');
        out << left << option.help;
        if (!option.defaultValue.empty()) out << " (default: " << option.defaultValue << ")";
        out << "\n";
    }
    out << "  --help                  this text\n";
    return out.str();
}

std::string Arguments::text(const std::string& name) const {
    const auto given = values_.find(name);
    if (given != values_.end()) return given->second;
    const OptionSpec* option = find(name);
    return option ? option->defaultValue : std::string();
}

double Arguments::real(const std::string& name) const {
    const std::string value = text(name);
    errno = 0;
    char* end = nullptr;
    const double parsed = std::strtod(value.c_str(), &end);
    if (value.empty() || end != value.c_str() + value.size() || errno == ERANGE)
        throw optionError(name, value, "not a number");
    if (!std::isfinite(parsed)) throw optionError(name, value, "must be finite");
    return parsed;
}

double Arguments::positiveReal(const std::string& name) const {
    const double parsed = real(name);
    if (!(parsed > 0)) throw optionError(name, text(name), "must be > 0");
    return parsed;
}

long long Arguments::integer(const std::string& name, long long minimum) const {
    const std::string value = text(name);
    errno = 0;
    char* end = nullptr;
    const long long parsed = std::strtoll(value.c_str(), &end, 10);
    if (value.empty() || end != value.c_str() + value.size() || errno == ERANGE)
        throw optionError(name, value, "not an integer");
    if (parsed < minimum) throw optionError(name, value, "must be >= " + std::to_string(minimum));
    return parsed;
}

std::map<std::string, std::string> Arguments::allValues() const {
    std::map<std::string, std::string> all;
    for (const OptionSpec& option : options_)
        if (!option.isFlag || given(option.name)) all[option.name] = text(option.name);
    return all;
}

}  // namespace bdpm::cli
