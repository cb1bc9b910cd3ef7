#include "folder_lock.hpp"

#include "interrupt_cleanup.hpp"

#include <opencv2/core.hpp>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <sstream>

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace cvomni {
namespace tools {

namespace {

std::string hostName()
{
    char buf[256] = {0};
    if (::gethostname(buf, sizeof buf - 1) != 0 || !buf[0])
        return "unknown";
    for (char* p = buf; *p; ++p)
        if (*p == ' ' || *p == '\n')
            *p = '_';
    return buf;
}

std::string utcNow()
{
    const std::time_t t = std::time(nullptr);
    std::tm tm{};
    ::gmtime_r(&t, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
}

/** The first line of the lock file (at most 4 KB; it is not followed if it is a symbolic link). */
bool readLock(const std::string& path, std::string& line)
{
    const int fd = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
    if (fd < 0)
        return false;
    char buf[4096];
    ssize_t n;
    do
        n = ::read(fd, buf, sizeof buf - 1);
    while (n < 0 && errno == EINTR);
    ::close(fd);
    if (n < 0)
        return false;
    line.assign(buf, size_t(n));
    const size_t nl = line.find('\n');
    if (nl != std::string::npos)
        line.resize(nl);
    return true;
}

} // namespace

bool parseLockLine(const std::string& line, LockInfo& info)
{
    std::istringstream in(line);
    std::string field;
    bool havePid = false, haveHost = false, haveTool = false, haveStarted = false;
    while (in >> field) {
        const size_t eq = field.find('=');
        if (eq == std::string::npos)
            return false;
        const std::string key = field.substr(0, eq), value = field.substr(eq + 1);
        if (key == "pid") {
            if (value.empty() || value.size() > 9 || value.find_first_not_of("0123456789") != std::string::npos)
                return false;
            info.pid = std::stol(value);
            havePid = true;
        } else if (key == "host") {
            info.host = value;
            haveHost = true;
        } else if (key == "tool") {
            info.tool = value;
            haveTool = true;
        } else if (key == "started") {
            info.started = value;
            haveStarted = true;
        }
    }
    return havePid && haveHost && haveTool && haveStarted && info.pid > 0;
}

std::string lockLine(const std::string& tool)
{
    return "pid=" + std::to_string(::getpid()) + " host=" + hostName() + " tool=" + tool + " started=" + utcNow() +
           "\n";
}

FolderLock::FolderLock(const std::string& dir, const std::string& tool)
    : path_((fs::path(dir) / kLockFileName).string())
{
    const std::string line = lockLine(tool);
    for (int attempt = 0; attempt < 3; ++attempt) {
        int fd;
        {
            const interrupt::Deferral section;  // no signal between the lock's creation and its registration
            fd = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
            if (fd >= 0)
                guard_ = std::make_unique<interrupt::TempGuard>(path_);
        }
        if (fd >= 0) {
            const bool ok = ::write(fd, line.data(), line.size()) == ssize_t(line.size());
            ::close(fd);
            if (!ok) {
                ::unlink(path_.c_str());
                guard_.reset();
                CV_Error(cv::Error::StsError, "cannot write the lock " + path_ + ": " + std::strerror(errno));
            }
            return;
        }
        if (errno != EEXIST)
            CV_Error(cv::Error::StsError, "cannot lock the folder " + dir + " (" + path_ + "): " + std::strerror(errno));
        std::string held;
        if (!readLock(path_, held))
            continue;  // removed meanwhile: try again
        LockInfo info;
        if (!parseLockLine(held, info))
            CV_Error(cv::Error::StsError, dir + " is locked by " + path_ + ", which is not a cvomni lock ('" +
                                              held.substr(0, 200) + "'); remove it if no tool is writing there");
        const bool sameHost = info.host == hostName();
        const bool dead = sameHost && info.pid != long(::getpid()) && ::kill(pid_t(info.pid), 0) != 0 && errno == ESRCH;
        if (!dead)
            CV_Error(cv::Error::StsError,
                     dir + " is being written by " + info.tool + " (pid " + std::to_string(info.pid) + " on host " +
                         info.host + " since " + info.started + "); wait for it to finish or give another folder" +
                         (sameHost ? "" : " (if that run is gone, remove " + path_ + ")"));
        // Stale: its process is gone (killed outright). Take it over; the O_EXCL create above decides between
        // two processes that both found it stale.
        ::unlink(path_.c_str());
    }
    CV_Error(cv::Error::StsError, "cannot lock the folder " + dir + ": " + path_ + " keeps changing");
}

FolderLock::~FolderLock()
{
    if (guard_) {
        std::string held;
        LockInfo info;
        const bool ours = readLock(path_, held) && parseLockLine(held, info) && info.pid == long(::getpid());
        const interrupt::Deferral section;
        if (ours)
            ::unlink(path_.c_str());
        guard_.reset();
    }
}

} // namespace tools
} // namespace cvomni
