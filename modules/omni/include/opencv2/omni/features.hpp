// cvomni: point correspondences between two fisheye images (the input of the paper's algorithm, step 1).
#ifndef OPENCV_OMNI_FEATURES_HPP
#define OPENCV_OMNI_FEATURES_HPP

#include <opencv2/core.hpp>

#include <vector>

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
    /** RootSIFT (Arandjelovic and Zisserman, CVPR 2012): each SIFT descriptor d is L1-normalised and square-rooted,
    \f$d' = \sqrt{d / \|d\|_1}\f$, so that the L2 distance of two descriptors compares them as the Hellinger kernel
    of their histograms does (a large bin no longer outweighs many small ones). The descriptors become CV_32F with
    unit L2 norm; the ratio test and the mutual check are unchanged. On by default: it measured better than plain SIFT on the realistic renders, at no measurable
cost (docs/benchmarks.md, "Matching on realistic renders"). */
    bool rootSift = true;
    /** Descriptors that survive the fisheye rim: keypoints whose ray lies more than rimAngle degrees off the optical
    axis are detected and described on perspective views of the image instead of on the fisheye image itself (see
    detectFeatures()). Needs the view field (center, radius > 0, affine) and the view angle fov. Off by default: more
    right matches for about twice the detection time (docs/benchmarks.md, "Matching on realistic renders").
    maxFeatures applies to each SIFT image (the fisheye image and each view). */
    bool perspectiveRim = false;
    /** Degrees: the full view angle at radius (OmniCamera's fov), the equidistant guess of the lens from which the
    perspective views are resampled (OmniCamera::fromViewField); > 0 with perspectiveRim, ignored otherwise. */
    double fov = 0;
    /** Degrees off the optical axis beyond which perspectiveRim takes the keypoints from the perspective views, in
    (0, 90). */
    double rimAngle = 55;
};

/** @brief The keypoints of one image and their descriptors, as matchFeatures() detects them (detectFeatures()).
Keep them to match one image with many others without detecting again. */
struct CV_EXPORTS ImageFeatures {
    /** Keypoint positions in pixels in this project's convention ((u, v) = (column, row), origin at the top-left
    corner of the top-left pixel; OpenCV's keypoint position + (0.5, 0.5)). */
    std::vector<Point2d> points;
    /** N x 128 CV_8U descriptors, one row per point: SIFT's (integers in [0, 255], 512 times a unit vector), or
    RootSIFT's round(512 sqrt(d / |d|_1)) of SIFT's d (MatchFeaturesParams::rootSift). */
    Mat descriptors;
    /** The descriptors are RootSIFT: two sets match only when they agree. */
    bool rootSift = false;
};

/** @brief Point correspondences between two images of a fisheye camera: OpenCV's SIFT keypoints inside the view
field (RootSIFT descriptors by default), brute-force L2 matching, Lowe's ratio test and a mutual check.
detectFeatures() then matchFeatures() on the features. To match again under the epipolar geometry of a first
estimate, see guidedMatchFeatures().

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

/** @brief The SIFT features of one image inside its view field: the first half of matchFeatures().

@param image as matchFeatures()'s images.
@param params see MatchFeaturesParams (maxFeatures, the view field, the mask, rootSift, perspectiveRim).
@return the features (at least two).

With params.perspectiveRim, the keypoints within rimAngle of the optical axis are SIFT's on the fisheye image, and
those farther out come from 8 perspective views (pinhole images of 80 degrees, resampled with
initUndistortMap from the equidistant lens of the view field, OmniCamera::fromViewField(center, radius, fov)), whose
axes lie on a cone halfway between rimAngle and the view field's edge, 45 degrees apart in azimuth. A keypoint found
in a view is kept when the view's axis is the nearest to its ray (so that each direction is described once) and
its ray lies beyond rimAngle; its position is mapped back through the same lens to the fisheye image, so it is
exact whatever the error of that guess (the guess only makes the views' local appearance more or less perspective).
Why: near the rim of a fisheye the image is compressed radially (by a factor theta / sin(theta) against the
tangential direction for an equidistant lens, 1.6 at 95 degrees), and a point that moves between the centre of one
view and the rim of the other looks stretched differently in the two: SIFT, which is invariant to scale and rotation
but not to such a stretch, misses it. The views undo the stretch locally. Perspective views rather than resampled
patches per keypoint, because SIFT then also detects on the undistorted image (the rim keypoints are found where
they are stable), and the cost is one remap per view.

Throws cv::Exception as matchFeatures() does for one image (its name in the messages is "image"), and on
perspectiveRim without the view field or fov.
*/
CV_EXPORTS ImageFeatures detectFeatures(InputArray image, const MatchFeaturesParams& params = MatchFeaturesParams());

/** @brief The second half of matchFeatures(): matches features detected by detectFeatures() with the same
params (rootSift alike on both sides).
@param features1, features2 the features of the two images.
@param points1, points2, scores, params as matchFeatures().
@return the number of matches. Throws cv::Exception when a set has descriptors that do not fit its points, or the
two sets have descriptors of different lengths or kinds (SIFT and RootSIFT). */
CV_EXPORTS int matchFeatures(const ImageFeatures& features1, const ImageFeatures& features2, OutputArray points1,
                             OutputArray points2, OutputArray scores = noArray(),
                             const MatchFeaturesParams& params = MatchFeaturesParams());

//! @}

} // namespace omni
} // namespace cv

#endif
