#include "output.hpp"

#include "interrupt_cleanup.hpp"
#include "safe_output.hpp"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <fcntl.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace cvomni {
namespace render {

namespace {

/** Encodes the image in memory with OpenImageIO (the format from the extension of path), then writes it with the
one output writer (safe_output.hpp). */
void writeOiio(const std::string& path, const cv::Mat& image, OIIO::TypeDesc type,
               const std::vector<std::string>& channels)
{
    CV_Assert(image.isContinuous());
    auto out = OIIO::ImageOutput::create(path);
    if (!out)
        CV_Error(cv::Error::StsError, "cannot write " + path + ": " + OIIO::geterror());
    if (!out->supports("ioproxy"))
        CV_Error(cv::Error::StsError, "cannot write " + path + ": its format cannot be encoded in memory");
    OIIO::ImageSpec spec(image.cols, image.rows, image.channels(), type);
    if (!channels.empty())
        spec.channelnames = channels;
    if (type == OIIO::TypeDesc::FLOAT)
        spec.attribute("compression", "zip");
    // No time stamp, so that a render is byte-for-byte reproducible.
    spec.attribute("DateTime", "");
    std::vector<unsigned char> bytes;
    OIIO::Filesystem::IOVecOutput memory(bytes);
    const bool ok = out->set_ioproxy(&memory) && out->open(path, spec) && out->write_image(type, image.data) &&
                    out->close();
    if (!ok)
        CV_Error(cv::Error::StsError, "cannot write " + path + ": " + out->geterror());
    tools::writeFileAtomically(path, bytes);
}

} // namespace

void ensureWritableFolder(const std::string& dir, const std::string& what)
{
    if (dir.empty())
        CV_Error(cv::Error::StsBadArg, "the " + what + " name is empty");
    std::error_code ec;
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
        CV_Error(cv::Error::StsBadArg, what + " " + dir + " exists and is not a folder");
    fs::create_directories(dir, ec);
    if (ec)
        CV_Error(cv::Error::StsError, "cannot create " + what + " " + dir + ": " + ec.message());
    // A probe created the way the writer creates its temporaries (a new file, never through a symbolic link).
    const std::string probe = (fs::path(dir) / cv::format(".write_test_%d", static_cast<int>(getpid()))).string();
    const interrupt::Deferral section;  // the probe is never left behind by a signal
    const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd < 0) {
        if (errno == EEXIST || errno == ELOOP)
            return;  // something is there already: the writer's own checks decide
        CV_Error(cv::Error::StsError, what + " " + dir + " is not writable: " + std::strerror(errno));
    }
    ::close(fd);
    ::unlink(probe.c_str());
}

void writeImage8(const std::string& path, const cv::Mat& image)
{
    CV_Assert(image.depth() == CV_8U && (image.channels() == 3 || image.channels() == 1));
    writeOiio(path, image.isContinuous() ? image : image.clone(), OIIO::TypeDesc::UINT8, {});
}

void writeFloatExr(const std::string& path, const cv::Mat& image)
{
    CV_Assert(image.type() == CV_32FC1);
    writeOiio(path, image.isContinuous() ? image : image.clone(), OIIO::TypeDesc::FLOAT, {"Y"});
}

void writeText(const std::string& path, const std::string& text)
{
    tools::writeFileAtomically(path, text);
}

cv::Mat readImageFloat(const std::string& path)
{
    auto in = OIIO::ImageInput::open(path);
    if (!in)
        CV_Error(cv::Error::StsError, "cannot read " + path + ": " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    const int nc = spec.nchannels == 1 ? 1 : 3;
    std::vector<float> buf(size_t(spec.width) * spec.height * spec.nchannels);
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, buf.data()))
        CV_Error(cv::Error::StsError, "cannot read " + path + ": " + in->geterror());
    cv::Mat out(spec.height, spec.width, CV_32FC(nc));
    for (int y = 0; y < spec.height; ++y)
        for (int x = 0; x < spec.width; ++x)
            for (int c = 0; c < nc; ++c)
                out.ptr<float>(y)[x * nc + c] =
                    buf[(size_t(y) * spec.width + x) * spec.nchannels + std::min(c, spec.nchannels - 1)];
    return out;
}

} // namespace render
} // namespace cvomni
