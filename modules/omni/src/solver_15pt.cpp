// The 15-point solver of the two-parameter lens (Micusik and Pajdla, CVPR 2003, eq. 8):
// (D1 + a D2 + a^2 D3) h = 0 with h = (F11..F33, bF13, bF23, bF31, bF32, bF33, b^2 F33), linearised at (a0, b0).
//
// n == 15: the square QEP. n > 15: the paper's least-squares form, the QEP premultiplied by D1'
// (polyeig(D1'D3, D1'D2, D1'D1) with eigenvalues 1/a in the paper; the same equations in a are solved here).
// In both cases D2 (and D1'D2) has non-zero columns only at F13, F23, F31, F32, F33, bF33 and D3 only at F33, so
// the nine a-free columns are eliminated (qep_elimination.hpp): the determinant of a 6 x 6 QEP, a polynomial of
// degree 7 in a (at most 7 finite eigenvalues), instead of the 30 x 30 companion pencil.
//
// Candidate extraction, for every real eigenvalue a with 0 < a < 10. "Real" has a loose tolerance,
// |Im a| <= 0.1 max(1, |a|) (the real part is taken, once per pair): one linearisation away from the truth moves
// the roots by the linearisation bias, and a root near the true a often splits into a complex pair; counting the
// nearly real pairs finds the truth from more samples for a few more candidates per solve
// (docs/benchmarks.md, "Choices in the code").
// For every such a:
// - b in one step, as the least-squares ratio of the six products of h over their factors,
//     b = sum_i n_i d_i / sum_i d_i^2,  (n_i) = (bF13, bF23, bF31, bF32, bF33, b^2 F33),
//                                        (d_i) = (F13,  F23,  F31,  F32,  F33,  bF33),
//   which weighs each ratio by its denominator (a noisy small factor does not decide b);
// - rejected when (a, b) is not a lens over the view field (the division lens's one rule,
//   lens::DivisionLens::fieldProblem): |b| R^2 >= 1 (theta(r) not monotonic), or a field of view that is
//   meaningless, theta(R) not in [1e-6, pi]. A collapsed field of view
//   (theta(R) far from theta_m) is for the caller to reject with its own tolerance.
#include "lens_solvers.hpp"
#include "lens/division.hpp"
#include "linearization.hpp"
#include "qep_elimination.hpp"

#include <cmath>

namespace cv {
namespace omni {
namespace detail {

namespace {

constexpr int kN = 15, kK = 6;
// Columns of h that D2 touches (F33 last but one: the D3 column), and the others.
constexpr int kLambdaCols[kK] = {2, 5, 6, 7, 8, 13};
constexpr int kFreeCols[kN - kK] = {0, 1, 3, 4, 9, 10, 11, 12, 14};
constexpr int kQuadratic = 4; // index of F33 in kLambdaCols
constexpr double kImagTol = 0.1; // see the header comment

inline void checkPoint(const Vec2d& x, const char* who)
{
    if (!(std::isfinite(x[0]) && std::isfinite(x[1])))
        CV_Error(Error::StsBadArg, format("%s: an image point is NaN or infinite", who));
}

} // namespace

int solveLensTwoParameter(const Vec2d* x1, const Vec2d* x2, const int* idx, int n, double R, double a0,
                          double b0, std::vector<LensCandidate>& out,
                          std::vector<Matx33d>* fundamentals)
{
    static const char* who = "solveLensTwoParameter";
    checkSolverInput(x1, x2, n, kN, R, who);
    if (!(std::isfinite(a0) && a0 > 0 && std::isfinite(b0)))
        CV_Error(Error::StsOutOfRange,
                 format("%s: the expansion point needs a > 0 and a finite b (got a0 = %g, b0 = %g)", who, a0, b0));

    typedef Eigen::Matrix<double, kN, kN> Mat15;
    Mat15 M0, M1;
    Eigen::Matrix<double, kN, 1> m2;
    double d1[kN], d2[kN], d3[kN];
    // The QEP row of correspondence k of the sample in d1, d2, d3; false when it has no ray at the expansion point.
    const auto rowOf = [&](int k) {
        const int i = idx ? idx[k] : k;
        checkPoint(x1[i], who);
        checkPoint(x2[i], who);
        LinearizedRay p, q;
        if (!linearizeTwoParameter(x1[i], a0, b0, p) || !linearizeTwoParameter(x2[i], a0, b0, q))
            return false;
        qepRowTwoParameter(p, q, d1, d2, d3);
        return true;
    };
    if (n == kN) {
        for (int k = 0; k < n; ++k) {
            if (!rowOf(k))
                return 0;
            setSquareQepRow(k, d1, d2, d3, M0, M1, m2);
        }
    } else {
        // Least squares: D1' (D1 + a D2 + a^2 D3) h = 0.
        M0.setZero();
        M1.setZero();
        m2.setZero();
        for (int k = 0; k < n; ++k) {
            if (!rowOf(k))
                return 0;
            const Eigen::Map<const Eigen::Matrix<double, kN, 1>> r1(d1), r2(d2);
            M0.selfadjointView<Eigen::Upper>().rankUpdate(r1);
            for (int c : kLambdaCols)
                M1.col(c) += r1 * d2[c];
            m2 += r1 * d3[8];
        }
        M0.triangularView<Eigen::StrictlyLower>() = M0.transpose();
    }

    double as[kK + 1];
    Eigen::Matrix<double, kN, 1> hs[kK + 1];
    const int found = solveColumnStructuredQep<kN, kK>(M0, M1, m2, kFreeCols, kLambdaCols, kQuadratic, 0.0, 10.0,
                                                       kImagTol, as, hs);

    int added = 0;
    for (int j = 0; j < found; ++j) {
        const double* h = hs[j].data();
        const double num[6] = {h[9], h[10], h[11], h[12], h[13], h[14]};
        const double den[6] = {h[2], h[5], h[6], h[7], h[8], h[13]};
        double sn = 0.0, sd = 0.0;
        for (int i = 0; i < 6; ++i) {
            sn += num[i] * den[i];
            sd += den[i] * den[i];
        }
        if (!(sd > 0))
            continue;
        const double a = as[j], b = sn / sd;
        if (!lens::DivisionLens::validOverField(a, b, R))
            continue;
        out.push_back(LensCandidate{a, b});
        if (fundamentals)
            fundamentals->push_back(Matx33d(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]));
        ++added;
    }
    return added;
}

} // namespace detail
} // namespace omni
} // namespace cv
