#include "safe_output.hpp"

#include "interrupt_cleanup.hpp"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <random>

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace cvomni {
namespace tools {

namespace {

std::string errnoText(int e) { return std::strerror(e); }

std::string folderOf(const std::string& path)
{
    const fs::path p(path);
    return p.has_parent_path() ? p.parent_path().string() : std::string(".");
}

void fsyncFolder(const std::string& dir)
{
    const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0)
        return;  // the rename is done; a folder that cannot be opened for reading cannot be synced either
    ::fsync(fd);
    ::close(fd);
}

/** "<12 random digits>": std::random_device (the kernel's getrandom) seeds a generator once per process. */
std::string randomDigits()
{
    static thread_local std::mt19937_64 gen = [] {
        std::random_device rd;
        std::seed_seq seq{rd(), rd(), rd(), rd(), static_cast<unsigned>(::getpid())};
        return std::mt19937_64(seq);
    }();
    return cv::format("%012llu", static_cast<unsigned long long>(gen() % 1000000000000ull));
}

bool isHexDigit(char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); }

} // namespace

std::string temporaryHostTag()
{
    static const std::string tag = [] {
        char host[256] = {0};
        if (::gethostname(host, sizeof(host) - 1) != 0)
            host[0] = '\0';
        uint32_t h = 2166136261u;  // FNV-1a
        for (const char* c = host; *c; ++c)
            h = (h ^ static_cast<unsigned char>(*c)) * 16777619u;
        return cv::format("%08x", h);
    }();
    return tag;
}

namespace {

bool writeAll(int fd, const void* data, size_t size)
{
    const char* p = static_cast<const char*>(data);
    while (size > 0) {
        const ssize_t n = ::write(fd, p, size);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            return false;
        }
        p += n;
        size -= size_t(n);
    }
    return true;
}

} // namespace

void checkOutputTarget(const std::string& path, const std::string& what)
{
    if (path.empty())
        CV_Error(cv::Error::StsBadArg, "the " + what + " file name is empty");
    if (fs::path(path).filename().empty())
        CV_Error(cv::Error::StsBadArg, what + " '" + path + "' names a folder, not a file");
    struct stat st;
    if (::stat(path.c_str(), &st) != 0) {
        if (errno == ENOENT) {
            struct stat lst;
            if (::lstat(path.c_str(), &lst) == 0 && S_ISLNK(lst.st_mode))
                CV_Error(cv::Error::StsBadArg, what + " '" + path + "' is a symbolic link to nothing; refusing to "
                                               "replace it");
            return;  // a new file
        }
        CV_Error(cv::Error::StsError, "cannot write " + what + " '" + path + "': " + errnoText(errno));
    }
    if (S_ISREG(st.st_mode))
        return;
    const char* kind = S_ISDIR(st.st_mode)    ? "a folder"
                       : S_ISCHR(st.st_mode)  ? "a character device"
                       : S_ISBLK(st.st_mode)  ? "a block device"
                       : S_ISFIFO(st.st_mode) ? "a FIFO"
                       : S_ISSOCK(st.st_mode) ? "a socket"
                                              : "not a regular file";
    CV_Error(cv::Error::StsBadArg, what + " '" + path + "' exists and is " + kind +
                                       "; only a regular file is replaced (give another name)");
}

StagedFile::StagedFile(const std::string& target, const void* data, size_t size) : target_(target)
{
    checkOutputTarget(target);
    const fs::path t(target);
    const std::string dir = folderOf(target);
    int fd = -1;
    for (int attempt = 0; attempt < 100 && fd < 0; ++attempt) {
        tmp_ = (fs::path(dir) / ("." + t.stem().string() + ".tmp" + std::to_string(::getpid()) + "_" +
                                 randomDigits() + "-" + temporaryHostTag() + t.extension().string()))
                   .string();
        {
            const interrupt::Deferral section;  // no signal between the file's creation and its registration
            fd = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
            if (fd >= 0)
                guard_ = std::make_unique<interrupt::TempGuard>(tmp_);  // ours: removed if a signal ends the process
        }
        if (fd < 0) {
            const int e = errno;
            if (e != EEXIST)
                CV_Error(cv::Error::StsError, "cannot write '" + target + "': cannot create a temporary file in '" +
                                                  dir + "': " + errnoText(e));
        }
    }
    if (fd < 0)
        CV_Error(cv::Error::StsError, "cannot write '" + target + "': no free temporary name in '" + dir + "'");
    const bool ok = writeAll(fd, data, size) && ::fsync(fd) == 0;
    const int e = errno;
    const bool closed = ::close(fd) == 0;
    if (!ok || !closed) {
        ::unlink(tmp_.c_str());
        guard_.reset();
        CV_Error(cv::Error::StsError, "cannot write '" + target + "': " + errnoText(ok ? errno : e));
    }
}

