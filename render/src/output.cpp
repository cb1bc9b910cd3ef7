#include "output.hpp"

#include "interrupt_cleanup.hpp"

#include <OpenImageIO/imageio.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <unistd.h>

namespace fs = std::filesystem;

namespace cvomni {
namespace render {

namespace {

/** A temporary name beside path that keeps its extension (OpenImageIO picks the format from it). */
std::string tempName(const std::string& path)
{
    static std::atomic<int> counter{0};
    const fs::path p(path);
    const std::string name = "." + p.stem().string() + cv::format(".tmp%d_%d", static_cast<int>(getpid()),
                                                                    counter++) + p.extension().string();
    return (p.parent_path() / name).string();
}

void commit(const std::string& tmp, const std::string& path)
{
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) {
        fs::remove(tmp, ec);
        CV_Error(cv::Error::StsError, "cannot rename " + tmp + " to " + path + ": " + ec.message());
    }
}

void writeOiio(const std::string& path, const cv::Mat& image, OIIO::TypeDesc type,
               const std::vector<std::string>& channels)
{
    CV_Assert(image.isContinuous());
    const std::string tmp = tempName(path);
    const interrupt::TempGuard guard(tmp);  // removed if a signal ends the process before the rename
    auto out = OIIO::ImageOutput::create(path);
    if (!out)
        CV_Error(cv::Error::StsError, "cannot write " + path + ": " + OIIO::geterror());
    OIIO::ImageSpec spec(image.cols, image.rows, image.channels(), type);
    if (!channels.empty())
        spec.channelnames = channels;
    if (type == OIIO::TypeDesc::FLOAT)
        spec.attribute("compression", "zip");
    // No time stamp, so that a render is byte-for-byte reproducible.
    spec.attribute("DateTime", "");
    bool ok = out->open(tmp, spec) && out->write_image(type, image.data) && out->close();
    if (!ok) {
        const std::string err = out->geterror();
        std::error_code ec;
        fs::remove(tmp, ec);
        CV_Error(cv::Error::StsError, "cannot write " + path + ": " + err);
    }
    commit(tmp, path);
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
    const std::string probe = (fs::path(dir) / cv::format(".write_test_%d", static_cast<int>(getpid()))).string();
    const interrupt::TempGuard guard(probe);
    FILE* f = std::fopen(probe.c_str(), "wb");
    if (!f)
        CV_Error(cv::Error::StsError, what + " " + dir + " is not writable: " + std::strerror(errno));
    std::fclose(f);
    fs::remove(probe, ec);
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
    const std::string tmp = tempName(path);
    const interrupt::TempGuard guard(tmp);
    {
        std::ofstream f(tmp, std::ios::binary);
        f << text;
        f.flush();
        if (!f) {
            std::error_code ec;
            fs::remove(tmp, ec);
            CV_Error(cv::Error::StsError, "cannot write " + path);
        }
    }
    commit(tmp, path);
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
