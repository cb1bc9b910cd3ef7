// Tests of the clean-up on a signal (interrupt_cleanup.hpp), each in a forked child so that the signal ends the
// child, not the test: a registered temporary is removed; a signal that arrives between a file's creation and its
// registration (inside a Deferral) waits for the registration, so the file is removed too; a folder is removed only
// when empty; what was released stays.
#include "interrupt_cleanup.hpp"
#include "temp_dir.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>

#include <fcntl.h>
#include <pthread.h>
#include <sys/wait.h>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace cvomni::interrupt;

namespace {

struct TempDir : cvomni::test::TempDir {
    TempDir() : cvomni::test::TempDir("cvomni_interrupt_") {}
};

/** Runs body in a forked child with the handlers installed; returns the child's wait status. */
int inChild(const std::function<void()>& body)
{
    const pid_t pid = ::fork();
    if (pid == 0) {
        installHandlers();
        body();
        ::_exit(0);
    }
    int status = 0;
    ::waitpid(pid, &status, 0);
    return status;
}

void touch(const fs::path& p) { std::ofstream(p) << "x"; }

} // namespace

TEST(InterruptCleanup, RegisteredTemporaryIsRemovedAndTheSignalEndsTheProcess)
{
    TempDir d;
    const fs::path tmp = d.path / ".a.tmp1.png", kept = d.path / "kept.png";
    const int status = inChild([&] {
        touch(kept);
        {
            TempGuard released(kept.string());
            released.release();
        }
        touch(tmp);
        TempGuard g(tmp.string());
        std::raise(SIGTERM);
        ::_exit(3);  // not reached: the signal ends the child
    });
    ASSERT_TRUE(WIFSIGNALED(status)) << "child exit " << WEXITSTATUS(status);
    EXPECT_EQ(WTERMSIG(status), SIGTERM);
    EXPECT_FALSE(fs::exists(tmp));
    EXPECT_TRUE(fs::exists(kept));
}

TEST(InterruptCleanup, SignalBetweenCreationAndRegistrationWaitsForTheDeferral)
{
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
        TempDir d;
        const fs::path tmp = d.path / ".b.tmp2.png";
        const int status = inChild([&] {
            Deferral section;
            const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0644);
            std::raise(sig);  // handled now, but the clean-up waits for the section
            static TempGuard g(tmp.string());
            ::close(fd);
            if (!fs::exists(tmp))
                ::_exit(4);  // removed before it was registered: the deferral did not wait
        });
        ASSERT_TRUE(WIFSIGNALED(status)) << "signal " << sig << ": child exit " << WEXITSTATUS(status);
        EXPECT_EQ(WTERMSIG(status), sig);
        EXPECT_FALSE(fs::exists(tmp)) << "signal " << sig;
    }
}

TEST(InterruptCleanup, SignalInAnotherThreadWaitsForTheDeferral)
{
    TempDir d;
    const fs::path tmp = d.path / ".c.tmp3.png";
    const int status = inChild([&] {
        Deferral section;
        touch(tmp);
        std::thread([] { ::kill(::getpid(), SIGTERM); }).join();
        ::usleep(20000);  // the handler has run in some thread by now
        static TempGuard g(tmp.string());
    });
    ASSERT_TRUE(WIFSIGNALED(status)) << "child exit " << WEXITSTATUS(status);
    EXPECT_FALSE(fs::exists(tmp));
}

TEST(InterruptCleanup, LastDeferralInAThreadThatBlocksTheSignalStillEndsTheProcess)
{
    TempDir d;
    const fs::path tmp = d.path / ".e.tmp5.png";
    const int status = inChild([&] {
        std::atomic<int> stage{0};
        std::thread b([&] {
            sigset_t set;
            sigemptyset(&set);
            sigaddset(&set, SIGTERM);
            pthread_sigmask(SIG_BLOCK, &set, nullptr);
            Deferral section;
            touch(tmp);
            static TempGuard g(tmp.string());
            stage = 1;
            while (stage.load() != 2)
                ::usleep(1000);
        }); // leaving the section here, in the blocking thread, must end the process
        while (stage.load() != 1)
            ::usleep(1000);
        ::kill(::getpid(), SIGTERM); // handled by this thread (b blocks it): deferred to b's section
        stage = 2;
        b.join();
        ::_exit(6); // the process went on after the signal
    });
    ASSERT_TRUE(WIFSIGNALED(status)) << "child exit " << WEXITSTATUS(status);
    EXPECT_EQ(WTERMSIG(status), SIGTERM);
    EXPECT_FALSE(fs::exists(tmp));
}

TEST(InterruptCleanup, NewDeferralAfterTheSignalCreatesNothing)
{
    TempDir d;
    const fs::path tmp = d.path / ".d.tmp4.png";
    const int status = inChild([&] {
        {
            Deferral outer;
            std::raise(SIGTERM);
            std::thread([&] {
                Deferral inner;  // the process is ending: this waits instead of creating anything
                touch(tmp);
            }).detach();
            ::usleep(20000);
        }
        ::_exit(5);  // not reached: leaving the outer section ends the process
    });
    ASSERT_TRUE(WIFSIGNALED(status)) << "child exit " << WEXITSTATUS(status);
    EXPECT_FALSE(fs::exists(tmp));
}

TEST(InterruptCleanup, OnlyAnEmptyRegisteredFolderIsRemoved)
{
    TempDir d;
    const fs::path empty = d.path / "empty", full = d.path / "full";
    fs::create_directory(empty);
    fs::create_directory(full);
    touch(full / "finished.png");
    const int status = inChild([&] {
        TempGuard a(empty.string(), true), b(full.string(), true);
        std::raise(SIGINT);
    });
    ASSERT_TRUE(WIFSIGNALED(status));
    EXPECT_FALSE(fs::exists(empty));
    EXPECT_TRUE(fs::exists(full / "finished.png"));
}
