// omni_calibrate: from a folder of fisheye images of a rigid scene to a calibrated omnidirectional camera, the
// pairwise motions and the trajectory (Micusik and Pajdla, CVPR 2003: algorithm of section 4, sequences of
// section 5), written as calib.json:
//
//   {"camera": {"a", "b", "scale", "center", "radius", "fov_deg"},
//    "pairs":  [{"i", "j", "R", "t", "inliers"}],            X_j = R X_i + t, |t| = 1
//    "poses":  [{"index", "image", "R_cw", "t_cw"}],         X_cam = R_cw X_world + t_cw
//    "lens_std": {"fov_deg", "ray_angle_deg"}}               standard deviations (deg): bundle adjusted or one pair
//
// The chain: read the images (sorted by file name) -> the view field of every image (detectViewField; the median
// over frames, frames that disagree are reported) -> SIFT features of every image inside that view field, then
// matches of consecutive frames (matchFeatures, in its two halves) -> the sequence (calibrateSequence, the paper's
// approach 1, 2 or 3) -> bundle adjustment of lens, poses and points (bundleAdjustSequence, >= 3 frames) ->
// calib.json and, on request, undistorted views.
//
// Memory stays flat on long sequences: no stage keeps pixels. The images are decoded one at a time, for the view
// field, again for the features (they need the common view field, known only after every image is read) and, with
// --undistort, once more to write the views; only the view fields, the features (SIFT keypoints with 8-bit
// descriptors, about 136 bytes each) and the matches are kept per frame.
//
// Long sequences (--video FILE, or --images DIR with --keyframe-step DEG): the frames are decoded one at a time, twice:
// the view field (in up to about 60 frames spread over the sequence, and the frames together), then the keyframes
// (cv::omni::KeyframeSelector: corners tracked from the last keyframe, a new one when their rays moved --keyframe-step
// degrees, or --keyframe-tracks of them are lost), with the SIFT features of each keyframe; the keyframes up to
// --max-gap apart (3 by default) and, with --loop-pairs, earlier keyframes of a similar bag of SIFT words are matched,
// and the same sequence and bundle adjustment follow. Only the keyframes' features are kept (at most --max-keyframes).
//
// Nothing is written unless the whole chain succeeds; every output file is written to a temporary name in its
// folder and renamed into place, so a reader never sees half a file.
#include "cli_parse.hpp"
#include "folder_lock.hpp"
#include "image_features.hpp"
#include "image_limits.hpp"
#include "keyframe_overlap.hpp"
#include "interrupt_cleanup.hpp"
#include "safe_output.hpp"
#include "opencv2/omni.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <malloc.h>
#include <signal.h>
#include <unistd.h>

namespace fs = std::filesystem;
using cv::omni::OmniCamera;

namespace {

/** A user-facing failure: its message is printed as "omni_calibrate: error: <message>" and the exit code is 1. */
struct Failure : std::runtime_error {
    using std::runtime_error::runtime_error;
};

struct Options {
    std::string images;
    std::string video;              // --video FILE (instead of --images)
    double keyframeStep = -1;       // --keyframe-step DEG; < 0: not given (10 with --video, every image with --images)
    double keyframeTracks = 0.5;    // --keyframe-tracks FRACTION
    int maxKeyframes = 100;         // --max-keyframes N
    int loopPairs = 0;              // --loop-pairs N
    bool maxGapGiven = false;
    double fov = 0;
    double fovSigma = 1.0;
    double fovCheck = 3.0;
    std::string lensModel = "division";
    std::string out;
    std::string undistort;
    int approach = cv::omni::SEQUENCE_MEDIAN_RANSAC;
    bool bundle = true;
    uint64_t seed = 0;
    double threshold = cv::omni::THRESHOLD_AUTO; // pixels; THRESHOLD_AUTO (0): estimated from the matches
    int maxFeatures = 0;
    bool rootSift = true;       // --no-root-sift: plain SIFT descriptors
    bool rimViews = false;      // --rim-views: the rim's keypoints from perspective views
    bool guidedMatching = true; // --no-guided-matching: the first matches only
    int maxGap = 1;
    std::vector<double> center;
    double radius = 0;
    std::string mask;  // --mask FILE; empty: mask.png in the images folder, if there is one
    bool quiet = false;
    uint64_t maxImagePixels = cvomni::tools::kDefaultMaxImagePixels;
    std::vector<std::string> exports;  // FORMAT:PATH
};

/** --max-image-pixels: an image whose header claims more pixels is refused before it is decoded. */
uint64_t gMaxImagePixels = cvomni::tools::kDefaultMaxImagePixels;

// ---------------------------------------------------------------------------------------------------------------
// Progress on stderr: one line per stage and per item, or a bar redrawn in place when stderr is a terminal.
class Progress {
public:
    explicit Progress(bool quiet) : quiet_(quiet), tty_(isatty(STDERR_FILENO) != 0) {}

    void stage(const std::string& msg)
    {
        if (quiet_)
            return;
        endBar();
        std::cerr << "omni_calibrate: " << msg << std::endl;
    }

    /** Item k (1-based) of n. On a terminal a bar, otherwise the line itself when `line` is set. */
    void item(int k, int n, const std::string& msg, bool line = true)
    {
        if (quiet_)
            return;
        if (tty_) {
            const int width = 30;
            const int filled = n > 0 ? (width * k) / n : width;
            std::string bar(static_cast<size_t>(filled), '#');
            bar.resize(width, '.');
            std::cerr << "\r  [" << bar << "] " << k << "/" << n << " " << msg << "\033[K" << std::flush;
            barOpen_ = true;
            if (k == n)
                endBar();
        } else if (line) {
            std::cerr << "  " << k << "/" << n << " " << msg << std::endl;
        }
    }

    /** Starts the clock of the ETA of ticks(). */
    void startClock()
    {
        start_ = std::chrono::steady_clock::now();
        lastLine_ = start_ - std::chrono::hours(1);
    }

    /** Item k (1-based) of about n (n <= 0: unknown) with the rate and the time left since startClock(). On a
    terminal a bar; otherwise a line at most once a second, and at the last item (k == n) or when `force`. */
    void tick(int k, int n, const std::string& msg, bool force = false)
    {
        if (quiet_)
            return;
        const auto now = std::chrono::steady_clock::now();
        const double secs = std::chrono::duration<double>(now - start_).count();
        std::string eta = fmt("%.1f", secs > 0 ? k / secs : 0.0) + " /s";
        if (n > 0 && k <= n && secs > 0 && k > 0)
            eta += ", ETA " + duration((n - k) * secs / k);
        else if (n <= 0)
            eta += ", " + duration(secs) + " so far";
        const std::string text = msg + " (" + eta + ")";
        if (tty_) {
            item(k, n > 0 ? std::max(n, k) : k, text);
            if (n <= 0 || k >= n)
                endBarIfOpen();
            return;
        }
        if (force || k == n || k == 1 || std::chrono::duration<double>(now - lastLine_).count() >= 1.0) {
            lastLine_ = now;
            std::cerr << "  " << k << "/" << (n > 0 ? std::to_string(n) : std::string("?")) << " " << text
                      << std::endl;
        }
    }

    void endBarIfOpen() { endBar(); }

