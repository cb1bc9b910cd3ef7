// cvomni: bundle adjustment of many views of one omnidirectional camera: one lens (a, b), every pose and every
// scene point, from the pairwise estimates of a sequence (the paper's "starting point for a bundle adjustment",
// Micusik and Pajdla, CVPR 2003, section 5).
#ifndef OPENCV_OMNI_BUNDLE_ADJUSTMENT_HPP
#define OPENCV_OMNI_BUNDLE_ADJUSTMENT_HPP

#include <opencv2/core.hpp>

#include <limits>
#include <string>
#include <vector>

#include "opencv2/omni/camera.hpp"
#include "opencv2/omni/sequence.hpp"

namespace cv {
namespace omni {

//! @addtogroup omni
//! @{

//! Robust losses of the bundle adjustment, applied to the squared reprojection error in pixels.
enum BundleAdjustmentLoss : int {
    BA_LOSS_SQUARED = 0, //!< plain least squares
    BA_LOSS_HUBER = 1,   //!< Huber: quadratic up to lossScale pixels, linear beyond
    BA_LOSS_CAUCHY = 2   //!< Cauchy: log(1 + (e / lossScale)^2)
};

/** @brief Options of the bundle adjustment (bundleAdjustOmni, bundleAdjustSequence, the adjustments of
calibrateRig and calibrateImages): the loss, the threshold and its passes, the lens model and its prior, the track
rules. */
struct CV_EXPORTS BundleOptions {
    BundleAdjustmentLoss loss = BA_LOSS_HUBER; //!< the robust loss
    double lossScale = 1.0;      //!< scale of the robust loss, pixels (> 0)
    /** Inlier threshold, pixels (<= 0: one pass with the robust loss on everything). The passes follow a
    coarse-to-fine schedule: the initial triangulation and the first pass (robust loss) accept errors up to
    8 x threshold, the second (robust loss) 2 x threshold, and the last pass is plain least squares on the
    observations within min(threshold, 3 sigma) (the maximum-likelihood estimate under Gaussian noise), sigma
    the noise estimated from the second pass's residuals (their median / 1.1774), at least 0.1 x threshold.
    The passes before a re-selection (the first, with the lens held, and the second) stop at a relative decrease
    of the cost of 1e-4 per iteration; the last pass, and the passes whose costs the prior's test compares, at 1e-9.
    The lens's covariance is computed once, for the result. Also the threshold of the final inlier mask. */
    double threshold = 3.0;
    int maxIterations = 100;     //!< Levenberg-Marquardt iterations per pass (>= 1)
    bool refineLens = true;      //!< estimate a and b (false: the oracle that is given the lens)
    bool refineCenter = false;   //!< estimate the view-field centre too (shared by all frames)
    /** Degrees: the field of view the user gives (the full view angle \f$2\theta_m\f$ at the view-field
    radius R, e.g. omni_calibrate --fov), the centre of the field-of-view prior. Read only when fovPriorSigma
    is not 0, and must then be in (0, 360). */
    double fovPrior = 0;
    /** Degrees: the field-of-view prior. On turntables and short sequences the lens is weakly constrained
    (rotations about one axis let the scale of theta trade against the rotation angle); the user's field of
    view pins it.
    - 0 (default): no prior, the lens from the images only.
    - > 0: the standard deviation of the field of view; one residual
      \f$(2\theta(R) - \mathrm{fovPrior}) / \mathrm{fovPriorSigma}\f$ (degrees over degrees) is added,
      with \f$\theta(R) = a R / (1 + b R^2)\f$ (eq. 3 at the rim, R in model units), weighted like one
      pixel of reprojection error. The adjustment starts from the prior's field of view (a from the initial
      b as below): on turntables the initial lens can be degrees off.
    - < 0: the field of view is exact, the paper's one-parameter model \f$a = (1 + b R^2)\,\theta_m / R\f$
      (section 3, \f$\theta_m\f$ = fovPrior / 2): only b is estimated, a follows from it. */
    double fovPriorSigma = 0;
    /** The test of the soft prior (fovPriorSigma > 0, lens refined) against the images, in standard deviations: the
    last pass runs again without the prior, from its result and on the same observations, and the prior-data
    conflict \f$z = |\mathrm{fov}_D - \mathrm{fovPrior}| / \sqrt{\sigma_D^2 + \mathrm{fovPriorSigma}^2}\f$
    follows from the two fits (\f$\mathrm{fov}_D\f$ the view angle without the prior, \f$\sigma_D\f$ its
    standard deviation from the rise of the cost between them and the noise of the residuals;
    BundleAdjustmentResult::fovPriorConflict). Where that z exceeds fovPriorCheck, the last pass runs once more with
    the view angle held at fovPrior, and \f$\sigma_D\f$ comes from the rise of the data's cost between their optimum
    and that point of its profile instead (fovPriorProfiled): a valley that curves (a turntable's) is as wide at
    fovPrior as the profile says, not as its curvature near the prior extrapolates. Where z still exceeds fovPriorCheck,
    the frames are asked too: the delete-a-group jackknife of the view angle without the prior
    (BundleAdjustmentResult::fovJackknifeStdDev) replaces \f$\sigma_D\f$ where that lowers z (a lens the motion
    leaves weakly determined, or errors shared within frames, as JPEG's); estimated from few groups, it makes z a
    Student t, which is read at the normal deviate of the same tail. When z still exceeds fovPriorCheck (3: a right
    prior does that by chance 0.27 % of the time), fovPrior is wrong by more than the prior and the images allow together, and the result is
    the adjustment without the prior (fovPriorDropped). Where the images hardly constrain the view angle (a
    turntable) z stays small and the prior is kept. 0: the prior is always used; >= 0. */
    double fovPriorCheck = 3.0;
    /** Tracks with fewer inlier observations are not used (>= 2). 3 by default: an outlier match that is
    consistent with the epipolar geometry of its pair is a perfect two-view "point"; a third view exposes it. */
    int minTrackLength = 3;
    /** Degrees: tracks whose rays meet at a smaller angle (parallax) are not used; their depth is not
    determined and would make the reduced camera system near-singular. */
    double minTriangulationAngle = 0.5;
    double trackTolerance = 1e-3; //!< pixels: observations of one frame closer than this are one point (buildTracks)
    int numThreads = 1;          //!< threads of the solver
    /** The lens model the adjustment estimates (opencv2/omni/lens.hpp): empty (the default) the camera's own; a model
    name ("division", "kb", "ds", "eucm", ...): the camera is first converted into it (convertCamera), then adjusted
    in it, its parameters (the principal point among them only with refineCenter) together with the poses and
    points, each kept within the range of the model (positive focal lengths, ds's xi in (-1, 1), ...). "ds" is
    reached through "eucm" (the camera adjusted in eucm first, its result converted into ds and adjusted again): the
    ds lens nearest a division lens lies where the adjustment stalls on the bound of xi. "auto": the division lens,
    then kb, radial_poly and eucm started from its result and ds from eucm's, and the one with the least Bayesian information
    criterion is returned: 2K ln(cost / 2K) + k ln(2K) over the K observations that every candidate reconstructs, the
    squared errors truncated at the threshold, k the free lens parameters; a model other than the division lens only
    where its cost is also at least 5 % below the division lens's (the criterion takes the errors of matched features
    as independent, which they are not). The exact prior (fovPriorSigma < 0) is
    the division lens's alone; for the other models the soft prior is on twice the mean ray angle over the view
    field's rim. */
    std::string lensModel;
};

/** @brief The previous name of BundleOptions, kept for one release. */
using BundleAdjustmentParams = BundleOptions;

/** @brief The result of a bundle adjustment. Observations are indexed as in the input (frameIds, trackIds,
pixels); tracks by their id. */
struct CV_EXPORTS BundleAdjustmentResult {
    OmniCamera camera;            //!< the adjusted camera (a, b, centre when refined; fov = view angle at radius)
    std::vector<Matx33d> R_cw;    //!< world-to-camera rotations, X_cam = R_cw X_world + t_cw
    std::vector<Vec3d> t_cw;      //!< world-to-camera translations (the gauge: see bundleAdjustOmni)
    /** numTracks x 4 CV_64F homogeneous world points (X, Y, Z, W), unit norm, W >= 0; W = 0 for a point at
    infinity. Rows of tracks that were not reconstructed are zero (see pointValid). */
    Mat points;
    Mat pointValid;               //!< numTracks x 1 CV_8U, 1 for the reconstructed tracks
    Mat inliers;                  //!< numObservations x 1 CV_8U, 1 for observations within threshold at the end
    Mat errors;                   //!< numObservations x 1 CV_64F reprojection error in pixels (-1: not computable)
    double initialRms = 0;        //!< RMS reprojection error (pixels) of the inliers of the initial estimate
    double finalRms = 0;          //!< RMS reprojection error (pixels) of the final inliers
    int numInliers = 0;           //!< number of final inlier observations
    int iterations = 0;           //!< solver iterations over all passes
    /** With the soft field-of-view prior and its test (fovPriorSigma > 0, fovPriorCheck > 0): the prior-data
    conflict in standard deviations (see BundleOptions::fovPriorCheck); 0 otherwise. */
    double fovPriorConflict = 0;
    bool fovPriorDropped = false; //!< the conflict exceeded fovPriorCheck: the result is without the prior
    /** True when the two-fit test found a conflict and the profile decided it: the last pass again with the view
    angle held at fovPrior, the conflict (fovPriorConflict) then from the rise of the cost between the data's optimum
    and that profile point (a turntable's valley curves: the two fits alone see its curvature at the prior). */
    bool fovPriorProfiled = false;
    /** With fovPriorProfiled: the data's standard deviation of the view angle (degrees) along the profile (the secant
    from the data's optimum to fovPrior); infinity otherwise. Where the valley curves it is the interval to report
    rather than fovStdDev's first-order one. */
    double fovProfileStdDev = std::numeric_limits<double>::infinity();
    /** When the profile still finds a conflict: the delete-a-group jackknife of the data's view angle (degrees), the
    fit without the prior again without each of min(frames, 8) groups of frames (frame f in group f mod 8), from at
    least 4 frames; infinity when not computed. fovPriorConflict is then the smaller of the profile's z and the
    jackknife's: t = |fov_D - fovPrior| / sqrt(jackknife^2 + fovPriorSigma^2), read as Student's t of the
    Welch-Satterthwaite degrees of freedom (the jackknife's are groups - 1) and given as the normal deviate of the
    same two-sided tail. The
    prior is dropped only when the frames agree that it is wrong. */
    double fovJackknifeStdDev = std::numeric_limits<double>::infinity();
    /** The covariance of the adjusted (a, b) (paper's units): the Gauss-Newton covariance of the last pass over its
    reprojection errors, the noise variance estimated from them (their sum of squares over the degrees of freedom),
    the poses, the points and a refined centre marginalised, and the soft prior's information added when the result
    uses it (an exact prior, fovPriorSigma < 0, leaves a rank-one covariance along its line). Zero when it is not
    known (refineLens = false, or see fovStdDev). */
    Matx22d lensCovariance;
    /** Degrees, from lensCovariance to first order: the standard deviation of the view angle at the radius (that of
    camera.fov), and the largest standard deviation of theta over the view field (the scale of the ray-angle error
    the result can be expected to have). +inf when the images leave the lens undetermined: the normal equations of
    the last pass are rank deficient, so there is no covariance (a motion that cannot calibrate, e.g. a pure
    rotation about one axis without a prior); 0 when the lens is held (refineLens = false). */
    double fovStdDev = 0;
    double rayAngleStdDev = 0; //!< see fovStdDev
    /** The covariance of camera.lensParams() (K x K CV_64F, the units of the parameters; held parameters 0), from the
    last pass as lensCovariance; empty when it is not known. */
    Mat lensParamCovariance;
};

/** @brief Builds tracks (points seen in several frames) from pairwise matches by union-find on (frame, pixel):
two observations of one frame are one point when their pixel coordinates agree within tolerance.
@param points1, points2 per pair, the matches (as in calibrateSequence).
@param pairFrames M x 2 frame indices (empty: consecutive pairs).
@param masks optional per pair N_k x 1 masks (non-zero: use the match), e.g. the inliers of calibrateSequence.
@param frameIds, trackIds output K x 1 CV_32S: the frame and track of every observation.
@param pixels output K x 2 CV_64F: its pixel coordinates.
@param tolerance pixel tolerance (>= 0).
@return the number of tracks. A track that would hold two different points of one frame (inconsistent
matches) is dropped. Tracks have at least two observations. */
CV_EXPORTS int buildTracks(InputArrayOfArrays points1, InputArrayOfArrays points2, InputArray pairFrames,
                           InputArrayOfArrays masks, OutputArray frameIds, OutputArray trackIds,
                           OutputArray pixels, double tolerance = 1e-3);

/** @brief Bundle adjustment of one omnidirectional camera: jointly the lens (a, b) shared by all frames (and
optionally the centre), every pose and every scene point, minimising the robust sum of squared reprojection
errors in pixels,

\f[ \sum_{k} \rho\left(\left\| \pi_{a,b}\!\left(R_{f_k} (X_{t_k} - C_{f_k} W_{t_k})\right) - \mathbf{u}_k \right\|^2\right), \f]

with the projection \f$\pi_{a,b}\f$ through the closed-form inverse of the division model (eq. 3),
\f$\theta = \mathrm{atan2}(\sqrt{x^2 + y^2}, z)\f$, \f$r = 2\theta / (a + \sqrt{a^2 - 4 b \theta^2})\f$: valid
for rays past 90 degrees (no division by z) and for points at infinity (homogeneous points). An observation whose
point has no image through the lens (an angle past the peak of theta(r)) has no error: the solver rejects a step that
leads there, and the lens stays valid over the view field (OmniCamera::validate's rule).

Initialisation: every track is triangulated from its rays (linear, then the observations above the threshold
of the pass are dropped one by one). Gauge: the first frame of the observations keeps its pose, and the
distance between its optical centre and that of the next frame with observations keeps its initial value.
Three passes with tightening inlier thresholds (see BundleOptions::threshold).

@param frameIds K x 1 integers: the frame of every observation (indices into R_cw / t_cw).
@param trackIds K x 1 integers >= 0: the track (scene point) of every observation.
@param pixels K x 2 pixel coordinates.
@param camera the initial camera (a, b, centre, radius, scale, affine).
@param R_cw, t_cw initial world-to-camera poses of every frame.
@param params options.
@return the adjusted camera, poses, points, per-observation errors and inliers. Throws cv::Exception on
malformed input (mismatched lengths, NaN, frame indices without a pose, negative ids) or when fewer than two
frames are observed.
@note Ceres logs through glog. In a process that has not initialised glog (google::InitGoogleLogging) when the
first adjustment runs, glog's level is raised to errors (FLAGS_minloglevel), so that Ceres' warnings on its own
iterations do not reach stderr; initialise glog first to keep them. */
CV_EXPORTS BundleAdjustmentResult bundleAdjustOmni(InputArray frameIds, InputArray trackIds, InputArray pixels,
                                                   const OmniCamera& camera, const std::vector<Matx33d>& R_cw,
                                                   const std::vector<Vec3d>& t_cw,
                                                   const BundleOptions& params = BundleOptions());

/** @brief Bundle adjustment of a calibrated sequence: buildTracks on the matches of every valid pair of
`initial` within a loose epipolar threshold (4 x threshold pixels, with the pair's E and the common lens: the
pairs' own inlier masks, selected with a lens whose error grows to the rim, would drop the periphery that
carries the lens), then bundleAdjustOmni from its camera and trajectory. The unit steps of the chained trajectory are
first rescaled so that consecutive pairs agree on the depths of the points they share (the scale of each step,
unobservable from two views, follows from three), when the pairs are the consecutive ones.

With params.refineLens, a second start is adjusted too: the equidistant lens (b = 0) of the field of view
(params.fovPrior when fovPriorSigma is not 0, else that of initial.camera) with every pair's motion re-estimated
with it (findEssentialWithLens, recoverOmniPose). Forward and U-shaped paths leave the pairwise lens unobservable,
so the median lens of `initial` can be degrees off. The result with the smaller truncated squared error over all
tracked observations is returned. Tracks are built once, from the matches either start accepts.
@param points1, points2, pairFrames the correspondences given to calibrateSequence.
@param initial the result of calibrateSequence.
@param params options.
@param frameIds, trackIds, pixels optional outputs: the observations the result indexes. */
CV_EXPORTS BundleAdjustmentResult bundleAdjustSequence(InputArrayOfArrays points1, InputArrayOfArrays points2,
                                                       const SequenceCalibration& initial,
                                                       InputArray pairFrames = noArray(),
                                                       const BundleOptions& params = BundleOptions(),
                                                       OutputArray frameIds = noArray(),
                                                       OutputArray trackIds = noArray(),
                                                       OutputArray pixels = noArray());

//! @}

} // namespace omni
} // namespace cv

#endif
