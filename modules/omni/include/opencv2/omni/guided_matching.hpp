// cvomni: guided matching, feature matches searched again under the epipolar geometry of a first estimate.
#ifndef OPENCV_OMNI_GUIDED_MATCHING_HPP
#define OPENCV_OMNI_GUIDED_MATCHING_HPP

#include <opencv2/core.hpp>

#include "opencv2/omni/camera.hpp"
#include "opencv2/omni/features.hpp"

namespace cv {
namespace omni {

//! @addtogroup omni
//! @{

/** @brief Parameters of guidedMatchFeatures(). */
struct CV_EXPORTS GuidedMatchParams {
    /** A pair of keypoints is a candidate when its epipolar distance (see guidedMatchFeatures) is below sigmas times
    the noise scale; > 0. 3 keeps 99.7 % of the right matches under Gaussian noise of that scale. */
    double sigmas = 3.0;
    /** The least epipolar bound in pixels, whatever the noise scale: keypoint positions have an error of their own
    (SIFT's sub-pixel fit, JPEG) that a small estimated scale of the first matches can understate; >= 0. */
    double minThreshold = 1.0;
    /** Lowe's ratio test among the candidates of a keypoint only: the best descriptor distance of the keypoints
    within the epipolar bound against the best of the others within rivalFactor times the bound (the rivals); in
    (0, 1]. A keypoint without a rival passes it (its score is then 1 - ratio). */
    double ratio = 0.8;
    /** The rivals of the ratio test lie within this many times the epipolar bound, >= 1 (1: the candidates
    themselves). Wider than the bound because a first estimate's E is itself uncertain: a look-alike just outside the
    bound makes the best candidate as ambiguous as one inside it. */
    double rivalFactor = 3.0;
    /** Keep a match only when each point is the other's best candidate. */
    bool crossCheck = true;
};

/** @brief Feature matches searched again under the epipolar geometry of a first estimate (guided matching, as in
Hartley and Zisserman, section 11.9, on the sphere of rays).

For every keypoint pair (p, q) of features1 x features2 the rays x = camera(p), y = camera(q) give the epipolar
constraint \f$f = y^\top E x = 0\f$; its distance in pixels is the Sampson distance through the lens,
\f[ d = \frac{|y^\top E x|}{\sqrt{\|J_p^\top E^\top y\|^2 + \|J_q^\top E x\|^2}}, \f]
\f$J_p = \partial x / \partial p\f$ (3 x 2, the lens's derivative at p, by central differences of
OmniCamera::pixelsToRays, so that every lens model works), the pixel residual whose noise scale findOmniEssential
estimates (OmniEssentialInfo::noiseSigma). The candidates of a keypoint are the keypoints of the other image with
\f$d < \max(\mathrm{sigmas} \cdot \mathrm{noiseSigma}, \mathrm{minThreshold})\f$; Lowe's ratio test runs among
them only, then the mutual check. Compared with unguided matching (matchFeatures()), a right match whose descriptor
has a near twin elsewhere in the image (a repeated texture, a similar corner on the other side of the view) is no
longer refused by the ratio test, and a wrong match off the epipolar curve cannot be made. E does not tell a ray from
its antipode (f is odd in y): both lie on the curve.

@param features1, features2 the features of the two images (detectFeatures(), the same MatchFeaturesParams on both
sides), at least one point each.
@param camera the lens of both images (e.g. findOmniEssential's estimate): every model works.
@param E 3 x 3 essential matrix of the pair, q' E p = 0 for rays p (image 1) and q (image 2) (findOmniEssential's
convention), finite, not zero; its scale does not matter (d is homogeneous in E).
@param noiseSigma pixels: the noise scale of the correspondences (OmniEssentialInfo::noiseSigma), finite, >= 0.
@param points1, points2 output: the matches, N x 2 CV_64F pixels in this project's convention (or the type of a
fixed-type output, as matchFeatures()), sorted by score, best first.
@param scores optional output N x 1 CV_64F: 1 - d1 / d2 of each match (d1, d2 the best and second-best descriptor
distances among its candidates).
@param params see GuidedMatchParams.
@return the number of matches N (0 is not an error). Points the lens cannot map have no candidate.

Cost: the epipolar distance of all N1 N2 pairs (a few multiply-adds each, rows in parallel), descriptor distances only
for the candidates and their rivals: less than the brute-force matching of matchFeatures().
Throws cv::Exception naming the argument on: features whose descriptors do not fit their points or each other, an
empty feature set, NaN points or descriptors, E not 3 x 3, non-finite or zero, noiseSigma negative or not finite,
parameters out of range.
*/
CV_EXPORTS int guidedMatchFeatures(const ImageFeatures& features1, const ImageFeatures& features2,
                                   const OmniCamera& camera, InputArray E, double noiseSigma, OutputArray points1,
                                   OutputArray points2, OutputArray scores = noArray(),
                                   const GuidedMatchParams& params = GuidedMatchParams());

/** @overload
Detects the features of both images with detectFeatures(image, featureParams) first (the images as matchFeatures()
takes them). */
CV_EXPORTS int guidedMatchFeatures(InputArray image1, InputArray image2, const OmniCamera& camera, InputArray E,
                                   double noiseSigma, OutputArray points1, OutputArray points2,
                                   OutputArray scores = noArray(), const GuidedMatchParams& params = GuidedMatchParams(),
                                   const MatchFeaturesParams& featureParams = MatchFeaturesParams());

//! @}

} // namespace omni
} // namespace cv

#endif
