// The quadratic eigenvalue problem (A0 + lambda A1 + lambda^2 A2) v = 0 of Micusik and Pajdla (CVPR 2003,
// eq. 8), solved as MATLAB's polyeig: companion linearisation + real QZ (Tisseur and Meerbergen, SIAM Review
// 2001, section 3.4), with the eigenvalue scaling of Fan, Lin and Van Dooren (SIMAX 2004) for backward
// stability. The QZ is LAPACK's dggev (balancing, then QZ with a bounded number of sweeps): Eigen's RealQZ loops
// forever on some badly scaled pencils (its zero-chasing branch does not count as an iteration; the fuzzer found
// four such inputs, regressions/polyeig/qz_hang_*).
#include "opencv2/omni/polyeig.hpp"

#include <Eigen/Core>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <vector>

namespace cv {
namespace omni {

namespace {

// LAPACK (Fortran calling convention, the hidden lengths of the character arguments last).
extern "C" void dggev_(const char* jobvl, const char* jobvr, const int* n, double* a, const int* lda, double* b,
                       const int* ldb, double* alphar, double* alphai, double* beta, double* vl, const int* ldvl,
                       double* vr, const int* ldvr, double* work, const int* lwork, int* info, size_t jobvlLen,
                       size_t jobvrLen);

using Eigen::Index;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
typedef std::complex<double> Complex;

MatrixXd toEigen(InputArray input, const char* name, int& n)
{
    if (input.empty())
        CV_Error(Error::StsBadArg, format("polyeig: %s is empty", name));
    Mat m = input.getMat();
    if (m.dims != 2 || m.channels() != 1 || (m.depth() != CV_32F && m.depth() != CV_64F))
        CV_Error(Error::StsUnsupportedFormat,
                 format("polyeig: %s must be a 2-D single-channel CV_32F or CV_64F matrix (got type %s, %d dims)",
                        name, typeToString(m.type()).c_str(), m.dims));
    if (m.rows != m.cols)
        CV_Error(Error::StsBadSize, format("polyeig: %s must be square (got %d x %d)", name, m.rows, m.cols));
    if (n >= 0 && m.rows != n)
        CV_Error(Error::StsUnmatchedSizes,
                 format("polyeig: A0, A1, A2 must have the same size (%s is %d x %d, A0 is %d x %d)", name, m.rows,
                        m.cols, n, n));
    n = m.rows;
    Mat d;
    m.convertTo(d, CV_64F);
    if (!checkRange(d, true, nullptr, -DBL_MAX, DBL_MAX))
        CV_Error(Error::StsBadArg, format("polyeig: %s contains NaN or infinite values", name));
    MatrixXd e(n, n);
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
            e(i, j) = d.at<double>(i, j);
    return e;
}

// Backward error of an eigenpair: |P(lambda) v| / ((|A0| + |lambda| |A1| + |lambda|^2 |A2|) |v|).
double backwardError(const MatrixXd& A0, const MatrixXd& A1, const MatrixXd& A2, double n0, double n1, double n2,
                     Complex lambda, const VectorXcd& v)
{
    const double nv = v.norm();
    if (!(nv > 0))
        return std::numeric_limits<double>::infinity();
    const VectorXcd r = A0.cast<Complex>() * v + lambda * (A1.cast<Complex>() * v) +
                        (lambda * lambda) * (A2.cast<Complex>() * v);
    const double l = std::abs(lambda);
    const double denom = (n0 + l * n1 + l * l * n2) * nv;
    const double e = denom > 0 ? r.norm() / denom : r.norm() / nv;
    // A NaN error (QZ returns NaN vectors for some singular pencils) must lose every comparison.
    return std::isfinite(e) ? e : std::numeric_limits<double>::infinity();
}

// Unit vector with its largest entry real and positive, so that the eigenvector of a real eigenvalue is real.
VectorXcd normalizePhase(const VectorXcd& v)
{
    Index k = 0;
    v.cwiseAbs().maxCoeff(&k);
    const double mag = std::abs(v(k));
    if (!(mag > 0))
        return v;
    const Complex phase = std::conj(v(k)) / mag;
    VectorXcd u = v * (phase / mag);  // largest entry 1 first: the norm of tiny or huge vectors neither under- nor
    u(k) = Complex(u(k).real(), 0.0); // overflows
    return u / u.norm();
}

// The generalised eigenproblem L z = mu M z by LAPACK's dggev: alphas / betas are the eigenvalues (betas >= 0),
// Z the right eigenvectors (columns; complex pairs from dggev's real storage) when wantVectors.
void generalizedEigen(MatrixXd L, MatrixXd M, bool wantVectors, VectorXcd& alphas, Eigen::VectorXd& betas,
                      MatrixXcd& Z)
{
    const int m = static_cast<int>(L.rows());
    Eigen::VectorXd alphar(m), alphai(m);
    betas.resize(m);
    MatrixXd VR(wantVectors ? m : 1, wantVectors ? m : 1);
    const int one = 1, ldvr = static_cast<int>(VR.rows());
    double vl = 0, query = 0;
    int lwork = -1, info = 0;
    const char jobvl = 'N', jobvr = wantVectors ? 'V' : 'N';
    dggev_(&jobvl, &jobvr, &m, L.data(), &m, M.data(), &m, alphar.data(), alphai.data(), betas.data(), &vl, &one,
           VR.data(), &ldvr, &query, &lwork, &info, 1, 1);
    lwork = std::max(static_cast<int>(query), 8 * m + 16);
    std::vector<double> work(static_cast<size_t>(lwork));
    dggev_(&jobvl, &jobvr, &m, L.data(), &m, M.data(), &m, alphar.data(), alphai.data(), betas.data(), &vl, &one,
           VR.data(), &ldvr, work.data(), &lwork, &info, 1, 1);
    if (info != 0)
        CV_Error(Error::StsNoConv, format("polyeig: the QZ iteration did not converge (n = %d, LAPACK dggev info %d)",
                                          m / 2, info));
    alphas.resize(m);
    for (int k = 0; k < m; ++k)
        alphas(k) = Complex(alphar(k), alphai(k));
    if (!wantVectors)
        return;
    // A complex pair (alphai(k) > 0, then its conjugate): v_k = VR(:, k) + i VR(:, k + 1), v_k+1 its conjugate.
    Z.resize(m, m);
    for (int k = 0; k < m; ++k) {
        if (alphai(k) == 0.0 || k + 1 == m) {
            Z.col(k) = VR.col(k).cast<Complex>();
        } else {
            for (int i = 0; i < m; ++i) {
                Z(i, k) = Complex(VR(i, k), VR(i, k + 1));
                Z(i, k + 1) = Complex(VR(i, k), -VR(i, k + 1));
            }
            ++k;
        }
    }
}

/** Divides the three coefficients by their largest entry (the eigenpairs are unchanged, and the norms below do not
overflow: entries near DBL_MAX made them inf, and QZ on a non-finite pencil never terminates), then sets to zero the
entries below 1e-32 of their matrix's largest or below 1e-150 of the largest of all: far below the rounding level of
any backward-stable solver (eps times the pencil's norm), they would make QZ iterate on subnormal numbers (fuzzed:
5e-324, or 1 beside 6e306). Returns the largest entry. */
double normalizeCoefficients(MatrixXd& A0, MatrixXd& A1, MatrixXd& A2)
{
    const double amax = std::max({A0.cwiseAbs().maxCoeff(), A1.cwiseAbs().maxCoeff(), A2.cwiseAbs().maxCoeff()});
    if (amax > 0) {
        A0 /= amax;
        A1 /= amax;
        A2 /= amax;
    }
    for (MatrixXd* A : {&A0, &A1, &A2}) {
        const double floor = std::max(1e-150, 1e-32 * A->cwiseAbs().maxCoeff());
        *A = A->unaryExpr([floor](double x) { return std::abs(x) < floor ? 0.0 : x; });
    }
    return amax;
}

/** Fan-Lin-Van Dooren scaling of the coefficients of norms n0, n1, n2: lambda = gamma mu and the pencil times delta
make the three comparable in norm; (1, 1) when the norms are too far apart to balance (e.g. 1e-300 vs 1). */
void balancingScale(double n0, double n1, double n2, double& gamma, double& delta)
{
    gamma = 1.0;
    delta = 1.0;
    if (n0 > 0 && n2 > 0) {
        gamma = std::sqrt(n0 / n2);
        delta = 2.0 / (n0 + gamma * n1);
        if (!(std::isfinite(gamma) && gamma > 0 && std::isfinite(delta) && delta > 0 &&
              std::isfinite(gamma * gamma * delta) && std::isfinite(gamma * delta))) {
            gamma = 1.0;
            delta = 1.0;
        }
    }
}

/** The eigenvalues lambda = gamma alpha / beta of the scaled pencil; infinite (and flagged) where beta is at the
rounding level of the (unit-size) right-hand pencil, of norm normM and size m. */
void eigenvaluesOf(const VectorXcd& alphas, const Eigen::VectorXd& betas, double gamma, double normM, Index m,
                   std::vector<Complex>& lambdas, std::vector<bool>& infinite)
{
    const double infTol = 10.0 * static_cast<double>(m) * std::numeric_limits<double>::epsilon() * normM;
    lambdas.assign(static_cast<size_t>(m), Complex());
    infinite.assign(static_cast<size_t>(m), false);
    for (Index k = 0; k < m; ++k) {
        const double beta = betas(k);
        if (std::abs(beta) <= infTol * std::max(1.0, std::abs(alphas(k)))) {
            infinite[k] = true;
            lambdas[k] = Complex(std::numeric_limits<double>::infinity(), 0.0);
        } else {
            Complex mu = alphas(k) / beta;
            lambdas[k] = gamma * mu;
        }
    }
}

/** The eigenvector of a finite eigenvalue lambda from the companion vector z = [lambda v; v]: the half with the
smaller backward error, or, where that error is not below 1e-12 (multiple eigenvalues can spoil QZ's
back-substitution), the null vector of P(lambda) when it is better. */
VectorXcd finiteEigenvector(const MatrixXd& A0, const MatrixXd& A1, const MatrixXd& A2, double n0, double n1,
                            double n2, const Complex& lambda, const VectorXcd& z)
{
    const Index n = A0.rows();
    const VectorXcd top = z.head(n), bottom = z.tail(n);
    const double eTop = backwardError(A0, A1, A2, n0, n1, n2, lambda, top);
    const double eBottom = backwardError(A0, A1, A2, n0, n1, n2, lambda, bottom);
    VectorXcd v = eTop < eBottom ? top : bottom;
    const double e = std::min(eTop, eBottom);
    if (!(e < 1e-12)) {
        const MatrixXcd P = A0.cast<Complex>() + lambda * A1.cast<Complex>() + (lambda * lambda) * A2.cast<Complex>();
        Eigen::JacobiSVD<MatrixXcd> svd(P, Eigen::ComputeFullV);
        const VectorXcd w = svd.matrixV().col(n - 1);
        if (backwardError(A0, A1, A2, n0, n1, n2, lambda, w) < e)
            v = w;
    }
    return v;
}

} // namespace

void polyeig(InputArray A0_, InputArray A1_, InputArray A2_, OutputArray eigenvalues, OutputArray eigenvectors)
{
    int n = -1;
    MatrixXd A0 = toEigen(A0_, "A0", n);
    MatrixXd A1 = toEigen(A1_, "A1", n);
    MatrixXd A2 = toEigen(A2_, "A2", n);
    const double amax = normalizeCoefficients(A0, A1, A2);
    const double n0 = A0.norm(), n1 = A1.norm(), n2 = A2.norm();
    double gamma, delta;
    balancingScale(n0, n1, n2, gamma, delta);

    // First companion form: [-A1 -A0; I 0] z = mu [A2 0; 0 I] z with z = [mu v; v].
    const Index m = 2 * static_cast<Index>(n);
    MatrixXd L = MatrixXd::Zero(m, m), M = MatrixXd::Zero(m, m);
    L.topLeftCorner(n, n) = -(gamma * delta) * A1;
    L.topRightCorner(n, n) = -delta * A0;
    L.bottomLeftCorner(n, n).setIdentity();
    M.topLeftCorner(n, n) = (gamma * gamma * delta) * A2;
    M.bottomRightCorner(n, n).setIdentity();
    if (!L.allFinite() || !M.allFinite())
        CV_Error(Error::StsOutOfRange,
                 format("polyeig: the coefficients cannot be balanced in double precision (norms %g, %g, %g after "
                        "dividing by the largest entry %g)", n0, n1, n2, amax));

    const bool wantVectors = eigenvectors.needed();
    VectorXcd alphas;
    Eigen::VectorXd betas;
    MatrixXcd Z;
    generalizedEigen(L, M, wantVectors, alphas, betas, Z);
    std::vector<Complex> lambdas;
    std::vector<bool> infinite;
    eigenvaluesOf(alphas, betas, gamma, M.norm(), m, lambdas, infinite);
    Mat values(static_cast<int>(m), 1, CV_64FC2);
    for (Index k = 0; k < m; ++k)
        values.at<Vec2d>(static_cast<int>(k)) = Vec2d(lambdas[k].real(), infinite[k] ? 0.0 : lambdas[k].imag());
    values.copyTo(eigenvalues);
    if (!wantVectors)
        return;

    // Null vectors of A2 for the infinite eigenvalues (QZ gives none for them), smallest singular values first.
    Eigen::JacobiSVD<MatrixXd> svdA2;
    bool haveSvdA2 = false;
    int infCount = 0;
    Mat vectors(n, static_cast<int>(m), CV_64FC2);
    for (Index k = 0; k < m; ++k) {
        VectorXcd v;
        if (infinite[k]) {
            if (!haveSvdA2) {
                svdA2.compute(A2, Eigen::ComputeFullV);
                haveSvdA2 = true;
            }
            // Singular values are sorted in decreasing order: the last columns of V span the null space.
            const Index col = n - 1 - (infCount % n);
            ++infCount;
            v = svdA2.matrixV().col(col).cast<Complex>();
        } else {
            v = finiteEigenvector(A0, A1, A2, n0, n1, n2, lambdas[k], Z.col(k));
        }
        v = normalizePhase(v);
        if (!v.allFinite())
            CV_Error(Error::StsNoConv,
                     format("polyeig: no finite eigenvector found for eigenvalue %d (lambda = %g%+gi); the pencil is "
                            "singular or too badly scaled", static_cast<int>(k), lambdas[k].real(), lambdas[k].imag()));
        for (int i = 0; i < n; ++i)
            vectors.at<Vec2d>(i, static_cast<int>(k)) = Vec2d(v(i).real(), v(i).imag());
    }
    vectors.copyTo(eigenvectors);
}

} // namespace omni
} // namespace cv
