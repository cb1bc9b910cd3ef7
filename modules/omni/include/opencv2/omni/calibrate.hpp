// cvomni: from fisheye images of a rigid scene to a calibrated omnidirectional camera, its motions and its
// trajectory: the whole chain of Micusik and Pajdla (CVPR 2003, section 4 for a pair, section 5 for a sequence).
#ifndef OPENCV_OMNI_CALIBRATE_HPP
#define OPENCV_OMNI_CALIBRATE_HPP

#include "opencv2/omni/camera.hpp"
#include "opencv2/omni/essential.hpp"
#include "opencv2/omni/rig.hpp"
#include "opencv2/omni/sequence.hpp"
#include "opencv2/omni/view_field.hpp"

#include <opencv2/core.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace cv {
namespace omni {

//! @addtogroup omni
//! @{

/** @brief Options of calibrateImages() and calibrateVideo().

Messages (exceptions and warnings) name the options by the flags of the omni_calibrate command, which sets
them: fov is --fov, fovSigma --fov-sigma, center and radius --center and --radius, maskFile --mask, and so on. */
struct CV_EXPORTS CalibrateImagesParams {
    /** Full view angle of the lens at the edge of its view field, degrees, in (0, 360): the paper's prior
    theta_m = fov / 2 (e.g. 183 for a Nikon FC-E8). Required. */
    double fov = 0;
    /** Standard deviation of fov in degrees, the prior of every pair's refinement and of the bundle adjustment.
    0: no prior (the lens from the images only); negative: fov is exact (the division model's one-parameter
    form, lensModel "division" only). */
    double fovSigma = 1.0;
    /** The bundle adjustment's test of the fov prior, in standard deviations (0: the prior is always used). */
    double fovCheck = 3.0;
    /** The lens model of the bundle adjustment: "division", "kb", "ds", "eucm", "mei", "radial_poly", "ocam" or
    "auto". The pairs are always estimated in the division model (the QEP). */
    std::string lensModel = "division";
    /** The paper's sequence approach, SEQUENCE_PER_PAIR (1), SEQUENCE_MEDIAN (2) or SEQUENCE_MEDIAN_RANSAC (3). */
    SequenceApproach approach = SEQUENCE_MEDIAN_RANSAC;
    /** Refine the lens, the poses and the scene points by bundle adjustment (at least 3 posed frames). */
    bool bundle = true;
    /** The robust loops of every pair (RobustOptions): the seed of the random samplers (--seed: the same seed gives
    the same result), the inlier threshold in pixels in (0, 1000] or THRESHOLD_AUTO (--threshold; estimated from the
    matches of every pair), the confidence and the iteration limit. method must be OMNI_RANSAC. */
    RobustOptions robust;

    /** The view field given instead of detected: radius > 0 (pixels) with its centre (u, v) inside the images.
    radius 0: detected (in every image, their median; the images together when too few show the rim). */
    Point2d center = Point2d(-1, -1);
    double radius = 0;
    /** Usable pixels (CV_8UC1, non-zero = usable, the images' size): left out of the view field and of the
    features (the camera body, a tripod). When empty, maskFile is read; when that is empty too, the file
    mask.png of the images folder, if there is one (calibrateImages of a folder only). */
    Mat mask;
    std::string maskFile;

    /** Keep the N strongest SIFT keypoints per image (0: all). */
    int maxFeatures = 0;
    /** RootSIFT descriptors (false: plain SIFT). */
    bool rootSift = true;
    /** Keypoints beyond 55 degrees off the axis detected on perspective views (MatchFeaturesParams::perspectiveRim). */
    bool rimViews = false;
    /** Per pair, a first estimate from the matches, then the features matched again along its epipolar curves. */
    bool guidedMatching = true;
    /** Match images up to maxGap apart in the sequence, >= 1; 0: 1 for every image, 3 for keyframes. */
    int maxGap = 0;
    /** An image whose header claims more pixels is refused before it is decoded. */
    uint64_t maxImagePixels = uint64_t(1) << 28;

    /** Keyframes (KeyframeSelector) instead of every image: a new one when the tracked points moved this many
    degrees on the sphere, in [0, 90) (0: every frame). Negative: every image (calibrateImages), 10 degrees
    (calibrateVideo). */
    double keyframeStep = -1;
    /** Keyframes: a new one when fewer than this fraction of the tracked points remain, in [0, 1). */
    double keyframeTracks = 0.5;
    /** Keyframes: at most this many (past it every other one is dropped and the step doubled); 0: no limit. */
    int maxKeyframes = 100;
    /** Keyframes: also match each keyframe with up to N earlier ones beyond maxGap of a similar bag of words. */
    int loopPairs = 0;

