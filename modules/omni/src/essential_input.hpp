// The checks of the arguments that the functions of a pair of views share (findOmniEssential, findEssentialWithLens,
// recoverOmniPose, selectOmniMotion, omniEpipolarError, solveOmniMinimal): an essential matrix, two point arrays of one
// length, an optional N x 1 uint8 mask, and the pixels in model units. Each check throws cv::Exception saying what is
// wrong.
#ifndef OMNI_SRC_ESSENTIAL_INPUT_HPP
#define OMNI_SRC_ESSENTIAL_INPUT_HPP

#include "opencv2/omni/camera.hpp"

#include <opencv2/core.hpp>

#include <cfloat>
#include <vector>

namespace cv {
namespace omni {
namespace detail {

/** E as a Matx33d: a 3x3 float32 or float64 matrix of finite values. */
inline Matx33d essentialArgument(InputArray E)
{
    Mat Em = E.getMat();
    if (Em.empty() || Em.total() != 9 || Em.channels() != 1 || (Em.depth() != CV_32F && Em.depth() != CV_64F))
        CV_Error(Error::StsBadArg, "E must be a 3x3 float32 or float64 matrix");
    Mat E64;
    Em.reshape(1, 3).convertTo(E64, CV_64F);
    if (!checkRange(E64, true, nullptr, -DBL_MAX, DBL_MAX))
        CV_Error(Error::StsBadArg, "E contains NaN or infinite values");
    return Matx33d(E64.ptr<double>());
}

/** points1, points2 as N x 2 CV_64F (toPoints2d), of the same N. */
inline void pointPairArguments(InputArray points1, InputArray points2, Mat& p1, Mat& p2)
{
    p1 = toPoints2d(points1, "points1");
    p2 = toPoints2d(points2, "points2");
    if (p1.rows != p2.rows)
        CV_Error(Error::StsUnmatchedSizes,
                 format("points1 and points2 must have the same number of points (got %d and %d)", p1.rows,
                        p2.rows));
}

/** The flags (0 / 1) of an N x 1 CV_8U mask; all 1 when it is empty. */
inline std::vector<uchar> maskArgument(InputArray mask, int n)
{
    std::vector<uchar> flags(n, 1);
    if (mask.empty())
        return flags;
    Mat m = mask.getMat();
    if (static_cast<int>(m.total()) != n || m.channels() != 1 || m.depth() != CV_8U)
        CV_Error(Error::StsBadArg,
                 format("mask must be an N x 1 uint8 array with N = %d (got %d elements, depth %d)", n,
                        static_cast<int>(m.total()), m.depth()));
    if (!m.isContinuous())
        m = m.clone();
    for (int i = 0; i < n; ++i)
        flags[i] = m.ptr<uchar>()[i] ? 1 : 0;
    return flags;
}

/** The pixel (u, v) in the lens model's units: A (u - c) / scale (camera's affine A, centre c), whose radius r the
model theta = a r / (1 + b r^2) takes. */
inline Vec2d modelPointOf(const OmniCamera& camera, double u, double v)
{
    const Matx22d A = camera.affine * (1.0 / camera.scale);
    return A * Vec2d(u - camera.center.x, v - camera.center.y);
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
