// omni_calibrate: from a folder of fisheye images (or a video) of a rigid scene to a calibrated omnidirectional
// camera, the pairwise motions and the trajectory (Micusik and Pajdla, CVPR 2003), written as calib.json:
//
//   {"camera": {"a", "b", "scale", "center", "radius", "fov_deg"},
//    "pairs":  [{"i", "j", "R", "t", "inliers"}],            X_j = R X_i + t, |t| = 1
//    "poses":  [{"index", "image", "R_cw", "t_cw"}],         X_cam = R_cw X_world + t_cw
//    "lens_std": {"fov_deg", "ray_angle_deg"}}               standard deviations (deg): bundle adjusted or one pair
//
// The chain itself is the library's (cv::omni::calibrateImages and calibrateVideo, opencv2/omni/calibrate.hpp);
// this program parses the command line, prints the progress, and writes the outputs: calib.json, the undistorted
// views (--undistort) and the other tools' files (--export).
//
// Nothing is written unless the whole chain succeeds; every output file is written to a temporary name in its
// folder and renamed into place, so a reader never sees half a file.
#include "cli_parse.hpp"
#include "folder_lock.hpp"
#include "image_limits.hpp"
#include "interrupt_cleanup.hpp"
#include "safe_output.hpp"
#include "opencv2/omni.hpp"

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <malloc.h>
#include <signal.h>
#include <unistd.h>

namespace fs = std::filesystem;
using cv::omni::CalibratedFrame;
using cv::omni::CalibrateImagesResult;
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
    std::string rig;                   // --rig DIR (instead of --images): RIG/<camera>/<frame>.png
    bool sharedLens = false;           // --shared-lens
    double baseline = 1.0;             // --baseline M
    std::string panorama;              // --panorama DIR
    std::string lensModels;            // --lens-models M0,M1,... (one per camera of --rig)
};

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

    /** A report of the library (cv::omni::CalibrateProgress). */
    void report(const cv::omni::CalibrateProgress& p)
    {
        switch (p.kind) {
        case cv::omni::CALIBRATE_WARNING: warn(p.message); break;
        case cv::omni::CALIBRATE_ITEM:
            if (p.timed)
                tick(p.item, p.count, p.message, p.elapsed, p.force);
            else
                item(p.item, p.count, p.message, p.line);
            break;
        default: stage(p.message);
        }
    }

    /** Item k (1-based) of about n (n <= 0: unknown) with the rate and the time left after `secs` seconds of the
    pass. On a terminal a bar; otherwise a line at most once a second, and at the last item (k == n) or when
    `force`. */
    void tick(int k, int n, const std::string& msg, double secs, bool force)
    {
        if (quiet_)
            return;
        const auto now = std::chrono::steady_clock::now();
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
    std::chrono::steady_clock::time_point lastLine_;
};

