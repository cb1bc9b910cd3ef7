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

/** The SIFT keypoints of one image inside its view field, as matchFeatures() detects them. */
struct ImageFeatures {
    std::vector<Point2f> points;  //!< OpenCV keypoint positions (pixel centres at integer coordinates)
    Mat descriptors;              //!< N x 128 CV_8U (SIFT's descriptor values are integers in [0, 255])
};

/** Throws on MatchFeaturesParams out of range (the checks of matchFeatures). */
void checkMatchFeaturesParams(const MatchFeaturesParams& params);

/** The features of `image` (the image types of matchFeatures); `name` names it in the messages. Throws as
matchFeatures does for that image: empty, unsupported type, NaN/inf, no view field, a view field leaving no
pixel, fewer than two keypoints. */
ImageFeatures detectImageFeatures(InputArray image, const MatchFeaturesParams& params, const std::string& name);

/** matchFeatures() on detected features: ratio test, mutual check, one match per pair of locations, sorted by
distinctiveness; writes the points in the project's +0.5 convention. Returns the number of matches. */
int matchImageFeatures(const ImageFeatures& f1, const ImageFeatures& f2, OutputArray points1, OutputArray points2,
                       OutputArray scores, const MatchFeaturesParams& params);

} // namespace detail
} // namespace omni
} // namespace cv

#endif