StagedFile::StagedFile(StagedFile&& o) noexcept
    : target_(std::move(o.target_)), tmp_(std::move(o.tmp_)), guard_(std::move(o.guard_)), done_(o.done_)
{
    o.done_ = true;
}

StagedFile::~StagedFile()
{
    if (!done_ && !tmp_.empty())
        ::unlink(tmp_.c_str());
}

void StagedFile::commit()
{
    if (done_)
        return;
    try {
        checkOutputTarget(target_);  // the target may have been replaced while the file was written
    } catch (...) {
        ::unlink(tmp_.c_str());
        done_ = true;
        guard_.reset();
        throw;
    }
    int renamed, e;
    {
        const interrupt::Deferral section;
        renamed = ::rename(tmp_.c_str(), target_.c_str());
        e = errno;
        if (renamed != 0)
            ::unlink(tmp_.c_str());
        done_ = true;
        guard_.reset();
    }
    if (renamed != 0)
        CV_Error(cv::Error::StsError, "cannot write '" + target_ + "': cannot rename its temporary '" + tmp_ +
                                          "' over it: " + errnoText(e));
    fsyncFolder(folderOf(target_));
}

void writeFileAtomically(const std::string& path, const void* data, size_t size)
{
    StagedFile f(path, data, size);
    f.commit();
}

bool parseTemporaryName(const std::string& name, std::string& target, long& pid, std::string* host)
{
    if (host)
        host->clear();
    const size_t at = name.rfind(".tmp");
    if (name.size() < 2 || name[0] != '.' || at == std::string::npos || at < 2)
        return false;
    size_t end = at + 4;
    while (end < name.size() && std::isdigit(static_cast<unsigned char>(name[end])))
        ++end;
    const size_t digits = end - (at + 4);
    if (digits == 0 || digits > 9)
        return false;
    pid = std::stol(name.substr(at + 4, digits));
    if (end < name.size() && name[end] == '_') {
        size_t r = end + 1;
        while (r < name.size() && std::isdigit(static_cast<unsigned char>(name[r])))
            ++r;
        if (r == end + 1)
            return false;
        end = r;
        if (end + 9 <= name.size() && name[end] == '-' &&
            std::all_of(name.begin() + long(end) + 1, name.begin() + long(end) + 9, isHexDigit)) {
            if (host)
                *host = name.substr(end + 1, 8);
            end += 9;
        }
    }
    const std::string ext = name.substr(end);
    if (!ext.empty() && (ext[0] != '.' || ext.find('.', 1) != std::string::npos))
        return false;
    target = name.substr(1, at - 1) + ext;
    return true;
}

void removeDeadTemporaries(const std::string& dir, const std::function<bool(const std::string&)>& keepTarget)
{
    DIR* d = ::opendir(dir.c_str());
    if (!d)
        return;
    while (const dirent* e = ::readdir(d)) {
        const std::string name = e->d_name;
        std::string target, host;
        long pid = 0;
        if (!parseTemporaryName(name, target, pid, &host) || (keepTarget && !keepTarget(target)))
            continue;
        if (!host.empty() && host != temporaryHostTag())
            continue;  // another host's: its pid says nothing here
        if (pid == long(::getpid()) || pid <= 0 || ::kill(pid_t(pid), 0) == 0 || errno != ESRCH)
            continue;
        const std::string path = (fs::path(dir) / name).string();
        struct stat st;
        if (::lstat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode) && st.st_uid == ::geteuid())
            ::unlink(path.c_str());
    }
    ::closedir(d);
}

} // namespace tools
} // namespace cvomni
