// A program run by a test as a child process, without a shell: its stderr comes through a pipe the test can
// read while it runs, stdout goes to /dev/null, and its exit reports the peak resident memory (ru_maxrss)
// and how it ended. The tests that measure memory, wait for progress lines or kill a run use it.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <string>
#include <vector>

namespace bdpm::test {

class ChildProcess {
public:
    explicit ChildProcess(const std::vector<std::string>& argv) : start_(std::chrono::steady_clock::now()) {
        int pipeEnds[2];
        REQUIRE(::pipe(pipeEnds) == 0);
        std::vector<char*> words;
        for (const std::string& word : argv) words.push_back(const_cast<char*>(word.c_str()));
        words.push_back(nullptr);
        pid_ = ::fork();
        REQUIRE(pid_ >= 0);
        if (pid_ == 0) {
            const int devNull = ::open("/dev/null", O_WRONLY);
            ::dup2(devNull, 1);
            ::dup2(pipeEnds[1], 2);
            ::close(pipeEnds[0]);
            ::execv(words[0], words.data());
            ::_exit(127);
        }
        ::close(pipeEnds[1]);
        errFd_ = pipeEnds[0];
    }
    ~ChildProcess() {
        if (pid_ > 0 && !exited_) {
            ::kill(pid_, SIGKILL);
            ::waitpid(pid_, nullptr, 0);
        }
        if (errFd_ >= 0) ::close(errFd_);
    }
    ChildProcess(const ChildProcess&) = delete;
    ChildProcess& operator=(const ChildProcess&) = delete;

    pid_t pid() const { return pid_; }
    // Seconds since the child was started.
    double elapsed() const {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    }
    // Reads stderr until it contains needle or until `seconds` after the start; true if it does.
    bool waitForText(const std::string& needle, double seconds) {
        while (err_.find(needle) == std::string::npos) {
            const double left = seconds - elapsed();
            if (left <= 0 || !readSome(left)) return err_.find(needle) != std::string::npos;
        }
        return true;
    }
    // Reads what stderr holds now, waiting at most `seconds` for the first bytes; false at its end.
    bool readSome(double seconds) {
        pollfd poller{errFd_, POLLIN, 0};
        if (::poll(&poller, 1, static_cast<int>(seconds * 1000) + 1) <= 0) return true;
        char buffer[4096];
        const ssize_t count = ::read(errFd_, buffer, sizeof buffer);
        if (count <= 0) return false;
        err_.append(buffer, static_cast<size_t>(count));
        return true;
    }
    const std::string& err() const { return err_; }
    void kill(int signal) const { ::kill(pid_, signal); }

    struct Exit {
        bool exited = false;  // by exit(), with status
        int status = -1;
        int signal = 0;           // the signal that ended it, if one did
        long maxResidentKiB = 0;  // ru_maxrss
    };
    // Reads stderr to its end and reaps the child.
    Exit wait() {
        while (readSome(60)) {
        }
        int wait = 0;
        rusage usage{};
        REQUIRE(::wait4(pid_, &wait, 0, &usage) == pid_);
        exited_ = true;
        Exit result;
        result.exited = WIFEXITED(wait);
        result.status = result.exited ? WEXITSTATUS(wait) : -1;
        result.signal = WIFSIGNALED(wait) ? WTERMSIG(wait) : 0;
        result.maxResidentKiB = usage.ru_maxrss;
        return result;
    }

private:
    std::chrono::steady_clock::time_point start_;
    pid_t pid_ = -1;
    int errFd_ = -1;
    bool exited_ = false;
    std::string err_;
};

}  // namespace bdpm::test
