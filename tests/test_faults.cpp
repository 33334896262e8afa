// Faults in ref/io: a full disk and a file-size limit give a named error and leave the previous outputs as
// they were, with no temporary behind; two processes writing to one output folder are refused.
#include <fcntl.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>

#include "ref/core/error.h"
#include "ref/core/rng.h"
#include "ref/io/exr_io.h"
#include "ref/io/json.h"
#include "ref/io/output_folder_lock.h"

#ifndef BDPM_SOURCE_DIR
#error "BDPM_SOURCE_DIR must name the repository root"
#endif
#ifndef BDPM_BINARY_DIR
#error "BDPM_BINARY_DIR must name the build folder"
#endif

namespace {

namespace fs = std::filesystem;
using bdpm::ExrImage;

const std::string kBinary = std::string(BDPM_BINARY_DIR) + "/bdpm";

class Scratch {
public:
    Scratch() {
        char pattern[] = "/tmp/bdpm-test-faults-XXXXXX";
        REQUIRE(::mkdtemp(pattern) != nullptr);
        path_ = pattern;
    }
    ~Scratch() {
        std::error_code ignored;
        fs::remove_all(path_, ignored);
    }
    Scratch(const Scratch&) = delete;
    Scratch& operator=(const Scratch&) = delete;
    std::string file(const std::string& name) const { return (path_ / name).string(); }
    const fs::path& path() const { return path_; }

private:
    fs::path path_;
};

std::string readBytes(const std::string& path) {
    std::ifstream file(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>());
}

std::vector<std::string> entriesOf(const fs::path& dir) {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir)) names.push_back(entry.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}

// Noise does not compress: an image whose EXR is about 4 bytes per value.
ExrImage noiseImage(int side) {
    ExrImage image;
    image.width = image.height = side;
    bdpm::PathRng rng(9, 0, bdpm::RngRole::Test, static_cast<uint64_t>(side));
    for (const char* name : {"mean", "variance"})
        for (int p = 0; p < side * side; ++p)
            image.channels[name].push_back(static_cast<float>(rng.uniform()));
    return image;
}

// What a write into a folder without room must do: throw "cannot write PATH: reason", keep the old file
// byte for byte and leave nothing else in the folder. Returns what went wrong, empty if nothing (plain code,
// no Catch assertions: it also runs in a forked child).
std::string namedFailureProblem(const fs::path& dir, const std::string& reason) {
    const std::string json = (dir / "render.json").string(), exr = (dir / "render.exr").string();
    const std::string oldJson = readBytes(json), oldExr = readBytes(exr);
    const std::vector<std::string> before = entriesOf(dir);
    auto messageOf = [](auto write) -> std::string {
        try {
            write();
        } catch (const std::runtime_error& error) {
            return error.what();
        }
        return "no error";
    };
    const std::string jsonMessage = messageOf([&] { bdpm::writeFileAtomic(json, std::string(200000, 'x')); });
    if (jsonMessage != "cannot write " + json + ": " + reason) return "writeFileAtomic: " + jsonMessage;
    const std::string exrMessage = messageOf([&] { bdpm::writeExr(exr, noiseImage(160)); });
    if (exrMessage != "cannot write " + exr + ": " + reason) return "writeExr: " + exrMessage;
    if (readBytes(json) != oldJson || readBytes(exr) != oldExr) return "a previous output changed";
    if (entriesOf(dir) != before) return "the folder's entries changed";
    return "";
}

// A tmpfs mounted for the test's lifetime; mounted() is false without the right to mount.
class SmallTmpfs {
public:
    explicit SmallTmpfs(const fs::path& at) : at_(at) {
        fs::create_directory(at_);
        mounted_ = ::mount("tmpfs", at_.c_str(), "tmpfs", 0, "size=64k") == 0;
        error_ = mounted_ ? 0 : errno;
    }
    ~SmallTmpfs() {
        if (mounted_) ::umount(at_.c_str());
    }
    SmallTmpfs(const SmallTmpfs&) = delete;
    SmallTmpfs& operator=(const SmallTmpfs&) = delete;
    bool mounted() const { return mounted_; }
    int error() const { return error_; }

private:
    fs::path at_;
    bool mounted_ = false;
    int error_ = 0;
};

void writePreviousOutputs(const fs::path& dir) {
    bdpm::writeFileAtomic((dir / "render.json").string(), "{\"previous\": true}\n");
    bdpm::writeExr((dir / "render.exr").string(), noiseImage(8));
}

// A tiny Cornell box scene for the command-line cases.
std::string smallScene(const Scratch& scratch) {
    std::string text = readBytes(std::string(BDPM_SOURCE_DIR) + "/scenes/cornell_paper.scene");
    text.replace(text.find("resolution 256 256"), 18, "resolution 48 48");
    const std::string path = scratch.file("small.scene");
    std::ofstream(path) << text;
    return path;
}

struct Run {
    int status = -1;
    std::string err;
};

Run runShell(const std::string& command, const Scratch& scratch) {
    const std::string errPath = scratch.file("stderr.txt");
    const int status = std::system((command + " > /dev/null 2> " + errPath).c_str());
    Run run;
    run.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    run.err = readBytes(errPath);
    return run;
}

}  // namespace

TEST_CASE("faults: a full file system gives a named error and keeps the previous outputs", "[faults]") {
    Scratch scratch;
    const fs::path disk = scratch.path() / "disk";
    // A 64 KiB tmpfs needs the right to mount (root in CI); without it the file-size limit below covers
    // the same paths with EFBIG instead of ENOSPC.
    const SmallTmpfs tmpfs(disk);
    if (!tmpfs.mounted()) {
        WARN("cannot mount a tmpfs here (" << std::strerror(tmpfs.error())
                                           << "): only the file-size limit is tested");
        return;
    }
    writePreviousOutputs(disk);
    CHECK(namedFailureProblem(disk, std::strerror(ENOSPC)) == "");
}

