// How "auto" chooses a lens model, for the bundle adjustment and the two-view refinement alike: the least Bayesian
// information criterion among the candidates, and a model richer than the division lens only where it also lowers the
// cost by a margin.
#ifndef OMNI_SRC_LENS_MODEL_CHOICE_HPP
#define OMNI_SRC_LENS_MODEL_CHOICE_HPP

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace cv {
namespace omni {
namespace detail {

/** The least decrease of the truncated cost, relative to the division lens's, at which "auto" takes a richer model.
The criterion counts every residual as independent; the localisation errors of matched features are not (they are
shared within a frame and a track), so on a division lens it finds the few parameters more of a richer curve worth a
fraction of a percent of the cost, while a real lens the division curve misses lowers it by far more
(docs/benchmarks.md, "Real lens curves"). */
constexpr double kAutoMinCostDecrease = 0.05;

/** The Bayesian information criterion n ln(cost / n) + k ln n of a fit of n residuals with k free parameters. */
inline double bayesianInformationCriterion(double cost, double n, int k)
{
    n = std::max(n, 1.0);
    return n * std::log(std::max(cost, 1e-300) / n) + k * std::log(n);
}

/** The candidate "auto" returns, of criteria bic and costs cost (the same residuals for every candidate), candidate 0
the division lens: the least criterion, unless its cost is not below (1 - kAutoMinCostDecrease) times the division
lens's; then the division lens. */
inline size_t chooseLensModel(const std::vector<double>& bic, const std::vector<double>& cost)
{
    size_t best = 0;
    for (size_t c = 1; c < bic.size(); ++c)
        if (bic[c] < bic[best])
            best = c;
    if (best != 0 && !(cost[best] < (1.0 - kAutoMinCostDecrease) * cost[0]))
        best = 0;
    return best;
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
