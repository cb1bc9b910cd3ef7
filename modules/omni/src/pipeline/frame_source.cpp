// The frames of a long sequence, decoded one at a time and from the start again: a list of images, or a video.
#include "pipeline/pipeline.hpp"

#include <opencv2/videoio.hpp>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include <unistd.h>

namespace fs = std::filesystem;

namespace cv {
namespace omni {
namespace pipeline {

namespace {

class FolderSource : public FrameSource {
public:
    FolderSource(std::vector<Frame> frames, std::string folder, uint64_t maxPixels)
        : frames_(std::move(frames)), folder_(std::move(folder)), maxPixels_(maxPixels)
    {
    }
    bool next(Mat& image) override
    {
        if (k_ >= frames_.size())
            return false;
        image = readImage(frames_, k_++, size_, maxPixels_);
        return true;
    }
    bool skip() override
    {
        if (k_ >= frames_.size())
            return false;
        ++k_;
        return true;
    }
    void rewind() override { k_ = 0; }
    int countHint() const override { return static_cast<int>(frames_.size()); }
    std::string name(int k) const override { return frames_[static_cast<size_t>(k)].name(); }
    std::string path(int k) const override { return frames_[static_cast<size_t>(k)].path; }
    std::string what() const override { return "image folder '" + folder_ + "'"; }

private:
    std::vector<Frame> frames_;
    std::string folder_;
    uint64_t maxPixels_;
    size_t k_ = 0;
    Size size_;
};

class VideoSource : public FrameSource {
public:
    VideoSource(std::string file, uint64_t maxPixels, Reporter& reporter)
        : file_(std::move(file)), maxPixels_(maxPixels), reporter_(reporter)
    {
        open();
    }
    bool next(Mat& image) override;
    bool skip() override;
    void rewind() override
    {
        cap_.release();
        open();
    }
    int countHint() const override { return count_; }
    std::string name(int k) const override
    {
        char buf[32];
        std::snprintf(buf, sizeof buf, "#%06d", k);
        return fs::path(file_).filename().string() + buf;
    }
    std::string path(int) const override { return file_; }
    std::string what() const override { return "video '" + file_ + "'"; }

private:
    void open();
    /** The end of the video (`ok` false, or an empty frame): false, with a warning when the header announced
    more frames; fails at frame 0. */
    bool ended();
    std::string file_;
    uint64_t maxPixels_;
    Reporter& reporter_;
    VideoCapture cap_;
    int k_ = 0, count_ = 0;
    bool warned_ = false;
    Size size_;
};

bool VideoSource::ended()
{
    if (k_ == 0)
        fail("the video '" + file_ + "' has no frame that this OpenCV can decode (empty, damaged, or a codec it "
             "lacks)");
    if (count_ > 0 && k_ < count_ && !warned_) {
        reporter_.warn("the video '" + file_ + "' ended after " + std::to_string(k_) + " of the " +
                       std::to_string(count_) + " frames its header announces (damaged or cut short?)");
        warned_ = true;
    }
    return false;
}

bool VideoSource::next(Mat& image)
{
    bool ok = false;
    try {
        ok = cap_.read(image);  // into the caller's buffer: no new pixels a frame
    } catch (const Exception& e) {
        fail("cannot decode frame " + std::to_string(k_) + " of the video '" + file_ + "': " + e.err);
    }
    if (!ok || image.empty())
        return ended();
    if (size_.empty())
        size_ = image.size();
    else if (image.size() != size_)
        fail("the frames of the video '" + file_ + "' differ in size: frame 0 is " + std::to_string(size_.width) +
             "x" + std::to_string(size_.height) + " but frame " + std::to_string(k_) + " is " +
             std::to_string(image.cols) + "x" + std::to_string(image.rows) +
             "; all frames must come from one camera at one resolution");
    ++k_;
    return true;
}

bool VideoSource::skip()
{
    if (k_ == 0) {  // the first frame is read, so that its checks and size hold for the others
        Mat first;
        return next(first);
    }
    bool ok = false;
    try {
        ok = cap_.grab();
    } catch (const Exception& e) {
        fail("cannot decode frame " + std::to_string(k_) + " of the video '" + file_ + "': " + e.err);
    }
    if (!ok)
        return ended();
    ++k_;
    return true;
}

void VideoSource::open()
{
    std::error_code ec;
    if (!fs::exists(file_, ec))
        fail("the video '" + file_ + "' does not exist");
    if (!fs::is_regular_file(file_, ec))  // a folder, a FIFO or a device would block or mislead the decoder
        fail("--video '" + file_ + "' is not a regular file");
    if (access(file_.c_str(), R_OK) != 0)
        fail("cannot read the video '" + file_ + "': " + std::strerror(errno));
    if (fs::file_size(file_, ec) == 0)
        fail("the video '" + file_ + "' is empty (0 bytes)");
    k_ = 0;
    bool opened = false;
    for (int api : {static_cast<int>(CAP_FFMPEG), static_cast<int>(CAP_OPENCV_MJPEG)}) {
        try {
            opened = cap_.open(file_, api);
        } catch (const Exception&) {
            opened = false;
        }
        if (opened)
            break;
    }
    if (!opened)
        fail("cannot open the video '" + file_ + "': not a video, damaged, or a container or codec this OpenCV "
             "cannot decode (its backends: FFmpeg, MJPEG)");
    const double n = cap_.get(CAP_PROP_FRAME_COUNT);
    count_ = n > 0 && n < 1e9 ? static_cast<int>(n) : 0;
    const double w = cap_.get(CAP_PROP_FRAME_WIDTH), h = cap_.get(CAP_PROP_FRAME_HEIGHT);
    if (w > 0 && h > 0 && w * h > static_cast<double>(maxPixels_))
        fail("the video '" + file_ + "' is " + std::to_string(static_cast<long long>(w)) + "x" +
             std::to_string(static_cast<long long>(h)) + ", more pixels per frame than --max-image-pixels " +
             std::to_string(maxPixels_));
}

} // namespace

std::unique_ptr<FrameSource> folderSource(std::vector<Frame> frames, const std::string& folder, uint64_t maxPixels)
{
    return std::make_unique<FolderSource>(std::move(frames), folder, maxPixels);
}

std::unique_ptr<FrameSource> videoSource(const std::string& file, uint64_t maxPixels, Reporter& reporter)
{
    return std::make_unique<VideoSource>(file, maxPixels, reporter);
}

} // namespace pipeline
} // namespace omni
} // namespace cv
