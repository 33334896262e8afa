// Command-line options: `--name value` pairs and positional arguments, every option with a default and help.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace bdpm::cli {

struct OptionSpec {
    std::string name;          // without the leading dashes
    std::string defaultValue;  // "" for no default
    std::string help;
    bool isFlag = false;  // takes no value
};

class Arguments {
public:
    Arguments(std::string command, std::string usage, std::vector<OptionSpec> options);

    // Parses args (after the command word); throws InputError naming the option and the value.
    void parse(const std::vector<std::string>& args);
    // parse(), then the help on stdout if asked for: returns false when the command should stop there.
    bool parseOrPrintHelp(const std::vector<std::string>& args);
    // Checks that the given options were passed; throws InputError naming the first missing one.
    void require(const std::vector<std::string>& names) const;
    // Exactly one positional SCENE and an --out DIR, as most commands need.
    void requireSceneAndOut() const;
    std::string helpText() const;
    bool helpRequested() const { return helpRequested_; }
    const std::string& command() const { return command_; }
    // Whether the command has the option (given or not).
    bool hasOption(const std::string& name) const { return find(name) != nullptr; }

    const std::vector<std::string>& positional() const { return positional_; }
    bool given(const std::string& name) const { return values_.count(name) != 0; }
    bool flag(const std::string& name) const { return given(name); }
    std::string text(const std::string& name) const;
    // Checked conversions: the whole value must parse, be finite and satisfy the bound.
    double real(const std::string& name) const;
    double positiveReal(const std::string& name) const;
    long long integer(const std::string& name, long long minimum) const;
    // All values (given or default), for the JSON summary.
    std::map<std::string, std::string> allValues() const;

private:
    const OptionSpec* find(const std::string& name) const;

    std::string command_, usage_;
    std::vector<OptionSpec> options_;
    std::map<std::string, std::string> values_;
    std::vector<std::string> positional_;
    bool helpRequested_ = false;
};

}  // namespace bdpm::cli
