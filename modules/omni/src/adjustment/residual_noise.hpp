// The noise scale the residuals of an adjustment show, for the last pass's inlier threshold.
#ifndef OMNI_SRC_ADJUSTMENT_RESIDUAL_NOISE_HPP
#define OMNI_SRC_ADJUSTMENT_RESIDUAL_NOISE_HPP

#include <algorithm>
#include <cmath>
#include <vector>

namespace cv {
namespace omni {
namespace detail {

/** Pixels: the noise sigma of Gaussian pixel errors that the reprojection errors e (their lengths) show: their median
over 1.1774 (the median of a 2D Gaussian error's length, the Rayleigh distribution), corrected for the fit (a track of
L observations, perTrack, has 2L residuals and 3 point parameters: the residuals shrink by sqrt((2L - 3) / 2L) on
average). -1 with fewer than 10 errors. e is reordered. */
inline double residualNoiseSigma(std::vector<double>& e, const std::vector<int>& perTrack)
{
    double measurements = 0, dof = 0;
    for (int L : perTrack)
        if (L >= 2) {
            measurements += 2.0 * L;
            dof += 2.0 * L - 3.0;
        }
    if (e.size() < 10 || !(dof > 0))
        return -1;
    std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
    return e[e.size() / 2] / 1.1774 / std::sqrt(dof / measurements);
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
