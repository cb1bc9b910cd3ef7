// The test of the field-of-view prior against the data (findOmniEssential's final refinement and the bundle
// adjustment, fovPriorSigma > 0): is the view angle the user gave consistent with the one the correspondences give
// on their own? A lens specification several degrees off (a nominal "185 degrees" for a lens of 190) otherwise
// pulls the estimate off by degrees where the data alone would have been right.
#ifndef OMNI_SRC_FOV_PRIOR_CONFLICT_HPP
#define OMNI_SRC_FOV_PRIOR_CONFLICT_HPP

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/core/cvdef.h>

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

/** P(|T| > t) for Student's t with nu >= 1 degrees of freedom (an integer; Abramowitz and Stegun 26.7.3 and 26.7.4,
with theta = atan(t / sqrt(nu))). */
inline double studentTwoSidedTail(double t, int nu)
{
    t = std::abs(t);
    if (std::isnan(t) || nu < 1)
        return std::numeric_limits<double>::quiet_NaN();
    const double th = std::atan(t / std::sqrt(static_cast<double>(nu)));
    const double c2 = std::cos(th) * std::cos(th), s = std::sin(th);
    double inside; // P(|T| <= t)
    if (nu % 2 == 1) {
        // (2 / pi) (theta + sin theta (cos theta + 2/3 cos^3 theta + ... + 2 4 ... (nu - 3) / (1 3 ... (nu - 2)) cos^(nu - 2) theta))
        double term = std::cos(th), sum = nu >= 3 ? term : 0.0;
        for (int j = 3; j <= nu - 2; j += 2) {
            term *= c2 * (j - 1) / j;
            sum += term;
        }
        inside = 2.0 / CV_PI * (th + s * sum);
    } else {
        // sin theta (1 + 1/2 cos^2 theta + ... + 1 3 ... (nu - 3) / (2 4 ... (nu - 2)) cos^(nu - 2) theta)
        double term = 1.0, sum = 1.0;
        for (int j = 2; j <= nu - 2; j += 2) {
            term *= c2 * (j - 1) / j;
            sum += term;
        }
        inside = s * sum;
    }
    return std::min(1.0, std::max(0.0, 1.0 - inside));
}

/** The standard normal deviate z >= 0 of the two-sided tail p: P(|Z| > z) = erfc(z / sqrt(2)) = p (bisection;
p in (0, 1], 0 gives infinity). */
inline double normalDeviateOfTwoSidedTail(double p)
{
    if (!(p > 0))
        return std::numeric_limits<double>::infinity();
    if (p >= 1)
        return 0.0;
    double lo = 0, hi = 40;
    for (int i = 0; i < 200 && hi - lo > 1e-12; ++i) {
        const double mid = 0.5 * (lo + hi);
        (std::erfc(mid / std::sqrt(2.0)) > p ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

/** The conflict from the frames (the delete-a-group jackknife, BundleAdjustmentResult::fovJackknifeStdDev), in the
same standard deviations as fovPriorConflict. delta as there; jackSigma the jackknife's standard deviation of the
data's view angle from `groups` fits (>= 2). That standard deviation is itself an estimate of groups - 1 degrees of
freedom, so t = |delta| / sqrt(jackSigma^2 + sigmaP^2) is not normal: as in Welch's t test it is read as Student's
t with the Welch-Satterthwaite degrees of freedom nu = (jackSigma^2 + sigmaP^2)^2 / (jackSigma^4 / (groups - 1))
(the prior's variance known; rounded down), and returned as the normal deviate of the same two-sided tail. With 5
frames and sigmaP = 1 a t of 3.2 (jackSigma 1.5) then reads as 2.5, where a normal 3.2 would happen by chance 0.14 %
of the time.
Returns 0 when the inputs say nothing (delta or jackSigma not finite, fewer than 2 groups). */
inline double fovPriorConflictJackknife(double delta, double jackSigma, double sigmaP, int groups)
{
    if (!std::isfinite(delta) || !std::isfinite(jackSigma) || jackSigma < 0 || !(sigmaP > 0) || groups < 2)
        return 0.0;
    const double v = jackSigma * jackSigma + sigmaP * sigmaP;
    const double t = std::abs(delta) / std::sqrt(v);
    const double nu = v * v * (groups - 1) / std::pow(jackSigma, 4); // infinite for jackSigma 0
    if (!(nu < 1e4))                                                 // as good as normal
        return t;
    return normalDeviateOfTwoSidedTail(studentTwoSidedTail(t, static_cast<int>(std::floor(nu))));
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