    void warn(const std::string& msg)
    {
        endBar();  // warnings are printed even with --quiet
        std::cerr << "omni_calibrate: warning: " << msg << std::endl;
    }

private:
    void endBar()
    {
        if (barOpen_) {
            std::cerr << std::endl;
            barOpen_ = false;
        }
    }
    static std::string duration(double s)
    {
        char buf[32];
        if (s < 60)
            std::snprintf(buf, sizeof buf, "%.0f s", s);
        else if (s < 3600)
            std::snprintf(buf, sizeof buf, "%d min %02d s", static_cast<int>(s) / 60, static_cast<int>(s) % 60);
        else
            std::snprintf(buf, sizeof buf, "%d h %02d min", static_cast<int>(s) / 3600, (static_cast<int>(s) / 60) % 60);
        return buf;
    }
    static std::string fmt(const char* f, double x)
    {
        char buf[64];
        std::snprintf(buf, sizeof buf, f, x);
        return buf;
    }
    bool quiet_;
    bool tty_;
    bool barOpen_ = false;
    std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now(), lastLine_;
};

std::string lower(std::string s)
{
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

std::string fmt(const char* f, double x)
{
    char buf[64];
    std::snprintf(buf, sizeof buf, f, x);
    return buf;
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

// ---------------------------------------------------------------------------------------------------------------
// Checks of the outputs before any work, so that an unwritable destination fails in a second, not after the
// calibration. Nothing is created here.

/** The folder a file will be written into must exist and be writable. */
void checkWritableFileDestination(const std::string& file, const char* what)
{
    if (file.empty())
        throw Failure("--out must name a file (got an empty name)");
    const fs::path p = fs::absolute(fs::path(file));
    if (p.filename().empty())
        throw Failure(std::string(what) + " '" + file + "' names a folder, not a file");
    std::error_code ec;
    if (fs::is_directory(p, ec))
        throw Failure(std::string(what) + " '" + file + "' is a folder, not a file");
    const fs::path dir = p.parent_path();
    if (!fs::is_directory(dir, ec))
        throw Failure(std::string("cannot write ") + what + " '" + file + "': the folder '" + dir.string() +
                      "' does not exist or is not a folder");
    if (access(dir.c_str(), W_OK | X_OK) != 0)
        throw Failure(std::string("cannot write ") + what + " '" + file + "': the folder '" + dir.string() +
                      "' is not writable (" + std::strerror(errno) + ")");
    try {
        cvomni::tools::checkOutputTarget(file, what);  // a device, a FIFO, ... is never replaced
    } catch (const cv::Exception& e) {
        throw Failure(e.err);
    }
}

/** The undistortion folder must be a writable folder, or not exist yet inside a writable one. */
void checkWritableFolder(const std::string& folder)
{
    if (folder.empty())
        throw Failure("--undistort must name a folder (got an empty name)");
    const fs::path p = fs::absolute(fs::path(folder));
    std::error_code ec;
    if (fs::exists(p, ec)) {
        if (!fs::is_directory(p, ec))
            throw Failure("--undistort '" + folder + "' exists and is not a folder");
        if (access(p.c_str(), W_OK | X_OK) != 0)
            throw Failure("--undistort folder '" + folder + "' is not writable (" + std::strerror(errno) + ")");
        return;
    }
    fs::path parent = p.parent_path();
    while (!parent.empty() && !fs::exists(parent, ec))
        parent = parent.parent_path();
    if (parent.empty() || !fs::is_directory(parent, ec) || access(parent.c_str(), W_OK | X_OK) != 0)
        throw Failure("cannot create the --undistort folder '" + folder + "': '" + parent.string() +
                      "' is not a writable folder");
}

// ---------------------------------------------------------------------------------------------------------------
// Stage 1: the images.

/** One image of the sequence. Its pixels are not kept: an image is decoded when a stage needs it and released after,
so that memory does not grow with the length of the sequence (only the per-frame view field and features do). */
struct Frame {
    fs::path path;
    std::string label;  // the name in messages and in calib.json when not the file's (a video's frame)
    int index = 0;      // the frame's number in the input (the image's in the sorted folder, the video's frame)
    std::string name() const { return label.empty() ? path.filename().string() : label; }
};

/** The image files of the folder: regular files sorted by name. Files without an image extension are skipped with
a warning; a file with an image extension that cannot be decoded is an error when it is read (dropping it would
silently break the sequence). */
//! The mask of usable pixels that an images folder may hold (used when --mask is not given).
const char* const kMaskName = "mask.png";

std::vector<Frame> listImages(const std::string& folder, Progress& progress)
{
    const fs::path dir(folder);
    std::error_code ec;
    if (!fs::exists(dir, ec))
        throw Failure("the image folder '" + folder + "' does not exist");
    if (!fs::is_directory(dir, ec))
        throw Failure("--images '" + folder + "' is not a folder");

    std::vector<fs::path> files;
    std::vector<std::string> skipped;
    fs::directory_iterator it(dir, ec);
    if (ec)
        throw Failure("cannot list the image folder '" + folder + "': " + ec.message());
    for (const fs::directory_entry& e : it) {
        const std::string name = e.path().filename().string();
        if (name.empty() || name[0] == '.')
            continue;  // hidden files (editor swap files, .DS_Store, ...)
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
        progress.warn("skipping '" + s + "': not an image file (by its extension)");
    if (files.empty())
        throw Failure("no image files in '" + folder + "'" +
                      (skipped.empty() ? std::string(" (the folder is empty)")
                                       : " (" + std::to_string(skipped.size()) +
                                             " other file(s) skipped; images need an extension such as .png, .jpg, "
                                             ".tif or .exr)"));
    if (files.size() < 2)
        throw Failure("only one image in '" + folder + "' (" + files[0].filename().string() +
                      "): the calibration needs at least two views of the scene");
    std::vector<Frame> frames;
    for (const fs::path& f : files)
        frames.push_back({f, std::string(), static_cast<int>(frames.size())});
    return frames;
}

/** The decoded image of frame k. `size` is the size of the sequence's images: empty for the first image read (it
is set from it); every other image must have it. */
cv::Mat readImage(const std::vector<Frame>& frames, size_t k, cv::Size& size)
{
    const fs::path& file = frames[k].path;
    // The file is read once and decoded from memory, after the checks of image_limits.hpp: the size its header
    // claims against --max-image-pixels, a damaged OpenEXR header (OpenEXR allocates what a header announces), a
    // PNG or JPEG cut short (the decoders only warn).
    cv::Mat img;
    try {
        const std::vector<unsigned char> bytes = cvomni::tools::readFileBytes(file.string());
        cvomni::tools::checkImageBytes(file.string(), bytes, gMaxImagePixels, "--max-image-pixels");
        img = cv::imdecode(bytes, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
    } catch (const cv::Exception& e) {
        if (e.err.find("CV_IO_MAX_IMAGE_PIXELS") != std::string::npos)
            throw Failure("cannot read '" + file.string() + "': its header claims more pixels than OpenCV decodes "
                          "(2^30; the environment variable OPENCV_IO_MAX_IMAGE_PIXELS raises that)");
        throw Failure(e.err.rfind("cannot read", 0) == 0 ? e.err : "cannot read '" + file.string() + "': " + e.err);
    }
    if (img.empty())
        throw Failure("cannot read '" + file.string() +
                      "': not an image, damaged, or a format this OpenCV cannot decode");
    if (size.empty())
        size = img.size();
    else if (img.size() != size)
        throw Failure("the images differ in size: '" + frames[0].name() + "' is " + std::to_string(size.width) + "x" +
                      std::to_string(size.height) + " but '" + frames[k].name() + "' is " + std::to_string(img.cols) +
                      "x" + std::to_string(img.rows) + "; all images must come from one camera at one resolution");
    return img;
}

// ---------------------------------------------------------------------------------------------------------------
// Stage 2: the view field, common to all frames (one lens).

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/** Reads every image once: checks that it decodes and that all have one size (before any long work), and detects
the view field in each unless it is given. Returns the fields (`ok` marks the frames where one was found). */
std::vector<cv::omni::ViewField> readAllImages(const std::vector<Frame>& frames, bool detect, std::vector<char>& ok,
                                               cv::Size& size, const cv::Mat& mask, cv::omni::ViewFieldSequence& seq,
                                               Progress& progress)
{
    cv::omni::ViewFieldParams params;
    params.mask = mask;
    progress.stage("reading " + std::to_string(frames.size()) + " images" +
                   (detect ? " and detecting the view field in every one" : ""));
    std::vector<cv::omni::ViewField> fields(frames.size());
    ok.assign(frames.size(), 0);
    for (size_t k = 0; k < frames.size(); ++k) {
        const cv::Mat img = readImage(frames, k, size);
        const int n = static_cast<int>(frames.size());
        if (!mask.empty() && mask.size() != size)
            throw Failure("the mask is " + std::to_string(mask.cols) + "x" + std::to_string(mask.rows) +
                          " but the images are " + std::to_string(size.width) + "x" + std::to_string(size.height));
        seq.add(img);
        if (!detect) {
            progress.item(static_cast<int>(k + 1), n, frames[k].name(), false);
            continue;
        }
        try {
            fields[k] = cv::omni::detectViewField(img, params);
            ok[k] = 1;
            progress.item(static_cast<int>(k + 1), n,
                          frames[k].name() + ": centre (" + fmt("%.2f", fields[k].center.x) + ", " +
                              fmt("%.2f", fields[k].center.y) + "), radius " + fmt("%.2f", fields[k].radius) +
                              (fields[k].elliptic ? " (elliptic)" : ""));
        } catch (const cv::Exception& e) {
            progress.warn("no view field found in '" + frames[k].name() + "': " + e.err);
        }
    }
    return fields;
}

/** The view field of the lens from those of the frames: the median, frames that disagree reported and left out. */
/** The view field of the frames together (ViewFieldSequence::detect), where the frames one by one give none. */
cv::omni::ViewField jointViewField(const cv::omni::ViewFieldSequence& seq, const cv::Mat& mask, const std::string& why,
                                   Progress& progress)
{
    cv::omni::ViewFieldParams params;
    params.mask = mask;
    cv::omni::ViewField vf;
    try {
        vf = seq.detect(params);
    } catch (const cv::Exception& e) {
        throw Failure(why + "; the images together give none either (" + e.err +
                      "); give the view field with --center X Y --radius R");
    }
    progress.stage(why + "; the view field of the " + std::to_string(seq.frames()) + " images together: centre (" +
                   fmt("%.2f", vf.center.x) + ", " + fmt("%.2f", vf.center.y) + "), radius " + fmt("%.2f", vf.radius) +
                   " px" + (vf.elliptic ? ", elliptic" : ""));
    return vf;
}

cv::omni::ViewField commonViewField(const std::vector<std::string>& frames, const std::vector<cv::omni::ViewField>& fields,
                                    const std::vector<char>& ok, const cv::omni::ViewFieldSequence& seq,
                                    const cv::Mat& mask, Progress& progress)
{
    std::vector<double> cx, cy, rad, a00, a01, a11;
    for (size_t k = 0; k < frames.size(); ++k)
        if (ok[k]) {
            cx.push_back(fields[k].center.x);
            cy.push_back(fields[k].center.y);
            rad.push_back(fields[k].radius);
        }
    // Frames that show too little of the rim give no field; the frames together may show all of it.
    if (2 * cx.size() < frames.size())
        return jointViewField(seq, mask, "the view field was found in " + std::to_string(cx.size()) + " of the " +
                                             std::to_string(frames.size()) + " images one by one", progress);

    // One lens took every image: a frame whose field differs from the median by more than 1 % of the radius
    // (at least 1.5 px) is reported and left out of the median.
    const cv::Point2d c0(median(cx), median(cy));
    const double r0 = median(rad);
    const double tol = std::max(1.5, 0.01 * r0);
    std::vector<int> agree;
    for (size_t k = 0; k < frames.size(); ++k) {
        if (!ok[k])
            continue;
        const double dc = cv::norm(fields[k].center - c0), dr = std::abs(fields[k].radius - r0);
        if (dc > tol || dr > tol)
            progress.warn("the view field of '" + frames[k] + "' (centre " +
                          fmt("%.1f", fields[k].center.x) + ", " + fmt("%.1f", fields[k].center.y) + ", radius " +
                          fmt("%.1f", fields[k].radius) + ") differs from the median (centre " + fmt("%.1f", c0.x) +
                          ", " + fmt("%.1f", c0.y) + ", radius " + fmt("%.1f", r0) + "); not used for the lens");
        else
            agree.push_back(static_cast<int>(k));
    }
    if (2 * agree.size() < cx.size() || agree.empty())
        throw Failure("the view fields of the images disagree (fewer than half lie within " + fmt("%.1f", tol) +
                      " px of the median): are they from one camera? Give the field with --center X Y --radius R");

    cx.clear(), cy.clear(), rad.clear();
    for (int k : agree) {
        cx.push_back(fields[k].center.x);
        cy.push_back(fields[k].center.y);
        rad.push_back(fields[k].radius);
        a00.push_back(fields[k].affine(0, 0));
        a01.push_back(fields[k].affine(0, 1));
        a11.push_back(fields[k].affine(1, 1));
    }
    cv::omni::ViewField vf;
    vf.center = cv::Point2d(median(cx), median(cy));
    vf.radius = median(rad);
    cv::Matx22d A(median(a00), median(a01), median(a01), median(a11));
    const double det = cv::determinant(A);
    if (det > 0 && std::isfinite(det))
        A *= 1.0 / std::sqrt(det);  // A of unit determinant, as detectViewField defines it
    else
        A = cv::Matx22d::eye();
    vf.affine = A;
    vf.elliptic = cv::norm(A - cv::Matx22d::eye(), cv::NORM_INF) > 0;
    progress.stage("view field: centre (" + fmt("%.2f", vf.center.x) + ", " + fmt("%.2f", vf.center.y) +
                   "), radius " + fmt("%.2f", vf.radius) + " px (median of " + std::to_string(agree.size()) +
                   " images)" + (vf.elliptic ? ", elliptic" : ""));
    return vf;
}

/** The user's mask of usable pixels (non-zero = usable): --mask FILE, else mask.png in the images folder; empty
when there is neither. */
cv::Mat readMask(const Options& opt, Progress& progress)
{
    if (opt.mask.empty() && opt.images.empty())
        return cv::Mat();  // --video: only --mask
    const fs::path file = opt.mask.empty() ? fs::path(opt.images) / kMaskName : fs::path(opt.mask);
    std::error_code ec;
    if (opt.mask.empty() && !fs::is_regular_file(file, ec))
        return cv::Mat();
    const std::string what = opt.mask.empty() ? "the mask '" + file.string() + "'" : "--mask '" + opt.mask + "'";
    if (!fs::is_regular_file(file, ec))
        throw Failure(what + " is not a file");
    cv::Mat m;
    try {
        m = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
    } catch (const cv::Exception& e) {
        throw Failure("cannot read " + what + ": " + e.err);
    }
    if (m.empty())
        throw Failure("cannot read " + what + ": not an image, damaged, or a format this OpenCV cannot decode");
    m = m != 0;
    if (cv::countNonZero(m) == 0)
        throw Failure(what + " marks no pixel as usable (non-zero = usable)");
    progress.stage("mask " + file.string() + ": " + fmt("%.1f", 100.0 * cv::countNonZero(m) / m.total()) +
                   " % of the pixels usable");
    return m;
}

/** The pixels features may use: the user's mask less the static pixels of the sequence (the camera's body). */
cv::Mat usablePixels(const cv::Mat& mask, const cv::omni::ViewFieldSequence& seq, Progress& progress)
{
    const cv::Mat still = seq.staticPixels();
    if (still.empty() || cv::countNonZero(still) == 0)
        return mask;
    cv::Mat usable = still == 0;
    if (!mask.empty())
        usable &= mask;
    progress.stage("static pixels (the camera body, content that does not change over the images): " +
                   fmt("%.1f", 100.0 * cv::countNonZero(still) / still.total()) + " % of the image, left out of the "
                   "features");
    return usable;
}

// ---------------------------------------------------------------------------------------------------------------
// Stage 3: correspondences of consecutive frames.

struct Matches {
    std::vector<cv::Mat> points1, points2;  // N_k x 2 CV_64F
    std::vector<cv::Vec2i> frames;          // (i, j) of every kept pair
};

/** The SIFT features of every frame inside the common view field, each image decoded once more and released;
`errors[k]` is why frame k has none (empty when it has). */
std::vector<cv::omni::detail::ImageFeatures> detectFeatures(const std::vector<Frame>& frames,
                                                             const cv::omni::MatchFeaturesParams& mp, cv::Size& size,
                                                             std::vector<std::string>& errors, Progress& progress)
{
    progress.stage("detecting SIFT features inside the view field of every image");
    std::vector<cv::omni::detail::ImageFeatures> features(frames.size());
    errors.assign(frames.size(), std::string());
    for (size_t k = 0; k < frames.size(); ++k) {
        const cv::Mat img = readImage(frames, k, size);
        try {
            features[k] = cv::omni::detail::detectImageFeatures(img, mp, frames[k].name());
        } catch (const cv::Exception& e) {
            errors[k] = e.err;
        }
        progress.item(static_cast<int>(k + 1), static_cast<int>(frames.size()),
                      frames[k].name() + ": " +
                          (errors[k].empty() ? std::to_string(features[k].points.size()) + " keypoints"
                                             : std::string("none (see the pairs)")));
    }
    return features;
}

/** Guided matching of one pair: a first lens and E from the matches p1, p2 (findOmniEssential as the estimation
runs it), then the features matched again under that epipolar geometry (guidedMatchFeatures). Replaces p1, p2 and
count with the guided matches when they are at least as many as the first estimate's inliers (a wrong E gathers few
matches along its curves); a first estimate that fails keeps the first matches. Returns what happened, for the
progress line. */
std::string guidedRematch(const cv::omni::ImageFeatures& f1, const cv::omni::ImageFeatures& f2,
                          const OmniCamera& camera0, const Options& opt, int minMatches, cv::Mat& p1, cv::Mat& p2,
                          int& count)
{
    cv::omni::OmniEssentialParams ep;
    ep.seed = opt.seed;
    ep.fovPriorSigma = opt.fovSigma;
    OmniCamera cam;
    cv::omni::OmniEssentialInfo info;
    cv::Mat E, g1, g2;
    int guided = 0;
    try {
        E = cv::omni::findOmniEssential(p1, p2, camera0, cam, info, cv::omni::OMNI_RANSAC, 0.999, opt.threshold, 10000,
                                        cv::noArray(), ep);
        if (E.empty())
            return " (guided matching not used: no first estimate)";
        guided = cv::omni::guidedMatchFeatures(f1, f2, cam, E, info.noiseSigma, g1, g2);
    } catch (const cv::Exception& e) {
        return " (guided matching not used: " + e.err + ")";
    }
    if (guided < std::max(minMatches, info.numInliers))
        return " (guided matching not used: " + std::to_string(guided) + " guided matches for " +
               std::to_string(info.numInliers) + " inliers of the first estimate)";
    const std::string note = " (" + std::to_string(count) + " before guided matching, " +
                             std::to_string(info.numInliers) + " inliers of the first estimate)";
    p1 = g1;
    p2 = g2;
    count = guided;
    return note;
}

/** The feature options of every frame: the view field, the usable pixels and the matching flags. */
cv::omni::MatchFeaturesParams featureParams(const cv::omni::ViewField& vf, const cv::Mat& usable, const Options& opt)
{
    cv::omni::MatchFeaturesParams mp;
    mp.maxFeatures = opt.maxFeatures;
    mp.center = vf.center;
    mp.radius = vf.radius;
    mp.affine = vf.affine;
    mp.mask = usable;
    mp.rootSift = opt.rootSift;
    mp.perspectiveRim = opt.rimViews;
    mp.fov = opt.fov;
    return mp;
}

Matches matchPairs(const std::vector<Frame>& frames, const cv::omni::ViewField& vf, const cv::Mat& usable,
                   const Options& opt, cv::Size& size, Progress& progress)
{
    const int kMinMatches = 15;  // the 15-point model needs at least 15 correspondences
    const int numFrames = static_cast<int>(frames.size());
    const cv::omni::MatchFeaturesParams mp = featureParams(vf, usable, opt);
    const OmniCamera camera0 = vf.camera(opt.fov);
    std::vector<std::string> errors;
    const std::vector<cv::omni::detail::ImageFeatures> features = detectFeatures(frames, mp, size, errors, progress);

    std::vector<cv::Vec2i> todo;  // consecutive pairs first (the trajectory is chained along them), then wider gaps
    for (int gap = 1; gap <= std::min(opt.maxGap, numFrames - 1); ++gap)
        for (int i = 0; i + gap < numFrames; ++i)
            todo.emplace_back(i, i + gap);
    progress.stage("matching " + std::to_string(todo.size()) + " pairs of images (" +
                   std::string(opt.rootSift ? "RootSIFT" : "SIFT") + " inside the view field" +
                   (opt.rimViews ? ", the rim from perspective views" : "") +
                   (opt.guidedMatching ? ", then guided by a first estimate per pair" : "") +
                   (opt.maxGap > 1 ? ", frames up to " + std::to_string(opt.maxGap) + " apart)" : ", consecutive)"));
    Matches m;
    for (size_t k = 0; k < todo.size(); ++k) {
        const int i = todo[k][0], j = todo[k][1];
        const std::string names = frames[i].name() + " - " + frames[j].name();
        cv::Mat p1, p2;
        int count = 0;
        std::string guidedNote;
        try {
            for (int f : {i, j})
                if (!errors[f].empty())
                    throw cv::Exception(cv::Error::StsError, errors[f], "", "", 0);
            count = cv::omni::detail::matchImageFeatures(features[i], features[j], p1, p2, cv::noArray(), mp);
            if (opt.guidedMatching && count >= kMinMatches)
                guidedNote = guidedRematch(features[i], features[j], camera0, opt, kMinMatches, p1, p2, count);
        } catch (const cv::Exception& e) {
            progress.warn("no matches for " + names + ": " + e.err);
            count = 0;
        }
        progress.item(static_cast<int>(k + 1), static_cast<int>(todo.size()),
                      names + ": " + std::to_string(count) + " matches" + guidedNote);
        if (count < kMinMatches) {
            progress.warn("pair " + names + " has " + std::to_string(count) + " matches (at least " +
                          std::to_string(kMinMatches) + " needed); the pair is not used");
            continue;
        }
        m.points1.push_back(p1);
        m.points2.push_back(p2);
        m.frames.emplace_back(i, j);
    }
    if (m.frames.empty())
        throw Failure("nothing matches: no pair of images has " + std::to_string(kMinMatches) +
                      " or more feature matches. The images must show one rigid, textured scene from nearby "
                      "positions, in the order of their file names");
    return m;
}

// ---------------------------------------------------------------------------------------------------------------
// Stage 4-5: the sequence and the bundle adjustment.

struct Result {
    OmniCamera camera;
    std::vector<cv::omni::SequencePair> pairs;  // the valid pairs; R, t consistent with the poses
    std::vector<cv::Matx33d> R_cw;
    std::vector<cv::Vec3d> t_cw;
    std::vector<uchar> posed;
    bool bundleAdjusted = false;
    // The standard deviations of the view angle and of theta over the view field (degrees; +inf: the images leave
    // the lens undetermined): the bundle adjustment's, or of the one pair of two images (omniLensUncertainty).
    bool haveLensStd = false;
    double fovStdDev = 0, rayAngleStdDev = 0;
};

/** The lens's standard deviations; priorSigma > 0: the soft prior of that sigma is in them. */
void reportLensStd(const Result& res, double priorSigma, Progress& progress)
{
    if (std::isfinite(res.fovStdDev)) {
        progress.stage("lens uncertainty (one standard deviation): view angle " + fmt("%.2f", res.camera.fov) + " +- " +
                       fmt("%.3f", res.fovStdDev) + " deg, theta at most +- " + fmt("%.3f", res.rayAngleStdDev) +
                       " deg over the view field");
        // The prior acts on the view angle alone, so 1 / sd^2 = 1 / sd_images^2 + 1 / sigma^2: the images' own
        // share. Below half of the information, the view angle is mostly --fov's.
        if (priorSigma > 0 && res.fovStdDev > std::sqrt(0.5) * priorSigma) {
            const double info = 1.0 / (res.fovStdDev * res.fovStdDev) - 1.0 / (priorSigma * priorSigma);
            progress.warn("the images determine the view angle only to +- " +
                          (info > 0 ? fmt("%.2f", 1.0 / std::sqrt(info)) : std::string("(nothing)")) +
                          " deg on their own: the lens rests mostly on --fov (--fov-sigma " + fmt("%g", priorSigma) +
                          "); images with more rotation, or translation across the view, calibrate it better");
        }
    } else
        progress.warn("the images leave the lens undetermined (the normal equations of its fit are singular): the "
                      "motion cannot calibrate it; give --fov with --fov-sigma, or images with more rotation and "
                      "translation");
}

/** The lens in words: "a A, b B" for the paper's models, "MODEL P1, P2, ..." (its parameters) for the others. */
std::string lensText(const OmniCamera& c, const char* numberFormat, const char* separator)
{
    if (c.model == "division" || c.model == "equidistant")
        return std::string("a ") + fmt(numberFormat, c.a) + separator + "b " + fmt(numberFormat, c.b);
    std::string s = c.model;
    for (size_t k = 0; k < c.params.size(); ++k)
        s += (k ? ", " : " ") + fmt("%.6g", c.params[k]);
    return s;
}

const char* approachName(int a)
{
    switch (a) {
    case cv::omni::SEQUENCE_PER_PAIR: return "approach 1: a, b and E per pair";
    case cv::omni::SEQUENCE_MEDIAN: return "approach 2: median a, b, then E per pair";
    default: return "approach 3: 9-then-15-point RANSAC per pair, median a, b, then E per pair";
    }
}

/** A view field given by --center and --radius must lie in the images (`what`: "images" or "frames"). */
void checkGivenViewField(const Options& opt, cv::Size size, const std::string& what)
{
    if (!(opt.center[0] >= 0 && opt.center[0] <= size.width && opt.center[1] >= 0 && opt.center[1] <= size.height))
        throw Failure("--center " + fmt("%g", opt.center[0]) + " " + fmt("%g", opt.center[1]) + " must lie inside the " +
                      what + " (" + std::to_string(size.width) + "x" + std::to_string(size.height) + ")");
    if (opt.radius > std::hypot(size.width, size.height))
        throw Failure("--radius " + fmt("%g", opt.radius) + " is larger than the " + what + "' diagonal (" +
                      fmt("%g", std::hypot(size.width, size.height)) + " px)");
}

Result calibrate(const Matches& m, int numFrames, const cv::omni::ViewField& vf, const Options& opt,
                 const std::vector<Frame>& frames, cv::Size size, Progress& progress)
{
    OmniCamera camera0 = vf.camera(opt.fov);
    // The image size: radial_poly's principal point is relative to the image centre (--lens-model radial_poly, auto).
    camera0.width = size.width;
    camera0.height = size.height;
    cv::Mat pairFrames(static_cast<int>(m.frames.size()), 2, CV_32S);
    for (size_t k = 0; k < m.frames.size(); ++k) {
        pairFrames.at<int>(static_cast<int>(k), 0) = m.frames[k][0];
        pairFrames.at<int>(static_cast<int>(k), 1) = m.frames[k][1];
    }
    cv::omni::SequenceParams sp;
    sp.threshold = opt.threshold;
    sp.essential.seed = opt.seed;
    // The user's --fov as the prior of every pair's refinement too: with two images there is no bundle adjustment,
    // and in a sequence the pairs' median lens starts it.
    sp.essential.fovPriorSigma = opt.fovSigma;

    progress.stage(std::string("estimating the lens and the motions (") + approachName(opt.approach) + ")");
    const auto t0 = std::chrono::steady_clock::now();
    cv::omni::SequenceCalibration seq;
    try {
        seq = cv::omni::calibrateSequence(m.points1, m.points2, camera0,
                                           cv::omni::SequenceApproach(opt.approach), pairFrames, sp);
    } catch (const cv::Exception& e) {
        throw Failure("the calibration failed: no pair of images gave a lens and a motion (" + e.err +
                      "). Are the images of one rigid scene, taken by one lens of the given --fov?");
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    int nValid = 0;
    for (size_t k = 0; k < seq.pairs.size(); ++k) {
        const cv::omni::SequencePair& p = seq.pairs[k];
        const std::string names = frames[p.i].name() + " - " + frames[p.j].name();
        if (p.valid) {
            ++nValid;
            const double angle = std::acos(std::min(1.0, std::max(-1.0, (cv::trace(p.R) - 1.0) / 2.0))) * 180 / CV_PI;
            progress.item(static_cast<int>(k + 1), static_cast<int>(seq.pairs.size()),
                          names + ": a " + fmt("%.4f", p.a) + ", b " + fmt("%.4f", p.b) + ", rotation " +
                              fmt("%.2f", angle) + " deg, " + std::to_string(p.inliers) + " inliers");
            if (p.motion == cv::omni::OMNI_MOTION_ROTATION)
                progress.warn("pair " + names + ": no parallax above the noise (a rotation, or too short a "
                              "baseline): its translation is not observable, and the trajectory keeps the centre over it");
            else if (p.motion == cv::omni::OMNI_MOTION_PLANAR)
                progress.warn("pair " + names + ": the matches lie on one plane, which leaves the lens and the "
                              "motion of the pair ambiguous");
        } else {
            progress.warn("pair " + names + ": no lens and motion found; the pair is not used");
        }
    }
    if (nValid == 0)
        throw Failure("the calibration failed: no pair of images gave a lens and a motion");
    progress.stage("lens: a " + fmt("%.5f", seq.camera.a) + ", b " + fmt("%.5f", seq.camera.b) + ", view angle " +
                   fmt("%.2f", seq.camera.fov) + " deg at the radius (" + fmt("%.1f", secs) + " s)");
    progress.stage("noise of the matches: " + fmt("%.3f", seq.noiseSigma) + " px (median over the pairs), inlier threshold " +
                   fmt("%.3f", seq.threshold) + " px" + (opt.threshold == cv::omni::THRESHOLD_AUTO ? " (estimated)" : " (--threshold)"));

    Result res;
    res.camera = seq.camera;
    res.R_cw = seq.R_cw;
    res.t_cw = seq.t_cw;
    res.posed = seq.posed;
    // Frames after the last usable pair are not in the sequence at all: give every frame an entry.
    res.R_cw.resize(numFrames, cv::Matx33d::eye());
    res.t_cw.resize(numFrames, cv::Vec3d(0, 0, 0));
    res.posed.resize(numFrames, 0);
    for (const cv::omni::SequencePair& p : seq.pairs)
        if (p.valid)
            res.pairs.push_back(p);

    const int numPosed = static_cast<int>(std::count(res.posed.begin(), res.posed.end(), 1));
    if (opt.bundle && numPosed >= 3) {
        progress.stage("bundle adjustment of the lens, " + std::to_string(numPosed) + " poses and the scene points");
        try {
            cv::omni::BundleAdjustmentParams bp;
            bp.threshold = std::max(3.0, 3.0 * seq.threshold);
            // The user's --fov is a prior of the lens, not exact: on turntables and short sequences the images
            // alone leave the scale of theta weakly observed.
            bp.fovPrior = opt.fov;
            bp.fovPriorSigma = opt.fovSigma;
            bp.fovPriorCheck = opt.fovCheck;
            bp.lensModel = opt.lensModel;
            bp.numThreads = 1;  // one thread: the same seed gives the same bits (parallel sums are not associative)
            const auto t1 = std::chrono::steady_clock::now();
            cv::omni::BundleAdjustmentResult ba =
                cv::omni::bundleAdjustSequence(m.points1, m.points2, seq, pairFrames, bp);
            ba.camera.validate();
            if (!std::isfinite(ba.finalRms) || ba.numInliers <= 0)
                throw cv::Exception(cv::Error::StsError, "no inliers or a non-finite error", "", "", 0);
            res.camera = ba.camera;
            for (size_t f = 0; f < ba.R_cw.size() && f < res.R_cw.size(); ++f)
                if (res.posed[f]) {
                    res.R_cw[f] = ba.R_cw[f];
                    res.t_cw[f] = ba.t_cw[f];
                }
            res.bundleAdjusted = true;
            res.haveLensStd = true;
            res.fovStdDev = ba.fovStdDev;
            res.rayAngleStdDev = ba.rayAngleStdDev;
            // The pairwise motions from the adjusted poses (unit translation, as the contract has it).
            for (cv::omni::SequencePair& p : res.pairs) {
                const cv::Matx33d R = res.R_cw[p.j] * res.R_cw[p.i].t();
                cv::Vec3d t = res.t_cw[p.j] - R * res.t_cw[p.i];
                const double n = cv::norm(t);
                if (n > 0)
                    t *= 1.0 / n;
                else
                    t = p.t; // the same centre: keep the pair's unit t (a rotation pair's, see the warning above)
                p.R = R;
                p.t = t;
            }
            const double secsBa = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
            if (ba.fovPriorDropped)
                progress.warn("the images give a view angle of " + fmt("%.2f", ba.camera.fov) + " deg at the radius, " +
                              fmt("%.1f", ba.fovPriorConflict) + " standard deviations from --fov " +
                              fmt("%.2f", opt.fov) + " (--fov-sigma " + fmt("%g", opt.fovSigma) +
                              "): the prior was not used; check --fov" +
                              (ba.fovPriorProfiled ? " (the images alone: " + fmt("%.2f", ba.camera.fov) + " +- " +
                                                         fmt("%.2f", ba.fovProfileStdDev) +
                                                         " deg along the profile of the cost)"
                                                   : std::string()));
            progress.stage("adjusted lens: " + lensText(res.camera, "%.5f", ", ") + ", reprojection RMS " +
                           fmt("%.3f", ba.initialRms) + " -> " + fmt("%.3f", ba.finalRms) +
                           " px over " + std::to_string(ba.numInliers) + " observations (" + fmt("%.1f", secsBa) +
                           " s)");
            reportLensStd(res, ba.fovPriorDropped ? 0.0 : opt.fovSigma, progress);
        } catch (const cv::Exception& e) {
            progress.warn("the bundle adjustment failed (" + e.err + "); keeping the pairwise estimate");
        }
    } else if (opt.bundle) {
        progress.stage("bundle adjustment skipped: it needs at least 3 posed frames (" + std::to_string(numPosed) +
                       " here)");
    }
    if (!res.bundleAdjusted && res.pairs.size() == 1) {
        // One pair (two images): the uncertainty of its lens from its inliers.
        const cv::omni::SequencePair& p = res.pairs[0];
        size_t pairIndex = 0; // of p among the matched pairs
        while (!seq.pairs[pairIndex].valid)
            ++pairIndex;
        try {
            const cv::omni::OmniLensUncertainty u = cv::omni::omniLensUncertainty(
                m.points1[pairIndex], m.points2[pairIndex], res.camera, p.R, p.t, p.mask, opt.fovSigma);
            res.haveLensStd = true;
            res.fovStdDev = u.fovStdDev;
            res.rayAngleStdDev = u.rayAngleStdDev;
            reportLensStd(res, opt.fovSigma, progress);
        } catch (const cv::Exception& e) {
            progress.warn("no uncertainty of the lens (" + e.err + ")");
        }
    }
    if (opt.lensModel != "auto" && res.camera.model != opt.lensModel) {
        // No adjustment in the requested model: the pairs' division lens, represented in it.
        cv::omni::OmniCamera c;
        const double err = cv::omni::convertCamera(res.camera, opt.lensModel, c);
        progress.warn("--lens-model " + opt.lensModel + ": no bundle adjustment in it; the division lens of the pairs "
                      "is converted into it (largest ray-angle difference " + fmt("%.4f", err) + " deg)");
        res.camera = c;
    }
    for (int f = 0; f < numFrames; ++f)
        if (!res.posed[f])
            progress.warn("frame '" + frames[f].name() +
                          "' is not connected to the others by a valid pair; it has no pose in the output");
    return res;
}

// ---------------------------------------------------------------------------------------------------------------
// Outputs, atomically: a temporary file in the destination folder, then rename().

nlohmann::ordered_json matToJson(const cv::Matx33d& R)
{
    nlohmann::ordered_json j = nlohmann::ordered_json::array();
    for (int r = 0; r < 3; ++r)
        j.push_back({R(r, 0), R(r, 1), R(r, 2)});
    return j;
}

nlohmann::ordered_json vecToJson(const cv::Vec3d& t)
{
    return nlohmann::ordered_json::array({t[0], t[1], t[2]});
}

std::string calibJson(const Result& res, const std::vector<Frame>& frames, int numInputFrames)
{
    nlohmann::ordered_json cam;
    cam["model"] = res.camera.model;
    cam["params"] = res.camera.lensParams();
    if (res.camera.model == "division" || res.camera.model == "equidistant") {
        cam["a"] = res.camera.a;
        cam["b"] = res.camera.b;
        cam["scale"] = res.camera.scale;
    }
    cam["center"] = {res.camera.center.x, res.camera.center.y};
    cam["radius"] = res.camera.radius;
    cam["fov_deg"] = res.camera.fov;
    if (res.camera.width > 0 && res.camera.height > 0) {
        cam["width"] = res.camera.width;
        cam["height"] = res.camera.height;
    }
    if (cv::norm(res.camera.affine - cv::Matx22d::eye(), cv::NORM_INF) > 0)  // only for an elliptic view field
        cam["affine"] = {{res.camera.affine(0, 0), res.camera.affine(0, 1)},
                         {res.camera.affine(1, 0), res.camera.affine(1, 1)}};
    nlohmann::ordered_json pairs = nlohmann::ordered_json::array();
    for (const cv::omni::SequencePair& p : res.pairs) {
        nlohmann::ordered_json j;
        j["i"] = frames[p.i].index;
        j["j"] = frames[p.j].index;
        j["R"] = matToJson(p.R);
        j["t"] = vecToJson(p.t);
        j["inliers"] = p.inliers;
        pairs.push_back(j);
    }
    nlohmann::ordered_json poses = nlohmann::ordered_json::array();
    for (size_t f = 0; f < frames.size(); ++f) {
        if (!res.posed[f])
            continue;
        nlohmann::ordered_json j;
        j["index"] = frames[f].index;
        j["image"] = frames[f].name();
        j["R_cw"] = matToJson(res.R_cw[f]);
        j["t_cw"] = vecToJson(res.t_cw[f]);
        poses.push_back(j);
    }
    nlohmann::ordered_json root;
    root["camera"] = cam;
    root["pairs"] = pairs;
    root["poses"] = poses;
    if (numInputFrames >= 0) {
        // Keyframes (--video, --keyframe-step): how many frames the input had and which were used.
        nlohmann::ordered_json k;
        k["frames"] = numInputFrames;
        nlohmann::ordered_json sel = nlohmann::ordered_json::array();
        for (const Frame& f : frames)
            sel.push_back(f.index);
        k["selected"] = sel;
        root["keyframes"] = k;
    }
    if (res.haveLensStd) {
        // The lens's standard deviations (degrees), null when the images leave the lens undetermined.
        nlohmann::ordered_json u;
        auto value = [](double x) { return std::isfinite(x) ? nlohmann::ordered_json(x) : nlohmann::ordered_json(); };
        u["fov_deg"] = value(res.fovStdDev);
        u["ray_angle_deg"] = value(res.rayAngleStdDev);
        root["lens_std"] = u;
    }
    return root.dump(2) + "\n";
}

/** An undistorted image keeps the depth of the input where the format can (PNG: 8/16 bit; EXR: float). */
fs::path undistortedName(const fs::path& dir, const Frame& f, int depth, const char* kind)
{
    const std::string ext = depth == CV_32F || depth == CV_64F ? ".exr" : ".png";
    return dir / (f.path.stem().string() + "_" + kind + ext);
}

cv::Mat forWriting(const cv::Mat& img)
{
    if (img.depth() == CV_8U || img.depth() == CV_16U || img.depth() == CV_32F)
        return img;
    cv::Mat out;
    img.convertTo(out, img.depth() == CV_64F ? CV_32F : CV_16U);
    return out;
}

/** Encodes and stages every output (safe_output.hpp: a temporary beside its target), then renames them all,
calib.json last; on any failure the temporaries are removed and nothing is left behind. The --undistort folder is
locked while it is written (folder_lock.hpp). */
void writeOutputs(const Options& opt, const Result& res, const std::vector<Frame>& frames, cv::Size size,
                  Progress& progress, int numInputFrames = -1)
{
    std::vector<cvomni::tools::StagedFile> staged;  // removed by their destructors unless committed
    std::unique_ptr<cvomni::tools::FolderLock> lock;
    std::unique_ptr<cvomni::interrupt::TempGuard> dirGuard;  // the folder this run created, removed on a signal
    bool createdDir = false;
    fs::path udir;
    auto cleanup = [&]() {
        staged.clear();
        lock.reset();
        std::error_code ec;
        if (createdDir)
            fs::remove(udir, ec);  // only succeeds when it is still empty
    };
    auto isUndistortedName = [&](const std::string& target) {
        for (const Frame& f : frames)
            for (const char* kind : {"perspective", "equirect"})
                for (int depth : {CV_8U, CV_32F})
                    if (undistortedName(udir, f, depth, kind).filename().string() == target)
                        return true;
        return false;
    };
    try {
        if (!opt.undistort.empty()) {
            udir = fs::path(opt.undistort);
            std::error_code ec;
            if (!fs::exists(udir, ec)) {
                fs::create_directories(udir, ec);
                if (ec)
                    throw Failure("cannot create the --undistort folder '" + opt.undistort + "': " + ec.message());
                createdDir = true;
                dirGuard = std::make_unique<cvomni::interrupt::TempGuard>(udir.string(), true);
            }
            try {
                lock = std::make_unique<cvomni::tools::FolderLock>(udir.string(), "omni_calibrate");
            } catch (const cv::Exception& e) {
                throw Failure(e.err);
            }
            cvomni::tools::removeDeadTemporaries(udir.string(), isUndistortedName);
            // A perspective view along the optical axis (100 degrees across, the input's short side) and the
            // whole sphere as an equirectangular panorama (2:1).
            const int s = std::min(size.width, size.height);
            const cv::Size perspSize(s, s), equiSize(2 * s, s);
            progress.stage("writing a perspective (100 deg, " + std::to_string(s) + "x" + std::to_string(s) +
                           ") and an equirectangular (" + std::to_string(2 * s) + "x" + std::to_string(s) +
                           ") view of every image to " + opt.undistort);
            cv::Mat px, py, ex, ey;
            cv::omni::initUndistortMap(res.camera, cv::omni::UNDISTORT_PERSPECTIVE, perspSize, px, py, cv::noArray(), 100.0);
            cv::omni::initUndistortMap(res.camera, cv::omni::UNDISTORT_EQUIRECTANGULAR, equiSize, ex, ey);
            for (size_t k = 0; k < frames.size(); ++k) {
                const cv::Mat image = readImage(frames, k, size);  // one image in memory at a time
                const std::pair<const char*, std::pair<cv::Mat*, cv::Mat*>> views[] = {
                    {"perspective", {&px, &py}}, {"equirect", {&ex, &ey}}};
                for (const auto& v : views) {
                    cv::Mat out;
                    cv::remap(image, out, *v.second.first, *v.second.second, cv::INTER_LINEAR,
                              cv::BORDER_CONSTANT);
                    const fs::path target = undistortedName(udir, frames[k], image.depth(), v.first);
                    std::vector<unsigned char> bytes;
                    try {
                        if (!cv::imencode(target.extension().string(), forWriting(out), bytes))
                            throw Failure("cannot write '" + target.string() + "': the encoder failed");
                        staged.emplace_back(target.string(), bytes.data(), bytes.size());
                    } catch (const cv::Exception& e) {
                        throw Failure(e.err.rfind("cannot write", 0) == 0 ? e.err
                                                                           : "cannot write '" + target.string() +
                                                                                 "': " + e.err);
                    }
                }
                progress.item(static_cast<int>(k + 1), static_cast<int>(frames.size()), frames[k].name(), false);
            }
        }
        const fs::path out = fs::absolute(fs::path(opt.out));
        const std::string outName = out.filename().string();
        cvomni::tools::removeDeadTemporaries(out.parent_path().string(),
                                             [&](const std::string& t) { return t == outName; });
        Result withSize = res;
        withSize.camera.width = size.width;
        withSize.camera.height = size.height;
        const std::string json = calibJson(withSize, frames, numInputFrames);
        try {
            staged.emplace_back(out.string(), json.data(), json.size());
            for (cvomni::tools::StagedFile& f : staged)  // calib.json last: it is there only when everything is
                f.commit();
        } catch (const cv::Exception& e) {
            throw Failure(e.err);
        }
    } catch (...) {
        cleanup();
        throw;
    }
    lock.reset();
    progress.stage("wrote " + opt.out);
}

/** --export FORMAT:PATH split and checked (FORMAT one of cv::omni::cameraFileFormats()). */
std::pair<std::string, std::string> exportTarget(const std::string& arg)
{
    const size_t colon = arg.find(':');
    const std::vector<std::string> formats = cv::omni::cameraFileFormats();
    std::string names;
    for (const std::string& f : formats)
        names += (names.empty() ? "" : ", ") + f;
    if (colon == std::string::npos || colon == 0 || colon + 1 == arg.size())
        throw Failure("--export '" + arg + "' is not FORMAT:PATH (formats: " + names + ")");
    const std::string format = arg.substr(0, colon);
    if (std::find(formats.begin(), formats.end(), format) == formats.end())
        throw Failure("--export '" + arg + "': unknown format '" + format + "' (formats: " + names + ")");
    return {format, arg.substr(colon + 1)};
}

/** The calibrated camera written in the other tools' formats (after calib.json). */
void writeExports(const Options& opt, OmniCamera camera, cv::Size size, Progress& progress)
{
    camera.width = size.width;
    camera.height = size.height;
    for (const std::string& e : opt.exports) {
        const auto target = exportTarget(e);
        cv::omni::CameraExport r;
        try {
            cv::omni::writeCamera(camera, target.second, target.first, std::string(), &r);
        } catch (const cv::Exception& ex) {
            throw Failure("--export " + e + ": " + ex.err + " (" + opt.out + " is written)");
        }
        progress.stage("exported " + target.second + " (" + r.format + ", model " + r.model +
                       "): max angular error " + fmt("%.4f", r.maxAngularErrorDeg) + " deg, rays held up to " +
                       fmt("%.2f", r.heldAngleDeg) + " deg");
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Long sequences (--video FILE, or --images DIR with --keyframe-step): the frames are decoded one at a time, twice
// (the view field, then the keyframes with their features); only the keyframes' features are kept.

/** The frames of a video file or of an images folder, decoded one at a time, from the start again by rewind(). */
class FrameSource {
public:
    virtual ~FrameSource() = default;
    /** The next frame, checked (decodes, the size of the first); false at the end. */
    virtual bool next(cv::Mat& image) = 0;
    virtual void rewind() = 0;
    /** The number of frames, when known before the end (a video's header may not say: 0). */
    virtual int countHint() const = 0;
    /** The name of frame k in messages and in calib.json. */
    virtual std::string name(int k) const = 0;
    /** The file of frame k (the video itself for a video). */
    virtual fs::path path(int k) const = 0;
    virtual std::string what() const = 0;  // "video 'x.avi'" / "image folder 'dir'"
};

class FolderSource : public FrameSource {
public:
    explicit FolderSource(std::vector<Frame> frames, std::string folder) : frames_(std::move(frames)), folder_(folder) {}
    bool next(cv::Mat& image) override
    {
        if (k_ >= frames_.size())
            return false;
        image = readImage(frames_, k_++, size_);
        return true;
    }
    void rewind() override { k_ = 0; }
    int countHint() const override { return static_cast<int>(frames_.size()); }
    std::string name(int k) const override { return frames_[static_cast<size_t>(k)].name(); }
    fs::path path(int k) const override { return frames_[static_cast<size_t>(k)].path; }
    std::string what() const override { return "image folder '" + folder_ + "'"; }

private:
    std::vector<Frame> frames_;
    std::string folder_;
    size_t k_ = 0;
    cv::Size size_;
};

class VideoSource : public FrameSource {
public:
    explicit VideoSource(std::string file) : file_(std::move(file)) { open(); }
    bool next(cv::Mat& image) override
    {
        cv::Mat frame;
        bool ok = false;
        try {
            ok = cap_.read(frame);
        } catch (const cv::Exception& e) {
            throw Failure("cannot decode frame " + std::to_string(k_) + " of the video '" + file_ + "': " + e.err);
        }
        if (!ok || frame.empty()) {
            if (k_ == 0)
                throw Failure("the video '" + file_ + "' has no frame that this OpenCV can decode (empty, damaged, "
                              "or a codec it lacks)");
            if (count_ > 0 && k_ < count_ && !warned_) {
                std::cerr << "omni_calibrate: warning: the video '" << file_ << "' ended after " << k_ << " of the "
                          << count_ << " frames its header announces (damaged or cut short?)" << std::endl;
                warned_ = true;
            }
            return false;
        }
        if (size_.empty())
            size_ = frame.size();
        else if (frame.size() != size_)
            throw Failure("the frames of the video '" + file_ + "' differ in size: frame 0 is " +
                          std::to_string(size_.width) + "x" + std::to_string(size_.height) + " but frame " +
                          std::to_string(k_) + " is " + std::to_string(frame.cols) + "x" + std::to_string(frame.rows) +
                          "; all frames must come from one camera at one resolution");
        ++k_;
        image = frame;
        return true;
    }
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
    fs::path path(int) const override { return fs::path(file_); }
    std::string what() const override { return "video '" + file_ + "'"; }

private:
    void open()
    {
        std::error_code ec;
        if (!fs::exists(file_, ec))
            throw Failure("the video '" + file_ + "' does not exist");
        if (!fs::is_regular_file(file_, ec))  // a folder, a FIFO or a device would block or mislead the decoder
            throw Failure("--video '" + file_ + "' is not a regular file");
        if (access(file_.c_str(), R_OK) != 0)
            throw Failure("cannot read the video '" + file_ + "': " + std::strerror(errno));
        if (fs::file_size(file_, ec) == 0)
            throw Failure("the video '" + file_ + "' is empty (0 bytes)");
        k_ = 0;
        bool opened = false;
        for (int api : {static_cast<int>(cv::CAP_FFMPEG), static_cast<int>(cv::CAP_OPENCV_MJPEG)}) {
            try {
                opened = cap_.open(file_, api);
            } catch (const cv::Exception&) {
                opened = false;
            }
            if (opened)
                break;
        }
        if (!opened)
            throw Failure("cannot open the video '" + file_ + "': not a video, damaged, or a container or codec this "
                          "OpenCV cannot decode (its backends: FFmpeg, MJPEG)");
        const double n = cap_.get(cv::CAP_PROP_FRAME_COUNT);
        count_ = n > 0 && n < 1e9 ? static_cast<int>(n) : 0;
        const double w = cap_.get(cv::CAP_PROP_FRAME_WIDTH), h = cap_.get(cv::CAP_PROP_FRAME_HEIGHT);
        if (w > 0 && h > 0 && w * h > static_cast<double>(gMaxImagePixels))
            throw Failure("the video '" + file_ + "' is " + std::to_string(static_cast<long long>(w)) + "x" +
                          std::to_string(static_cast<long long>(h)) + ", more pixels per frame than --max-image-pixels " +
                          std::to_string(gMaxImagePixels));
    }
    std::string file_;
    cv::VideoCapture cap_;
    int k_ = 0, count_ = 0;
    bool warned_ = false;
    cv::Size size_;
};

/** A keyframe: its frame number and its features (the pixels are not kept). */
struct Keyframe {
    int index = 0;
    cv::omni::detail::ImageFeatures features;
    std::string error;  // why it has no features
};

/** Pass 1: every frame decoded once, for the view field (detected in up to about 60 frames spread over the
sequence, and the frames together) and to count them. */
cv::omni::ViewField videoViewField(FrameSource& src, const Options& opt, const cv::Mat& mask, cv::Size& size,
                                   cv::omni::ViewFieldSequence& seq, int& numFrames, Progress& progress)
{
    const bool given = opt.radius > 0;
    const int hint = src.countHint();
    const int stride = hint > 60 ? (hint + 59) / 60 : 1;
    progress.stage("reading the " + src.what() + (hint > 0 ? " (" + std::to_string(hint) + " frames)" : "") +
                   (given ? "" : ": the view field in every " + (stride > 1 ? std::to_string(stride) + "th frame" : std::string("frame"))));
    cv::omni::ViewFieldParams params;
    params.mask = mask;
    std::vector<cv::omni::ViewField> fields;
    std::vector<char> ok;
    std::vector<std::string> names;
    cv::Mat img;
    int k = 0;
    progress.startClock();
    while (src.next(img)) {
        if (size.empty())
            size = img.size();
        if (!mask.empty() && mask.size() != size)
            throw Failure("the mask is " + std::to_string(mask.cols) + "x" + std::to_string(mask.rows) +
                          " but the frames of the " + src.what() + " are " + std::to_string(size.width) + "x" +
                          std::to_string(size.height));
        try {
            seq.add(img);
        } catch (const cv::Exception& e) {
            throw Failure("frame " + src.name(k) + " of the " + src.what() + ": " + e.err);
        }
        if (!given && k % stride == 0) {
            names.push_back(src.name(k));
            fields.emplace_back();
            ok.push_back(0);
            try {
                fields.back() = cv::omni::detectViewField(img, params);
                ok.back() = 1;
            } catch (const cv::Exception& e) {
                progress.warn("no view field found in " + src.name(k) + ": " + e.err);
            }
        }
        ++k;
        progress.tick(k, hint, src.name(k - 1));
    }
    progress.endBarIfOpen();
    numFrames = k;
    if (k < 2)
        throw Failure("the " + src.what() + " has only one frame: the calibration needs at least two views");
    if (given) {
        cv::omni::ViewField vf;
        vf.center = cv::Point2d(opt.center[0], opt.center[1]);
        vf.radius = opt.radius;
        return vf;
    }
    return commonViewField(names, fields, ok, seq, mask, progress);
}

/** Pass 2: the keyframes (KeyframeSelector) and their SIFT features. At --max-keyframes, every other keyframe is
dropped and the step doubled, so that a video of any length ends with at most that many, spread over all of it. */
std::vector<Keyframe> selectKeyframes(FrameSource& src, const cv::omni::ViewField& vf, const cv::Mat& usable,
                                      const cv::omni::MatchFeaturesParams& mp, const Options& opt, int numFrames,
                                      Progress& progress)
{
    cv::omni::KeyframeParams kp;
    kp.minAngle = opt.keyframeStep > 0 ? opt.keyframeStep : 90.0;
    if (opt.keyframeStep == 0)
        kp.maxFrameGap = 1;  // --keyframe-step 0: every frame
    kp.minTrackedFraction = opt.keyframeTracks;
    kp.mask = usable;
    std::unique_ptr<cv::omni::KeyframeSelector> sel;
    try {
        sel = std::make_unique<cv::omni::KeyframeSelector>(vf.camera(opt.fov), kp);
    } catch (const cv::Exception& e) {
        throw Failure("the keyframe selection: " + e.err);
    }
    progress.stage("choosing keyframes: a new one when the tracked points moved " + fmt("%g", kp.minAngle) +
                   " deg on the sphere (median), or fewer than " + fmt("%.0f", 100 * kp.minTrackedFraction) +
                   " % of them are still tracked; SIFT features of each");
    std::vector<Keyframe> keys;
    cv::Mat img, last;
    cv::omni::KeyframeDecision d;
    src.rewind();
    progress.startClock();
    int k = 0;
    auto addKey = [&](const cv::Mat& image, int index) {
        Keyframe key;
        key.index = index;
        try {
            key.features = cv::omni::detail::detectImageFeatures(image, mp, src.name(index));
        } catch (const cv::Exception& e) {
            key.error = e.err;
        }
        keys.push_back(std::move(key));
    };
    while (src.next(img)) {
        d = sel->add(img);
        if (d.keyframe) {
            addKey(img, k);
            if (opt.maxKeyframes > 0 && static_cast<int>(keys.size()) > opt.maxKeyframes) {
                std::vector<Keyframe> kept;
                for (size_t i = 0; i < keys.size(); i += 2)
                    kept.push_back(std::move(keys[i]));
                keys = std::move(kept);
                cv::omni::KeyframeParams p = sel->params();
                p.minAngle = std::min(90.0, 2 * p.minAngle);
                if (p.maxFrameGap > 0)
                    p.maxFrameGap *= 2;
                sel->setParams(p);
                progress.warn("more than --max-keyframes " + std::to_string(opt.maxKeyframes) +
                              " keyframes: every other one dropped, the step is now " + fmt("%g", p.minAngle) + " deg");
            }
        }
        last = img;
        ++k;
        progress.tick(k, numFrames,
                      std::to_string(keys.size()) + " keyframes, " + src.name(k - 1) + ": moved " +
                          fmt("%.2f", d.medianAngle) + " deg, " + std::to_string(d.tracked) + " tracks" +
                          (d.keyframe ? std::string(", keyframe (") + d.reason + ")" : std::string()),
                      d.keyframe);
    }
    progress.endBarIfOpen();
    // The end of the sequence is worth a keyframe when it moved half a step since the last one.
    if (!d.keyframe && !last.empty() && d.medianAngle >= 0.5 * sel->params().minAngle)
        addKey(last, k - 1);
    last.release();
    if (keys.size() < 2)
        throw Failure("only one keyframe in the " + src.what() + " (" + std::to_string(numFrames) +
                      " frames): the tracked points moved less than --keyframe-step " + fmt("%g", opt.keyframeStep) +
                      " deg over it. Does the camera move? A smaller --keyframe-step takes smaller motions");
    progress.stage(std::to_string(keys.size()) + " keyframes of " + std::to_string(numFrames) + " frames");
    if (keys.size() < 3)
        progress.warn("only " + std::to_string(keys.size()) + " keyframes: one pair and no bundle adjustment. The "
                      "tracked points moved little on the sphere (a short video, or a translation, whose median "
                      "parallax grows slowly); a smaller --keyframe-step (e.g. 3) takes more keyframes");
    return keys;
}

/** The pairs of keyframes matched: up to --max-gap apart, then loop closures (keyframe_overlap.hpp). */
Matches matchKeyframes(const std::vector<Keyframe>& keys, const std::vector<Frame>& frames,
                       const cv::omni::MatchFeaturesParams& mp, const Options& opt, int maxGap, Progress& progress)
{
    const int kMinMatches = 15, kMinLoopMatches = 40;
    std::vector<cv::Mat> globals(keys.size());
    int loops = 0;
    if (opt.loopPairs > 0 && static_cast<int>(keys.size()) > maxGap + 1) {
        std::vector<cv::Mat> desc;
        int total = 0;
        for (const Keyframe& k : keys) {
            desc.push_back(k.features.descriptors);
            total += k.features.descriptors.rows;
        }
        if (total >= 256) {
            cv::omni::detail::KeyframeVocabulary voc;
            voc.train(desc, 64, 20000, opt.seed);
            for (size_t k = 0; k < keys.size(); ++k)
                globals[k] = voc.describe(keys[k].features.descriptors);
        }
    }
    const double kMinSimilarity = 0.5;
    const std::vector<cv::Vec2i> todo =
        cv::omni::detail::keyframePairs(globals, maxGap, globals.empty() || globals[0].empty() ? 0 : opt.loopPairs,
                                        kMinSimilarity);
    int numNear = 0;
    for (const cv::Vec2i& p : todo)
        numNear += p[1] - p[0] <= maxGap;
    progress.stage("matching " + std::to_string(todo.size()) + " pairs of keyframes (" + std::to_string(numNear) +
                   " up to " + std::to_string(maxGap) + " apart, " + std::to_string(todo.size() - numNear) +
                   " loop-closure candidates by their bag of words)");
    Matches m;
    progress.startClock();
    for (size_t t = 0; t < todo.size(); ++t) {
        const int i = todo[t][0], j = todo[t][1];
        const bool loop = j - i > maxGap;
        const std::string names = frames[i].name() + " - " + frames[j].name();
        cv::Mat p1, p2;
        int count = 0;
        if (keys[i].error.empty() && keys[j].error.empty()) {
            try {
                count = cv::omni::detail::matchImageFeatures(keys[i].features, keys[j].features, p1, p2,
                                                             cv::noArray(), mp);
            } catch (const cv::Exception& e) {
                progress.warn("no matches for " + names + ": " + e.err);
            }
        } else if (!loop) {
            progress.warn("no matches for " + names + ": " + (keys[i].error.empty() ? keys[j].error : keys[i].error));
        }
        progress.tick(static_cast<int>(t + 1), static_cast<int>(todo.size()),
                      names + ": " + std::to_string(count) + " matches" + (loop ? " (loop closure)" : ""));
        if (count < (loop ? kMinLoopMatches : kMinMatches)) {
            if (!loop)
                progress.warn("pair " + names + " has " + std::to_string(count) + " matches (at least " +
                              std::to_string(kMinMatches) + " needed); the pair is not used");
            continue;
        }
        loops += loop;
        m.points1.push_back(p1);
        m.points2.push_back(p2);
        m.frames.emplace_back(i, j);
    }
    progress.endBarIfOpen();
    if (loops > 0)
        progress.stage(std::to_string(loops) + " loop-closure pairs kept (" + std::to_string(kMinLoopMatches) +
                       " matches or more)");
    if (m.frames.empty())
        throw Failure("nothing matches: no pair of keyframes has " + std::to_string(kMinMatches) +
                      " or more feature matches. The frames must show one rigid, textured scene");
    return m;
}

/** --video, or --images with --keyframe-step: the keyframes instead of every frame. */
int runKeyframes(const Options& opt, Progress& progress)
{
    std::unique_ptr<FrameSource> src;
    if (!opt.video.empty())
        src = std::make_unique<VideoSource>(opt.video);
    else
        src = std::make_unique<FolderSource>(listImages(opt.images, progress), opt.images);
    const cv::Mat mask = readMask(opt, progress);
    cv::Size size;
    cv::omni::ViewFieldSequence seq;
    int numFrames = 0;
    const cv::omni::ViewField vf = videoViewField(*src, opt, mask, size, seq, numFrames, progress);
    if (opt.radius > 0) {
        checkGivenViewField(opt, size, "frames");
        progress.stage("view field given: centre (" + fmt("%.2f", vf.center.x) + ", " + fmt("%.2f", vf.center.y) +
                       "), radius " + fmt("%.2f", vf.radius) + " px");
    }
    try {
        vf.camera(opt.fov).validate();
    } catch (const cv::Exception& e) {
        throw Failure("the view field and --fov do not make a valid lens: " + e.err);
    }
    const cv::Mat usable = usablePixels(mask, seq, progress);
    const cv::omni::MatchFeaturesParams mp = featureParams(vf, usable, opt);
    const std::vector<Keyframe> keys = selectKeyframes(*src, vf, usable, mp, opt, numFrames, progress);
    std::vector<Frame> frames;
    for (const Keyframe& k : keys)
        frames.push_back({src->path(k.index), src->name(k.index), k.index});
    const int maxGap = opt.maxGapGiven ? opt.maxGap : 3;
    const Matches m = matchKeyframes(keys, frames, mp, opt, maxGap, progress);
    const Result res = calibrate(m, static_cast<int>(frames.size()), vf, opt, frames, size, progress);
    writeOutputs(opt, res, frames, size, progress, numFrames);
    writeExports(opt, res.camera, size, progress);
    if (!opt.quiet)
        std::cout << lensText(res.camera, "%.6f", "  ") << "  view angle "
                  << fmt("%.3f", res.camera.fov) << " deg  centre (" << fmt("%.2f", res.camera.center.x) << ", "
                  << fmt("%.2f", res.camera.center.y) << ")  radius " << fmt("%.2f", res.camera.radius) << "  pairs "
                  << res.pairs.size() << "  keyframes " << frames.size() << "/" << numFrames
                  << (res.bundleAdjusted ? "  (bundle adjusted)" : "") << "\n";
    return 0;
}

int run(const Options& opt)
{
    Progress progress(opt.quiet);
    // Check everything that does not need the images first, and the destinations before the long work.
    if (!std::isfinite(opt.fovSigma))
        throw Failure("--fov-sigma must be a finite number of degrees (got " + fmt("%g", opt.fovSigma) + ")");
    if (opt.fovSigma > 0 && opt.fovSigma < 1e-6)
        throw Failure("--fov-sigma " + fmt("%g", opt.fovSigma) +
                      " is too small to weigh against the residuals (>= 1e-6 degrees); a negative value makes --fov "
                      "exact");
    if (opt.fovSigma < 0 && opt.lensModel != "division")
        throw Failure("a negative --fov-sigma (the view angle exact) is the division lens's one-parameter model; with "
                      "--lens-model " + opt.lensModel + " give a positive --fov-sigma");
    if (!(opt.fovCheck >= 0 && std::isfinite(opt.fovCheck)))
        throw Failure("--fov-check must be >= 0 and finite, in standard deviations (0: the prior is never tested) "
                      "(got " + fmt("%g", opt.fovCheck) + ")");
    if (!(opt.fov > 0 && opt.fov < 360))
        throw Failure("--fov must be the lens's full view angle in degrees, in (0, 360) (got " + fmt("%g", opt.fov) +
                      ")");
    if (!(opt.threshold >= 0 && opt.threshold <= 1000))
        throw Failure("--threshold must be a number of pixels in (0, 1000], or auto (0) to estimate it from the "
                      "matches (got " + fmt("%g", opt.threshold) + ")");
    if (opt.maxFeatures < 0)
        throw Failure("--max-features must be >= 0 (0 keeps every keypoint)");
    gMaxImagePixels = opt.maxImagePixels;
    if (opt.center.size() == 2 && !(opt.radius > 0))
        throw Failure("--center needs --radius R (the view-field radius in pixels, > 0)");
    if (opt.radius > 0 && opt.center.size() != 2)
        throw Failure("--radius needs --center X Y");
    if (opt.images.empty() == opt.video.empty())
        throw Failure(opt.images.empty() ? "give the frames: --images DIR or --video FILE"
                                         : "--images and --video exclude each other: give one");
    if (opt.keyframeStep != -1 && !(opt.keyframeStep >= 0 && opt.keyframeStep < 90))
        throw Failure("--keyframe-step must be in [0, 90) degrees (0: every frame) (got " + fmt("%g", opt.keyframeStep) +
                      ")");
    if (!(opt.keyframeTracks >= 0 && opt.keyframeTracks < 1))
        throw Failure("--keyframe-tracks must be a fraction in [0, 1) (got " + fmt("%g", opt.keyframeTracks) + ")");
    if (!opt.video.empty() && !opt.undistort.empty())
        throw Failure("--undistort is for --images (the views of every image); with --video it is not available");
    checkWritableFileDestination(opt.out, "the output");
    for (const std::string& e : opt.exports)
        checkWritableFileDestination(exportTarget(e).second, "--export");
    if (!opt.undistort.empty()) {
        checkWritableFolder(opt.undistort);
        std::error_code ec;
        if (fs::equivalent(opt.undistort, opt.images, ec))
            throw Failure("--undistort '" + opt.undistort + "' is the --images folder: the views written there "
                          "would be read as images of the sequence by the next run; give another folder");
    }
    if (!opt.video.empty() || opt.keyframeStep >= 0) {
        Options o = opt;
        if (o.keyframeStep < 0)
            o.keyframeStep = 10.0;
        return runKeyframes(o, progress);
    }

    const std::vector<Frame> frames = listImages(opt.images, progress);
    const bool given = opt.radius > 0;
    std::vector<char> ok;
    cv::Size size;
    const cv::Mat mask = readMask(opt, progress);
    cv::omni::ViewFieldSequence seq;
    const std::vector<cv::omni::ViewField> fields = readAllImages(frames, !given, ok, size, mask, seq, progress);
    cv::omni::ViewField vf;
    if (given) {
        checkGivenViewField(opt, size, "images");
        vf.center = cv::Point2d(opt.center[0], opt.center[1]);
        vf.radius = opt.radius;
        progress.stage("view field given: centre (" + fmt("%.2f", vf.center.x) + ", " + fmt("%.2f", vf.center.y) +
                       "), radius " + fmt("%.2f", vf.radius) + " px");
    } else {
        std::vector<std::string> names;
        for (const Frame& f : frames)
            names.push_back(f.name());
        vf = commonViewField(names, fields, ok, seq, mask, progress);
    }
    try {
        vf.camera(opt.fov).validate();
    } catch (const cv::Exception& e) {
        throw Failure("the view field and --fov do not make a valid lens: " + e.err);
    }

    const Matches m = matchPairs(frames, vf, usablePixels(mask, seq, progress), opt, size, progress);
    const Result res = calibrate(m, static_cast<int>(frames.size()), vf, opt, frames, size, progress);
    writeOutputs(opt, res, frames, size, progress);
    writeExports(opt, res.camera, size, progress);
    if (!opt.quiet)
        std::cout << lensText(res.camera, "%.6f", "  ") << "  view angle "
                  << fmt("%.3f", res.camera.fov) << " deg  centre (" << fmt("%.2f", res.camera.center.x) << ", "
                  << fmt("%.2f", res.camera.center.y) << ")  radius " << fmt("%.2f", res.camera.radius) << "  pairs "
                  << res.pairs.size() << "/" << frames.size() - 1
                  << (res.bundleAdjusted ? "  (bundle adjusted)" : "") << "\n";
    return 0;
}

} // namespace

int main(int argc, char** argv)
{
    // OpenCV reads EXR only when asked to (CVE-driven default); the renderer writes EXR, so ask unless the user said
    // otherwise.
    setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);
#ifdef __GLIBC__
    // Flat memory on long sequences: glibc raises its mmap threshold to the largest block freed so far (an image or
    // a SIFT pyramid level, megabytes), after which such buffers come from the heap, where the small features kept
    // per frame pin the freed space: the peak then grew by about 1 MB per frame more than the features (measured on
    // 1024 px images). A fixed threshold keeps every large buffer in a mapping of its own, returned when freed.
    mallopt(M_MMAP_THRESHOLD, 1 << 20);
#endif
    // SIGINT/SIGTERM/SIGHUP while the outputs are written: their temporaries are removed and nothing is left
    // behind (calib.json is renamed last, so it exists only when everything else is complete).
    cvomni::interrupt::installHandlers();

    Options opt;
    CLI::App app{
        "omni_calibrate: self-calibration of an omnidirectional (fisheye, possibly > 180 degree) camera from a folder "
        "of images (--images) or a video (--video) of a rigid scene, after Micusik and Pajdla, CVPR 2003. No "
        "calibration target: the lens model theta = a r / (1 + b r^2) and the camera motion come from feature matches "
        "between consecutive images (sorted by file name), or between keyframes of the video. Writes calib.json: {\"camera\": {a, b, scale, center, radius, fov_deg}, \"pairs\": "
        "[{i, j, R, t, inliers}] (X_j = R X_i + t, |t| = 1), \"poses\": [{index, image, R_cw, t_cw}] (X_cam = R_cw "
        "X_world + t_cw, frame 0 is the world), \"lens_std\": {fov_deg, ray_angle_deg} (after a bundle adjustment, or "
        "of the one pair of two images: the standard deviations of the view angle and of theta over the view field in "
        "degrees, null when the images leave the lens undetermined)}. Nothing is written unless the calibration succeeds. Exit code 0 on "
        "success, 1 on bad input or a failed calibration, > 1 on a bad command line."};
    app.add_option("--images", opt.images,
                   "Folder of the images (png, jpg, tif, exr, ...; all of one size, from one lens). They are taken in "
                   "the order of their file names and consecutive images are matched. Files without an image "
                   "extension are skipped with a warning; an image file that cannot be decoded is an error. Every "
                   "image is used unless --keyframe-step is given");
    app.add_option("--video", opt.video,
                   "A video file instead of --images (any container and codec of OpenCV's FFmpeg backend: mp4, avi, "
                   "mkv, ...): decoded one frame at a time, twice (the view field, then the keyframes); only the "
                   "keyframes' features are kept, so memory does not grow with its length. calib.json's poses are "
                   "the keyframes', \"index\" the frame number in the video");
    app.add_option("--keyframe-step", opt.keyframeStep,
                   "Keyframes: a new one when the points tracked from the last keyframe (Lucas-Kanade) have moved "
                   "this many degrees on the sphere (median, rays through the view field's lens), or when --keyframe-"
                   "tracks of them are lost. Default 10 with --video; with --images the keyframes are chosen only when "
                   "it is given. 0: every frame")
        ->type_name("DEG");
    app.add_option("--keyframe-tracks", opt.keyframeTracks,
                   "Keyframes: a new one when fewer than this fraction of the last keyframe's tracked points remain")
        ->capture_default_str();
    app.add_option("--max-keyframes", opt.maxKeyframes,
                   "At most N keyframes: past it, every other keyframe is dropped and the step doubled (the "
                   "keyframes stay spread over the whole video). 0: no limit")
        ->check(cvomni::tools::integerIn(0, 1000000))
        ->capture_default_str();
    app.add_option("--loop-pairs", opt.loopPairs,
                   "Keyframes: also match each keyframe with up to N earlier ones, beyond --max-gap, whose bag of "
                   "SIFT words is alike (loop closure; a pair is kept with 40 matches or more). 0: none (the default: on "
                   "rendered turntables these wide pairs pulled the bundle adjustment's lens 8 degrees off, see "
                   "docs/benchmarks.md)")
        ->check(cvomni::tools::integerIn(0, 1000))
        ->capture_default_str();
    app.add_option("--fov", opt.fov,
                   "Full view angle of the lens in degrees at the edge of its view field (e.g. 183 for a Nikon "
                   "FC-E8): the paper's prior theta_m = fov / 2")
        ->required();
    app.add_option("--fov-sigma", opt.fovSigma,
                   "Uncertainty of --fov in degrees (its standard deviation), used by the refinement of every "
                   "pair (findOmniEssential's fovPriorSigma) and by the bundle adjustment: "
                   "--fov is a prior of the lens, not exact, and it pins the lens that turntables and short "
                   "sequences leave weakly constrained. 0: no prior (the lens from the images only); negative: "
                   "--fov is exact (the paper's one-parameter model a = (1 + b R^2) theta_m / R)")
        ->capture_default_str();
    app.add_option("--fov-check", opt.fovCheck,
                   "The bundle adjustment's test of the --fov-sigma prior against the images, in standard deviations: "
                   "when the view angle the images give alone is further from --fov than this (the prior and the "
                   "images' own uncertainty combined), --fov is taken to be wrong, the adjustment is without it, and "
                   "a warning says so. 0: the prior is always used")
        ->capture_default_str();
    app.add_option("--lens-model", opt.lensModel,
                   "The lens model of the bundle adjustment: division (Micusik and Pajdla's, the pairs' model), kb "
                   "(Kannala-Brandt), ds (double sphere), eucm (extended unified), or auto (division, then the "
                   "others from it, the one of the least information criterion). The pairs are always estimated in "
                   "the division model (the QEP)")
        ->check(CLI::IsMember({"division", "kb", "ds", "eucm", "mei", "radial_poly", "ocam", "auto"}))
        ->capture_default_str();
    app.add_option("--out", opt.out, "Output calib.json (written atomically: a temporary file, then renamed)")
        ->required();
    app.add_option("--undistort", opt.undistort,
                   "Also write two undistorted views of every image into this folder (created if needed): "
                   "<name>_perspective.png (a pinhole of 100 degrees along the optical axis, the short side of the "
                   "input square) and <name>_equirect.png (the whole sphere, 2:1, optical axis at the centre); EXR "
                   "for float input");
    app.add_option("--approach", opt.approach,
                   "The paper's sequence approach (section 5): 1 = a, b and E per pair; 2 = median a, b, then E per "
                   "pair; 3 = 9-then-15-point RANSAC per pair, median a, b, then E per pair with RANSAC (the best)")
        ->check(CLI::Range(1, 3))
        ->capture_default_str();
    app.add_flag("--bundle,!--no-bundle", opt.bundle,
                 "Refine the lens, every pose and the scene points by bundle adjustment when at least 3 frames are "
                 "posed (default: on)");
    app.add_option("--seed", opt.seed, "Seed of the random samplers: the same seed gives the same result")
        ->check(cvomni::tools::integerIn(0, 9223372036854775807LL))
        ->capture_default_str();
    std::string thresholdArg = "auto";
    app.add_option("--threshold", thresholdArg,
                   "Inlier threshold in pixels (the Oliensis epipolar error converted to pixels), or auto: 3 times the "
                   "noise scale estimated from the matches of every pair (printed)")
        ->capture_default_str();
    app.add_option("--max-features", opt.maxFeatures,
                   "Keep the N strongest SIFT keypoints per image (0 keeps all; fewer is faster)")
        ->capture_default_str();
    app.add_flag("--root-sift,!--no-root-sift", opt.rootSift,
                 "RootSIFT descriptors (L1-normalised, square-rooted SIFT; default: on)");
    app.add_flag("--rim-views,!--no-rim-views", opt.rimViews,
                 "Detect and describe the keypoints beyond 55 degrees off the axis on perspective views of the images "
                 "(the fisheye rim's stretch undone; slower; default: off)");
    app.add_flag("--guided-matching,!--no-guided-matching", opt.guidedMatching,
                 "Per pair, estimate a first lens and essential matrix from the matches, then match again along its "
                 "epipolar curves (ratio test among the candidates within 3 noise scales) and estimate from those "
                 "(default: on)");
    app.add_option("--max-gap", opt.maxGap,
                   "Also match images up to N apart in the sequence (pairs (i, i+1), ..., (i, i+N)): more pairs "
                   "for the lens median and more observations for the bundle adjustment, at the cost of matching "
                   "time (N - 1 more pairs per frame). 1: consecutive images only. With keyframes the default is 3")
        ->check(cvomni::tools::integerIn(1, 1000000))
        ->capture_default_str();
    app.add_option("--center", opt.center,
                   "View-field centre X Y in pixels ((u, v) = (column, row), origin at the top-left corner of the "
                   "top-left pixel); with --radius it replaces the detection of the view field")
        ->expected(2);
    app.add_option("--radius", opt.radius, "View-field radius in pixels; with --center");
    app.add_option("--mask", opt.mask,
                   "Image of the usable pixels (non-zero = usable), the size of the images: masked-out pixels (the "
                   "camera body, a tripod, a date stamp) are used neither for the view field nor for features. "
                   "Default: mask.png in the --images folder, if there is one");
    app.add_option("--export", opt.exports,
                   "Also write the camera as FORMAT's file at PATH, after calib.json (repeatable): FORMAT one of "
                   "cvomni, basalt, kalibr, ocamcalib, opencv-omnidir, opencv-fisheye, colmap, woodscape; the lens is "
                   "refitted to the format's model and the fit error is printed (see omni_convert)")
        ->type_name("FORMAT:PATH");
    app.add_flag("--quiet", opt.quiet, "No progress (warnings and errors are still printed on stderr)");
    app.add_option("--max-image-pixels", opt.maxImagePixels,
                   "An image whose header claims more pixels is refused before it is decoded")
        ->check(cvomni::tools::integerIn(1, 1LL << 40))
        ->capture_default_str();
    // NaN and inf are refused for every floating-point flag (each message names its flag).
    cvomni::tools::requireFiniteFloats(app);

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    opt.maxGapGiven = app.count("--max-gap") > 0;
    try {
        if (thresholdArg == "auto") {
            opt.threshold = cv::omni::THRESHOLD_AUTO;
        } else {
            size_t used = 0;
            try {
                opt.threshold = std::stod(thresholdArg, &used);
            } catch (const std::exception&) {
                used = 0;
            }
            if (used != thresholdArg.size() || !(opt.threshold > 0) || !std::isfinite(opt.threshold))
                throw Failure("--threshold must be a positive number of pixels, or auto to estimate it from the "
                              "matches (got '" + thresholdArg + "')");
        }
        return run(opt);
    } catch (const Failure& e) {
        std::cerr << "omni_calibrate: error: " << e.what() << std::endl;
    } catch (const cv::Exception& e) {
        std::cerr << "omni_calibrate: error: " << e.err << std::endl;
    } catch (const std::exception& e) {
        std::cerr << "omni_calibrate: error: " << e.what() << std::endl;
    }
    return 1;
}