std::string fmt(const char* f, double x)
{
    char buf[64];
    std::snprintf(buf, sizeof buf, f, x);
    return buf;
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

/** An output folder (`flag`: --undistort, --panorama) must be a writable folder, or not exist yet inside a writable
one. */
void checkWritableFolder(const std::string& folder, const std::string& flag = "--undistort")
{
    if (folder.empty())
        throw Failure(flag + " must name a folder (got an empty name)");
    const fs::path p = fs::absolute(fs::path(folder));
    std::error_code ec;
    if (fs::exists(p, ec)) {
        if (!fs::is_directory(p, ec))
            throw Failure(flag + " '" + folder + "' exists and is not a folder");
        if (access(p.c_str(), W_OK | X_OK) != 0)
            throw Failure(flag + " folder '" + folder + "' is not writable (" + std::strerror(errno) + ")");
        return;
    }
    fs::path parent = p.parent_path();
    while (!parent.empty() && !fs::exists(parent, ec))
        parent = parent.parent_path();
    if (parent.empty() || !fs::is_directory(parent, ec) || access(parent.c_str(), W_OK | X_OK) != 0)
        throw Failure("cannot create the " + flag + " folder '" + folder + "': '" + parent.string() +
                      "' is not a writable folder");
}

/** The decoded image of a file, for the undistorted views and the panoramas (the library checked it when it
calibrated). */
cv::Mat readImage(const std::string& path, uint64_t maxPixels)
{
    try {
        return cvomni::tools::decodeImageFile(path, maxPixels, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
    } catch (const cv::Exception& e) {
        throw Failure(e.err);
    }
}

/** The lens in words: "a A, b B" for the paper's models, "MODEL P1, P2, ..." (its parameters) for the others. */
std::string lensText(const OmniCamera& c)
{
    if (c.model == "division" || c.model == "equidistant")
        return "a " + fmt("%.6f", c.a) + "  b " + fmt("%.6f", c.b);
    std::string s = c.model;
    for (size_t k = 0; k < c.params.size(); ++k)
        s += (k ? ", " : " ") + fmt("%.6g", c.params[k]);
    return s;
}

// ---------------------------------------------------------------------------------------------------------------
// Outputs, atomically: a temporary file in the destination folder, then rename().

/** An undistorted image keeps the depth of the input where the format can (PNG: 8/16 bit; EXR: float). */
fs::path undistortedName(const fs::path& dir, const CalibratedFrame& f, int depth, const char* kind)
{
    const std::string ext = depth == CV_32F || depth == CV_64F ? ".exr" : ".png";
    return dir / (fs::path(f.path).stem().string() + "_" + kind + ext);
}

cv::Mat forWriting(const cv::Mat& img)
{
    if (img.depth() == CV_8U || img.depth() == CV_16U || img.depth() == CV_32F)
        return img;
    cv::Mat out;
    img.convertTo(out, img.depth() == CV_64F ? CV_32F : CV_16U);
    return out;
}

/** A perspective view along the optical axis (100 degrees across, the input's short side) and the whole sphere
as an equirectangular panorama (2:1) of every frame, encoded and staged (not yet renamed into place). */
void stageUndistortedViews(const Options& opt, const CalibrateImagesResult& res, const fs::path& udir,
                           std::vector<cvomni::tools::StagedFile>& staged, Progress& progress)
{
    const cv::Size size = res.imageSize;
    const int s = std::min(size.width, size.height);
    const cv::Size perspSize(s, s), equiSize(2 * s, s);
    progress.stage("writing a perspective (100 deg, " + std::to_string(s) + "x" + std::to_string(s) +
                   ") and an equirectangular (" + std::to_string(2 * s) + "x" + std::to_string(s) +
                   ") view of every image to " + opt.undistort);
    cv::Mat px, py, ex, ey;
    cv::omni::initUndistortMap(res.camera, cv::omni::UNDISTORT_PERSPECTIVE, perspSize, px, py, cv::noArray(), 100.0);
    cv::omni::initUndistortMap(res.camera, cv::omni::UNDISTORT_EQUIRECTANGULAR, equiSize, ex, ey);
    const std::pair<const char*, std::pair<cv::Mat*, cv::Mat*>> views[] = {{"perspective", {&px, &py}},
                                                                           {"equirect", {&ex, &ey}}};
    for (size_t k = 0; k < res.frames.size(); ++k) {
        const cv::Mat image = readImage(res.frames[k].path, opt.maxImagePixels);  // one image in memory at a time
        for (const auto& v : views) {
            cv::Mat out;
            cv::remap(image, out, *v.second.first, *v.second.second, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
            const fs::path target = undistortedName(udir, res.frames[k], image.depth(), v.first);
            std::vector<unsigned char> bytes;
            try {
                if (!cv::imencode(target.extension().string(), forWriting(out), bytes))
                    throw Failure("cannot write '" + target.string() + "': the encoder failed");
                staged.emplace_back(target.string(), bytes.data(), bytes.size());
            } catch (const cv::Exception& e) {
                throw Failure(e.err.rfind("cannot write", 0) == 0 ? e.err
                                                                   : "cannot write '" + target.string() + "': " + e.err);
            }
        }
        progress.item(static_cast<int>(k + 1), static_cast<int>(res.frames.size()), res.frames[k].name, false);
    }
}

/** An output folder (--undistort, --panorama) while it is written: created when missing (and then removed again on a
signal or a failure while it is still empty), and locked (folder_lock.hpp). */
struct OutputFolder {
    fs::path dir;
    bool created = false;
    std::unique_ptr<cvomni::interrupt::TempGuard> guard;
    std::unique_ptr<cvomni::tools::FolderLock> lock;

    void open(const std::string& folder, const char* flag)
    {
        dir = fs::path(folder);
        std::error_code ec;
        if (!fs::exists(dir, ec)) {
            {
                const cvomni::interrupt::Deferral section;  // no signal between the creation and the registration
                fs::create_directories(dir, ec);
                if (!ec)
                    guard = std::make_unique<cvomni::interrupt::TempGuard>(dir.string(), true);
            }
            if (ec)
                throw Failure(std::string("cannot create the ") + flag + " folder '" + folder + "': " + ec.message());
            created = true;
        }
        try {
            lock = std::make_unique<cvomni::tools::FolderLock>(dir.string(), "omni_calibrate");
        } catch (const cv::Exception& e) {
            throw Failure(e.err);
        }
    }
    /** After a failure: unlocked, and removed if this run created it and it is still empty. */
    void abandon()
    {
        lock.reset();
        std::error_code ec;
        if (created)
            fs::remove(dir, ec);  // only succeeds when it is still empty
    }
};

/** Stages calib.json (`json` at opt.out) after the staged outputs and commits them all, calib.json last: it is there
only when everything is. */
void commitWithCalibration(const Options& opt, const std::string& json, std::vector<cvomni::tools::StagedFile>& staged)
{
    const fs::path out = fs::absolute(fs::path(opt.out));
    const std::string outName = out.filename().string();
    cvomni::tools::removeDeadTemporaries(out.parent_path().string(), [&](const std::string& t) { return t == outName; });
    try {
        staged.emplace_back(out.string(), json.data(), json.size());
        for (cvomni::tools::StagedFile& f : staged)
            f.commit();
    } catch (const cv::Exception& e) {
        throw Failure(e.err);
    }
}

/** Encodes and stages every output (safe_output.hpp: a temporary beside its target), then renames them all,
calib.json last; on any failure the temporaries are removed and nothing is left behind. The --undistort folder is
locked while it is written (folder_lock.hpp). */
void writeOutputs(const Options& opt, const CalibrateImagesResult& res, Progress& progress)
{
    std::vector<cvomni::tools::StagedFile> staged;  // removed by their destructors unless committed
    OutputFolder folder;
    auto isUndistortedName = [&](const std::string& target) {
        for (const CalibratedFrame& f : res.frames)
            for (const char* kind : {"perspective", "equirect"})
                for (int depth : {CV_8U, CV_32F})
                    if (undistortedName(folder.dir, f, depth, kind).filename().string() == target)
                        return true;
        return false;
    };
    try {
        if (!opt.undistort.empty()) {
            folder.open(opt.undistort, "--undistort");
            cvomni::tools::removeDeadTemporaries(folder.dir.string(), isUndistortedName);
            stageUndistortedViews(opt, res, folder.dir, staged, progress);
        }
        commitWithCalibration(opt, cv::omni::calibrationJson(res), staged);
    } catch (...) {
        staged.clear();
        folder.abandon();
        throw;
    }
    folder.lock.reset();
    progress.stage("wrote " + opt.out);
}

// ---------------------------------------------------------------------------------------------------------------
// Rigs (--rig): calibrateRigImages, then the rig's calib.json and the panoramas (--panorama).

/** The frames whose panorama is written: those at least two cameras of known pose saw, and at least half of them. */
std::vector<int> panoramaFrames(const cv::omni::CalibrateRigImagesResult& res)
{
    int known = 0;
    for (const cv::omni::RigCameraCalibration& c : res.rig.cameras)
        known += c.extrinsicKnown;
    std::vector<int> frames;
    for (size_t f = 0; f < res.frameNames.size(); ++f) {
        int seen = 0;
        for (size_t c = 0; c < res.images.size(); ++c)
            seen += res.rig.cameras[c].extrinsicKnown && !res.images[c][f].empty();
        if (seen >= 2 && 2 * seen >= known)
            frames.push_back(static_cast<int>(f));
    }
    return frames;
}

/** The panorama of frame f (stitchPanorama with the estimated lenses and rotations, the masks applied; a camera
without an image of f, or of unknown pose, takes no part), encoded as PNG. */
std::vector<unsigned char> encodePanorama(const Options& opt, const cv::omni::CalibrateRigImagesResult& res, int f,
                                          const std::string& target)
{
    std::vector<cv::Mat> images, masks;
    std::vector<OmniCamera> cameras;
    std::vector<cv::Matx33d> R;
    int h = 0, type = -1;
    for (size_t c = 0; c < res.images.size(); ++c) {
        const cv::Size size = res.imageSizes[c];
        const bool take = res.rig.cameras[c].extrinsicKnown && !res.images[c][f].empty();
        cv::Mat img = take ? readImage(res.images[c][f], opt.maxImagePixels) : cv::Mat();
        if (!img.empty() && img.channels() == 1)
            cv::cvtColor(img, img, cv::COLOR_GRAY2BGR); // a grey camera beside colour ones
        if (!img.empty() && img.channels() == 4)
            cv::cvtColor(img, img, cv::COLOR_BGRA2BGR);
        if (!img.empty() && type < 0)
            type = img.type();
        if (!img.empty() && img.type() != type)
            throw Failure("--panorama: the images of frame '" + res.frameNames[f] + "' differ in depth ('" +
                          res.images[c][f] + "'); a panorama needs one pixel type");
        images.push_back(img);
        masks.push_back(!take ? cv::Mat::zeros(size, CV_8U)
                              : res.masks[c].empty() ? cv::Mat(size, CV_8U, cv::Scalar(255)) : res.masks[c]);
        cameras.push_back(res.rig.cameras[c].camera);
        R.push_back(res.rig.cameras[c].extrinsicKnown ? res.rig.cameras[c].R_cr : cv::Matx33d::eye());
        h = std::max(h, size.height);
    }
    for (size_t c = 0; c < images.size(); ++c)
        if (images[c].empty())
            images[c] = cv::Mat::zeros(res.imageSizes[c], type);
    cv::Mat pano;
    std::vector<unsigned char> bytes;
    try {
        cv::omni::stitchPanorama(images, cameras, R, cv::Size(2 * h, h), pano, masks);
        if (!cv::imencode(".png", forWriting(pano), bytes))
            throw Failure("cannot write '" + target + "': the encoder failed");
    } catch (const cv::Exception& e) {
        throw Failure("--panorama: frame '" + res.frameNames[f] + "': " + e.err);
    }
    return bytes;
}

/** The panoramas (staged) and the rig's calib.json, committed together, calib.json last; nothing is left behind on a
failure. The --panorama folder is locked while it is written. */
void writeRigOutputs(const Options& opt, const cv::omni::CalibrateRigImagesResult& res, Progress& progress)
{
    std::vector<cvomni::tools::StagedFile> staged;
    OutputFolder folder;
    try {
        if (!opt.panorama.empty()) {
            folder.open(opt.panorama, "--panorama");
            const std::vector<int> frames = panoramaFrames(res);
            cvomni::tools::removeDeadTemporaries(folder.dir.string(), [&](const std::string& t) {
                for (int f : frames)
                    if (t == res.frameNames[f] + ".png")
                        return true;
                return false;
            });
            progress.stage("writing the panorama of " + std::to_string(frames.size()) + " frame(s) to " + opt.panorama);
            if (frames.empty())
                progress.warn("--panorama: no frame was seen by two or more cameras of known pose; no panorama");
            for (size_t k = 0; k < frames.size(); ++k) {
                const std::string target = (folder.dir / (res.frameNames[frames[k]] + ".png")).string();
                const std::vector<unsigned char> bytes = encodePanorama(opt, res, frames[k], target);
                try {
                    staged.emplace_back(target, bytes.data(), bytes.size());
                } catch (const cv::Exception& e) {
                    throw Failure(e.err.rfind("cannot write", 0) == 0 ? e.err : "cannot write '" + target + "': " + e.err);
                }
                progress.item(static_cast<int>(k + 1), static_cast<int>(frames.size()), res.frameNames[frames[k]],
                              false);
            }
        }
        commitWithCalibration(opt, cv::omni::rigCalibrationJson(res), staged);
    } catch (...) {
        staged.clear();
        folder.abandon();
        throw;
    }
    folder.lock.reset();
    progress.stage("wrote " + opt.out);
}

/** The rig's summary on stdout: per camera its lens, its view angle and its pose in the rig. */
void printRig(const cv::omni::CalibrateRigImagesResult& res)
{
    for (const cv::omni::RigCameraCalibration& c : res.rig.cameras) {
        std::cout << c.name << ": " << lensText(c.camera) << "  view angle " << fmt("%.3f", c.camera.fov)
                  << " deg  centre (" << fmt("%.2f", c.camera.center.x) << ", " << fmt("%.2f", c.camera.center.y)
                  << ")  radius " << fmt("%.2f", c.camera.radius);
        if (c.extrinsicKnown) {
            cv::Vec3d rvec;
            cv::Rodrigues(cv::Mat(c.R_cr), rvec);
            std::cout << "  rotation " << fmt("%.3f", cv::norm(rvec) * 180 / CV_PI) << " deg  t_cr (" << fmt("%.4f", c.t_cr[0])
                      << ", " << fmt("%.4f", c.t_cr[1]) << ", " << fmt("%.4f", c.t_cr[2]) << ")";
        } else {
            std::cout << "  pose in the rig unknown (no overlap)";
        }
        std::cout << "\n";
    }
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
void writeExports(const Options& opt, const OmniCamera& camera, Progress& progress)
{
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

/** The file of one camera of a rig for a format that holds one camera: PATH with "_<camera>" before its extension
(calib_results.txt -> calib_results_cam0.txt). */
std::string cameraExportPath(const std::string& path, const std::string& camera)
{
    const fs::path p(path);
    return (p.parent_path() / (p.stem().string() + "_" + camera + p.extension().string())).string();
}

/** The calibrated rig written in the other tools' formats (after calib.json): the rig formats (cvomni, basalt,
kalibr) as one file with every camera and its pose in the rig; the others as one file per camera
(cameraExportPath), which holds its lens and not its pose. */
void writeRigExports(const Options& opt, const cv::omni::RigCalibration& rig, Progress& progress)
{
    const std::vector<std::string> rigFormats = cv::omni::rigFileFormats();
    for (const std::string& e : opt.exports) {
        const auto target = exportTarget(e);
        try {
            if (std::find(rigFormats.begin(), rigFormats.end(), target.first) != rigFormats.end()) {
                const std::vector<cv::omni::CameraExport> r = cv::omni::writeRig(rig.cameras, target.second,
                                                                                  target.first);
                progress.stage("exported " + target.second + " (" + target.first + ", " + std::to_string(r.size()) +
                               " cameras with their poses in the rig)");
                for (size_t c = 0; c < r.size(); ++c)
                    progress.stage("  " + rig.cameras[c].name + ": model " + r[c].model + ", max angular error " +
                                   fmt("%.4f", r[c].maxAngularErrorDeg) + " deg, rays held up to " +
                                   fmt("%.2f", r[c].heldAngleDeg) + " deg");
                continue;
            }
            for (const cv::omni::RigCameraCalibration& c : rig.cameras) {
                const std::string path = cameraExportPath(target.second, c.name);
                cv::omni::CameraExport r;
                cv::omni::writeCamera(c.camera, path, target.first, std::string(), &r);
                progress.stage("exported " + path + " (" + r.format + ", model " + r.model + "): max angular error " +
                               fmt("%.4f", r.maxAngularErrorDeg) + " deg, rays held up to " +
                               fmt("%.2f", r.heldAngleDeg) + " deg");
            }
            progress.stage("  (" + target.first + " holds one camera: one file per camera, its lens only; the poses "
                           "in the rig are in " + opt.out + ")");
        } catch (const cv::Exception& ex) {
            throw Failure("--export " + e + ": " + ex.err + " (" + opt.out + " is written)");
        }
    }
}

/** The options of the rig calibration from the command line's. */
cv::omni::CalibrateRigImagesParams rigParams(const Options& opt, const cv::omni::CalibrateImagesParams& images)
{
    cv::omni::CalibrateRigImagesParams p;
    p.images = images;
    p.sharedLens = opt.sharedLens;
    p.baseline = opt.baseline;
    if (!opt.lensModels.empty()) {
        std::string item;
        for (size_t k = 0; k <= opt.lensModels.size(); ++k) {
            if (k == opt.lensModels.size() || opt.lensModels[k] == ',') {
                if (item.empty())
                    throw Failure("--lens-models '" + opt.lensModels + "' must be a comma-separated list of lens "
                                  "models, one per camera (an empty entry)");
                p.lensModels.push_back(item);
                item.clear();
            } else {
                item += opt.lensModels[k];
            }
        }
    }
    return p;
}

/** The checks of --rig's options against the others. */
void checkRigOptions(const Options& opt, const cv::omni::CalibrateRigImagesParams& params)
{
    if (!opt.undistort.empty())
        throw Failure("--undistort is for --images; with --rig, --panorama DIR writes the panorama of every frame");
    if (!opt.mask.empty())
        throw Failure("--mask is for --images: a rig's masks are the mask.png of each camera's folder");
    if (opt.keyframeStep != -1)
        throw Failure("--keyframe-step is for --images and --video; with --rig every frame is used");
    if (opt.center.size() == 2 && !(opt.radius > 0))
        throw Failure("--center needs --radius R (the view-field radius in pixels, > 0)");
    if (opt.radius > 0 && opt.center.size() != 2)
        throw Failure("--radius needs --center X Y");
    try {
        params.validate();
    } catch (const cv::Exception& e) {
        throw Failure(e.err);
    }
    checkWritableFileDestination(opt.out, "the output");
    for (const std::string& e : opt.exports)
        checkWritableFileDestination(exportTarget(e).second, "--export");
    if (!opt.panorama.empty()) {
        checkWritableFolder(opt.panorama, "--panorama");
        std::error_code ec;
        const fs::path p = fs::weakly_canonical(fs::absolute(opt.panorama), ec);
        const fs::path r = fs::weakly_canonical(fs::absolute(opt.rig), ec);
        if (std::mismatch(r.begin(), r.end(), p.begin(), p.end()).first == r.end())
            throw Failure("--panorama '" + opt.panorama + "' is inside the --rig folder: the panoramas would be read "
                          "as a camera by the next run; give another folder");
    }
}

int runRig(const Options& opt, const cv::omni::CalibrateImagesParams& images)
{
    Progress progress(opt.quiet);
    const cv::omni::CalibrateRigImagesParams params = rigParams(opt, images);
    checkRigOptions(opt, params);
    const auto report = [&progress](const cv::omni::CalibrateProgress& p) { progress.report(p); };
    const cv::omni::CalibrateRigImagesResult res = cv::omni::calibrateRigImages(opt.rig, params, report);
    writeRigOutputs(opt, res, progress);
    writeRigExports(opt, res.rig, progress);
    if (!opt.quiet)
        printRig(res);
    return 0;
}

/** The options of the library from the command line's. */
cv::omni::CalibrateImagesParams calibrationParams(const Options& opt)
{
    cv::omni::CalibrateImagesParams p;
    p.fov = opt.fov;
    p.fovSigma = opt.fovSigma;
    p.fovCheck = opt.fovCheck;
    p.lensModel = opt.lensModel;
    p.approach = static_cast<cv::omni::SequenceApproach>(opt.approach);
    p.bundle = opt.bundle;
    p.robust.seed = opt.seed;
    p.robust.threshold = opt.threshold;
    if (opt.center.size() == 2 && opt.radius > 0) {
        p.center = cv::Point2d(opt.center[0], opt.center[1]);
        p.radius = opt.radius;
    }
    p.maskFile = opt.mask;
    p.maxFeatures = opt.maxFeatures;
    p.rootSift = opt.rootSift;
    p.rimViews = opt.rimViews;
    p.guidedMatching = opt.guidedMatching;
    p.maxGap = opt.maxGapGiven ? opt.maxGap : 0;
    p.maxImagePixels = opt.maxImagePixels;
    p.keyframeStep = opt.keyframeStep;
    p.keyframeTracks = opt.keyframeTracks;
    p.maxKeyframes = opt.maxKeyframes;
    p.loopPairs = opt.loopPairs;
    return p;
}

/** The command line's own checks, and the destinations, before any long work. */
void checkOptions(const Options& opt, const cv::omni::CalibrateImagesParams& params)
{
    try {
        params.validate();
    } catch (const cv::Exception& e) {
        throw Failure(e.err);
    }
    if (opt.center.size() == 2 && !(opt.radius > 0))
        throw Failure("--center needs --radius R (the view-field radius in pixels, > 0)");
    if (opt.radius > 0 && opt.center.size() != 2)
        throw Failure("--radius needs --center X Y");
    if (opt.images.empty() == opt.video.empty())
        throw Failure(opt.images.empty() ? "give the frames: --images DIR, --video FILE or --rig DIR"
                                         : "--images and --video exclude each other: give one");
    if (!opt.panorama.empty() || opt.sharedLens || !opt.lensModels.empty())
        throw Failure(std::string(!opt.panorama.empty() ? "--panorama" : opt.sharedLens ? "--shared-lens" : "--lens-models") +
                      " is for --rig (a rig's cameras)");
    if (opt.keyframeStep != -1 && !(opt.keyframeStep >= 0 && opt.keyframeStep < 90))
        throw Failure("--keyframe-step must be in [0, 90) degrees (0: every frame) (got " + fmt("%g", opt.keyframeStep) +
                      ")");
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
}

int run(const Options& opt)
{
    Progress progress(opt.quiet);
    const cv::omni::CalibrateImagesParams params = calibrationParams(opt);
    if (!opt.rig.empty()) {
        if (!opt.images.empty() || !opt.video.empty())
            throw Failure("--rig excludes --images and --video: give one");
        return runRig(opt, params);
    }
    checkOptions(opt, params);
    const auto report = [&progress](const cv::omni::CalibrateProgress& p) { progress.report(p); };
    const CalibrateImagesResult res = opt.video.empty() ? cv::omni::calibrateImages(opt.images, params, report)
                                                        : cv::omni::calibrateVideo(opt.video, params, report);
    writeOutputs(opt, res, progress);
    writeExports(opt, res.camera, progress);
    if (!opt.quiet) {
        std::cout << lensText(res.camera) << "  view angle " << fmt("%.3f", res.camera.fov) << " deg  centre ("
                  << fmt("%.2f", res.camera.center.x) << ", " << fmt("%.2f", res.camera.center.y) << ")  radius "
                  << fmt("%.2f", res.camera.radius) << "  pairs " << res.pairs.size();
        if (res.keyframes)
            std::cout << "  keyframes " << res.frames.size() << "/" << res.numInputFrames;
        else
            std::cout << "/" << res.frames.size() - 1;
        std::cout << (res.bundleAdjusted ? "  (bundle adjusted)" : "") << "\n";
    }
    return 0;
}

/** The program's description, the head of --help. */
const char* const kDescription =
    "omni_calibrate: self-calibration of an omnidirectional (fisheye, possibly > 180 degree) camera from a folder "
    "of images (--images) or a video (--video) of a rigid scene, after Micusik and Pajdla, CVPR 2003. No "
    "calibration target: the lens model theta = a r / (1 + b r^2) and the camera motion come from feature matches "
    "between consecutive images (sorted by file name), or between keyframes of the video. Writes calib.json: {\"camera\": {a, b, scale, center, radius, fov_deg}, \"pairs\": "
    "[{i, j, R, t, inliers}] (X_j = R X_i + t, |t| = 1), \"poses\": [{index, image, R_cw, t_cw}] (X_cam = R_cw "
    "X_world + t_cw, frame 0 is the world), \"lens_std\": {fov_deg, ray_angle_deg} (after a bundle adjustment, or "
    "of the one pair of two images: the standard deviations of the view angle and of theta over the view field in "
    "degrees, null when the images leave the lens undetermined)}. Nothing is written unless the calibration succeeds. Exit code 0 on "
    "success, 1 on bad input or a failed calibration, > 1 on a bad command line.";

/** The frames: --images, --video or --rig (and the rig's own options), and the keyframes. */
void addFrameOptions(CLI::App& app, Options& opt)
{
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
    app.add_option("--rig", opt.rig,
                   "A rig's folder instead of --images: RIG/<camera>/<frame>.png|jpg, one sub-folder per camera (in "
                   "name order; the first is the rig frame), the same frame name for the images of one instant (a "
                   "camera may miss frames), and optionally RIG/<camera>/mask.png (non-zero = usable: the rig's own "
                   "body zero). Every lens, every camera's pose in the rig and the rig's pose at every frame are "
                   "estimated together from each camera's consecutive frames and every two cameras at each instant. "
                   "calib.json is then {\"rig\": [{name, camera, R_cr, t_cr, extrinsic_known, lens_std, "
                   "extrinsic_std, inliers, rms_px}], \"frames\": [{name, index, posed, R_rw, t_rw, views}], \"pairs\": "
                   "[...]} with X_cam = R_cr X_rig + t_cr and X_rig = R_rw X_world + t_rw");
    app.add_flag("--shared-lens", opt.sharedLens, "--rig: one lens for every camera (the same lens parameters)");
    app.add_option("--baseline", opt.baseline,
                   "--rig: the scale, the distance between cameras 0 and 1 (metres, or any unit: t_cr and t_rw are in it)")
        ->capture_default_str();
    app.add_option("--lens-models", opt.lensModels,
                   "--rig: the lens model of each camera, in name order, comma-separated (e.g. ds,kb), instead of "
                   "--lens-model for all")
        ->type_name("M0,M1,...");
    app.add_option("--panorama", opt.panorama,
                   "--rig: also write the equirectangular 360-degree panorama of every frame seen by two or more "
                   "cameras (and at least half of them) into this folder (created if needed) as <frame>.png, stitched "
                   "with the estimated calibration and blended across the seams, the masks applied (2h x h, h the "
                   "cameras' image height). A wrong calibration shows as a double image at the seams");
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
}

/** The lens: the view angle's prior and the model of the bundle adjustment. */
void addLensOptions(CLI::App& app, Options& opt)
{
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
}

/** The outputs: calib.json and the undistorted views. */
void addOutputOptions(CLI::App& app, Options& opt)
{
    app.add_option("--out", opt.out, "Output calib.json (written atomically: a temporary file, then renamed)")
        ->required();
    app.add_option("--undistort", opt.undistort,
                   "Also write two undistorted views of every image into this folder (created if needed): "
                   "<name>_perspective.png (a pinhole of 100 degrees along the optical axis, the short side of the "
                   "input square) and <name>_equirect.png (the whole sphere, 2:1, optical axis at the centre); EXR "
                   "for float input");
}

/** The estimation: the sequence approach, the bundle adjustment, the robust estimation (thresholdArg: --threshold's
text, parsed by thresholdOf) and the features and their matching. */
void addEstimationOptions(CLI::App& app, Options& opt, std::string& thresholdArg)
{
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
}

/** The view field given instead of detected, and the mask of the usable pixels. */
void addViewFieldOptions(CLI::App& app, Options& opt)
{
    app.add_option("--center", opt.center,
                   "View-field centre X Y in pixels ((u, v) = (column, row), origin at the top-left corner of the "
                   "top-left pixel); with --radius it replaces the detection of the view field")
        ->expected(2);
    app.add_option("--radius", opt.radius, "View-field radius in pixels; with --center");
    app.add_option("--mask", opt.mask,
                   "Image of the usable pixels (non-zero = usable), the size of the images: masked-out pixels (the "
                   "camera body, a tripod, a date stamp) are used neither for the view field nor for features. "
                   "Default: mask.png in the --images folder, if there is one");
}

/** The other tools' files, the progress, and the largest image read. */
void addExportOptions(CLI::App& app, Options& opt)
{
    app.add_option("--export", opt.exports,
                   "Also write the camera as FORMAT's file at PATH, after calib.json (repeatable): FORMAT one of "
                   "cvomni, basalt, kalibr, ocamcalib, opencv-omnidir, opencv-fisheye, colmap, woodscape; the lens is "
                   "refitted to the format's model and the fit error is printed (see omni_convert). With --rig: cvomni, "
                   "basalt (T_imu_cam) and kalibr (T_cn_cnm1) get every camera and its pose in the rig in one file; "
                   "the other formats hold one camera: one file per camera, PATH with _<camera> before its extension "
                   "(calib_results.txt -> calib_results_cam0.txt), its lens only")
        ->type_name("FORMAT:PATH");
    app.add_flag("--quiet", opt.quiet, "No progress (warnings and errors are still printed on stderr)");
    app.add_option("--max-image-pixels", opt.maxImagePixels,
                   "An image whose header claims more pixels is refused before it is decoded")
        ->check(cvomni::tools::integerIn(1, 1LL << 40))
        ->capture_default_str();
}

/** Every option of the command line, in the order of --help; NaN and inf are refused for every floating-point flag
(each message names its flag). */
void addOptions(CLI::App& app, Options& opt, std::string& thresholdArg)
{
    addFrameOptions(app, opt);
    addLensOptions(app, opt);
    addOutputOptions(app, opt);
    addEstimationOptions(app, opt, thresholdArg);
    addViewFieldOptions(app, opt);
    addExportOptions(app, opt);
    cvomni::tools::requireFiniteFloats(app);
}

/** --threshold's value: THRESHOLD_AUTO for auto, otherwise a positive finite number of pixels. */
double thresholdOf(const std::string& thresholdArg)
{
    if (thresholdArg == "auto")
        return cv::omni::THRESHOLD_AUTO;
    double threshold = cv::omni::THRESHOLD_AUTO;
    size_t used = 0;
    try {
        threshold = std::stod(thresholdArg, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (used != thresholdArg.size() || !(threshold > 0) || !std::isfinite(threshold))
        throw Failure("--threshold must be a positive number of pixels, or auto to estimate it from the "
                      "matches (got '" + thresholdArg + "')");
    return threshold;
}

/** The process's settings before any work: OpenEXR, glibc's large buffers, the interruption handlers. */
void prepareProcess()
{
    // OpenCV reads EXR only when asked to (CVE-driven default); the renderer writes EXR, so ask unless the user said
    // otherwise.
    setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);
#ifdef __GLIBC__
    // Flat memory on long sequences: glibc raises its mmap threshold to the largest block freed so far (an image or
    // a SIFT pyramid level, megabytes), after which such buffers come from the heap, where the small features kept
    // per frame pin the freed space, and the peak grows with every frame by more than the features (docs/benchmarks.md,
    // "Choices in the code"). A fixed threshold keeps every large buffer in a mapping of its own, returned when freed.
    mallopt(M_MMAP_THRESHOLD, 1 << 20);
#endif
    // SIGINT/SIGTERM/SIGHUP while the outputs are written: their temporaries are removed and nothing is left
    // behind (calib.json is renamed last, so it exists only when everything else is complete).
    cvomni::interrupt::installHandlers();
}

/** The run of the parsed command line; a failure printed as "omni_calibrate: error: <message>", exit code 1. */
int runReportingFailures(Options& opt, const std::string& thresholdArg)
{
    try {
        opt.threshold = thresholdOf(thresholdArg);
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

} // namespace

int main(int argc, char** argv)
{
    prepareProcess();
    Options opt;
    CLI::App app{kDescription};
    std::string thresholdArg = "auto";
    addOptions(app, opt, thresholdArg);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    opt.maxGapGiven = app.count("--max-gap") > 0;
    return runReportingFailures(opt, thresholdArg);
}