    /** Throws cv::Exception (StsOutOfRange) naming the option out of range. calibrateImages calls it first. */
    void validate() const;
};

/** @brief What a progress callback receives. */
enum CalibrateProgressKind {
    CALIBRATE_STAGE = 0,  //!< a stage begins, or its summary: one line
    CALIBRATE_ITEM = 1,   //!< item `item` (1-based) of `count` of the current stage (count <= 0: not known yet)
    CALIBRATE_WARNING = 2 //!< something the user should know; the calibration goes on
};

/** @brief One progress report of calibrateImages() and calibrateVideo(). */
struct CV_EXPORTS CalibrateProgress {
    int kind = CALIBRATE_STAGE; //!< a CalibrateProgressKind
    std::string message;
    int item = 0, count = 0;
    /** ITEM: worth a line of its own in a log (false: only a progress bar shows it). */
    bool line = true;
    /** ITEM of a long pass over a video's frames: `elapsed` seconds since the pass began give its rate; such
    items come for every frame, and a log may thin them out unless `force`. */
    bool timed = false;
    bool force = false;
    double elapsed = 0;
};

/** @brief The progress callback: called from the calling thread; an exception it throws ends the calibration. */
typedef std::function<void(const CalibrateProgress&)> CalibrateProgressCallback;

/** @brief One frame of the calibration: an image of the input, or a keyframe. */
struct CV_EXPORTS CalibratedFrame {
    std::string path;  //!< its file (the video itself for a video's frame)
    std::string name;  //!< its name in messages and in calib.json ("000003.png", "walk.mp4#000120")
    int index = 0;     //!< its number in the input: the image's in the (sorted) list, the video's frame
    bool posed = false;
    Matx33d R_cw = Matx33d::eye(); //!< world-to-camera pose, X_cam = R_cw X_world + t_cw (frame 0 is the world)
    Vec3d t_cw = Vec3d(0, 0, 0);
    /** Why the frame has no pose (empty when posed). */
    std::string unposedReason;
};

/** @brief The result of calibrateImages() and calibrateVideo(). */
struct CV_EXPORTS CalibrateImagesResult {
    /** The calibrated lens (with width and height of the images), in params.lensModel unless that is "auto". */
    OmniCamera camera;
    /** The frames calibrated: every image, or the keyframes. Pairs index into this list. */
    std::vector<CalibratedFrame> frames;
    /** The pairs that gave a lens and a motion: i, j index frames; X_j = R X_i + t with |t| = 1 (from the
    adjusted poses after a bundle adjustment), their inliers and motion class. */
    std::vector<SequencePair> pairs;
    /** The view field used (given or detected) and the size of the images. */
    ViewField viewField;
    Size imageSize;
    /** Frames of the input (images, or the video's frames); keyframes: whether they were chosen from them. */
    int numInputFrames = 0;
    bool keyframes = false;
    /** The pairs of frames whose features were matched (those with 15 matches or more were estimated). */
    int numPairsMatched = 0;
    /** The noise of the matches (median over the pairs) and the inlier threshold used, pixels. */
    double noiseSigma = 0, threshold = 0;
    bool bundleAdjusted = false;
    /** Standard deviations (degrees) of the view angle and of theta over the view field: the bundle
    adjustment's, or of the one pair of two images; +inf when the images leave the lens undetermined. */
    bool haveLensStd = false;
    double fovStdDev = 0, rayAngleStdDev = 0;
    /** The warnings, also given to the progress callback. */
    std::vector<std::string> warnings;
};

/** @brief Calibrates an omnidirectional camera from a folder of images of a rigid scene.

The chain: the images (regular files with an image extension, sorted by name; hidden files and mask.png are
not frames, other files are skipped with a warning) are decoded one at a time and checked (one size, within
maxImagePixels) -> the view field (given, or detectViewField in every image and their median, frames that
disagree reported and left out; the images together by ViewFieldSequence when too few show the rim) -> the usable
pixels (the mask less the static pixels of the sequence) -> SIFT (RootSIFT) features inside the view field ->
matches of the images up to maxGap apart, re-matched under a first estimate per pair (guidedMatchFeatures) ->
calibrateSequence (the paper's approach 1, 2 or 3) -> bundleAdjustSequence (>= 3 posed frames), or the
uncertainty of the one pair (omniLensUncertainty). With params.keyframeStep >= 0 the keyframes of the images are
used instead of every image, as calibrateVideo does. Memory does not grow with the pixels: only each frame's
features are kept.

@param folder the folder of the images.
@param params the options; params.fov is required.
@param progress optional progress callback.
@return the camera, the frames with their poses, the pairs, the lens's uncertainty.
@throws cv::Exception with a message that says what was wrong and where: a missing or empty folder, fewer than two
images, an image that cannot be decoded, images of different sizes, a mask of another size, options out of range,
no view field, nothing that matches, or no pair that gives a lens and a motion.
*/
CV_EXPORTS CalibrateImagesResult calibrateImages(const std::string& folder, const CalibrateImagesParams& params,
                                                 const CalibrateProgressCallback& progress = CalibrateProgressCallback());

/** @overload
@param files the image files, in the order of the sequence (at least two).
*/
CV_EXPORTS CalibrateImagesResult calibrateImages(const std::vector<std::string>& files,
                                                 const CalibrateImagesParams& params,
                                                 const CalibrateProgressCallback& progress = CalibrateProgressCallback());

/** @brief Calibrates an omnidirectional camera from a video of a rigid scene, through its keyframes.

The frames are decoded one at a time, twice: the view field (detected in up to about 60 frames spread over the
video, and in those frames together; the frames between them are decoded but not converted), then the keyframes (KeyframeSelector with params.keyframeStep, 10 degrees
when negative) with their SIFT features; keyframes up to maxGap apart (3 when 0) and, with loopPairs, earlier
keyframes of a similar bag of SIFT words are matched; the calibration follows as in calibrateImages(). Only the
keyframes' features are kept. result.frames are the keyframes, their index the frame number in the video.
@throws cv::Exception for a missing, empty or undecodable video, frames of different sizes, one keyframe only, and
the errors of calibrateImages().
*/
CV_EXPORTS CalibrateImagesResult calibrateVideo(const std::string& file, const CalibrateImagesParams& params,
                                                const CalibrateProgressCallback& progress = CalibrateProgressCallback());

/** @brief The calibration as calib.json text: {"camera": {"model", "params", ("a", "b", "scale" for the division
lens), "center", "radius", "fov_deg", "width", "height", ("affine")}, "pairs": [{"i", "j", "R", "t", "inliers"}],
"poses": [{"index", "image", "R_cw", "t_cw"}], ("keyframes": {"frames", "selected"}), ("lens_std": {"fov_deg",
"ray_angle_deg"}, null when undetermined)}. Pair and pose indices are the frames' indices in the input. */
CV_EXPORTS std::string calibrationJson(const CalibrateImagesResult& result);

/** @brief Writes calibrationJson(result) to `path`, completely or not at all (a temporary file renamed into
place). @throws cv::Exception when the file cannot be written. */
CV_EXPORTS void writeCalibration(const CalibrateImagesResult& result, const std::string& path);

// ---------------------------------------------------------------------------------------------------------------
// Rigs: several cameras fixed to each other, a folder of images per camera.

/** @brief Options of calibrateRigImages(). */
struct CV_EXPORTS CalibrateRigImagesParams {
    /** The options shared with calibrateImages(), for every camera: fov (required; every camera's view angle unless
    fovs says otherwise), fovSigma (the prior of the pairs and of the rig's adjustment), fovCheck, lensModel (every
    camera's unless lensModels says otherwise; not "auto" for a linked camera), seed, threshold, the feature options
    (maxFeatures, rootSift, rimViews, guidedMatching), maxImagePixels, and center with radius (when given, the view
    field of every camera). Not used here: approach, bundle, maxGap, the keyframe options, mask and maskFile (each
    camera's mask is its folder's mask.png). */
    CalibrateImagesParams images;
    /** Per camera (in name order), the full view angle in degrees (overrides images.fov); empty: images.fov for all. */
    std::vector<double> fovs;
    /** Per camera, the lens model (overrides images.lensModel where not empty); empty: images.lensModel for all. */
    std::vector<std::string> lensModels;
    /** One lens for every camera (RigCalibrationParams::sharedLens). */
    bool sharedLens = false;
    /** The scale: the distance between cameras 0 and 1, in the caller's unit (> 0). */
    double baseline = 1.0;

