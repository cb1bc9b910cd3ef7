// omniLensUncertainty: the first-order covariance of a two-view lens (a, b) from its inliers' pixel epipolar
// residuals (refine.hpp's normal equations, the pose marginalised).
#include "opencv2/omni/essential.hpp"
#include "division_model.hpp"
#include "essential_input.hpp"
#include "lens_covariance.hpp"
#include "refine.hpp"

#include <cmath>
#include <limits>
#include <vector>

namespace cv {
namespace omni {

OmniLensUncertainty omniLensUncertainty(InputArray points1, InputArray points2, const OmniCamera& camera,
                                        InputArray R, InputArray t, InputArray mask, double fovPriorSigma)
{
    camera.validate();
    detail::requirePaperLens(camera, "omniLensUncertainty");
    Mat p1, p2;
    detail::pointPairArguments(points1, points2, p1, p2);
    const int n = p1.rows;
    const std::vector<uchar> inlier = detail::maskArgument(mask, n);
    int count = 0;
    for (uchar f : inlier)
        count += f;
    if (count < 8)
        CV_Error(Error::StsBadArg, format("omniLensUncertainty needs at least 8 inlier correspondences (got %d)", count));
    if (!std::isfinite(fovPriorSigma))
        CV_Error(Error::StsBadArg, "fovPriorSigma must be finite (0: no prior, > 0: degrees, < 0: exact)");
    detail::LensPose model;
    model.a = camera.a;
    model.b = camera.b;
    model.R = detail::rotationArgument(R);
    const Mat tm = t.getMat();
    if (tm.total() != 3 || tm.channels() != 1 || (tm.depth() != CV_32F && tm.depth() != CV_64F))
        CV_Error(Error::StsBadArg, "t must be a 3-vector of float32 or float64");
    Mat t64;
    tm.reshape(1, 3).convertTo(t64, CV_64F);
    const Vec3d tv(t64.ptr<double>());
    const double tn = norm(tv);
    if (!(tn > 0) || !std::isfinite(tn))
        CV_Error(Error::StsBadArg, "t must be finite and non-zero");
    model.t = tv * (1.0 / tn);

    const std::vector<detail::PolarPoint> x1 = detail::polarPointsOf(camera, p1), x2 = detail::polarPointsOf(camera, p2);
    detail::RefineSettings opt;
    opt.scale = camera.scale;
    opt.viewRadius = camera.radius / camera.scale;
    opt.fovPriorSigma = fovPriorSigma;
    opt.thetaM = detail::divisionTheta(opt.viewRadius, camera.a, camera.b);
    OmniLensUncertainty out;
    if (!detail::lensPoseCovariance(x1.data(), x2.data(), n, model, inlier, opt, out.lensCovariance)) {
        out.lensCovariance = Matx22d();
        out.fovStdDev = out.rayAngleStdDev = std::numeric_limits<double>::infinity();
        return out;
    }
    detail::lensStdDevs(camera.a, camera.b, opt.viewRadius, out.lensCovariance, out.fovStdDev, out.rayAngleStdDev);
    return out;
}

} // namespace omni
} // namespace cv
