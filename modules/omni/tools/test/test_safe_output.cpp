// Tests of the one output writer (safe_output.hpp): what it refuses to replace, the temporary it creates (an
// unpredictable name, never through a symbolic link, mode 0644 under the umask), and what it leaves on failure.
#include "safe_output.hpp"
#include "temp_dir.hpp"

#include <opencv2/core.hpp>

#include <gtest/gtest.h>

#include <functional>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace cvomni::tools;

namespace {

struct TempDir : cvomni::test::TempDir {
    TempDir() : cvomni::test::TempDir("cvomni_safe_output_") {}
};

std::string readAll(const fs::path& p)
{
    std::ifstream f(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

std::set<std::string> names(const fs::path& dir)
{
    std::set<std::string> s;
    for (const auto& e : fs::directory_iterator(dir))
        s.insert(e.path().filename().string());
    return s;
}

std::string errorOf(const std::function<void()>& f)
{
    try {
        f();
    } catch (const cv::Exception& e) {
        return e.err;
    }
    return "";
}

} // namespace

TEST(SafeOutput, WritesANewFileAndReplacesARegularOne)
{
    TempDir d;
    const fs::path t = d.path / "calib.json";
    writeFileAtomically(t.string(), std::string("first\n"));
    EXPECT_EQ(readAll(t), "first\n");
    writeFileAtomically(t.string(), std::string("second\n"));
    EXPECT_EQ(readAll(t), "second\n");
    EXPECT_EQ(names(d.path), std::set<std::string>{"calib.json"});  // no temporary left
}

TEST(SafeOutput, ModeIs0644UnderTheUmask)
{
    TempDir d;
    const mode_t old = ::umask(027);
    writeFileAtomically((d.path / "a.txt").string(), std::string("x"));
    ::umask(old);
    struct stat st;
    ASSERT_EQ(::stat((d.path / "a.txt").c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0640u);
    writeFileAtomically((d.path / "b.txt").string(), std::string("x"));
    ASSERT_EQ(::stat((d.path / "b.txt").c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0644u & ~old);
}

TEST(SafeOutput, RefusesADeviceAFifoAFolderAndLinksToThem)
{
    TempDir d;
    const fs::path fifo = d.path / "fifo";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
    EXPECT_NE(errorOf([&] { writeFileAtomically(fifo.string(), std::string("x")); }).find("is a FIFO"),
              std::string::npos);
    EXPECT_TRUE(fs::is_fifo(fifo));

    const fs::path dev = d.path / "null";
    fs::create_symlink("/dev/null", dev);  // a symbolic link to a character device
    EXPECT_NE(errorOf([&] { writeFileAtomically(dev.string(), std::string("x")); }).find("character device"),
              std::string::npos);
    EXPECT_TRUE(fs::is_symlink(dev));
    EXPECT_TRUE(fs::is_character_file("/dev/null"));

    fs::create_directory(d.path / "dir");
    EXPECT_NE(errorOf([&] { writeFileAtomically((d.path / "dir").string(), std::string("x")); }).find("is a folder"),
              std::string::npos);
    fs::create_symlink(d.path / "nowhere", d.path / "dangling");
    EXPECT_NE(errorOf([&] { writeFileAtomically((d.path / "dangling").string(), std::string("x")); })
                  .find("symbolic link to nothing"),
              std::string::npos);
    EXPECT_FALSE(fs::exists(d.path / "nowhere"));
    EXPECT_EQ(errorOf([&] { writeFileAtomically((d.path / "plain").string(), std::string("x")); }), "");  // control
    EXPECT_EQ(names(d.path), (std::set<std::string>{"fifo", "null", "dir", "dangling", "plain"}));
}

TEST(SafeOutput, TemporaryNamesAreUnpredictableAndNeverFollowALink)
{
    TempDir d;
    const fs::path t = d.path / "calib.json";
    // The names of earlier versions (".calib.tmp<pid>.json") and of this one without its random part: links to a
    // victim file, as another user of a shared folder could plant them.
    const fs::path victim = d.path / "victim.txt";
    std::ofstream(victim) << "precious";
    fs::create_symlink(victim, d.path / (".calib.tmp" + std::to_string(::getpid()) + ".json"));
    fs::create_symlink(victim, d.path / (".calib.tmp" + std::to_string(::getpid()) + "_0.json"));
    std::set<std::string> temps;
    for (int i = 0; i < 20; ++i) {
        StagedFile f(t.string(), "data", 4);
        const std::string name = fs::path(f.temporary()).filename().string();
        EXPECT_EQ(name.rfind(".calib.tmp" + std::to_string(::getpid()) + "_", 0), 0u) << name;
        EXPECT_EQ(name.size(), std::string(".calib.tmp_-.json").size() + std::to_string(::getpid()).size() + 12 + 8);
        const std::string tag = "-" + temporaryHostTag() + ".json";
        EXPECT_EQ(name.compare(name.size() - tag.size(), tag.size(), tag), 0) << name;
        EXPECT_FALSE(fs::is_symlink(f.temporary()));
        temps.insert(name);
        std::string target;
        long pid = 0;
        std::string host;
        EXPECT_TRUE(parseTemporaryName(name, target, pid, &host));
        EXPECT_EQ(target, "calib.json");
        EXPECT_EQ(pid, long(::getpid()));
        EXPECT_EQ(host, temporaryHostTag());
        f.commit();
    }
    EXPECT_EQ(temps.size(), 20u);  // 20 different names
    EXPECT_EQ(readAll(victim), "precious");
    EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(t)));
    EXPECT_EQ(readAll(t), "data");
}

TEST(SafeOutput, AnUncommittedFileLeavesNothing)
{
    TempDir d;
    {
        StagedFile f((d.path / "a.png").string(), "abc", 3);
        EXPECT_TRUE(fs::exists(f.temporary()));
    }
    EXPECT_TRUE(names(d.path).empty());
    // A folder that does not exist: an error naming the target, nothing created.
    const std::string err = errorOf([&] { writeFileAtomically((d.path / "no" / "a.png").string(), std::string()); });
    EXPECT_NE(err.find("a.png"), std::string::npos) << err;
    EXPECT_TRUE(names(d.path).empty());
}

TEST(SafeOutput, TheTargetReplacedByAFifoBeforeTheRenameIsNotReplaced)
{
    TempDir d;
    const fs::path t = d.path / "out.txt";
    StagedFile f(t.string(), "abc", 3);
    ASSERT_EQ(::mkfifo(t.c_str(), 0644), 0);
    EXPECT_NE(errorOf([&] { f.commit(); }).find("FIFO"), std::string::npos);
    EXPECT_TRUE(fs::is_fifo(t));
    EXPECT_EQ(names(d.path), std::set<std::string>{"out.txt"});
}

TEST(SafeOutput, DeadTemporariesAreRemovedOthersKept)
{
    TempDir d;
    // pid 999999999 exists on no Linux system (pid_max is at most 2^22). The tag of another host: this one's with its
    // first digit changed.
    std::string other = temporaryHostTag();
    other[0] = other[0] == '0' ? '1' : '0';
    const std::string ours = ".c.tmp999999999_123456789012-" + temporaryHostTag() + ".txt";
    const std::string theirs = ".d.tmp999999999_123456789012-" + other + ".txt";
    for (const std::string& n : {std::string(".calib.tmp999999999.json"), std::string(".000000.tmp999999999_0.png"),
                                 std::string(".a.tmp999999999_123456789012.txt"), ours, theirs})
        std::ofstream(d.path / n) << "x";
    const std::string mine = ".b.tmp" + std::to_string(::getpid()) + "_1.txt";
    std::ofstream(d.path / mine) << "x";
    std::ofstream(d.path / ".notatemp.json") << "x";
    fs::create_symlink("/etc/hostname", d.path / ".link.tmp999999999.txt");  // a link is never removed
    removeDeadTemporaries(d.path.string(), [](const std::string& t) { return t != "a.txt"; });
    EXPECT_EQ(names(d.path), (std::set<std::string>{".a.tmp999999999_123456789012.txt", mine, ".notatemp.json",
                                                    ".link.tmp999999999.txt", theirs}));
    // The names parse with their tag, the older ones without.
    std::string target, host;
    long pid = 0;
    EXPECT_TRUE(parseTemporaryName(theirs, target, pid, &host));
    EXPECT_EQ(target, "d.txt");
    EXPECT_EQ(host, other);
    EXPECT_TRUE(parseTemporaryName(".calib.tmp999999999.json", target, pid, &host));
    EXPECT_EQ(target, "calib.json");
    EXPECT_EQ(host, "");
    EXPECT_FALSE(parseTemporaryName(".d.tmp999999999_123-abc.txt", target, pid, &host));  // a short tag is not one
}
