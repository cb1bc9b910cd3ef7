// Interruption safety of the output writers: every file is written to a temporary name and renamed into place,
// so a reader never sees half a file; this header removes the temporaries that are in flight when SIGINT, SIGTERM
// or SIGHUP arrives, then lets the signal terminate the process as usual (exit status "killed by signal").
//
// The registry is a fixed table of slots written with atomics only, so that the handler is async-signal-safe
// (it calls unlink, rmdir, signal and raise, nothing else). Header-only, shared by omni_render and omni_calibrate.
#ifndef CVOMNI_INTERRUPT_CLEANUP_HPP
#define CVOMNI_INTERRUPT_CLEANUP_HPP

#include <atomic>
#include <csignal>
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

inline void handler(int sig)
{
    Slot* t = slots();
    for (int i = 0; i < kSlots; ++i)
        if (t[i].state.load() == kFile)
            ::unlink(t[i].path);
    for (int i = 0; i < kSlots; ++i)  // folders after their files; rmdir only removes an empty one
        if (t[i].state.load() == kFolder)
            ::rmdir(t[i].path);
    std::signal(sig, SIG_DFL);
    std::raise(sig);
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
