// The checks of the arguments that the functions of a pair of views share (findOmniEssential, findEssentialWithLens,
// recoverOmniPose, selectOmniMotion, omniEpipolarError, solveOmniMinimal): an essential matrix, two point arrays of one
// length, an optional N x 1 uint8 mask, and the pixels in model units. Each check throws cv::Exception saying what is
// wrong.
#ifndef OMNI_SRC_ESSENTIAL_INPUT_HPP
#define OMNI_SRC_ESSENTIAL_INPUT_HPP

#include "opencv2/omni/camera.hpp"
#include "epipolar_residual.hpp"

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

/** R as a Matx33d: a 3x3 float32 or float64 rotation (R'R = I within 1e-6, det R = +1). */
inline Matx33d rotationArgument(InputArray R)
{
    const Mat m = R.getMat();
    if (m.total() != 9 || (m.depth() != CV_32F && m.depth() != CV_64F) || m.channels() != 1)
        CV_Error(Error::StsBadArg, format("R must be a 3x3 CV_32F or CV_64F rotation matrix (got %d x %d, type %s)",
                                          m.rows, m.cols, typeToString(m.type()).c_str()));
    Mat d;
    m.reshape(1, 3).convertTo(d, CV_64F);
    const Matx33d Rm(d.ptr<double>());
    if (!checkRange(d))
        CV_Error(Error::StsBadArg, "R contains NaN or infinite values");
    const double orth = norm(Mat(Rm.t() * Rm - Matx33d::eye()), NORM_INF);
    if (!(orth < 1e-6 && determinant(Rm) > 0))
        CV_Error(Error::StsBadArg, format("R must be a rotation (R'R = I, det R = +1): |R'R - I| = %.3g, det = %.6g",
                                          orth, determinant(Rm)));
    return Rm;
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

/** The pixels p (N x 2 CV_64F, as pointPairArguments gives them) as polar model points (modelPointOf, polarOf): what
the pixel epipolar residuals take. */
inline std::vector<PolarPoint> polarPointsOf(const OmniCamera& camera, const Mat& p)
{
    std::vector<PolarPoint> out(p.rows);
    for (int i = 0; i < p.rows; ++i) {
        const Vec2d x = modelPointOf(camera, p.at<double>(i, 0), p.at<double>(i, 1));
        out[i] = polarOf(x[0], x[1]);
    }
    return out;
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
