// The two-view refinement in a lens model other than the paper's (RefineOptions::lensModel): from the division
// lens findOmniEssential estimated, the lens of the named model and the relative pose by Levenberg-Marquardt on the
// pixel epipolar residuals of the correspondences, selected again until the set is stable. "auto" picks the model
// by an information criterion.
#ifndef OMNI_SRC_REFINE_IN_MODEL_HPP
#define OMNI_SRC_REFINE_IN_MODEL_HPP

#include "opencv2/omni/camera.hpp"
#include "opencv2/omni/options.hpp"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace cv {
namespace omni {
namespace detail {

/** A lens, a relative pose X2 = R X1 + t (|t| = 1) and its selection of the correspondences. */
struct TwoViewInModel {
    OmniCamera camera;
    Matx33d R = Matx33d::eye();
    Vec3d t = Vec3d(1, 0, 0);
    std::vector<uchar> inliers; //!< n flags: the residual below threshold, and in front of both cameras
    std::vector<double> residuals; //!< n pixel epipolar residuals under the result (+inf where there is no ray)
    double threshold = 0;  //!< pixels: the threshold of the selection
    double noiseSigma = 0; //!< pixels: the noise scale of the residuals (0 when too few lie below the threshold)
    int freeParams = 0;    //!< lens parameters moved
};

/** The pixel epipolar residual of each correspondence under a camera of any model and the pose (R, t): the Sampson
distance of the pixel pair (u1, u2) to q' E p = 0, E = [t]x R, p and q the rays of u1 and u2, through the derivatives
of the rays in the pixels: q' E p / sqrt(|J1' E' q|^2 + |J2' E p|^2), J the 3 x 2 derivative of the ray in its pixel
(the lens type's unprojection, differentiated automatically). +inf where the lens has no ray. p1, p2: n x 2 CV_64F. */
std::vector<double> epipolarResidualsInModel(const Mat& p1, const Mat& p2, const OmniCamera& camera, const Matx33d& R,
                                             const Vec3d& t);

/** The refinement in the model named `model` (a name of lensModelNames() other than the paper's, or "auto") from the
division estimate (camera, R, t) of the correspondences p1, p2 (n x 2 CV_64F pixels): the camera converted into the
model (convertCamera; ds through eucm, as the bundle adjustment does), then its parameters (the principal point held:
two views hardly determine it) and (R, t) minimise the sum of squared residuals (epipolarResidualsInModel) of the
points within the threshold, with the rays' derivatives in the pixels taken at the start of each round; the points
are selected again over all n after each round until the set is stable. With autoThreshold the threshold follows the
noise scale of the refined residuals (as findOmniEssential's). The soft view-angle prior (fovPriorSigma > 0, on twice
the mean ray angle over the view field's rim, as the bundle adjustment's) is added when opts has it. "auto": the
division estimate, kb, radial_poly, eucm and ds (from eucm's), the one of the least Bayesian information criterion
n ln(cost / n) + k ln n over the points every candidate maps, cost the squared residuals truncated at the division
estimate's threshold, k the lens parameters moved, a richer model only where its cost is also kAutoMinCostDecrease
below the division estimate's (lens_model_choice.hpp); where the division estimate wins, it is returned as given, with
inliers empty (the caller's selection stands). model and opts are findOmniEssential's, checked there (checkLensModel: a model beside
the paper's or "auto", no exact prior). Throws cv::Exception when the model cannot hold the lens (convertCamera). */
TwoViewInModel refineTwoViewInModel(const Mat& p1, const Mat& p2, const OmniCamera& camera, const Matx33d& R,
                                    const Vec3d& t, double threshold, bool autoThreshold, const std::string& model,
                                    const OmniCamera& prior, const RefineOptions& opts);

} // namespace detail
} // namespace omni
} // namespace cv

#endif
