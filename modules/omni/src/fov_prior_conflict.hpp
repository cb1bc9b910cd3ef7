// The test of the field-of-view prior against the data (findOmniEssential's final refinement and the bundle
// adjustment, fovPriorSigma > 0): is the view angle the user gave consistent with the one the correspondences give
// on their own? A lens specification several degrees off (a nominal "185 degrees" for a lens of 190) otherwise
// pulls the estimate off by degrees where the data alone would have been right.
#ifndef OMNI_SRC_FOV_PRIOR_CONFLICT_HPP
#define OMNI_SRC_FOV_PRIOR_CONFLICT_HPP

#include <algorithm>
#include <cmath>
#include <limits>

namespace cv {
namespace omni {
namespace detail {

/** The prior-data conflict of the field-of-view prior, in standard deviations (Evans and Moshonov 2006: the prior
predictive check of a Gaussian prior), from two fits of one cost, with and without the prior:

    C(x) = D(x) + ((fov(x) - fov0) / sigmaP)^2,

D the sum of the squared pixel residuals, weighted as against one pixel of noise (the prior's convention).

- costDrop: min C - min D, the cost the prior adds at its own optimum over the data's (>= 0).
- delta: fov(x_D) - fov0, degrees, the view angle of the fit without the prior minus the prior's.
- sigmaP: the prior's standard deviation, degrees (> 0).
- noise2: the variance of the pixel noise, px^2, estimated from the fit without the prior.

Locally D(x) = min D + (fov(x) - fov(x_D))^2 / s^2 (s^2 the variance of the data's view angle per pixel^2 of
noise, the other parameters minimised out), and then costDrop = delta^2 / (s^2 + sigmaP^2) exactly: s^2 follows from
the two fits. Under a consistent prior, delta is Gaussian with the variance noise2 s^2 + sigmaP^2, and

    z = |delta| / sqrt(noise2 s^2 + sigmaP^2)

is the absolute value of a standard normal: z > 3 happens by chance 0.27 % of the time. A prior that the data
constrain hardly at all (a turntable, a degenerate motion: s^2 large) gives z near 0 whatever delta is, so it is
kept exactly where it is needed. Returns 0 when the drop is not positive (the prior costs nothing). */
inline double fovPriorConflict(double costDrop, double delta, double sigmaP, double noise2)
{
    if (!(costDrop > 0) || !(sigmaP > 0) || !std::isfinite(delta) || !std::isfinite(costDrop))
        return 0.0;
    const double s2 = std::max(delta * delta / costDrop - sigmaP * sigmaP, 0.0);
    const double var = std::max(noise2, 0.0) * s2 + sigmaP * sigmaP;
    return std::abs(delta) / std::sqrt(var);
}

/** The conflict from the profile of the data's cost along the view angle, for where the valley of the cost curves
(a turntable): the rise of the data's cost D from its optimum to the prior's view angle itself, the other parameters
re-solved with the view angle held at fov0 (profileDrop = D(x | fov = fov0) - min D, the same weighting as D).
fovPriorConflict infers the valley's width s^2 from the fit with the prior, that is from the curvature near fov0 when
the prior is tight; here the secant through the two ends gives it, s^2 = delta^2 / profileDrop, as exact on a
quadratic valley and right at fov0 on a curved one. z then as fovPriorConflict: |delta| / sqrt(noise2 s^2 +
sigmaP^2). dataSigma (optional) receives sqrt(noise2 s^2), degrees: the data's standard deviation of the view angle
along that secant. Returns 0 (and dataSigma infinity) when the drop is not positive: the data do not tell fov0 from
their own view angle. */
inline double fovPriorConflictProfile(double profileDrop, double delta, double sigmaP, double noise2,
                                      double* dataSigma = nullptr)
{
    if (dataSigma)
        *dataSigma = std::numeric_limits<double>::infinity();
    if (!(profileDrop > 0) || !(sigmaP > 0) || !std::isfinite(delta) || !std::isfinite(profileDrop))
        return 0.0;
    const double s2 = delta * delta / profileDrop;
    const double data2 = std::max(noise2, 0.0) * s2;
    if (dataSigma)
        *dataSigma = std::sqrt(data2);
    return std::abs(delta) / std::sqrt(data2 + sigmaP * sigmaP);
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
