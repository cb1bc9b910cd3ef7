// Descriptors that survive the fisheye rim: the keypoints far from the optical axis detected and described on
// perspective views of the image (MatchFeaturesParams::perspectiveRim; why and how: detectFeatures() in features.hpp).
#ifndef OMNI_SRC_RIM_VIEWS_HPP
#define OMNI_SRC_RIM_VIEWS_HPP

#include "opencv2/omni/camera.hpp"

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include <vector>

namespace cv {
namespace omni {
namespace detail {

//! The perspective views of the rim: this many, their axes 360 / kRimViews degrees apart in azimuth.
constexpr int kRimViews = 8;
//! Their full view angle (square views), degrees.
constexpr double kRimViewFov = 80.0;

/** SIFT on the 8-bit image `gray` within `mask` for the rays within rimAngleDeg of the axis of `lens`, and on the
kRimViews perspective views resampled from it through `lens` for the rays beyond; keypoints (OpenCV's positions in
the fisheye image, pixel centres at integers) and descriptors (one row each, SIFT's type). */
void detectWithRimViews(const Mat& gray, const Mat& mask, const OmniCamera& lens, double rimAngleDeg,
                        Feature2D& sift, std::vector<KeyPoint>& keypoints, Mat& descriptors);

} // namespace detail
} // namespace omni
} // namespace cv

#endif
