// Epipolar geometry of unit rays (Micusik and Pajdla, CVPR 2003, section 3): the essential matrix of ray pairs
// (the 8-point algorithm on the sphere) and the Oliensis error of eqs. (9)-(10).
#include "opencv2/omni/essential.hpp"
#include "essential_input.hpp"
#include "lens_solvers.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cv {
namespace omni {
namespace detail {

bool projectToEssential(const Matx33d& F, Matx33d& E, bool closedForm);

namespace {

// The smallest eigenvalue of a symmetric tridiagonal matrix (diagonal d, off-diagonal o) and its unit eigenvector:
// Newton's method on log det(T - x I) = sum_i log q_i from x = 0 up (q_i the pivots of the LDL' factorisation of
// T - x I, d/dx log q_i from the same recurrence), then two steps of inverse iteration on T - x I. det(T - x I) has
// only real roots, all >= 0 here (T is similar to the positive semidefinite A'A), so the iteration rises
// monotonically to the smallest, quadratically once near it (Newton's method on a polynomial with real roots, from
// below the smallest; at a double root linearly, halving the distance per step). x then sits at lambda0 to rounding,
// and each inverse step reduces the other eigenvectors by (lambda0 - x) / (lambda1 - x). count: how many eigenvalues
// are below tiny (a Sturm count). False when Newton's method has not converged in 100 steps or x is not finite.
bool smallestTridiagonalEigenpair(const double (&d)[9], const double (&o)[8], double tiny, double (&y)[9], int& count)
{
    double o2[8], o2max = 1;
    for (int i = 0; i < 8; ++i) {
        o2[i] = o[i] * o[i];
        o2max = std::max(o2max, o2[i]);
    }
    double scale = 0; // Gershgorin's bound on |T|
    for (int i = 0; i < 9; ++i)
        scale = std::max(scale, std::abs(d[i]) + (i > 0 ? std::abs(o[i - 1]) : 0.0) + (i < 8 ? std::abs(o[i]) : 0.0));
    if (!(scale > 0) || !std::isfinite(scale))
        return false;
    // A pivot smaller than this is taken as -pivMin in the count, as LAPACK's bisection (dstebz) does, so that
    // o^2 / q stays finite.
    const double pivMin = std::numeric_limits<double>::min() * o2max;
    count = 0;
    double q = d[0] - tiny;
    for (int i = 0; i < 9; ++i) {
        if (i > 0)
            q = d[i] - tiny - o2[i - 1] / q;
        if (std::abs(q) < pivMin)
            q = -pivMin;
        count += q < 0;
    }
    double x = 0;
    for (int it = 0; it < 100; ++it) {
        // sum_i q_i' / q_i with q_i' = d q_i / dx = -1 + o_{i-1}^2 q_{i-1}' / q_{i-1}^2.
        double q = d[0] - x, dq = -1, sum = 0;
        bool below = q > pivMin;
        for (int i = 0; i < 9; ++i) {
            const double r = 1.0 / q;
            sum += dq * r;
            if (i == 8)
                break;
            dq = -1 + o2[i] * dq * r * r;
            q = d[i + 1] - x - o2[i] * r;
            below = below && q > pivMin;
        }
        if (!below || !(sum < 0) || !std::isfinite(sum))
            break; // at the smallest eigenvalue to rounding (or past it by rounding: still as good for the vector)
        const double step = -1.0 / sum;
        x += step;
        if (step <= 1e-15 * x || step <= 1e-17 * scale)
            break;
        if (it == 99)
            return false; // a (nearly) double eigenvalue: Newton's method converges linearly there
    }
    if (!std::isfinite(x))
        return false;
    // Inverse iteration: (T - x I) y = y twice, from (1, ..., 1). A pivot below the rounding of T (x is lambda0 to
    // the last bits) becomes that rounding: a perturbation of T at the level of its own errors.
    const double pivFloor = 1e-16 * scale;
    double l[8], piv[9];
    piv[0] = d[0] - x;
    for (int i = 0; i < 9; ++i) {
        if (std::abs(piv[i]) < pivFloor)
            piv[i] = piv[i] < 0 ? -pivFloor : pivFloor;
        if (i == 8)
            break;
        l[i] = o[i] / piv[i];
        piv[i + 1] = d[i + 1] - x - l[i] * o[i];
    }
    for (double& v : y)
        v = 1.0;
    for (int step = 0; step < 2; ++step) {
        for (int i = 1; i < 9; ++i)
            y[i] -= l[i - 1] * y[i - 1];
        y[8] /= piv[8];
        for (int i = 7; i >= 0; --i)
            y[i] = y[i] / piv[i] - l[i] * y[i + 1];
        double n2 = 0;
        for (double v : y)
            n2 += v * v;
        const double inv = 1.0 / std::sqrt(n2);
        if (!std::isfinite(inv) || !(inv > 0))
            return false;
        for (double& v : y)
            v *= inv;
    }
    return true;
}

// The unit eigenvector of the smallest eigenvalue of the 9x9 A'A (lower triangle filled): Householder
// tridiagonalisation Q' A'A Q = T (Golub and Van Loan, algorithm 8.3.1), T's smallest eigenpair
// (smallestTridiagonalEigenpair), back by Q. Its cost does not depend on the gap between the two smallest
// eigenvalues. Inverse iteration on A'A itself, the earlier method, took 3 to 64 steps with noisy rays, and many
// more for the wrong lenses of minimal samples, before a full eigen decomposition; the essential matrices of
// solveOmniMinimal's solutions took 19.5 K instructions each on the speed benchmark's samples, now 12.5 K
// (callgrind). The reflections are written out: Eigen::Tridiagonalization runs them as dynamic-size blocks, and with
// it the call took 17.8 K instructions. False when the null space is not one-dimensional (the second smallest
// eigenvalue below 1e-14 of the trace: the rays do not determine E).
bool smallestEigenvector(const Eigen::Matrix<double, 9, 9>& AtA, Eigen::Matrix<double, 9, 1>& e)
{
    double S[9][9];
    for (int c = 0; c < 9; ++c)
        for (int r = c; r < 9; ++r)
            S[r][c] = S[c][r] = AtA(r, c);
    double tr = 0;
    for (int i = 0; i < 9; ++i)
        tr += S[i][i];
    if (!(tr > 0) || !std::isfinite(tr))
        return false;
    double v[7][9], beta[7], d[9], o[8];
    for (int k = 0; k < 7; ++k) {
        // H_k = I - beta v v' on rows and columns k + 1.. maps S(k+1.., k) onto a multiple of the first axis.
        double alpha2 = 0;
        for (int i = k + 1; i < 9; ++i)
            alpha2 += S[i][k] * S[i][k];
        const double alpha = std::sqrt(alpha2), x0 = S[k + 1][k];
        const double s = x0 >= 0 ? -alpha : alpha;
        o[k] = s;
        beta[k] = 0;
        if (alpha == 0)
            continue;
        for (int i = k + 1; i < 9; ++i)
            v[k][i] = S[i][k];
        v[k][k + 1] = x0 - s;
        beta[k] = 1.0 / (alpha * (alpha + std::abs(x0))); // 2 / v'v
        // B <- H B H for the trailing block B: p = beta B v, w = p - (beta p'v / 2) v, B -= v w' + w v'.
        double p[9], pv = 0;
        for (int i = k + 1; i < 9; ++i) {
            double sum = 0;
            for (int j = k + 1; j < 9; ++j)
                sum += S[i][j] * v[k][j];
            p[i] = beta[k] * sum;
            pv += p[i] * v[k][i];
        }
        const double K = 0.5 * beta[k] * pv;
        for (int i = k + 1; i < 9; ++i)
            p[i] -= K * v[k][i];
        for (int i = k + 1; i < 9; ++i)
            for (int j = k + 1; j < 9; ++j)
                S[i][j] -= v[k][i] * p[j] + p[i] * v[k][j];
    }
    for (int i = 0; i < 9; ++i)
        d[i] = S[i][i];
    o[7] = S[8][7];
    double y[9];
    int below = 0;
    if (!smallestTridiagonalEigenpair(d, o, 1e-14 * tr, y, below) || below > 1)
        return false;
    // e = Q y = H_0 H_1 ... H_6 y.
    for (int k = 6; k >= 0; --k) {
        if (beta[k] == 0)
            continue;
        double dot = 0;
        for (int i = k + 1; i < 9; ++i)
            dot += v[k][i] * y[i];
        dot *= beta[k];
        for (int i = k + 1; i < 9; ++i)
            y[i] -= dot * v[k][i];
    }
    for (int i = 0; i < 9; ++i)
        e(i) = y[i];
    return e.allFinite();
}

} // namespace

bool essentialFromRays(const Vec3d* rays1, const Vec3d* rays2, const int* idx, int n, Matx33d& E)
{
    if (n < 8)
        return false;
    // q' E p = sum_ij q_i p_j E_ij: one row (q (x) p) per pair. The null vector of the n x 9 matrix A is the
    // eigenvector of the smallest eigenvalue of A'A. Unit rays are already well scaled (|q (x) p| = 1), so
    // Hartley's normalisation is not needed and A'A loses little.
    Eigen::Matrix<double, 9, 9> AtA = Eigen::Matrix<double, 9, 9>::Zero();
    for (int k = 0; k < n; ++k) {
        const int i = idx ? idx[k] : k;
        const Vec3d& p = rays1[i];
        const Vec3d& q = rays2[i];
        const double row[9] = {q[0] * p[0], q[0] * p[1], q[0] * p[2], q[1] * p[0], q[1] * p[1],
                               q[1] * p[2], q[2] * p[0], q[2] * p[1], q[2] * p[2]};
        for (int c = 0; c < 9; ++c) // the lower triangle
            for (int r = c; r < 9; ++r)
                AtA(r, c) += row[r] * row[c];
    }
    Eigen::Matrix<double, 9, 1> e;
    if (!smallestEigenvector(AtA, e))
        return false;
    return projectToEssential(Matx33d(e(0), e(1), e(2), e(3), e(4), e(5), e(6), e(7), e(8)), E, false);
}

bool essentialFromFundamental(const Matx33d& F, Matx33d& E) { return projectToEssential(F, E, true); }

bool projectToEssential(const Matx33d& F_, Matx33d& E, bool closedForm)
{
    Eigen::Matrix3d F;
    F << F_(0, 0), F_(0, 1), F_(0, 2), F_(1, 0), F_(1, 1), F_(1, 2), F_(2, 0), F_(2, 1), F_(2, 2);
    if (!F.allFinite())
        return false;
    // Projection onto the essential manifold, singular values (1, 1, 0): with F'F = V diag(s^2) V',
    // U diag(1, 1, 0) V' = F (v1 v1' / s1 + v2 v2' / s2) (a 3x3 symmetric eigenproblem, cheaper than the SVD).
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    // closedForm: Eigen's closed-form 3x3 solver (about 5 times faster, a little less accurate when two
    // singular values nearly coincide); the iterative one otherwise.
    const Eigen::Matrix3d M = F.transpose() * F;
    if (closedForm)
        es.computeDirect(M);
    // Near a double eigenvalue 0 (F of rank one) the closed form is off by up to about 4e-9 of the largest (an
    // exact rank-one F gave +-7e-7 for 196): the iterative solver decides there.
    if (!closedForm || !(es.eigenvalues()(1) > 1e-6 * es.eigenvalues()(2)))
        es.compute(M);
    const Eigen::Vector3d s2 = es.eigenvalues(); // ascending
    if (!(s2(2) > 0) || !std::isfinite(s2(2)))
        return false;
    // Two singular values of the same order are needed; (s0, ~0, ~0) would be the projection of a rank-1
    // matrix, which carries no rotation (the bound is above the iterative solver's rounding, about 1e-16).
    if (!(s2(1) > 1e-12 * s2(2)))
        return false;
    const Eigen::Vector3d v1 = es.eigenvectors().col(2), v2 = es.eigenvectors().col(1);
    const Eigen::Matrix3d P =
        F * (v1 * v1.transpose() / std::sqrt(s2(2)) + v2 * v2.transpose() / std::sqrt(s2(1)));
    if (!P.allFinite())
        return false;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
            E(r, c) = P(r, c);
    return true;
}

double oliensisError(const Vec3d& p, const Vec3d& q, const Matx33d& E)
{
    const Vec3d Ep = E * p;
    const Vec3d Etq = E.t() * q;
    const double A = Ep.dot(Ep) + Etq.dot(Etq);
    const double c = q.dot(Ep);
    const double B = c * c;
    // eps = A/2 - sqrt(A^2/4 - B) = 2B / (A + sqrt(A^2 - 4B)): the second form has no cancellation when B << A.
    const double disc = std::max(A * A - 4.0 * B, 0.0);
    const double den = A + std::sqrt(disc);
    if (!(den > 0))
        return B > 0 ? 1.0 : 0.0;
    return 2.0 * B / den;
}

} // namespace detail

void omniEpipolarError(InputArray rays1, InputArray rays2, InputArray E_, OutputArray errors)
{
    const Mat r1 = toPoints3d(rays1, "rays1");
    const Mat r2 = toPoints3d(rays2, "rays2");
    if (r1.rows != r2.rows)
        CV_Error(Error::StsUnmatchedSizes,
                 format("rays1 and rays2 must have the same number of rays (got %d and %d)", r1.rows, r2.rows));
    Matx33d E = detail::essentialArgument(E_);
    // eps is quadratic in E: scale E so that its two largest singular values average 1, as for an essential
    // matrix [t]x R with |t| = 1.
    Mat w;
    SVD::compute(Mat(E), w, SVD::NO_UV);
    const double s = 0.5 * (w.at<double>(0) + w.at<double>(1));
    if (!(s > 0))
        CV_Error(Error::StsBadArg, "E must have rank 2 (its two largest singular values are zero)");
    E *= 1.0 / s;

    const int n = r1.rows;
    errors.create(n, 1, CV_64F);
    Mat err = errors.getMat();
    for (int i = 0; i < n; ++i) {
        Vec3d p(r1.ptr<double>(i)), q(r2.ptr<double>(i));
        const double np = norm(p), nq = norm(q);
        if (!(np > 0 && nq > 0))
            CV_Error(Error::StsBadArg, format("ray %d has zero length", i));
        err.at<double>(i) = detail::oliensisError(p / np, q / nq, E);
    }
}

} // namespace omni
} // namespace cv
