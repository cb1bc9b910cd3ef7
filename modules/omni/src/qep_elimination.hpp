// The small eigenproblem inside the QEPs of Micusik and Pajdla (CVPR 2003, eq. 8): D2 and D3 touch only K of
// the N columns (K = 6 of 15 in the two-parameter model, 5 of 9 in the one-parameter model), and D3 only one.
// Eliminating the N - K columns that carry no lambda leaves a K x K QEP whose quadratic term has rank one: its
// determinant is a polynomial of degree K + 1 in lambda, solved on the interval of valid lenses instead of the
// eigenvalues of the 2N x 2N companion pencil.
#ifndef OMNI_SRC_QEP_ELIMINATION_HPP
#define OMNI_SRC_QEP_ELIMINATION_HPP

#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/QR>

#include "real_roots.hpp"

#include <cmath>
#include <complex>

#if defined(__GNUC__) || defined(__clang__)
#define OMNI_FLATTEN __attribute__((flatten))
#else
#define OMNI_FLATTEN
#endif

namespace cv {
namespace omni {
namespace detail {

/** The lambda-free unknowns of the QEP eliminated: QR of A (false when A is rank deficient, a degenerate sample), and
C = Q' [B0 B1 b2]. */
template <int N, int K>
bool eliminateLambdaFree(const Eigen::Matrix<double, N, N - K>& A, const Eigen::Matrix<double, N, K>& B0,
                         const Eigen::Matrix<double, N, K>& B1, const Eigen::Matrix<double, N, 1>& b2,
                         Eigen::HouseholderQR<Eigen::Matrix<double, N, N - K>>& qr,
                         Eigen::Matrix<double, N, 2 * K + 1>& C)
{
    constexpr int M = N - K;
    qr.compute(A);
    const auto& QR = qr.matrixQR();
    double dmax = 0.0, dmin = HUGE_VAL;
    for (int i = 0; i < M; ++i) {
        dmax = std::max(dmax, std::abs(QR(i, i)));
        dmin = std::min(dmin, std::abs(QR(i, i)));
    }
    if (!(dmin > 1e-12 * dmax))
        return false;
    C.template leftCols<K>() = B0;
    C.template middleCols<K>(K) = B1;
    C.col(2 * K) = b2;
    // C <- Q' C = H_{M-1} ... H_0 C, H_k = I - tau_k v_k v_k' (v_k = (0..0, 1, QR(k+1.., k))), by hand: Eigen's
    // Householder sequence runs each reflection as a dynamic-size product, a call per column block.
    for (int k = 0; k < M; ++k) {
        const double tau = qr.hCoeffs()(k);
        for (int col = 0; col < 2 * K + 1; ++col) {
            double dot = C(k, col);
            for (int i = k + 1; i < N; ++i)
                dot += QR(i, k) * C(i, col);
            dot *= tau;
            C(k, col) -= dot;
            for (int i = k + 1; i < N; ++i)
                C(i, col) -= dot * QR(i, k);
        }
    }
    return true;
}

/** G(lambda) = Nt (B0 + lambda B1 + lambda^2 b2 e_q') from the bottom K rows of C = Q' [B0 B1 b2]: its determinant
vanishes at the eigenvalues. */
template <int N, int K>
Eigen::Matrix<double, K, K> eliminatedPencil(const Eigen::Matrix<double, N, 2 * K + 1>& C, int q, double l)
{
    const auto Cb = C.template bottomRows<K>();
    Eigen::Matrix<double, K, K> g = Cb.template leftCols<K>() + l * Cb.template middleCols<K>(K);
    g.col(q) += (l * l) * Cb.col(2 * K);
    return g;
}

/** The roots of det G in (lo, hi) (see solveEliminatedQep) into real[], at most K + 1; -1 when G is singular for every
lambda or det G is not finite. */
template <int N, int K>
int rootsOfEliminatedPencil(const Eigen::Matrix<double, N, 2 * K + 1>& C, int q, double lo, double hi, double imagTol,
                            double* real)
{
    // det G on [lo, hi] as a polynomial in t, lambda = mid + half t: its values at the Chebyshev points, each
    // against Hadamard's bound (the product of the column norms) to tell a singular QEP (every lambda a root).
    constexpr int D = K + 1;
    const double mid = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
    double f[D + 1], c[D + 1];
    double fmax = 0.0, relmax = 0.0;
    for (int k = 0; k <= D; ++k) {
        const Eigen::Matrix<double, K, K> g = eliminatedPencil<N, K>(C, q, mid + half * chebyshevNode<D>(k));
        f[k] = g.determinant();
        if (!std::isfinite(f[k]))
            return -1;
        double bound = 1.0;
        for (int j = 0; j < K; ++j)
            bound *= g.col(j).norm();
        fmax = std::max(fmax, std::abs(f[k]));
        relmax = std::max(relmax, bound > 0 ? std::abs(f[k]) / bound : 0.0);
    }
    if (!(fmax > 0) || !(relmax > 1e-13))
        return -1;
    for (double& fk : f)
        fk /= fmax;
    chebyshevInterpolation<D>(f, c);

    double t[D], crit[D - 1];
    int nCrit = 0;
    const int nt = realRootsInUnitInterval<D>(c, t, imagTol > 0 ? crit : nullptr, &nCrit);
    int nReal = 0;
    for (int k = 0; k < nt; ++k)
        real[nReal++] = mid + half * t[k];
    // Nearly real pairs: at the local minima of |det| on the real line (one per pair, once).
    std::complex<double> pairs[D - 1];
    int nPairs = 0;
    for (int k = 0; k < (imagTol > 0 ? nCrit : 0); ++k) {
        std::complex<double> z;
        if (!nearlyRealPair<D>(c, crit[k], z))
            continue;
        const double re = mid + half * z.real(), im = half * z.imag();
        bool seen = false;
        for (int j = 0; j < nPairs; ++j)
            seen = seen || std::abs(z - pairs[j]) <= 1e-9;
        if (seen || !(re > lo && re < hi) || !(im > 0) || im > imagTol * std::max(1.0, std::abs(re)) ||
            nReal == D)
            continue;
        pairs[nPairs++] = z;
        real[nReal++] = re;
    }
    return nReal;
}

/** The unit null vector [x; y] of the QEP at the root re: y the null vector of G(re), x the lambda-free unknowns by
back-substitution. False when it is not finite. */
template <int N, int K>
bool eliminatedNullVector(const Eigen::HouseholderQR<Eigen::Matrix<double, N, N - K>>& qr,
                          const Eigen::Matrix<double, N, 2 * K + 1>& C, int q, double re, Eigen::Matrix<double, N, 1>& h)
{
    constexpr int M = N - K;
    // Full-pivoting LU, G Pq = Pp^-1 L U with |U_ii| decreasing (cheaper than an SVD): the null vector solves U z = 0
    // with z_K = 1 (U_KK ~ 0), y = Pq z.
    const Eigen::FullPivLU<Eigen::Matrix<double, K, K>> lu(eliminatedPencil<N, K>(C, q, re));
    const auto& U = lu.matrixLU();
    Eigen::Matrix<double, K, 1> z;
    z(K - 1) = 1.0;
    for (int i = K - 2; i >= 0; --i)
        z(i) = U(i, i) != 0 ? -U.row(i).tail(K - 1 - i).dot(z.tail(K - 1 - i)) / U(i, i) : 0.0;
    const Eigen::Matrix<double, K, 1> y = lu.permutationQ() * z;
    // Back-substitution for the lambda-free unknowns: R x = -(Q' B(lambda) y)_top.
    Eigen::Matrix<double, M, 1> rhs = C.template topRows<M>().template leftCols<K>() * y +
                                       re * (C.template topRows<M>().template middleCols<K>(K) * y) +
                                       (re * re * y(q)) * C.template topRows<M>().col(2 * K);
    Eigen::Matrix<double, M, 1> x =
        -qr.matrixQR().template topLeftCorner<M, M>().template triangularView<Eigen::Upper>().solve(rhs);
    h.template head<M>() = x;
    h.template tail<K>() = y;
    const double nh = h.norm();
    if (!(nh > 0) || !std::isfinite(nh))
        return false;
    h /= nh;
    return true;
}

/** Solves M(lambda) h = 0 for the square N x N matrix
    M(lambda) = [ A | B0 + lambda B1 + lambda^2 b2 e_q' ]      (columns permuted: A the N - K lambda-free ones)
for the real lambda in the open interval (lo, hi).

Elimination: A = Q [R; 0] (Householder QR). The last K rows of Q' (call them Nt) annihilate A, so
det M(lambda) = 0 iff G(lambda) y = 0 has a solution y != 0, G(lambda) = Nt (B0 + lambda B1 + lambda^2 b2 e_q')
(K x K). det G is a polynomial of degree K + 1 in lambda (the number of finite eigenvalues of the QEP), here
interpolated at K + 2 Chebyshev points of [lo, hi] (lo, hi finite) and solved there (real_roots.hpp): no Schur
iteration, no heap.
The null vector y at each lambda comes from a full-pivoting LU of G(lambda); the lambda-free unknowns follow by
back-substitution: x = -R^-1 (Q' (B0 + lambda B1 + lambda^2 b2 e_q') y)_top.

The lambdas returned: the real roots of det G in (lo, hi) (its sign changes; a tangency is not a root), and with
imagTol > 0 also the real parts of the nearly real pairs, |Im lambda| <= imagTol max(1, |Re lambda|), one per
pair: a root that noise split into a complex pair shows as a local minimum of |det G| on the real line, from which
Newton's method in the complex plane finds the pair (nearlyRealPair). A pair too far from the real axis to leave
a minimum there is not found (the eigenvalues of the pencil, the earlier method, found those too).
Returns how many were written to lambdas (at most K + 1); when vectors is non-null it receives, per lambda, the unit
null vector [x; y] (A-part first, then the K lambda columns). Returns 0 when A is rank deficient (degenerate
sample), when G is singular for every lambda (|det G| below 1e-13 of Hadamard's bound at every point) or when det G
is not finite. */
template <int N, int K>
int solveEliminatedQep(const Eigen::Matrix<double, N, N - K>& A, const Eigen::Matrix<double, N, K>& B0,
                       const Eigen::Matrix<double, N, K>& B1, const Eigen::Matrix<double, N, 1>& b2, int q,
                       double lo, double hi, double imagTol, double* lambdas, Eigen::Matrix<double, N, 1>* vectors)
{
    Eigen::HouseholderQR<Eigen::Matrix<double, N, N - K>> qr(N, N - K);
    Eigen::Matrix<double, N, 2 * K + 1> C;
    if (!eliminateLambdaFree<N, K>(A, B0, B1, b2, qr, C))
        return 0;
    double real[K + 1];
    const int nReal = rootsOfEliminatedPencil<N, K>(C, q, lo, hi, imagTol, real);
    int count = 0;
    for (int k = 0; k < nReal; ++k) {
        lambdas[count] = real[k];
        if (vectors && !eliminatedNullVector<N, K>(qr, C, q, real[k], vectors[count]))
            continue;
        ++count;
    }
    return count;
}

/** Row k of the square QEP (one row per correspondence, n == N) from that row's coefficients of lambda^0, lambda^1
and lambda^2 (qepRowTwoParameter, qepRowOneParameter): d1 in M0, d2 in M1, and in m2 the one entry of d3 that is not
zero, at F33 (column 8 in both solvers' order of the unknowns). */
template <int N>
inline void setSquareQepRow(int k, const double* d1, const double* d2, const double* d3, Eigen::Matrix<double, N, N>& M0,
                            Eigen::Matrix<double, N, N>& M1, Eigen::Matrix<double, N, 1>& m2)
{
    for (int c = 0; c < N; ++c) {
        M0(k, c) = d1[c];
        M1(k, c) = d2[c];
    }
    m2(k) = d3[8];
}

/** solveEliminatedQep on the QEP (M0 + lambda M1 + lambda^2 m2 e') h = 0 in its natural column order, as both
solvers build it: M1 is non-zero only in the columns lambdaCols, the quadratic term only in column lambdaCols[q],
and freeCols are the other N - K. lambdas as solveEliminatedQep; vectors (when non-null) receive h in the natural
order. Compiled flat (GCC's flatten: Eigen's QR, LU and products and the root finder inlined into it; the same bits):
the 9-point solve takes 18 % fewer instructions (callgrind), findOmniEssential 5.7 % fewer. */
template <int N, int K>
OMNI_FLATTEN int solveColumnStructuredQep(const Eigen::Matrix<double, N, N>& M0, const Eigen::Matrix<double, N, N>& M1,
                                          const Eigen::Matrix<double, N, 1>& m2, const int (&freeCols)[N - K],
                                          const int (&lambdaCols)[K], int q, double lo, double hi, double imagTol,
                                          double* lambdas, Eigen::Matrix<double, N, 1>* vectors)
{
    Eigen::Matrix<double, N, N - K> A;
    Eigen::Matrix<double, N, K> B0, B1;
    for (int c = 0; c < N - K; ++c)
        A.col(c) = M0.col(freeCols[c]);
    for (int c = 0; c < K; ++c) {
        B0.col(c) = M0.col(lambdaCols[c]);
        B1.col(c) = M1.col(lambdaCols[c]);
    }
    Eigen::Matrix<double, N, 1> v[K + 1];
    const int found = solveEliminatedQep<N, K>(A, B0, B1, m2, q, lo, hi, imagTol, lambdas, vectors ? v : nullptr);
    for (int j = 0; vectors && j < found; ++j) {
        for (int c = 0; c < N - K; ++c)
            vectors[j](freeCols[c]) = v[j](c);
        for (int c = 0; c < K; ++c)
            vectors[j](lambdaCols[c]) = v[j](N - K + c);
    }
    return found;
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