    /** Throws cv::Exception (StsOutOfRange) naming the option out of range (by its omni_calibrate flag). */
    void validate() const;
};

/** @brief One pair of views whose features were matched by calibrateRigImages(). */
struct CV_EXPORTS RigImagePair {
    int camera1 = 0, frame1 = 0, camera2 = 0, frame2 = 0; //!< the views (indices of cameras and frames)
    int matches = 0;  //!< the matches found (after guided matching where it ran)
    bool used = false; //!< given to calibrateRig (at least 15 matches)
    int inliers = 0;  //!< the matches both of whose observations are inliers of the final adjustment
    Mat points1, points2; //!< the matches given to calibrateRig (N x 2 CV_64F pixels; empty when not used)
};

/** @brief The result of calibrateRigImages(). */
struct CV_EXPORTS CalibrateRigImagesResult {
    /** The calibration: the cameras (names, lenses with their view fields and image sizes, R_cr, t_cr, the
    uncertainties) and the rig's pose at every frame (frames in the order of frameNames). */
    RigCalibration rig;
    std::vector<std::string> frameNames;  //!< the frames (instants): the images' names without extension, sorted
    /** Per camera, per frame: the image file (empty where the camera has no image of that frame). */
    std::vector<std::vector<std::string>> images;
    /** Per camera: its mask.png (CV_8U, 255 usable; empty when the folder has none). */
    std::vector<Mat> masks;
    std::vector<ViewField> viewFields; //!< per camera: the view field used (given or detected)
    std::vector<Size> imageSizes;      //!< per camera: the size of its images
    std::vector<RigImagePair> pairs;   //!< every pair of views matched
    std::vector<std::string> warnings; //!< the warnings, also given to the progress callback
};

/** @brief Self-calibrates a rig of omnidirectional cameras from a folder of images: every camera's lens, its pose in
the rig and the rig's pose at every instant (calibrateRig()).

The folder holds one sub-folder per camera (RIG/<camera>/<frame>.png|jpg|...; the cameras in name order, camera 0 is
the rig frame; the same frame name is the same instant; a camera may miss frames) and optionally
RIG/<camera>/mask.png (non-zero = usable pixels: the rig's own body zero). Per camera, as calibrateImages() does for
one: its images are read once and checked (they decode, one size per camera, the mask's size), the view field given or
detected (the images of the camera jointly), the usable pixels (the mask less the camera's static pixels), SIFT
(RootSIFT) features inside them. Pairs: each camera's consecutive frames (re-matched under a first estimate of the
pair, guidedMatchFeatures, as calibrateImages does: one lens), and every two cameras at each instant they both have
(the features matched without guidance: the first estimate of such a pair would be between two lenses that are not yet
known); the pairs with at least 15 matches go to calibrateRig() with the cameras' view fields and masks, fovSigma as
the field-of-view prior centred on each camera's fov.

@param folder the rig folder.
@param params the options; params.images.fov is required.
@param progress optional progress callback.
@throws cv::Exception with a message that says what was wrong and where: a missing folder, no camera sub-folders, a
camera without images, an image that cannot be decoded, images of different sizes within one camera (naming both
files), a mask of another size, options out of range, no view field, and calibrateRig's errors (a camera with no
usable pair, too few matches).
*/
CV_EXPORTS CalibrateRigImagesResult calibrateRigImages(const std::string& folder, const CalibrateRigImagesParams& params,
                                                       const CalibrateProgressCallback& progress = CalibrateProgressCallback());

/** @brief The rig's calibration as calib.json text: {"rig": [{"name", "camera": {... as calibrationJson()'s
"camera"}, "R_cr", "t_cr", "extrinsic_known", "lens_std": {"fov_deg", "ray_angle_deg"}, "extrinsic_std":
{"rotation_deg", "translation_direction_deg"}, "inliers", "rms_px"}], "frames": [{"name", "index", "posed", "R_rw",
"t_rw", "views": [{"camera", "image"}]}], "pairs": [{"camera_i", "frame_i", "camera_j", "frame_j", "matches",
"inliers"}], "rms_px", "inliers"}; uncertainties null where undetermined or unknown. readCamera(path, index = k) reads
camera k of it. */
CV_EXPORTS std::string rigCalibrationJson(const CalibrateRigImagesResult& result);

/** @brief Writes rigCalibrationJson(result) to `path`, completely or not at all. @throws cv::Exception when the file
cannot be written. */
CV_EXPORTS void writeRigCalibration(const CalibrateRigImagesResult& result, const std::string& path);

//! @}

} // namespace omni
} // namespace cv

#endif
