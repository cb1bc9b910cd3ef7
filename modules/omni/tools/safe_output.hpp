// The one output writer of the command-line tools: a file is written completely or not at all, and the writer
// replaces nothing but a regular file.
//
// writeFileAtomically(target, bytes):
//  - refuses a target that exists and is not a regular file (a device, a FIFO, a socket, a folder, or a symbolic
//    link to one of those);
//  - creates its temporary in the target's folder, ".<stem>.tmp<pid>_<12 random digits>-<host tag><ext>", with
//    open(O_CREAT | O_EXCL | O_NOFOLLOW, 0644 & ~umask): a name nobody can guess in advance, and never a file
//    (or a symbolic link) that exists already;
//  - writes, fsyncs the file, renames it over the target, fsyncs the folder;
//  - removes its temporary on every error path, and on SIGINT, SIGTERM or SIGHUP (interrupt_cleanup.hpp).
// Errors are cv::Exception whose message names the target and says why.
#ifndef CVOMNI_TOOLS_SAFE_OUTPUT_HPP
#define CVOMNI_TOOLS_SAFE_OUTPUT_HPP

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace cvomni {
namespace interrupt {
class TempGuard;
}
namespace tools {

/** Throws cv::Exception when path exists and is not a regular file (after following symbolic links), or names
a folder. `what` names the output in the message (e.g. "--out"). */
void checkOutputTarget(const std::string& path, const std::string& what = "output");

/** Writes data[0, size) to path as described above. */
void writeFileAtomically(const std::string& path, const void* data, size_t size);
inline void writeFileAtomically(const std::string& path, const std::string& text)
{
    writeFileAtomically(path, text.data(), text.size());
}
inline void writeFileAtomically(const std::string& path, const std::vector<unsigned char>& bytes)
{
    writeFileAtomically(path, bytes.data(), bytes.size());
}

/** A file staged under its temporary name, renamed over its target by commit() (so that several files can be
renamed together once all are complete); removed by the destructor unless committed. */
class StagedFile {
public:
    /** Checks the target (checkOutputTarget), creates the temporary, writes data, fsyncs. */
    StagedFile(const std::string& target, const void* data, size_t size);
    ~StagedFile();
    StagedFile(StagedFile&& o) noexcept;
    StagedFile(const StagedFile&) = delete;
    StagedFile& operator=(const StagedFile&) = delete;
    StagedFile& operator=(StagedFile&&) = delete;

    /** Checks the target again, renames the temporary over it and fsyncs the folder. */
    void commit();
    const std::string& target() const { return target_; }
    const std::string& temporary() const { return tmp_; }

private:
    std::string target_, tmp_;
    std::unique_ptr<interrupt::TempGuard> guard_;  // removes the temporary on a signal
    bool done_ = false;
};

/** 8 hex digits of this host (a hash of its name): the temporaries' names carry it, so that a run on one host
never takes another host's live temporary in a shared (NFS) folder for a dead one. */
std::string temporaryHostTag();

/** The target name, the process id and the host tag of a temporary name ".<stem>.tmp<pid>[_<digits>[-<host tag>]]<ext>"
(the writer's, and those of earlier versions of the tools, without the tag or the digits; host receives "" then):
false for any other name. */
bool parseTemporaryName(const std::string& name, std::string& target, long& pid, std::string* host = nullptr);

/** Removes from dir the temporaries (regular files, not symbolic links) of processes that no longer exist on this
host (left by a run killed outright: SIGKILL, power loss), for targets accepted by `keep` (all when empty). A
temporary that carries another host's tag is left alone; one without a tag (an earlier version's) is taken as this
host's. */
void removeDeadTemporaries(const std::string& dir, const std::function<bool(const std::string&)>& target = {});

} // namespace tools
} // namespace cvomni

#endif