TEST_CASE("faults: a file-size limit gives a named error, not SIGXFSZ, and keeps the previous outputs",
          "[faults]") {
    Scratch scratch;
    writePreviousOutputs(scratch.path());
    // In a child, so that the limit and its signal stay out of the test program.
    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) {
        const rlimit limit{32768, 32768};
        if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) ::_exit(3);
        const std::string problem = namedFailureProblem(scratch.path(), std::strerror(EFBIG));
        if (!problem.empty()) std::fprintf(stderr, "file-size limit: %s\n", problem.c_str());
        ::_exit(problem.empty() ? 0 : 4);
    }
    int wait = 0;
    REQUIRE(::waitpid(child, &wait, 0) == child);
    INFO("child status " << wait);
    REQUIRE(WIFEXITED(wait));  // not killed by SIGXFSZ
    CHECK(WEXITSTATUS(wait) == 0);
    // The child's failed writes left the folder as it was.
    CHECK(entriesOf(scratch.path()) == std::vector<std::string>{"render.exr", "render.json"});
}

TEST_CASE("faults: bdpm under ulimit -f names the file it cannot write and keeps the previous render",
          "[faults][cli]") {
    Scratch scratch;
    const std::string scene = smallScene(scratch), out = scratch.file("out");
    const std::string render = kBinary + " render " + scene + " --out " + out +
                               " --iterations 1 --light-paths 300 --camera-paths 1 --threads 1";
    REQUIRE(runShell(render, scratch).status == 0);
    const std::string previous = readBytes(out + "/render.exr");
    const std::vector<std::string> outputs = entriesOf(out);
    // Two blocks of 512 bytes (sh's unit): the folder probe fits, render.exr (2.5 KB, written first) does
    // not.
    const Run limited = runShell("ulimit -f 2 && exec " + render + " --seed 2", scratch);
    INFO("stderr: " << limited.err);
    CHECK(limited.status == 1);
    // After the progress lines, one line names the file and the reason.
    CHECK_THAT(limited.err, Catch::EndsWith("\nbdpm: error: cannot write " + out +
                                            "/render.exr: " + std::strerror(EFBIG) + "\n"));
    CHECK(readBytes(out + "/render.exr") == previous);
    CHECK(entriesOf(out) == outputs);
}

TEST_CASE("faults: a second writer of one output folder is refused", "[faults]") {
    Scratch scratch;
    const std::string dir = scratch.path().string();
    SECTION("within one process, by flock on DIR/.lock") {
        {
            const bdpm::OutputFolderLock first(dir);
            CHECK(readBytes(bdpm::OutputFolderLock::lockPath(dir)) == std::to_string(::getpid()) + "\n");
            CHECK_THROWS_WITH(bdpm::OutputFolderLock(dir),
                              Catch::Equals(dir + ": output folder is in use by another bdpm process (pid " +
                                            std::to_string(::getpid()) + ", lock " + dir + "/.lock)"));
        }
        // Released and removed: the folder is free again and holds nothing of the lock.
        CHECK(entriesOf(scratch.path()).empty());
        const bdpm::OutputFolderLock again(dir);
    }
    SECTION("a folder that does not exist is an input error naming the lock file") {
        CHECK_THROWS_WITH(bdpm::OutputFolderLock(dir + "/absent"),
                          Catch::StartsWith(dir + "/absent/.lock: "));
    }
    SECTION("two bdpm processes") {
        const std::string scene = smallScene(scratch), out = scratch.file("out");
        const std::string errPath = scratch.file("first.txt");
        const std::vector<std::string> words = {
            kBinary, "render",         scene, "--out",     out, "--iterations", "100000", "--light-paths",
            "200",   "--camera-paths", "1",   "--threads", "1"};
        std::vector<char*> argv;
        for (const std::string& word : words) argv.push_back(const_cast<char*>(word.c_str()));
        argv.push_back(nullptr);
        const pid_t first = ::fork();
        REQUIRE(first >= 0);
        if (first == 0) {
            const int errFd = ::open(errPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
            ::dup2(errFd, 2);
            ::execv(kBinary.c_str(), argv.data());
            ::_exit(127);
        }
        // The first holds the lock once its pid is in the lock file, and handles Ctrl-C once it prints
        // progress (after its first second of iterations); 30 s bounds a stalled machine.
        const std::string lockFile = out + "/.lock", pid = std::to_string(first) + "\n";
        const auto start = std::chrono::steady_clock::now();
        while (
            (readBytes(lockFile) != pid || readBytes(errPath).find(" iterations, ") == std::string::npos) &&
            std::chrono::steady_clock::now() - start < std::chrono::seconds(30))
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        REQUIRE(readBytes(lockFile) == pid);

        const Run second = runShell(
            kBinary + " render " + scene + " --out " + out + " --iterations 1 --light-paths 100", scratch);
        CHECK(second.status == 2);
        CHECK(second.err == "bdpm: " + out + ": output folder is in use by another bdpm process (pid " +
                                std::to_string(first) + ", lock " + lockFile + ")\n");

        // The first finishes (Ctrl-C ends its iteration and writes its outputs) and removes its lock.
        REQUIRE(::kill(first, SIGINT) == 0);
        int wait = 0;
        REQUIRE(::waitpid(first, &wait, 0) == first);
        INFO("first: " << readBytes(errPath));
        CHECK(WIFEXITED(wait));
        CHECK(WEXITSTATUS(wait) == 130);
        CHECK(!fs::exists(lockFile));
        CHECK(fs::exists(out + "/render.exr"));
    }
}
