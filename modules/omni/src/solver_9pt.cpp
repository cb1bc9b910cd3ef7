// The 9-point solver of the one-parameter lens with the field-of-view prior (Micusik and Pajdla, CVPR 2003,
// section 2.1 ad ii): a = (1 + b R^2) theta_m / R, so the linearised ray (eq. 7) depends on b alone and
// (D1 + b D2 + b^2 D3) f = 0 in the nine entries of F (Fitzgibbon's structure).
//
// n == 9: the square QEP. n > 9: the least-squares form, premultiplied as the paper does for the two-parameter
// model by "D1'" of the QEP written in a: since a = (1 + b R^2) theta_m / R is affine in b, the constant term in a is
// D(b = -1/R^2), the rows at a = 0. Premultiplying by D(b)' at the root itself would make the pencil singular
// (rank D < 9 there on exact data: D1' = D(0)' fails for the equidistant lens b = 0); b = -1/R^2 is never a valid
// lens, so D(-1/R^2)' D(b) is singular only at the roots. The eigenvalue is b (not 1/b: b may be 0).
// D2 touches the columns F13, F23, F31, F32, F33 and D3 only F33: the four b-free columns are eliminated
// (qep_elimination.hpp), leaving the determinant of a 5 x 5 QEP, a polynomial of degree 6 in b (instead of the
// 18 x 18 companion pencil).
//
// Candidates: every real root b of that polynomial whose lens is valid over the view field, |b| R^2 < 1, found
// on the polynomial itself (imagTol = 0 in solveEliminatedQep: unlike the 15-point solver, a tolerance for nearly
// real pairs gained nothing on noise-free minimal samples); a follows from the prior, and theta(R) = theta_m by
// construction.
#include "lens_solvers.hpp"
#include "lens/division.hpp"
#include "linearization.hpp"
#include "qep_elimination.hpp"

#include <cmath>

namespace cv {
namespace omni {
namespace detail {

namespace {

constexpr int kN = 9, kK = 5;
constexpr int kLambdaCols[kK] = {2, 5, 6, 7, 8};
constexpr int kFreeCols[kN - kK] = {0, 1, 3, 4};
constexpr int kQuadratic = 4; // F33

inline void checkPoint(const Vec2d& x, const char* who)
{
    if (!(std::isfinite(x[0]) && std::isfinite(x[1])))
        CV_Error(Error::StsBadArg, format("%s: an image point is NaN or infinite", who));
}

// The QEP of the sample and its eliminated eigenproblem; rays(i, p, q) gives the linearised rays of correspondence i
// (false: no ray at the expansion point, no candidates).
template <class Rays>
int solveOneParameter(const Rays& rays, const int* idx, int n, double R, double thetaM,
                      std::vector<LensCandidate>& out, std::vector<Matx33d>* fundamentals)
{
    Eigen::Matrix<double, kN, kN> M0, M1;
    Eigen::Matrix<double, kN, 1> m2;
    double d1[kN], d2[kN], d3[kN];
    if (n == kN) {
        for (int k = 0; k < n; ++k) {
            LinearizedRay p, q;
            if (!rays(idx ? idx[k] : k, p, q))
                return 0;
            qepRowOneParameter(p, q, d1, d2, d3);
            setSquareQepRow(k, d1, d2, d3, M0, M1, m2);
        }
    } else {
        const double c = -1.0 / (R * R); // the premultiplier D(c)': see the header comment
        M0.setZero();
        M1.setZero();
        m2.setZero();
        for (int k = 0; k < n; ++k) {
            LinearizedRay p, q;
            if (!rays(idx ? idx[k] : k, p, q))
                return 0;
            qepRowOneParameter(p, q, d1, d2, d3);
            const Eigen::Map<const Eigen::Matrix<double, kN, 1>> r1(d1), r2(d2), r3(d3);
            const Eigen::Matrix<double, kN, 1> pre = r1 + c * r2 + (c * c) * r3;
            M0.noalias() += pre * r1.transpose();
            for (int col : kLambdaCols)
                M1.col(col) += pre * d2[col];
            m2 += pre * d3[8];
        }
    }
    const double bMax = 1.0 / (R * R);
    double bs[kK + 1];
    Eigen::Matrix<double, kN, 1> fs[kK + 1];
    const int found = solveColumnStructuredQep<kN, kK>(M0, M1, m2, kFreeCols, kLambdaCols, kQuadratic, -bMax, bMax,
                                                       0.0, bs, fundamentals ? fs : nullptr);
    for (int j = 0; j < found; ++j) {
        out.push_back(LensCandidate{lens::DivisionLens::aOfViewAngle(bs[j], R, thetaM), bs[j]});
        if (fundamentals)
            fundamentals->push_back(Matx33d(fs[j].data())); // F11..F33, row-major as Matx
    }
    return found;
}

} // namespace

int solveLensOneParameter(const Vec2d* x1, const Vec2d* x2, const int* idx, int n, double R, double thetaM,
                          double b0, std::vector<LensCandidate>& out, std::vector<Matx33d>* fundamentals)
{
    static const char* who = "solveLensOneParameter";
    checkSolverInput(x1, x2, n, kN, R, who);
    if (!(std::isfinite(thetaM) && thetaM > 0 && thetaM < CV_PI))
        CV_Error(Error::StsOutOfRange,
                 format("%s: theta_m (half the view angle) must be in (0, pi) radians (got %g)", who, thetaM));
    if (!(std::isfinite(b0) && std::abs(b0) * R * R < 1.0))
        CV_Error(Error::StsOutOfRange,
                 format("%s: the expansion point b0 = %g is not a valid lens (|b0| R^2 must be < 1)", who, b0));

    auto rays = [&](int i, LinearizedRay& p, LinearizedRay& q) {
        checkPoint(x1[i], who);
        checkPoint(x2[i], who);
        return linearizeOneParameter(x1[i], R, thetaM, b0, p) && linearizeOneParameter(x2[i], R, thetaM, b0, q);
    };
    return solveOneParameter(rays, idx, n, R, thetaM, out, fundamentals);
}

int solveLensOneParameter(const LinearizedRay* p1, const LinearizedRay* p2, const int* idx, int n, double R,
                          double thetaM, std::vector<LensCandidate>& out, std::vector<Matx33d>* fundamentals)
{
    CV_DbgAssert(p1 && p2 && n >= kN && R > 0 && thetaM > 0);
    auto rays = [&](int i, LinearizedRay& p, LinearizedRay& q) {
        p = p1[i];
        q = p2[i];
        return true;
    };
    return solveOneParameter(rays, idx, n, R, thetaM, out, fundamentals);
}

} // namespace detail
} // namespace omni
} // namespace cv
