// Internal face of findOmniEssential for benchmarks and tests: the per-stage statistics, and the robust
// essential matrix of a known lens (the "oracle" that the self-calibration is compared with).
#ifndef OMNI_SRC_FIND_OMNI_ESSENTIAL_HPP
#define OMNI_SRC_FIND_OMNI_ESSENTIAL_HPP

#include "robust_estimator.hpp"

#include <opencv2/core.hpp>

#include <vector>

namespace cv {
namespace omni {
struct OmniEssentialParams;
class OmniCamera;
namespace detail {

struct OmniEssentialStats {
    RobustStats stage9;         //!< the 9-point one-parameter stage (iterations, models, ...)
    RobustStats stage15;        //!< the 15-point two-parameter stage
    bool leastSquaresAccepted = false; //!< the re-linearised LS estimate on all inliers improved the score
    bool refined = false;       //!< the non-linear refinement ran and was kept
    //! MSAC scores (px^2) over all points of the start and the result of the final refinement, with its selection
    //! (cheirality included) when it runs, plus the field-of-view prior's term when params.fovPriorSigma > 0
    double scoreBeforeRefine = 0, scoreAfterRefine = 0;
    //! with the field-of-view prior (fovPriorSigma > 0, fovPriorCheck > 0): its conflict with the correspondences in
    //! standard deviations (fov_prior_conflict.hpp), and whether it exceeded the check (the result is then without it)
    double fovPriorConflict = 0;
    bool fovPriorDropped = false;
    //! the noise scale of the inliers under the result and the threshold of its selection (OmniEssentialInfo), px
    double noiseSigma = 0, threshold = 0;
    bool thresholdEstimated = false;
    int refinePasses = 0; //!< final refinements run (more than one when the estimated threshold moved after one)
    //! thread CPU time (ms) of the stages: 9-point loop, 15-point loop, least squares on all inliers, final refinement
    double ms9 = 0, ms15 = 0, msLeastSquares = 0, msRefine = 0;
    double msLensModel = 0; //!< thread CPU time (ms) of the refinement in params.lensModel (0 for division)
};

/** findOmniEssential with its statistics (stats may be null). */
Mat findOmniEssentialImpl(InputArray points1, InputArray points2, const OmniCamera& camera0, OmniCamera& camera,
                          OmniEstimationMethod method, double prob, double threshold, int maxIters, OutputArray mask,
                          const OmniEssentialParams& params, OmniEssentialStats* stats);

/** The essential matrix of a known lens (findEssentialWithLens, and the oracle the self-calibration is compared
with). method RANSAC: the robust loop (robustEstimate) on 8-point minimal samples of the rays, MSAC on the pixel
residual (epipolar_residual.hpp), LO by refining the pose with the lens fixed (options.localOptimization); then, with
finalRefinement, the pose refined on all the inliers, selected again with cheirality (refineLensPose). method
LEAST_SQUARES: the 8-point algorithm on every correspondence the lens maps, the inliers those within the threshold.
Points in pixels; options: prob, threshold (px), maxIters, seed, localOptimization. Returns E (empty when it fails),
mask (N x 1 CV_8U) and the loop's statistics. Throws cv::Exception on bad arguments. */
Mat findEssentialKnownLens(InputArray points1, InputArray points2, const OmniCamera& camera, int method,
                           const LoopSettings& options, bool finalRefinement, OutputArray mask, RobustStats* stats);

} // namespace detail
} // namespace omni
} // namespace cv

#endif
