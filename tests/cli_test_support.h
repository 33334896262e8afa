// Shared helpers of the tests that run the `bdpm` program: temporary folders, running a command with its
// output captured, and a small Cornell box.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace bdpm::test {

inline const std::string kBinary = std::string(BDPM_BINARY_DIR) + "/bdpm";
inline const std::string kCornell = std::string(BDPM_SOURCE_DIR) + "/scenes/cornell_paper.scene";

// A fresh folder /tmp/bdpm-test-cli-<pid>-<n>, removed with its contents at the end of the test.
class TempFolder {
public:
    TempFolder() {
        static int count = 0;
        path_ = "/tmp/bdpm-test-cli-" + std::to_string(::getpid()) + "-" + std::to_string(count++);
        std::filesystem::remove_all(path_);
        std::filesystem::create_directories(path_);
    }
    ~TempFolder() {
        std::error_code ignored;
        std::filesystem::remove_all(path_, ignored);
    }
    TempFolder(const TempFolder&) = delete;
    TempFolder& operator=(const TempFolder&) = delete;

    const std::string& path() const { return path_; }
    std::string file(const std::string& name) const { return path_ + "/" + name; }

private:
    std::string path_;
};

inline std::string readText(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

inline void writeText(const std::string& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary);
    out << text;
}

inline std::string quoted(const std::string& word) { return "'" + word + "'"; }

struct RunResult {
    int status = -1;  // exit status, -1 if the process did not exit normally
    std::string out, err;
};

// Runs `bdpm ARGS` through the shell with stdout and stderr captured in files of folder.
inline RunResult runBdpm(const std::string& args, const TempFolder& folder) {
    const std::string outPath = folder.file("stdout.txt"), errPath = folder.file("stderr.txt");
    const int wait = std::system(
        (quoted(kBinary) + " " + args + " >" + quoted(outPath) + " 2>" + quoted(errPath)).c_str());
    RunResult result;
    if (wait != -1 && WIFEXITED(wait)) result.status = WEXITSTATUS(wait);
    result.out = readText(outPath);
    result.err = readText(errPath);
    return result;
}

// The Cornell box at side x side pixels, written into folder; its path.
inline std::string cornellOfSide(const TempFolder& folder, int side) {
    std::string text = readText(kCornell);
    const size_t at = text.find("resolution 256 256");
    REQUIRE(at != std::string::npos);
    text.replace(at, std::string("resolution 256 256").size(),
                 "resolution " + std::to_string(side) + " " + std::to_string(side));
    const std::string path = folder.file("cornell" + std::to_string(side) + ".scene");
    writeText(path, text);
    return path;
}

// The Cornell box at 24x24, for end-to-end runs of the pipeline in well under a second each.
inline std::string smallCornell(const TempFolder& folder) { return cornellOfSide(folder, 24); }

inline void requireSuccess(const RunResult& run) {
    INFO("stderr: " << run.err);
    REQUIRE(run.status == 0);
}

}  // namespace bdpm::test
