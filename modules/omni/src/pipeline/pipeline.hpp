// The stages of calibrateImages and calibrateVideo (calibrate.hpp), one file each: the frames (frame_list.cpp,
// frame_source.cpp), the view field and the usable pixels (common_view_field.cpp), the matches of every pair of
// images (pair_matching.cpp) or of keyframes (keyframe_stage.cpp), the calibration (calibrate_matches.cpp), the
// progress (progress.cpp) and calib.json (calibration_json.cpp).
#ifndef OMNI_SRC_PIPELINE_PIPELINE_HPP
#define OMNI_SRC_PIPELINE_PIPELINE_HPP

#include "image_features.hpp"
#include "opencv2/omni/calibrate.hpp"
#include "opencv2/omni/features.hpp"
#include "opencv2/omni/view_field.hpp"

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace cv {
namespace omni {
namespace pipeline {

/** printf of one number, for messages. */
std::string fmt(const char* format, double x);

/** Throws the cv::Exception of a user-facing failure: `message` says what was wrong and where. */
[[noreturn]] void fail(const std::string& message);

/** The progress callback, and the warnings kept for the result. */
class Reporter {
public:
    Reporter(const CalibrateProgressCallback& callback, std::vector<std::string>& warnings)
        : callback_(callback), warnings_(warnings)
    {
    }
    void stage(const std::string& message);
    /** Item k (1-based) of n; `line`: worth a line of a log of its own. */
    void item(int k, int n, const std::string& message, bool line = true);
    /** Starts the clock of tick(). */
    void startClock() { start_ = std::chrono::steady_clock::now(); }
    /** Item k of about n (n <= 0: unknown) of a long pass, with the time since startClock(). */
    void tick(int k, int n, const std::string& message, bool force = false);
    void warn(const std::string& message);

private:
    void send(const CalibrateProgress& p) const;
    const CalibrateProgressCallback& callback_;
    std::vector<std::string>& warnings_;
    std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

/** One frame of the input. Its pixels are not kept: an image is decoded when a stage needs it and released after,
so that memory does not grow with the length of the sequence (only the per-frame view field and features do). */
struct Frame {
    std::string path;
    std::string label;  // the name in messages and in calib.json when not the file's (a video's frame)
    int index = 0;      // the frame's number in the input (the image's in the sorted folder, the video's frame)
    std::string name() const;
};

//! The mask of usable pixels that an images folder may hold (used when no mask is given).
extern const char* const kMaskName;

/** The entries of the folder `folder` that are not hidden (no leading '.'), in name order; fails when it does not
exist ("the WHAT folder '...' does not exist"), is not a folder ("FLAG '...' is not a folder") or cannot be listed. */
std::vector<std::filesystem::directory_entry> folderEntries(const std::string& folder, const std::string& what,
                                                            const std::string& flag);

/** The image files of a folder, sorted by name (frame_list.cpp): at least two. */
std::vector<Frame> listImages(const std::string& folder, Reporter& reporter);
/** The image files of a folder, sorted by name, at least one (`flag` names the folder's option in messages, `shown`
prefixes the names of the files skipped). */
std::vector<std::string> listImageFiles(const std::string& folder, const std::string& flag, const std::string& shown,
                                        Reporter& reporter);
/** The frames of a list of image files, in its order. */
std::vector<Frame> imageFrames(const std::vector<std::string>& files);
/** The decoded image of frame k; `size`: empty for the first image read (set from it), else every image's. */
Mat readImage(const std::vector<Frame>& frames, size_t k, Size& size, uint64_t maxPixels);
/** The mask of usable pixels (non-zero = usable): params.mask, params.maskFile, else mask.png in `folder` (when
not empty); empty when there is none. */
Mat readMask(const CalibrateImagesParams& params, const std::string& folder, Reporter& reporter);

/** The frames of a video file or of a list of images, decoded one at a time, from the start again by rewind(). */
class FrameSource {
public:
    virtual ~FrameSource() = default;
    /** The next frame, checked (decodes, the size of the first); false at the end. `image` is decoded into in
    place when it has the frames' size and type: a caller that keeps a frame keeps a copy. */
    virtual bool next(Mat& image) = 0;
    /** Steps over the next frame without converting it to an image (a video's frame is still decoded, the
    sequence needing it); false at the end. */
    virtual bool skip() = 0;
    virtual void rewind() = 0;
    /** The number of frames, when known before the end (a video's header may not say: 0). */
    virtual int countHint() const = 0;
    /** The name of frame k in messages and in calib.json. */
    virtual std::string name(int k) const = 0;
    /** The file of frame k (the video itself for a video). */
    virtual std::string path(int k) const = 0;
    virtual std::string what() const = 0;  // "video 'x.avi'" / "image folder 'dir'"
};
std::unique_ptr<FrameSource> folderSource(std::vector<Frame> frames, const std::string& folder, uint64_t maxPixels);
std::unique_ptr<FrameSource> videoSource(const std::string& file, uint64_t maxPixels, Reporter& reporter);

/** The view field and the usable pixels of a sequence (common_view_field.cpp). */
struct SequenceViewField {
    ViewField viewField;
    Mat mask;    // the user's mask (empty: none)
    Mat usable;  // the pixels features may use: the mask less the static pixels of the sequence
    Size size;   // of the images
};
/** Every image read once: checked (decodes, one size, the mask's size), the view field given or detected. */
SequenceViewField imagesViewField(const std::vector<Frame>& frames, const Mat& mask,
                                  const CalibrateImagesParams& params, Reporter& reporter);
/** The view field of the lens from those of some frames (`ok`: found): the median, frames that disagree reported
and left out; the frames together (seq) when fewer than half give one. */
ViewField commonViewField(const std::vector<std::string>& names, const std::vector<ViewField>& fields,
                          const std::vector<char>& ok, const ViewFieldSequence& seq, const Mat& mask,
                          Reporter& reporter);
/** params' center and radius, checked against the image size (`what`: "images" or "frames"), and reported. */
ViewField givenViewField(const CalibrateImagesParams& params, Size size, const std::string& what, Reporter& reporter);
/** Throws when the view field and params.fov do not make a valid lens. */
void checkLens(const ViewField& vf, double fov);
/** The user's mask less the static pixels of the sequence (the camera body). */
Mat usablePixels(const Mat& mask, const ViewFieldSequence& seq, Reporter& reporter);

/** Correspondences of the pairs of frames kept (at least kMinMatches each). */
struct Matches {
    std::vector<Mat> points1, points2;  // N_k x 2 CV_64F
    std::vector<Vec2i> frames;          // (i, j) of every kept pair
    std::vector<std::string> frameErrors;  // why frame k has no features (empty when it has)
    int numPairsMatched = 0;
};
//! The 15-point model needs at least 15 correspondences.
constexpr int kMinMatches = 15;

/** The feature options of every frame: the view field, the usable pixels and the matching options. */
MatchFeaturesParams featureParams(const ViewField& vf, const Mat& usable, const CalibrateImagesParams& params);
/** The features of every frame inside the view field and usable pixels of mp, each image decoded once more and
released; `errors[k]` is why frame k has none (empty when it has) (pair_matching.cpp). */
std::vector<ImageFeatures> detectFeatures(const std::vector<Frame>& frames, const MatchFeaturesParams& mp, Size size,
                                          uint64_t maxPixels, std::vector<std::string>& errors, Reporter& reporter);
/** Guided matching of one pair of images of one lens (camera0: its view field and params.fov): a first lens and E from
the matches p1, p2, then the features matched again under that geometry; replaces p1, p2 and count when that gives at
least as many matches as the first estimate's inliers. Returns what happened, for the progress line. */
std::string guidedRematch(const ImageFeatures& f1, const ImageFeatures& f2, const OmniCamera& camera0,
                          const CalibrateImagesParams& params, Mat& p1, Mat& p2, int& count);
/** The features of every image, then every pair up to params.maxGap apart matched (pair_matching.cpp). */
Matches matchPairs(const std::vector<Frame>& frames, const SequenceViewField& svf, const CalibrateImagesParams& params,
                   Reporter& reporter);

/** The keyframe path: the view field, the keyframes and their matches, then calibrateMatches (keyframe_stage.cpp). */
CalibrateImagesResult calibrateKeyframes(FrameSource& source, const Mat& mask, const CalibrateImagesParams& params,
                                         Reporter& reporter);

/** The lens, the motions and the poses from the matches: calibrateSequence, the bundle adjustment, the lens's
uncertainty (calibrate_matches.cpp). Fills everything of the result but frames' path, name and index, which it
takes from `frames`. */
CalibrateImagesResult calibrateMatches(const Matches& m, const ViewField& vf, const CalibrateImagesParams& params,
                                       const std::vector<Frame>& frames, Size size, Reporter& reporter);

} // namespace pipeline
} // namespace omni
} // namespace cv

#endif
