// Output files written completely or not at all: a temporary file in the destination's folder (rename() is atomic
// only within one file system), flushed and closed, then renamed over the destination.
#include "opencv2/omni/io.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <unistd.h>

namespace cv {
namespace omni {

void writeTextFileAtomically(const std::string& path, const std::string& text)
{
    if (path.empty())
        CV_Error(Error::StsBadArg, "writeCamera: empty output path");
    const size_t slash = path.find_last_of('/');
    const std::string dir = slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
    const std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
    if (base.empty())
        CV_Error(Error::StsBadArg, "'" + path + "': is a folder, not a file name");
    std::random_device rd;
    const std::string tmp =
        dir + "." + base + ".tmp" + std::to_string(getpid()) + "_" + std::to_string(rd() % 1000000);
    {
        std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
        if (!f)
            CV_Error(Error::StsError, "'" + path + "': cannot create '" + tmp + "': " + std::strerror(errno));
        f << text;
        f.flush();
        f.close();
        if (!f) {
            std::remove(tmp.c_str());
            CV_Error(Error::StsError, "'" + path + "': cannot write (disk full?)");
        }
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        const std::string why = std::strerror(errno);
        std::remove(tmp.c_str());
        CV_Error(Error::StsError, "'" + path + "': cannot move the temporary file into place: " + why);
    }
}

} // namespace omni
} // namespace cv
