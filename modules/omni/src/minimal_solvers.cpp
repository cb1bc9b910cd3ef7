// solveOmniMinimal: the 9- and 15-point solvers (solver_9pt.cpp, solver_15pt.cpp) on one sample in pixels, with the
// essential matrix of each solution's rays, as the robust loop of findOmniEssential forms its hypotheses.
#include "opencv2/omni/minimal_solvers.hpp"
#include "division_model.hpp"
#include "epipolar_residual.hpp"
#include "essential_input.hpp"
#include "lens_solvers.hpp"

#include <cmath>

namespace cv {
namespace omni {

std::vector<OmniMinimalSolution> solveOmniMinimal(InputArray points1, InputArray points2, const OmniCamera& camera0)
{
    camera0.validate();
    Mat p1, p2;
    detail::pointPairArguments(points1, points2, p1, p2);
    const int n = p1.rows;
    if (n != 9 && n != 15)
        CV_Error(Error::StsBadArg,
                 format("solveOmniMinimal needs 9 correspondences (the one-parameter solver) or 15 (the "
                        "two-parameter one), got %d", n));
    std::vector<Vec2d> x1(n), x2(n);
    for (int i = 0; i < n; ++i) {
        x1[i] = detail::modelPointOf(camera0, p1.at<double>(i, 0), p1.at<double>(i, 1));
        x2[i] = detail::modelPointOf(camera0, p2.at<double>(i, 0), p2.at<double>(i, 1));
    }
    const double R = camera0.radius / camera0.scale, thetaM = 0.5 * camera0.fov * CV_PI / 180.0;
    std::vector<detail::PolarPoint> q1(n), q2(n); // the same points for the rays of every candidate
    for (int i = 0; i < n; ++i) {
        q1[i] = detail::polarOf(x1[i][0], x1[i][1]);
        q2[i] = detail::polarOf(x2[i][0], x2[i][1]);
    }
    std::vector<detail::LensCandidate> candidates;
    if (n == 9)
        detail::solveLensOneParameter(x1.data(), x2.data(), nullptr, n, R, thetaM, camera0.b, candidates);
    else
        detail::solveLensTwoParameter(x1.data(), x2.data(), nullptr, n, R, camera0.a, camera0.b, candidates);

    std::vector<OmniMinimalSolution> out;
    std::vector<Vec3d> r1(n), r2(n);
    for (const detail::LensCandidate& l : candidates) {
        OmniMinimalSolution s;
        if (!detail::raysOfPairs(q1.data(), q2.data(), nullptr, n, l.a, l.b, r1.data(), r2.data()) ||
            !detail::essentialFromRays(r1.data(), r2.data(), nullptr, n, s.E))
            continue;
        s.E *= 1.0 / norm(s.E);
        s.camera = detail::cameraWithLens(camera0, l.a, l.b);
        out.push_back(s);
    }
    return out;
}

} // namespace omni
} // namespace cv
