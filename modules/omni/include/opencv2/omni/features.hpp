// cvomni: point correspondences between two fisheye images (the input of the paper's algorithm, step 1).
#ifndef OPENCV_OMNI_FEATURES_HPP
#define OPENCV_OMNI_FEATURES_HPP

#include <opencv2/core.hpp>

namespace cv {
namespace omni {

//! @addtogroup omni
//! @{

/** @brief Parameters of matchFeatures(). */
struct CV_EXPORTS MatchFeaturesParams {
    /** Keep the maxFeatures strongest SIFT keypoints of each image (cv::SIFT's nfeatures); 0 keeps all. */
    int maxFeatures = 0;
    /** Lowe's ratio test: keep a match when its descriptor distance is below ratio times the second best's;
    in (0, 1]. */
    double ratio = 0.8;
    /** Keep a match only when each point is the other's best match (mutual check). */
    bool crossCheck = true;
    /** Detect only inside the view field, a band at the rim excluded (the rim is a strong, repetitive edge):
    |A (u - center)| < radius (1 - rimMargin) - 3 px. Set false for images without a black surround. */
    bool useViewField = true;
    /** Fraction of the radius excluded at the rim, in [0, 1). */
    double rimMargin = 0.03;
    /** The view field, when known (the same lens takes both images); radius <= 0 detects it in each image with
    detectViewField(). */
    Point2d center = Point2d(0, 0);
    double radius = 0;
    Matx22d affine = Matx22d::eye();
    /** Optional CV_8UC1 mask of the image's size (both images, when they differ in size: each must match):
    non-zero = usable pixels. Keypoints are detected only on usable pixels at least 4 px from an unusable one
    (the camera's body, a tripod: content that moves with the camera and would match itself); combined with the
    view field. Empty: every pixel is usable. */
    Mat mask;
};

/** @brief Point correspondences between two images of a fisheye camera: OpenCV's SIFT keypoints inside the view
field, brute-force L2 matching, Lowe's ratio test and a mutual check.

@param image1, image2 the images: 1, 3 or 4 channels, CV_8U, CV_16U (scaled by 1/257), CV_32F or CV_64F (taken
as [0, 1], scaled down when brighter). They may differ in size.
@param points1, points2 output: matched points in pixels of the original images, in this project's convention
((u, v) = (column, row), origin at the top-left corner of the top-left pixel, so a keypoint at OpenCV position
p is p + (0.5, 0.5)). N x 2 CV_64F, or the type of a fixed-type output (std::vector<Point2f>/<Point2d>).
@param scores optional output: N x 1 CV_64F, the distinctiveness 1 - d1 / d2 of each match in [0, 1), d1 and d2
the best and second-best descriptor distances (higher is better, as findOmniEssential's matchScores expect). The
matches are sorted by it, best first, as PROSAC expects.
@param params see MatchFeaturesParams.
@return the number of matches N (0 is not an error).

Keypoints found more than once at the same place (SIFT's extra orientations) give one match, the best.
Throws cv::Exception naming the image when an image is empty, of an unsupported type, contains NaN or
infinite values, has no detectable view field (params.useViewField with radius <= 0), or has fewer than two
SIFT keypoints; and on parameters out of range.
*/
CV_EXPORTS int matchFeatures(InputArray image1, InputArray image2, OutputArray points1, OutputArray points2,
                             OutputArray scores = noArray(), const MatchFeaturesParams& params = MatchFeaturesParams());

//! @}

} // namespace omni
} // namespace cv

#endif
