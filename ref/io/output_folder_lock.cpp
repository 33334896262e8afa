#include "ref/io/output_folder_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>

#include "ref/core/error.h"

namespace bdpm {
namespace {

// The process id the holder wrote, for the message ("?" while it is being written).
std::string holderOf(int descriptor) {
    char text[32] = {};
    const ssize_t count = ::pread(descriptor, text, sizeof text - 1, 0);
    std::string pid = count > 0 ? std::string(text, static_cast<size_t>(count)) : "";
    while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
    return pid.empty() ? "?" : pid;
}

}  // namespace

OutputFolderLock::OutputFolderLock(const std::string& dir) : path_(lockPath(dir)) {
    // A holder removes the file when it ends; a lock taken on a file that was removed meanwhile is not the
    // folder's lock, so take it again on the file the path now names.
    for (;;) {
        descriptor_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
        if (descriptor_ < 0)
            throw InputError(path_, 0,
                             std::string("cannot create the output folder's lock: ") + std::strerror(errno));
        if (::flock(descriptor_, LOCK_EX | LOCK_NB) != 0) {
            const int lockErrno = errno;
            const std::string holder = holderOf(descriptor_);
            ::close(descriptor_);
            if (lockErrno == EWOULDBLOCK)
                throw InputError(dir, 0,
                                 "output folder is in use by another bdpm process (pid " + holder +
                                     ", lock " + path_ + ")");
            throw InputError(path_, 0,
                             std::string("cannot lock the output folder: ") + std::strerror(lockErrno));
        }
        struct stat opened {};
        struct stat named {};
        if (::fstat(descriptor_, &opened) == 0 && ::stat(path_.c_str(), &named) == 0 &&
            opened.st_dev == named.st_dev && opened.st_ino == named.st_ino)
            break;
        ::close(descriptor_);
    }
    const std::string pid = std::to_string(static_cast<long>(::getpid())) + "\n";
    if (::ftruncate(descriptor_, 0) != 0 || ::pwrite(descriptor_, pid.data(), pid.size(), 0) < 0) {
        // The lock holds without the id; only the message of a refused process loses it.
    }
}

OutputFolderLock::~OutputFolderLock() {
    // Removed while still held, so that no process can lock the old file after this one lets go.
    ::unlink(path_.c_str());
    ::close(descriptor_);
}

void holdOutputFolderLock(const std::string& dir) {
    static std::mutex mutex;
    static std::map<std::string, std::unique_ptr<OutputFolderLock>> held;
    std::error_code error;
    const std::string key = std::filesystem::weakly_canonical(dir, error).string();
    const std::lock_guard<std::mutex> lock(mutex);
    std::unique_ptr<OutputFolderLock>& slot = held[error ? dir : key];
    if (!slot) slot = std::make_unique<OutputFolderLock>(dir);
}

}  // namespace bdpm
