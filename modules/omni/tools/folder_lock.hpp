// The lock of an output folder: one writer at a time (omni_render --out, omni_calibrate --undistort).
//
// The lock is the file DIR/.cvomni.lock, created with open(O_CREAT | O_EXCL | O_NOFOLLOW), holding one line
//
//   pid=<pid> host=<hostname> tool=<name> started=<UTC time, ISO 8601: 2026-12-24T04:07:11Z>
//
// A second writer is refused with a message naming the holder. A lock of the same host whose process no longer
// exists is stale (a run killed outright) and is taken over. The lock is removed when its FolderLock is destroyed
// and on SIGINT, SIGTERM or SIGHUP (interrupt_cleanup.hpp). SECURITY.md documents the format for other tools.
#ifndef CVOMNI_TOOLS_FOLDER_LOCK_HPP
#define CVOMNI_TOOLS_FOLDER_LOCK_HPP

#include <memory>
#include <string>

namespace cvomni {
namespace interrupt {
class TempGuard;
}
namespace tools {

/** The name of the lock file in a locked folder. */
constexpr const char* kLockFileName = ".cvomni.lock";

/** What a lock file says (parseLockLine). */
struct LockInfo {
    long pid = 0;
    std::string host, tool, started;
};

/** Parses a lock file's line; false when it is not of the format above. */
bool parseLockLine(const std::string& line, LockInfo& info);

/** The lock line of this process for `tool`. */
std::string lockLine(const std::string& tool);

class FolderLock {
public:
    /** Locks the existing folder dir for `tool` (e.g. "omni_render"); throws cv::Exception naming the holder when
    another live process holds it ("DIR is being written by omni_render (pid 123 on host x since ...)"). */
    FolderLock(const std::string& dir, const std::string& tool);
    ~FolderLock();
    FolderLock(const FolderLock&) = delete;
    FolderLock& operator=(const FolderLock&) = delete;

    const std::string& path() const { return path_; }

private:
    std::string path_;
    std::unique_ptr<interrupt::TempGuard> guard_;
};

} // namespace tools
} // namespace cvomni

#endif
