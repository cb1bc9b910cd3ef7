// Epipolar geometry of unit rays (Micusik and Pajdla, CVPR 2003, section 3): the essential matrix of ray pairs
// (the 8-point algorithm on the sphere) and the Oliensis error of eqs. (9)-(10).
#include "opencv2/omni/essential.hpp"
#include "essential_input.hpp"
#include "lens_solvers.hpp"

#include <Eigen/Dense>

#include <cmath>

namespace cv {
namespace omni {
namespace detail {

bool projectToEssential(const Matx33d& F, Matx33d& E, bool closedForm);

namespace {

// x <- (L L')^-1 x for the lower-triangular 9 x 9 L, by the two substitutions written out (Eigen's LLT::solve ran
// them as dynamic-size blocks: a third of essentialFromRays' instructions).
inline void choleskySolve(const Eigen::Matrix<double, 9, 9>& L, Eigen::Matrix<double, 9, 1>& x)
{
    for (int i = 0; i < 9; ++i) {
        double v = x(i);
        for (int j = 0; j < i; ++j)
            v -= L(i, j) * x(j);
        x(i) = v / L(i, i);
    }
    for (int i = 8; i >= 0; --i) {
        double v = x(i);
        for (int j = i + 1; j < 9; ++j)
            v -= L(j, i) * x(j);
        x(i) = v / L(i, i);
    }
}

// The unit eigenvector of the smallest eigenvalue of the 9x9 A'A (lower triangle filled). Inverse iteration with
// a Cholesky factor of A'A + mu I (mu tiny, so that an exactly singular A'A factors too): every step multiplies
// the error by (lambda0 + mu) / (lambda1 + mu), so a well-determined E converges in a few steps, about ten times
// faster than a full 9x9 eigen decomposition (which remains the fall-back). False when the null space is not
// one-dimensional (the rays do not determine E).
bool smallestEigenvector(Eigen::Matrix<double, 9, 9>& AtA, Eigen::Matrix<double, 9, 1>& e)
{
    AtA.triangularView<Eigen::StrictlyUpper>() = AtA.transpose();
    const double tr = AtA.trace();
    if (!(tr > 0) || !std::isfinite(tr))
        return false;
    Eigen::Matrix<double, 9, 9> S = AtA;
    S.diagonal().array() += 1e-13 * tr;
    Eigen::LLT<Eigen::Matrix<double, 9, 9>> llt(S);
    if (llt.info() == Eigen::Success) {
        const Eigen::Matrix<double, 9, 9> L = llt.matrixL();
        e << 0.41, 0.29, 0.33, -0.27, 0.35, 0.31, 0.30, -0.34, 0.36; // generic start
        bool converged = false;
        // Up to 64 steps: with noisy rays the ratio of the two smallest eigenvalues is often 0.3 to 0.7 (about 5 % of
        // the speed benchmark's calls took 33 or more steps), and a step costs about 1/200 of the fall-back's
        // instructions.
        for (int it = 0; it < 64 && !converged; ++it) {
            Eigen::Matrix<double, 9, 1> next = e;
            choleskySolve(L, next);
            const double nn = next.norm();
            if (!(nn > 0) || !std::isfinite(nn))
                break;
            next /= nn;
            converged = std::min((next - e).squaredNorm(), (next + e).squaredNorm()) < 1e-24;
            e = next;
        }
        if (converged) {
            // The second smallest eigenvalue, by inverse iteration orthogonal to e: near zero = degenerate.
            Eigen::Matrix<double, 9, 1> f;
            f << 0.3, -0.25, 0.4, 0.35, -0.3, 0.28, -0.37, 0.32, 0.29;
            for (int it = 0; it < 3; ++it) {
                f -= e * e.dot(f);
                choleskySolve(L, f);
                f -= e * e.dot(f);
                const double nf = f.norm();
                if (!(nf > 0) || !std::isfinite(nf))
                    return false;
                f /= nf;
            }
            return f.dot(AtA * f) > 1e-14 * tr;
        }
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> eig(AtA);
    if (eig.info() != Eigen::Success)
        return false;
    if (!(eig.eigenvalues()(1) > 1e-14 * std::max(eig.eigenvalues()(8), 1e-300)))
        return false;
    e = eig.eigenvectors().col(0);
    return true;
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
