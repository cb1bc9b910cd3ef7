// cvomni: omnidirectional camera model and essential matrix from epipolar geometry
// (Micusik and Pajdla, CVPR 2003, sections 3-4).
#ifndef OPENCV_OMNI_ESSENTIAL_HPP
#define OPENCV_OMNI_ESSENTIAL_HPP

#include <opencv2/core.hpp>

#include <vector>

#include "opencv2/omni/camera.hpp"
#include "opencv2/omni/options.hpp"

namespace cv {
namespace omni {

//! @addtogroup omni
//! @{

/** @brief What findOmniEssential measured beside its estimate (the overload that takes it): the noise scale of the
correspondences and the inlier threshold of the final selection. */
struct CV_EXPORTS OmniEssentialInfo {
    /** Pixels: the noise scale of the inliers, the standard deviation sigma of Gaussian noise in each coordinate of
    each point that their epipolar residuals show under the returned model (the pixel residual is a Sampson distance:
    sigma itself for such noise); estimated whatever the threshold, 0 when no model was found. */
    double noiseSigma = 0;
    double threshold = 0;            //!< pixels: the inlier threshold used (the given one, or 3 noiseSigma)
    bool thresholdEstimated = false; //!< threshold was THRESHOLD_AUTO: the threshold followed noiseSigma
    int numInliers = 0;              //!< inliers of the returned mask
};

/** @brief Options of findOmniEssential beyond OpenCV's usual (method, prob, threshold, maxIters): the refinement
(RefineOptions: refine, localOptimization, fovPriorSigma, fovPriorCheck), the seed, and the stages of the lens's
estimation. A RefineOptions converts to it (the other fields at their defaults). */
struct CV_EXPORTS OmniEssentialParams : RefineOptions {
    OmniEssentialParams() = default;
    OmniEssentialParams(const RefineOptions& refineOptions) : RefineOptions(refineOptions) {} // NOLINT: implicit
    /** Seed of the random sampler: the same seed gives the same result. Read by the overloads of findOmniEssential
    that take no RobustOptions; where a RobustOptions is given (the overload that takes one, SequenceParams::robust,
    RigCalibrationParams::robust), its seed is read instead. */
    uint64_t seed = 0;
    bool pretest9 = true;         //!< run the 9-point one-parameter RANSAC as a pre-test (section 2.1)
    int relinearizeIters = 5;     //!< re-linearisation rounds of eq. (7) at the current estimate
    double fovTolerance = 0.25;   //!< reject models whose theta(radius) differs from theta_m by more (relative)
    /** Optional match quality of each correspondence (higher = better, e.g. the negated descriptor distance
    or the ratio-test margin), N values: the samplers then follow PROSAC (Chum and Matas 2005), drawing from
    the best-ranked correspondences first. Empty: uniform sampling. */
    std::vector<double> matchScores;
};

/** @brief Estimates the lens model (a, b) and the essential matrix from correspondences between two views of
one omnidirectional camera (Micusik and Pajdla, CVPR 2003, algorithm of section 4).

@param points1, points2 N x 2 pixel coordinates of corresponding points (vector<Point2f/Point2d>, N x 2 or
N x 1 x 2, CV_32F or CV_64F), N >= 15 (>= 9 when the 15-point stage cannot run, never fewer than 9).
@param camera0 the prior: centre, radius and field of view of the view field (a, b ignored).
@param camera output: camera0 with the estimated a and b (fov set to the estimated view angle at radius).
@param method RANSAC, LMEDS or LEAST_SQUARES.
@param prob confidence of the robust loop, in (0, 1).
@param threshold inlier threshold in pixels (> 0): the Oliensis angle converted to pixels at the ray; THRESHOLD_AUTO (0,
the default): estimated from the data (see below). Negative, NaN and infinite values are refused.
@param maxIters iteration limit of each robust stage, >= 1.
@param mask optional output N x 1 CV_8U, 1 for inliers. Points the model cannot map are outliers.
@param params further options, see OmniEssentialParams.
@return the 3x3 CV_64F essential matrix E = [t]x R with q' E p = 0 for rays p (view 1) and q (view 2),
singular values (1, 1, 0); an empty Mat (mask all 0, camera = camera0) when no model is found.

The inlier residual is the Oliensis angle (eqs. 9-10) in pixels: the Sampson distance of the pair to
q' E p = 0 through the lens's radial and tangential derivative at each ray; the robust loops use MSAC scoring of
its square, an adaptive iteration count, Wald's sequential probability ratio test (Matas and Chum, ICCV 2005) on
points in random order to reject bad hypotheses early, early termination of scoring, and PROSAC when
params.matchScores is given. Stage 2 uses seed + 1. With LMEDS the final inliers are within 2.5 robust standard deviations
(whatever the threshold).

Stages. With refine = false (the paper's algorithm), or localOptimization = false, or pretest9 = false: the
9-point RANSAC pre-test, the 15-point RANSAC of the two-parameter lens on its inliers, and the re-linearised
least-squares estimate from all inliers. With the defaults (refine and localOptimization on) the local
optimisation inside the 9-point loop already fits the two-parameter lens (a, b) with R, t by Levenberg-Marquardt;
the 15-point RANSAC (with local optimisation too) runs on its inliers as a second search of the lens, and the
least-squares step is skipped (the refinement that follows supersedes it; docs/benchmarks.md, "Stages of
findOmniEssential"). The final refinement and inlier
re-selection follow in both cases: with refine = true, least squares on the points within the threshold
(re-selected until the set is stable; a point must also be in front of both cameras where its parallax decides
it), then a leave-one-out test: an inlier whose residual under the fit without it (r / (1 - h), h its leverage)
reaches the threshold is dropped and the fit redone, until no inlier is dropped (wrong matches the lens/motion
trade-off bends the fit to hide below the threshold otherwise).

The threshold estimated from the data (threshold = THRESHOLD_AUTO). The noise scale sigma is a robust estimate from
the pixel residuals r of a model: the median m of those below a cut c, corrected for the truncation, solves
\f$\mathrm{erf}(m / (\sqrt 2 \sigma)) = \mathrm{erf}(c / (\sqrt 2 \sigma)) / 2\f$ (r is a Sampson distance, to first
order |N(0, sigma^2)| for inliers with noise sigma per coordinate; outliers spread over the view field and few fall
below the cut); the cut then moves to 3 sigma and the estimate is repeated until the cut settles, and the threshold
is that cut, within [0.05, 50] pixels. The robust loop's first stage runs with a threshold of 8 pixels; its model's
residuals give the first scale, with which the second stage and the refinement run; after each refinement the scale
is estimated again from the refined model's residuals (corrected for the 7 parameters fitted) and the refinement is
repeated with the new threshold while it moves by more than 5 % (at most twice more). This is an alternative
to MAGSAC++'s marginalisation over sigma (Barath et al., CVPR 2020) and to the a-contrario threshold of AC-RANSAC
(Moisan et al., IPOL 2012): one extra pass over the residuals per estimate, inside the existing stages.

The result does not depend on the order of the correspondences: they are sorted into one canonical order (match
score, then coordinates) before sampling, and the mask is returned in the caller's order.
*/
CV_EXPORTS Mat findOmniEssential(InputArray points1, InputArray points2, const OmniCamera& camera0,
                                 OmniCamera& camera, OmniEstimationMethod method = OMNI_RANSAC, double prob = 0.999,
                                 double threshold = THRESHOLD_AUTO, int maxIters = 10000, OutputArray mask = noArray(),
                                 const OmniEssentialParams& params = OmniEssentialParams());

/** @overload
@param info output: the noise scale of the correspondences and the threshold used (OmniEssentialInfo). */
CV_EXPORTS Mat findOmniEssential(InputArray points1, InputArray points2, const OmniCamera& camera0,
                                 OmniCamera& camera, OmniEssentialInfo& info, OmniEstimationMethod method = OMNI_RANSAC,
                                 double prob = 0.999,
                                 double threshold = THRESHOLD_AUTO, int maxIters = 10000, OutputArray mask = noArray(),
                                 const OmniEssentialParams& params = OmniEssentialParams());

/** @overload
The robust loop's options as one struct (method, threshold, confidence, maxIterations, seed: the method, threshold,
prob, maxIters arguments and params.seed of the overloads above), the refinement's as another.
@param robust the robust loop, see RobustOptions.
@param params the refinement (a RefineOptions converts to OmniEssentialParams), and the stages; its seed is not read.
@param info optional output: the noise scale of the correspondences and the threshold used (OmniEssentialInfo).

@code
cv::omni::RobustOptions robust;
robust.threshold = 1.0; // pixels; THRESHOLD_AUTO (the default) estimates it
cv::omni::RefineOptions refine;
refine.fovPriorSigma = 2; // degrees around camera0.fov
cv::Mat E = cv::omni::findOmniEssential(points1, points2, camera0, camera, robust, refine, mask);
@endcode */
CV_EXPORTS Mat findOmniEssential(InputArray points1, InputArray points2, const OmniCamera& camera0,
                                 OmniCamera& camera, const RobustOptions& robust,
                                 const OmniEssentialParams& params = OmniEssentialParams(),
                                 OutputArray mask = noArray(), OmniEssentialInfo* info = nullptr);

/** @brief Recovers the relative pose X2 = R X1 + t, |t| = 1, from an essential matrix, choosing among the four
decompositions by cheirality of rays that may point backwards (theta > 90 degrees): a point is in front of
a camera when its depth along the ray is positive, whatever the ray's direction.

@param E 3x3 essential matrix.
@param points1, points2 N x 2 pixel coordinates as in findOmniEssential.
@param camera the calibrated camera.
@param R output 3x3 CV_64F rotation. @param t output 3x1 CV_64F unit translation.
@param mask input/output N x 1 CV_8U: on input the inliers to use (all if empty), on output the inliers
that pass cheirality.
@return the number of points that pass cheirality. */
CV_EXPORTS int recoverOmniPose(InputArray E, InputArray points1, InputArray points2, const OmniCamera& camera,
                               OutputArray R, OutputArray t, InputOutputArray mask = noArray());

/** @brief The uncertainty of a lens estimated from two views.

To first order: the Gauss-Newton normal matrix H of (a, b, R, t) (t on the unit sphere) for the pixel epipolar
residuals of the inliers under camera and (R, t), as findOmniEssential's refinement minimises them, and
\f$\Sigma_{ab} = \sigma^2 (H^{-1})_{ab}\f$, the pose marginalised, with the noise variance \f$\sigma^2\f$ their sum of
squares over their number less the parameters (7; 6 with the exact prior). With fovPriorSigma > 0 (degrees, as
OmniEssentialParams) the prior's information is added; < 0 (the view angle exact) the covariance is along the line
of that prior. A first-order covariance sees only the local width of the cost's valley: for two views it is
somewhat optimistic, and where the valley curves (a small rotation about one axis, no prior) the estimate can be
many deviations off (docs/benchmarks.md, "How sure the calibration is").
*/
struct CV_EXPORTS OmniLensUncertainty {
    Matx22d lensCovariance;    //!< covariance of (a, b), paper's units; zero when undetermined
    /** Degrees: the standard deviation of the view angle at the radius, and the largest standard deviation of theta
    over the view field. +inf when the correspondences leave the lens undetermined (H singular to working
    precision, e.g. points all near the centre). */
    double fovStdDev = 0;
    double rayAngleStdDev = 0; //!< see fovStdDev
};

/** @brief The covariance of the lens of a two-view estimate (OmniLensUncertainty), e.g. of findOmniEssential's
camera with recoverOmniPose's R, t and mask.
@param points1, points2 N x 2 pixel coordinates as in findOmniEssential.
@param camera the estimated camera (its a, b; centre, radius, scale, affine).
@param R 3x3 rotation, @param t 3-vector translation (any non-zero length) of X2 = R X1 + t.
@param mask N x 1 CV_8U inliers to use (all if empty); at least 8.
@param fovPriorSigma the field-of-view prior the estimate was made with (0: none).
Throws cv::Exception on malformed input (sizes, NaN, R not a rotation, t zero, fewer than 8 inliers). */
CV_EXPORTS OmniLensUncertainty omniLensUncertainty(InputArray points1, InputArray points2, const OmniCamera& camera,
                                                   InputArray R, InputArray t, InputArray mask = noArray(),
                                                   double fovPriorSigma = 0);

/** @brief The Oliensis error (Micusik and Pajdla eqs. 9-10) of each correspondence:
\f$\epsilon = A/2 - \sqrt{A^2/4 - B}\f$, \f$A = p^\top E^\top E p + q^\top E E^\top q\f$, \f$B = (q^\top E p)^2\f$.
E is scaled internally so that its two largest singular values average 1 (eps is quadratic in E); for an
essential matrix eps is then the least sum of squared sines of the angles that move the two rays onto a pair
of epipolar planes (about the squared angle for small errors).
@param rays1, rays2 N x 3 rays (normalised internally). @param E 3x3 essential matrix.
@param errors output N x 1 CV_64F. */
CV_EXPORTS void omniEpipolarError(InputArray rays1, InputArray rays2, InputArray E, OutputArray errors);

//! @}

} // namespace omni
} // namespace cv

#endif
