// Interruption safety of the output writers: every file is written to a temporary name and renamed into place,
// so a reader never sees half a file; this header removes the temporaries that are in flight when SIGINT, SIGTERM
// or SIGHUP arrives, then lets the signal terminate the process as usual (exit status "killed by signal").
//
// The registry is a fixed table of slots written with atomics only, so that the handler is async-signal-safe
// (it calls unlink, rmdir, signal, pthread_sigmask and raise, nothing else). A file is created and registered inside a Deferral, so
// that a signal between the two cannot leave it behind. Header-only, shared by omni_render and omni_calibrate.
#ifndef CVOMNI_INTERRUPT_CLEANUP_HPP
#define CVOMNI_INTERRUPT_CLEANUP_HPP

#include <atomic>
#include <csignal>
#include <pthread.h>
#include <cstring>
#include <string>
#include <unistd.h>

namespace cvomni {
namespace interrupt {

namespace detail {

enum SlotState : int { kFree = 0, kClaimed = 1, kFile = 2, kFolder = 3 };

struct Slot {
    std::atomic<int> state{kFree};
    char path[4096];
};

inline Slot* slots()
{
    static Slot table[256];
    return table;
}
constexpr int kSlots = 256;

inline std::atomic<int>& dyingSignal()
{
    static std::atomic<int> sig{0};  // the signal being handled, 0 while none is
    return sig;
}

inline std::atomic<int>& deferrals()
{
    static std::atomic<int> n{0};  // the Deferral sections in progress, over all threads
    return n;
}

/** Removes what is registered and ends the process with the signal. Idempotent (two threads may both get here). */
inline void cleanUpAndDie(int sig)
{
    Slot* t = slots();
    for (int i = 0; i < kSlots; ++i)
        if (t[i].state.load() == kFile)
            ::unlink(t[i].path);
    for (int i = 0; i < kSlots; ++i)  // folders after their files; rmdir only removes an empty one
        if (t[i].state.load() == kFolder)
            ::rmdir(t[i].path);
    std::signal(sig, SIG_DFL);
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, sig);
    pthread_sigmask(SIG_UNBLOCK, &set, nullptr); // from a thread that blocks it, raise would only leave it pending
    std::raise(sig);
    ::_exit(128 + sig); // not reached unless the signal could not end the process
}

inline void handler(int sig)
{
    int none = 0;
    dyingSignal().compare_exchange_strong(none, sig);
    // A thread between creating a file and registering it: the last such thread to leave does the clean-up.
    if (deferrals().load() == 0)
        cleanUpAndDie(dyingSignal().load());
}

} // namespace detail

/** Installs the handler for SIGINT, SIGTERM and SIGHUP (once; later calls do nothing). Signals the process
ignores (e.g. SIGHUP under nohup) stay ignored. */
inline void installHandlers()
{
    static std::atomic<bool> done{false};
    if (done.exchange(true))
        return;
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
        struct sigaction old;
        if (sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN)
            continue;
        struct sigaction sa;
        std::memset(&sa, 0, sizeof(sa));
        sa.sa_handler = detail::handler;
        sigemptyset(&sa.sa_mask);
        sigaction(sig, &sa, nullptr);
    }
}

/** A section in which a file or folder is created (or removed) and its registration changed, so that a signal
never falls between the two: while any Deferral exists, in any thread, the handler leaves the clean-up to the last
one to end. Keep the section to the system calls and the registration (no waiting, no long work). */
class Deferral {
public:
    Deferral()
    {
        detail::deferrals().fetch_add(1);
        if (detail::dyingSignal().load() != 0) {  // the process is ending: create nothing more
            leave();
            for (;;)
                ::pause();  // the last section to leave ends the process
        }
    }
    ~Deferral() { leave(); }
    Deferral(const Deferral&) = delete;
    Deferral& operator=(const Deferral&) = delete;

private:
    static void leave()
    {
        if (detail::deferrals().fetch_sub(1) == 1 && detail::dyingSignal().load() != 0)
            detail::cleanUpAndDie(detail::dyingSignal().load());
    }
};

/** Registers a temporary file (or, with folder = true, a folder this run created and should remove if it is
still empty) for removal on a signal, for the guard's lifetime. Paths longer than 4095 bytes, or more than 256 at
once, are not registered (the write still works; only the clean-up on a signal is lost). */
class TempGuard {
public:
    explicit TempGuard(const std::string& path, bool folder = false)
    {
        if (path.size() >= sizeof(detail::Slot::path))
            return;
        detail::Slot* t = detail::slots();
        for (int i = 0; i < detail::kSlots; ++i) {
            int expected = detail::kFree;
            if (t[i].state.compare_exchange_strong(expected, detail::kClaimed)) {
                std::memcpy(t[i].path, path.c_str(), path.size() + 1);
                t[i].state.store(folder ? detail::kFolder : detail::kFile);
                slot_ = i;
                return;
            }
        }
    }
    ~TempGuard() { release(); }
    /** The file was renamed into place (or removed): no longer the handler's business. */
    void release()
    {
        if (slot_ >= 0)
            detail::slots()[slot_].state.store(detail::kFree);
        slot_ = -1;
    }
    TempGuard(const TempGuard&) = delete;
    TempGuard& operator=(const TempGuard&) = delete;
    TempGuard(TempGuard&& o) noexcept : slot_(o.slot_) { o.slot_ = -1; }

private:
    int slot_ = -1;
};

} // namespace interrupt
} // namespace cvomni

#endif
