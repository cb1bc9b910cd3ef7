// Re-linearisation (Micusik and Pajdla, CVPR 2003, eq. 7 expanded at the current estimate): one linearisation
// at (a0, 0) leaves a bias even on noise-free data (the true lens is away from the expansion point, where
// the linearised ray is not exact); expanding again at the estimate
// and solving again converges to the exact model, since the linearised ray is exact at its expansion point and
// the true lens is then an exact eigenvalue of the QEP.
#include "lens_solvers.hpp"
#include "division_model.hpp"
#include "linearization.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace cv {
namespace omni {
namespace detail {

namespace {

// Largest difference of theta(r) between two lenses at r = R/4, R/2, 3R/4, R (radians).
double lensDistance(const LensCandidate& l1, const LensCandidate& l2, double R)
{
    double d = 0.0;
    for (int k = 1; k <= 4; ++k) {
        const double r = 0.25 * k * R;
        d = std::max(d, std::abs(divisionTheta(r, l1.a, l1.b) - divisionTheta(r, l2.a, l2.b)));
    }
    return d;
}

/** A change of the lens below this (|da| / a, |db| R^2) that no longer shrinks from one round to the next is the
rounding floor of the solve: where the QEP has two nearly equal roots near the lens, their eigenvectors are nearly
parallel and the root is known only to about 1e-10 (two candidates 7e-4 apart in b R^2 were seen on noise-free data),
so a round can never move by less than tol = 1e-10. */
const double kStallTol = 1e-6;

template <typename Solve>
int iterate(Solve solve, double R, LensCandidate& lens, int maxRounds, double tol)
{
    LensCandidate cur = lens;
    std::vector<LensCandidate> cands;
    cands.reserve(8);
    double lastStep = HUGE_VAL;
    for (int round = 1; round <= maxRounds; ++round) {
        cands.clear();
        if (solve(cur, cands) <= 0)
            return 0;
        const LensCandidate* best = nullptr;
        double bestDist = HUGE_VAL;
        for (const LensCandidate& c : cands) {
            const double d = lensDistance(c, cur, R);
            if (d < bestDist) {
                bestDist = d;
                best = &c;
            }
        }
        const LensCandidate next = *best;
        const double step = std::max(std::abs(next.a - cur.a) / std::abs(cur.a), std::abs(next.b - cur.b) * R * R);
        const bool converged = step <= tol || (step >= lastStep && step <= kStallTol);
        lastStep = step;
        cur = next;
        if (converged) {
            lens = cur;
            return round;
        }
    }
    return 0;
}

void checkCommon(const Vec2d* x1, const Vec2d* x2, int n, int minimal, double R, int maxRounds, double tol,
                 const char* who)
{
    checkSolverInput(x1, x2, n, minimal, R, who);
    if (maxRounds < 1)
        CV_Error(Error::StsOutOfRange, format("%s: maxRounds must be >= 1 (got %d)", who, maxRounds));
    if (!(std::isfinite(tol) && tol > 0))
        CV_Error(Error::StsOutOfRange, format("%s: tol must be positive (got %g)", who, tol));
}

} // namespace

int relinearizeLensTwoParameter(const Vec2d* x1, const Vec2d* x2, const int* idx, int n, double R,
                                LensCandidate& lens, int maxRounds, double tol)
{
    static const char* who = "relinearizeLensTwoParameter";
    checkCommon(x1, x2, n, 15, R, maxRounds, tol, who);
    if (!(std::isfinite(lens.a) && lens.a > 0 && std::isfinite(lens.b)))
        CV_Error(Error::StsOutOfRange,
                 format("%s: the starting lens needs a > 0 and a finite b (got a = %g, b = %g)", who, lens.a, lens.b));
    auto solve = [&](const LensCandidate& at, std::vector<LensCandidate>& out) {
        return solveLensTwoParameter(x1, x2, idx, n, R, at.a, at.b, out);
    };
    return iterate(solve, R, lens, maxRounds, tol);
}

int relinearizeLensOneParameter(const Vec2d* x1, const Vec2d* x2, const int* idx, int n, double R, double thetaM,
                                LensCandidate& lens, int maxRounds, double tol)
{
    static const char* who = "relinearizeLensOneParameter";
    checkCommon(x1, x2, n, 9, R, maxRounds, tol, who);
    if (!(std::isfinite(lens.b) && std::abs(lens.b) * R * R < 1.0))
        CV_Error(Error::StsOutOfRange,
                 format("%s: the starting b = %g is not a valid lens (|b| R^2 must be < 1)", who, lens.b));
    LensCandidate start{lens::DivisionLens::aOfViewAngle(lens.b, R, thetaM), lens.b};
    auto solve = [&](const LensCandidate& at, std::vector<LensCandidate>& out) {
        return solveLensOneParameter(x1, x2, idx, n, R, thetaM, at.b, out);
    };
    const int rounds = iterate(solve, R, start, maxRounds, tol);
    if (rounds > 0)
        lens = start;
    return rounds;
}

} // namespace detail
} // namespace omni
} // namespace cv
