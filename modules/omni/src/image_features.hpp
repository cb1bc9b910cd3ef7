// The two halves of matchFeatures(), for callers that see every image many times (omni_calibrate matches an image
// with up to 2 * maxGap others): the features of one image are detected once and kept, the pixels are not.
#ifndef OMNI_SRC_IMAGE_FEATURES_HPP
#define OMNI_SRC_IMAGE_FEATURES_HPP

#include "opencv2/omni/features.hpp"

#include <string>
#include <vector>

namespace cv {
namespace omni {
namespace detail {

/** The features of one image (the public ImageFeatures: points in the project's +0.5 convention). */
using ImageFeatures = cv::omni::ImageFeatures;

/** Throws on MatchFeaturesParams out of range (the checks of matchFeatures). */
void checkMatchFeaturesParams(const MatchFeaturesParams& params);

/** The features of `image` (the image types of matchFeatures); `name` names it in the messages. Throws as
matchFeatures does for that image: empty, unsupported type, NaN/inf, no view field, a view field leaving no
pixel, fewer than two keypoints. */
ImageFeatures detectImageFeatures(InputArray image, const MatchFeaturesParams& params, const std::string& name);

/** matchFeatures() on detected features: ratio test, mutual check, one match per pair of locations, sorted by
distinctiveness. Returns the number of matches. */
int matchImageFeatures(const ImageFeatures& f1, const ImageFeatures& f2, OutputArray points1, OutputArray points2,
                       OutputArray scores, const MatchFeaturesParams& params);

/** Writes N x 2 (or N x 1) CV_64F values into an output of any fixed or free type (an empty m: 0 rows). */
void writePointsOut(const Mat& m, OutputArray out);

/** The descriptors as CV_32F rows for L2 matching, checked against the points: `name` names the set. */
Mat matchableDescriptors(const ImageFeatures& f, const std::string& function, const std::string& name);

} // namespace detail
} // namespace omni
} // namespace cv

#endif
