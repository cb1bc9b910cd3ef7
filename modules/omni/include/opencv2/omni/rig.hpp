// cvomni: self-calibration of a rig, several omnidirectional cameras fixed to each other, from correspondences: each
// lens, the cameras' poses in the rig and the rig's pose at every instant.
#ifndef OPENCV_OMNI_RIG_HPP
#define OPENCV_OMNI_RIG_HPP

#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "opencv2/omni/bundle_adjustment.hpp"
#include "opencv2/omni/camera.hpp"
#include "opencv2/omni/essential.hpp"

namespace cv {
namespace omni {

//! @addtogroup omni
//! @{

/** @brief One camera of a rig, as calibrateRig takes it. */
struct CV_EXPORTS RigCamera {
    std::string name; //!< the camera's name (in the results and the messages)
    /** The camera's view field (center, radius, affine, scale) and its image size (width, height > 0), e.g. from
    detectViewField, and fov, its full view angle in degrees at the radius (the field-of-view prior). Its lens (a, b,
    model) is not read: calibrateRig estimates it. */
    OmniCamera camera;
    /** Optional: height x width CV_8U, non-zero where the pixels see the scene (not the rig's own body); matches
    with a point where it is zero are not used. Empty: every pixel is usable. */
    Mat mask;
};

/** @brief The matches between two views of a rig: view (camera1, frame1) and view (camera2, frame2). A frame is an
instant (the same frame index: the same instant for every camera). Two kinds are used to initialise: within one camera
over time (camera1 == camera2, frame1 != frame2) and between cameras at one instant (camera1 != camera2, frame1 ==
frame2). Pairs of two cameras at two instants enter the bundle adjustment only. */
struct CV_EXPORTS RigPair {
    int camera1 = 0, frame1 = 0; //!< the first view: indices into the cameras, and frames >= 0
    int camera2 = 0, frame2 = 0; //!< the second view
    Mat points1;                 //!< N x 2 pixels in the first view (any layout toPoints2d accepts)
    Mat points2;                 //!< N x 2 pixels in the second view, points2[n] matching points1[n]
    /** Optional: the sizes of the two images (width x height); where given, they must be the camera's image size
    (every image of one camera has one size). Empty: not checked. */
    Size imageSize1, imageSize2;
};

/** @brief Options of calibrateRig. */
struct CV_EXPORTS RigCalibrationParams {
    /** The options of the bundle adjustment: the robust loss, the threshold and its schedule of passes, the
    iterations, refineCenter, the track rules, the threads and the lens model (lensModel: empty or "division" the
    paper's lens; a model name of opencv2/omni/lens.hpp, "auto" included, for every camera; see lensModels). The
    field-of-view prior: fovPriorSigma as there (0 none, > 0 soft, < 0 exact), centred on each camera's own
    RigCamera::camera.fov (adjustment.fovPrior is not read; the prior's test fovPriorCheck applies to a camera
    calibrated alone only: the rig's adjustment keeps the prior). Its track rules (minTrackLength,
    minTriangulationAngle) are those of a camera calibrated alone; the rig's own are minTrackLength and
    minTriangulationAngle below. */
    BundleOptions adjustment;
    /** The track rules of the rig's adjustment (in place of adjustment's): a point of one instant is often seen by two
    cameras only, across a short baseline. >= 2 observations; degrees >= 0. */
    int minTrackLength = 2;
    double minTriangulationAngle = 0.25;
    /** Per camera, the lens model (overrides adjustment.lensModel where not empty); empty: adjustment.lensModel for
    all. "auto" is accepted only for a camera calibrated alone (see calibrateRig). */
    std::vector<std::string> lensModels;
    /** One lens for every camera (the same lens parameters; each camera keeps its own view-field centre with the
    division lens, and for the other models the first camera's principal point is every camera's: they must have one
    image size). */
    bool sharedLens = false;
    double baseline = 1.0; //!< the scale: the distance between cameras 0 and 1 (> 0, in the caller's unit)
    /** The robust loops of the initialisation: findOmniEssential on every pair, then findEssentialWithLens through
    the initial lenses (threshold: THRESHOLD_AUTO, the default, every pair's estimated, then their median; confidence,
    maxIterations; seed + pair index for pair k), and calibrateSequence for a camera calibrated alone. method must be
    OMNI_RANSAC. The adjustment's threshold is adjustment.threshold. */
    RobustOptions robust;
    /** Options of findOmniEssential on every pair: the refinement (RefineOptions) and the stages; its seed is not read
    (robust.seed is). */
    OmniEssentialParams essential;
    int minPairMatches = 15; //!< pairs with fewer usable matches do not initialise (>= 9)
};

/** @brief The calibration of one camera of a rig. */
struct CV_EXPORTS RigCameraCalibration {
    std::string name;
    OmniCamera camera;             //!< the lens, in the camera's model, with its view field
    Matx33d R_cr = Matx33d::eye(); //!< rig to camera: X_cam = R_cr X_rig + t_cr (camera 0: identity)
    Vec3d t_cr = Vec3d(0, 0, 0);   //!< rig to camera translation
    /** False when the camera shares no pair of one instant with the cameras linked to camera 0 (linked by such
    pairs): its lens then comes from its own frames alone (calibrateSequence and bundleAdjustSequence), R_cr, t_cr
    are identity and zero, they are unknown. */
    bool extrinsicKnown = true;
    /** Degrees: the lens's uncertainty as BundleAdjustmentResult gives it (the standard deviation of the view angle
    at the radius, and the largest of the ray angle over the view field); +inf where the data leave the lens
    undetermined, 0 where it is held. */
    double fovStdDev = 0, rayAngleStdDev = 0;
    Mat lensParamCovariance; //!< the covariance of camera.lensParams() (empty when not known)
    /** Degrees: the standard deviation of the extrinsic rotation (the largest over the axes) and of the direction of
    the camera's centre in the rig (-R_cr^T t_cr, as seen from camera 0); 0 for camera 0, +inf when not known. */
    double rotationStdDev = 0, translationDirectionStdDev = 0;
    int numInliers = 0;   //!< this camera's inlier observations at the end
    double finalRms = 0;  //!< their RMS reprojection error, pixels
};

/** @brief The calibration of a rig. */
struct CV_EXPORTS RigCalibration {
    std::vector<RigCameraCalibration> cameras; //!< one per input camera, in the input order
    /** World to rig at every frame: X_rig = R_rw X_world + t_rw. The world is the rig at the first frame of the
    observations; frames of one camera alone are not posed (identity, see framePosed). */
    std::vector<Matx33d> R_rw;
    std::vector<Vec3d> t_rw;
    /** 1 for the frames whose pose is estimated. A frame whose views share no match with other frames of the rig
    (only pairs of its own instant) still calibrates the lenses and extrinsics but its pose relative to the world is
    not determined: 0, and its pose is (I, 0). */
    std::vector<uchar> framePosed;
    /** Per pair, N x 1 CV_8U: 1 where both observations of the match are inliers of the final adjustment (or, for a
    camera calibrated alone, of its sequence adjustment). */
    std::vector<Mat> inliers;
    /** Per pair, N x 1 CV_64F: the larger of the two reprojection errors of the match, pixels; -1 where its point is
    not reconstructed. */
    std::vector<Mat> errors;
    double finalRms = 0;  //!< RMS reprojection error of the final inlier observations of the rig, pixels
    int numInliers = 0;   //!< their number
    int iterations = 0;   //!< solver iterations over all passes
};

/** @brief Self-calibrates a rig of omnidirectional cameras from correspondences: every camera's lens, its pose in the
rig (R_cr, t_cr; camera 0 is the rig frame) and the rig's pose at every instant (R_rw, t_rw), with the rig held rigid:
the pose of camera c at frame f is \f$R_{cw} = R_{cr} R_{rw}\f$, \f$t_{cw} = R_{cr} t_{rw} + t_{cr}\f$.

Initialisation (the paper's method on every pair): findOmniEssential (the division lens and E from the quadratic
eigenvalue problem) on every pair of at least minPairMatches matches, those of two cameras first brought into the first
camera's view field (the second's scaled by the ratio of the radii about the centres). Every camera's lens is the
paper's one-parameter lens (the view field's view angle) with the b, among its own pairs' over time (or, where it has
none, its pairs' with other cameras; all pairs' with sharedLens) and their median, that explains those pairs best (by
their epipolar errors in pixels of the candidate lens; a pair's own lens is far off where its motion leaves the lens
undetermined, as a translation along the axis does). Every pair's motion is then estimated again through those lenses (findEssentialWithLens on its matches, the second view's
carried into the first view's lens, at the pairs' median threshold); the extrinsic rotations are chained over a
spanning tree of the camera pairs (the most matches first) and averaged over all of them, the frames' rotations
likewise over the pairs over time, and the translations solve the linear epipolar constraints of the unit
translations: first the cameras' centres in the rig (scaled to the baseline), then the rig's centre at every frame.

Adjustment: the matches link into tracks of views (buildTracks), triangulated robustly; then one bundle adjustment of
every lens, extrinsic, frame pose and point, minimising the robust sum of squared reprojection errors in the passes of
bundleAdjustOmni (see BundleOptions::threshold). Gauge: camera 0 is the rig frame, the rig at the first posed
frame is the world, and camera 1's distance to camera 0 is baseline (the next camera with a known extrinsic when camera 1
has none). Lens models other than the division lens are reached from the adjusted division lenses (convertCamera, ds
through eucm, as bundleAdjustOmni), each adjusted again with the rest. The uncertainties are the Gauss-Newton
covariances of the last pass, the noise from its residuals, all other parameters marginalised (a soft prior's
information added to its lens).

A rig seen at instants only (no pair over time with a translation): over the short baselines between its cameras the
lenses' scale of theta trades against the parallax, and the adjustment can settle where the cameras' offsets are
mirrored and many observations no longer fit. There the adjustments (in the division lens, then in the other models)
take a soft prior of 1 degree on every view angle about its view field's fov, the result is adjusted again with params'
own prior (none by default), and the one whose squared errors truncated at the threshold are smaller is returned (with
the 1-degree prior where that one is).

A camera with pairs over time but none with the linked cameras is calibrated alone (calibrateSequence, then
bundleAdjustSequence with params.adjustment and its lens model): its extrinsic is unknown (extrinsicKnown false). A rig
of one camera is such a camera: the result is that of calibrateSequence and bundleAdjustSequence.

@param cameras the cameras (at least one), each with its view field, image size and optional mask.
@param pairs the matches (see RigPair).
@param params options.
@return the calibration. Throws cv::Exception saying which camera, pair or option is wrong: a camera with no usable pair
at all (no overlap with another camera and no frames of its own), an image of another size than its camera's, a point
outside its image, a mask of another size than its image, too few matches to initialise, malformed arrays or indices.
*/
CV_EXPORTS RigCalibration calibrateRig(const std::vector<RigCamera>& cameras, const std::vector<RigPair>& pairs,
                                       const RigCalibrationParams& params = RigCalibrationParams());

//! @}

} // namespace omni
} // namespace cv

#endif
