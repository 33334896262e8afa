// The `bdpm` commands. Each parses its options, calls library code and returns the process exit status;
// InputError means status 2.
#pragma once

#include <string>
#include <vector>

namespace bdpm::cli {

int renderCommand(const std::vector<std::string>& args);
int referenceCommand(const std::vector<std::string>& args);
int estimateCommand(const std::vector<std::string>& args);
int mergeCommand(const std::vector<std::string>& args);
int predictCommand(const std::vector<std::string>& args);
int timingCommand(const std::vector<std::string>& args);
int optimiseCommand(const std::vector<std::string>& args);
int queryCommand(const std::vector<std::string>& args);
int renderSetCommand(const std::vector<std::string>& args);

}  // namespace bdpm::cli
