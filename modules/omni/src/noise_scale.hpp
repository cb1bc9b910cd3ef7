// The noise scale of epipolar residuals, estimated from the data: the threshold that adapts to them.
//
// The pixel epipolar residual (epipolar_residual.hpp) is the Sampson distance of a pair to the epipolar variety: for
// inliers with isotropic Gaussian noise of standard deviation sigma in each coordinate of both points it is, to first
// order, Gaussian with standard deviation sigma, and the outliers spread over the view field. The scale is a robust
// estimate of sigma from the residuals below a cut c, where the outliers are few: their median m, with the
// truncation corrected (the median of |N(0, sigma^2)| given |r| < c), solves
//     erf(m / (sqrt(2) sigma)) = erf(c / (sqrt(2) sigma)) / 2,
// and the cut follows the scale, c = k sigma, iterated to its fixed point (from a cut above the noise the outliers
// inside the cut move the median little, and each step lowers the cut towards k sigma). The threshold is then k sigma,
// at least a floor (the rounding of float coordinates, and a model fitted exactly to its points, leave no scale).
#ifndef OMNI_SRC_NOISE_SCALE_HPP
#define OMNI_SRC_NOISE_SCALE_HPP

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace cv {
namespace omni {
namespace detail {

//! The threshold at this many noise scales (3 sigma keeps 99.73 % of Gaussian inliers).
constexpr double kNoiseThresholdSigmas = 3.0;
//! The least estimated threshold, pixels.
constexpr double kNoiseThresholdFloor = 0.05;
//! The largest estimated threshold, pixels.
constexpr double kNoiseThresholdCeiling = 50.0;
//! The cut of the robust loop before any scale is known, pixels: the loop's model, the first scale estimate from
//! its residuals, and the threshold then follows the data (up or down).
constexpr double kNoiseStartThreshold = 8.0;
//! The fewest residuals below the cut that give a scale.
constexpr int kNoiseMinPoints = 8;

/** sigma from the median m of the residuals below the cut c (0 < m < c): the root of
erf(m / (sqrt(2) s)) - erf(c / (sqrt(2) s)) / 2 in s, by bisection on log s. +inf when m >= c / 2 (the residuals
below the cut are spread as uniformly as outliers: no Gaussian scale below the cut explains them). */
inline double truncatedGaussianScale(double m, double c)
{
    if (!(m > 0) || !(c > m))
        return m > 0 ? std::numeric_limits<double>::infinity() : 0.0;
    if (m >= 0.5 * c)
        return std::numeric_limits<double>::infinity();
    auto g = [&](double s) {
        const double k = 1.0 / (std::sqrt(2.0) * s);
        return std::erf(m * k) - 0.5 * std::erf(c * k);
    };
    // g > 0 for s -> 0 (1 - 1/2), g < 0 for s -> inf (m < c / 2): bracket [m / 10, 1000 c].
    double lo = std::log(0.1 * m), hi = std::log(1000.0 * c);
    for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        if (g(std::exp(mid)) > 0)
            lo = mid;
        else
            hi = mid;
    }
    return std::exp(0.5 * (lo + hi));
}

/** The noise scale of residuals r (pixels, not squared; +inf where the model has no ray): the truncation-corrected
median below the cut, the cut moved to kNoiseThresholdSigmas scales, until it settles (at most 20 steps), from
startCut. params: the parameters fitted to the points (their residuals are smaller than the noise by
sqrt((n - params) / n), corrected). Returns the scale (0 when fewer than kNoiseMinPoints residuals lie below the
cut) and writes the threshold (the final cut within [kNoiseThresholdFloor, kNoiseThresholdCeiling]) to threshold. */
inline double estimateNoiseScale(const std::vector<double>& r, double startCut, int params, double& threshold)
{
    std::vector<double> below;
    below.reserve(r.size());
    double cut = std::min(std::max(startCut, kNoiseThresholdFloor), kNoiseThresholdCeiling);
    double sigma = 0;
    for (int step = 0; step < 20; ++step) {
        below.clear();
        for (double x : r)
            if (x < cut)
                below.push_back(x);
        const int n = static_cast<int>(below.size());
        if (n < kNoiseMinPoints)
            break;
        std::nth_element(below.begin(), below.begin() + n / 2, below.end());
        double m = below[n / 2];
        if (n % 2 == 0)
            m = 0.5 * (m + *std::max_element(below.begin(), below.begin() + n / 2));
        double s = truncatedGaussianScale(m, cut);
        if (std::isfinite(s) && n > params + 1)
            s *= std::sqrt(static_cast<double>(n) / (n - params));
        // No scale below the cut (the residuals there are as spread as outliers): the cut is too tight; widen it.
        const double next = std::isfinite(s) ? kNoiseThresholdSigmas * s : 2.0 * cut;
        sigma = std::isfinite(s) ? s : sigma;
        const double clamped = std::min(std::max(next, kNoiseThresholdFloor), kNoiseThresholdCeiling);
        const bool settled = std::abs(clamped - cut) <= 1e-3 * cut;
        cut = clamped;
        if (settled)
            break;
    }
    threshold = cut;
    return sigma;
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
