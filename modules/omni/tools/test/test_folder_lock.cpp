// Tests of the lock of an output folder (folder_lock.hpp): its file and format, a second writer refused with the
// holder named, a stale lock (a dead process of this host) taken over, a live one of another host respected.
#include "folder_lock.hpp"
#include "temp_dir.hpp"

#include <opencv2/core.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include <unistd.h>

namespace fs = std::filesystem;
using namespace cvomni::tools;

namespace {

struct TempDir : cvomni::test::TempDir {
    TempDir() : cvomni::test::TempDir("cvomni_lock_") {}
};

std::string readAll(const fs::path& p)
{
    std::ifstream f(p);
    return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

std::string host()
{
    char buf[256] = {0};
    ::gethostname(buf, sizeof buf - 1);
    return buf;
}

} // namespace

TEST(FolderLock, FileFormatAndRemoval)
{
    TempDir d;
    const fs::path lockFile = d.path / ".cvomni.lock";
    {
        FolderLock lock(d.path.string(), "omni_render");
        ASSERT_TRUE(fs::is_regular_file(lockFile));
        const std::string line = readAll(lockFile);
        const std::regex format("pid=" + std::to_string(::getpid()) + " host=" + host() +
                                " tool=omni_render started=[0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9]{2}:[0-9]{2}:[0-9]{2}Z\n");
        EXPECT_TRUE(std::regex_match(line, format)) << line;
        LockInfo info;
        ASSERT_TRUE(parseLockLine(line, info));
        EXPECT_EQ(info.pid, long(::getpid()));
        EXPECT_EQ(info.tool, "omni_render");
    }
    EXPECT_FALSE(fs::exists(lockFile));
}

TEST(FolderLock, ASecondWriterIsRefusedNamingTheHolder)
{
    TempDir d;
    // A live process of this host: our parent.
    std::ofstream(d.path / ".cvomni.lock")
        << "pid=" << ::getppid() << " host=" << host() << " tool=omni_render started=2026-12-24T04:00:00Z\n";
    try {
        FolderLock lock(d.path.string(), "omni_calibrate");
        FAIL() << "a held lock was taken";
    } catch (const cv::Exception& e) {
        const std::string want = d.path.string() + " is being written by omni_render (pid " +
                                 std::to_string(::getppid()) + " on host " + host() + " since 2026-12-24T04:00:00Z)";
        EXPECT_NE(e.err.find(want), std::string::npos) << e.err;
    }
    EXPECT_NE(readAll(d.path / ".cvomni.lock").find("tool=omni_render"), std::string::npos);  // left alone
}

TEST(FolderLock, TwoLocksInOneProcessConflict)
{
    TempDir d;
    FolderLock first(d.path.string(), "omni_render");
    EXPECT_THROW(FolderLock(d.path.string(), "omni_render"), cv::Exception);
}

TEST(FolderLock, AStaleLockIsTakenOverALiveRemoteOneIsNot)
{
    TempDir d;
    const fs::path lockFile = d.path / ".cvomni.lock";
    std::ofstream(lockFile) << "pid=999999999 host=" << host() << " tool=omni_render started=2026-01-01T00:00:00Z\n";
    {
        FolderLock lock(d.path.string(), "omni_calibrate");
        EXPECT_NE(readAll(lockFile).find("tool=omni_calibrate"), std::string::npos);
    }
    EXPECT_FALSE(fs::exists(lockFile));
    // Another host: its pid cannot be checked from here, so the lock stands.
    std::ofstream(lockFile) << "pid=999999999 host=" << host() << "-other tool=omni_render started=2026-01-01T00:00:00Z\n";
    EXPECT_THROW(FolderLock(d.path.string(), "omni_calibrate"), cv::Exception);
    // Not a lock of this format: refused, not removed.
    std::ofstream(lockFile, std::ios::trunc) << "garbage\n";
    EXPECT_THROW(FolderLock(d.path.string(), "omni_calibrate"), cv::Exception);
    EXPECT_EQ(readAll(lockFile), "garbage\n");
}

TEST(FolderLock, ParseLockLine)
{
    LockInfo i;
    EXPECT_TRUE(parseLockLine("pid=12 host=h tool=t started=2026-01-01T00:00:00Z", i));
    EXPECT_EQ(i.pid, 12);
    EXPECT_EQ(i.host, "h");
    EXPECT_FALSE(parseLockLine("pid=-1 host=h tool=t started=x", i));
    EXPECT_FALSE(parseLockLine("pid=1 host=h tool=t", i));
    EXPECT_FALSE(parseLockLine("", i));
}
