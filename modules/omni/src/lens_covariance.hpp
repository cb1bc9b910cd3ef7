// The covariance of a lens (a, b) and what it says (the bundle adjustment's and omniLensUncertainty's): the
// standard deviations of theta over the view field, and the information of the soft field-of-view prior added.
#ifndef OMNI_SRC_LENS_COVARIANCE_HPP
#define OMNI_SRC_LENS_COVARIANCE_HPP

#include "lens/division.hpp"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>

namespace cv {
namespace omni {
namespace detail {

/** Degrees: the standard deviation of the view angle at the radius R (2 theta(R)), fovStd, and the largest standard
deviation of theta(r) over the view field, rayStd (on 64 radii up to R), of the lens (a, b) of covariance cov, to
first order: d theta = dtheta/d(a, b) . (da, db) (lens::DivisionLens::paramRates). */
inline void lensStdDevs(double a, double b, double R, const Matx22d& cov, double& fovStd, double& rayStd)
{
    constexpr int kRadii = 64;
    double sd = 0;
    rayStd = 0;
    for (int k = 1; k <= kRadii; ++k) {
        const double r = R * k / kRadii;
        double g[2], dg[2];
        lens::DivisionLens::paramRates(r * r, r, a, b, g, dg);
        const double v = g[0] * g[0] * cov(0, 0) + g[0] * g[1] * (cov(0, 1) + cov(1, 0)) + g[1] * g[1] * cov(1, 1);
        sd = std::sqrt(std::max(v, 0.0));
        rayStd = std::max(rayStd, sd);
    }
    rayStd *= 180.0 / CV_PI;
    fovStd = 2.0 * sd * 180.0 / CV_PI; // sd: at r = R
}

/** cov, the covariance of (a, b) from the pixel residuals alone, with the information of the soft field-of-view
prior added: its residual (2 theta(R) - fov) / sigmaDeg (degrees) has the derivative j = 360 / (pi sigmaDeg)
dtheta(R)/d(a, b) (lens::DivisionLens::paramRates), and the covariance becomes cov - cov j (1 + j' cov j)^-1 j' cov (Sherman-Morrison):
the prior bears on the lens alone, so it adds to the lens's marginal information whatever else was marginalised. */
inline Matx22d withFovPriorInformation(const Matx22d& cov, double a, double b, double R, double sigmaDeg)
{
    const double w = 360.0 / CV_PI / sigmaDeg;
    double g[2], dg[2];
    lens::DivisionLens::paramRates(R * R, R, a, b, g, dg);
    const Vec2d j(w * g[0], w * g[1]);
    const Vec2d Cj = cov * j;
    return cov - Cj * Cj.t() * (1.0 / (1.0 + j.dot(Cj)));
}

/** The normal matrix of an LDL' factorisation is positive definite to working precision: every pivot d(i) positive
and above 1e-12 of the matrix's diagonal entry in the same (pivoted) order, hp(i). Otherwise the data leave some
parameter undetermined, and there is no covariance. */
template <class Pivots, class Diagonal>
bool definiteToWorkingPrecision(const Pivots& d, const Diagonal& hp)
{
    for (int i = 0; i < static_cast<int>(d.size()); ++i)
        if (!(d(i) > 1e-12 * hp(i)))
            return false;
    return true;
}

/** cov is a covariance the results may report: finite, with non-negative variances. */
inline bool usableCovariance(const Matx22d& cov)
{
    return cov.val[0] >= 0 && cov.val[3] >= 0 && std::isfinite(cov.val[0] + cov.val[1] + cov.val[2] + cov.val[3]);
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
