// A folder of the tools' tests: made under /tmp with a unique name, removed with everything in it at the end.
#ifndef CVOMNI_TOOLS_TEST_TEMP_DIR_HPP
#define CVOMNI_TOOLS_TEST_TEMP_DIR_HPP

#include <filesystem>
#include <stdexcept>
#include <string>

#include <unistd.h>

namespace cvomni {
namespace test {

struct TempDir {
    std::filesystem::path path;
    /** /tmp/<prefix>XXXXXX. */
    explicit TempDir(const std::string& prefix)
    {
        std::string tmpl = "/tmp/" + prefix + "XXXXXX";
        if (!::mkdtemp(&tmpl[0]))
            throw std::runtime_error("cannot create a temporary folder " + tmpl);
        path = tmpl;
    }
    ~TempDir() { std::filesystem::remove_all(path); }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
};

} // namespace test
} // namespace cvomni

#endif
