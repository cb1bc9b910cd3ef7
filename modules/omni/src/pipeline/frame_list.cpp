// The frames of calibrateImages: the image files of a folder or of a list, decoded one at a time and checked, and
// the mask of usable pixels.
#include "pipeline/pipeline.hpp"

#include "image_limits.hpp"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cctype>
#include <filesystem>

namespace fs = std::filesystem;

namespace cv {
namespace omni {
namespace pipeline {

const char* const kMaskName = "mask.png";

std::string Frame::name() const
{
    return label.empty() ? fs::path(path).filename().string() : label;
}

namespace {

std::string lower(std::string s)
{
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

/** The file extensions read as images (what cv::imread decodes on Debian's OpenCV). */
bool hasImageExtension(const fs::path& p)
{
    static const char* const kExt[] = {".png", ".jpg",  ".jpeg", ".jpe", ".jp2", ".tif", ".tiff", ".bmp", ".dib",
                                       ".exr", ".hdr",  ".pic",  ".pfm", ".webp", ".ppm", ".pgm", ".pbm",
                                       ".pnm", ".pxm", ".sr",   ".ras"};
    const std::string e = lower(p.extension().string());
    return std::find_if(std::begin(kExt), std::end(kExt), [&](const char* x) { return e == x; }) != std::end(kExt);
}

std::string sizeText(int width, int height)
{
    return std::to_string(width) + "x" + std::to_string(height);
}

} // namespace

std::vector<fs::directory_entry> folderEntries(const std::string& folder, const std::string& what,
                                              const std::string& flag)
{
    std::error_code ec;
    if (!fs::exists(folder, ec))
        fail("the " + what + " folder '" + folder + "' does not exist");
    if (!fs::is_directory(folder, ec))
        fail(flag + " '" + folder + "' is not a folder");
    fs::directory_iterator it(folder, ec);
    if (ec)
        fail("cannot list the " + what + " folder '" + folder + "': " + ec.message());
    std::vector<fs::directory_entry> entries;
    for (const fs::directory_entry& e : it) {
        const std::string name = e.path().filename().string();
        if (!name.empty() && name[0] != '.') // hidden files: editor swap files, .DS_Store, ...
            entries.push_back(e);
    }
    std::sort(entries.begin(), entries.end());
    return entries;
}

/* Files without an image extension are skipped with a warning; a file with an image extension that cannot be
decoded is an error when it is read (dropping it would silently break the sequence). */
std::vector<std::string> listImageFiles(const std::string& folder, const std::string& flag, const std::string& shown,
                                        Reporter& reporter)
{
    std::error_code ec;
    std::vector<fs::path> files;
    std::vector<std::string> skipped;
    for (const fs::directory_entry& e : folderEntries(folder, "image", flag)) {
        const std::string name = e.path().filename().string();
        if (name == kMaskName)
            continue;  // the mask of usable pixels, not a frame
        if (e.is_directory(ec))
            continue;
        if (hasImageExtension(e.path()))
            files.push_back(e.path());
        else
            skipped.push_back(name);
    }
    std::sort(files.begin(), files.end());
    std::sort(skipped.begin(), skipped.end());
    for (const std::string& s : skipped)
        reporter.warn("skipping '" + shown + s + "': not an image file (by its extension)");
    if (files.empty())
        fail("no image files in '" + folder + "'" +
             (skipped.empty() ? std::string(" (the folder is empty)")
                              : " (" + std::to_string(skipped.size()) +
                                    " other file(s) skipped; images need an extension such as .png, .jpg, "
                                    ".tif or .exr)"));
    std::vector<std::string> out;
    for (const fs::path& f : files)
        out.push_back(f.string());
    return out;
}

std::vector<Frame> listImages(const std::string& folder, Reporter& reporter)
{
    const std::vector<std::string> files = listImageFiles(folder, "--images", std::string(), reporter);
    if (files.size() < 2)
        fail("only one image in '" + folder + "' (" + fs::path(files[0]).filename().string() +
             "): the calibration needs at least two views of the scene");
    std::vector<Frame> frames;
    for (const std::string& f : files)
        frames.push_back({f, std::string(), static_cast<int>(frames.size())});
    return frames;
}

std::vector<Frame> imageFrames(const std::vector<std::string>& files)
{
    if (files.size() < 2)
        fail("calibrateImages needs at least two images (got " + std::to_string(files.size()) + ")");
    std::vector<Frame> frames;
    for (const std::string& f : files) {
        std::error_code ec;
        if (!fs::is_regular_file(f, ec))
            fail("cannot read '" + f + "': " + (fs::exists(f, ec) ? "not a regular file" : "no such file"));
        frames.push_back({f, std::string(), static_cast<int>(frames.size())});
    }
    return frames;
}

Mat readImage(const std::vector<Frame>& frames, size_t k, Size& size, uint64_t maxPixels)
{
    const std::string& file = frames[k].path;
    const Mat img = cvomni::tools::decodeImageFile(file, maxPixels, IMREAD_ANYDEPTH | IMREAD_ANYCOLOR);
    if (size.empty())
        size = img.size();
    else if (img.size() != size)
        fail("the images differ in size: '" + frames[0].name() + "' is " + sizeText(size.width, size.height) +
             " but '" + frames[k].name() + "' is " + sizeText(img.cols, img.rows) +
             "; all images must come from one camera at one resolution");
    return img;
}

Mat readMask(const CalibrateImagesParams& params, const std::string& folder, Reporter& reporter)
{
    Mat m;
    std::string what, where;
    if (!params.mask.empty()) {
        m = params.mask;
        what = where = "the mask";
    } else {
        if (params.maskFile.empty() && folder.empty())
            return Mat();
        const fs::path file = params.maskFile.empty() ? fs::path(folder) / kMaskName : fs::path(params.maskFile);
        std::error_code ec;
        if (params.maskFile.empty() && !fs::is_regular_file(file, ec))
            return Mat();
        what = params.maskFile.empty() ? "the mask '" + file.string() + "'" : "--mask '" + params.maskFile + "'";
        where = "mask " + file.string();
        if (!fs::is_regular_file(file, ec))
            fail(what + " is not a file");
        m = cvomni::tools::decodeImageFile(file.string(), params.maxImagePixels, IMREAD_GRAYSCALE, what);
    }
    m = m != 0;
    if (countNonZero(m) == 0)
        fail(what + " marks no pixel as usable (non-zero = usable)");
    reporter.stage(where + ": " + fmt("%.1f", 100.0 * countNonZero(m) / m.total()) + " % of the pixels usable");
    return m;
}

} // namespace pipeline
} // namespace omni
} // namespace cv
