// One writer per output folder: an exclusive flock on DIR/.lock, so that two bdpm processes writing the
// same outputs (render.exr, coeffs.state, ...) cannot interleave them. The kernel drops the lock when its
// holder exits, even by SIGKILL, so a stale lock file never blocks a later run.
#pragma once

#include <string>

namespace bdpm {

class OutputFolderLock {
public:
    // Locks dir (which must exist) and writes this process's id into DIR/.lock. Throws InputError
    // "DIR: output folder is in use by another bdpm process (pid N)" when another holder has it, and
    // InputError naming the lock file when it cannot be created.
    explicit OutputFolderLock(const std::string& dir);
    // Removes DIR/.lock and releases it.
    ~OutputFolderLock();
    OutputFolderLock(const OutputFolderLock&) = delete;
    OutputFolderLock& operator=(const OutputFolderLock&) = delete;

    static std::string lockPath(const std::string& dir) { return dir + "/.lock"; }

private:
    std::string path_;
    int descriptor_ = -1;
};

// Takes the lock of dir for the rest of the process (released at exit); a folder this process already
// holds is not locked twice. What the commands call when they prepare their output folder.
void holdOutputFolderLock(const std::string& dir);

}  // namespace bdpm
