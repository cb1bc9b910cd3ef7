// The small eigenproblem inside the QEPs of Micusik and Pajdla (CVPR 2003, eq. 8): D2 and D3 touch only K of
// the N columns (K = 6 of 15 in the two-parameter model, 5 of 9 in the one-parameter model), and D3 only one.
// Eliminating the N - K columns that carry no lambda leaves a K x K QEP whose quadratic term has rank one, i.e.
// a (K + 1) x (K + 1) generalised eigenproblem instead of the 2N x 2N companion pencil.
#ifndef OMNI_SRC_QEP_ELIMINATION_HPP
#define OMNI_SRC_QEP_ELIMINATION_HPP

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>

#include "real_roots.hpp"

#include <cmath>

namespace cv {
namespace omni {
namespace detail {

/** Solves M(lambda) h = 0 for the square N x N matrix
    M(lambda) = [ A | B0 + lambda B1 + lambda^2 b2 e_q' ]      (columns permuted: A the N - K lambda-free ones)
for the real lambda in the open interval (lo, hi).

Elimination: A = Q [R; 0] (Householder QR). The last K rows of Q' (call them Nt) annihilate A, so
det M(lambda) = 0 iff Nt (B0 + lambda B1 + lambda^2 b2 e_q') y = 0 has a solution y != 0. With z = lambda y_q
this is the linear pencil of size K + 1
    [-Nt B0  0] [y]          [Nt B1  Nt b2] [y]
    [  0     1] [z] = lambda [ e_q'    0  ] [z]
(det is of degree K + 1 in lambda, the number of finite eigenvalues of the original QEP).
The lambda-free unknowns follow by back-substitution: x = -R^-1 (Q' (B0 + lambda B1 + lambda^2 b2 e_q') y)_top.

The real eigenvalues, two ways:
- imagTol > 0: the eigenvalues of the pencil (Eigen's real Schur form of its standard form), those with
  |Im lambda| <= imagTol max(1, |Re lambda|) (the real part is taken, once per complex pair): a root that noise
  split into a nearly real pair is kept.
- imagTol == 0: the real roots of det Nt (B0 + lambda B1 + lambda^2 b2 e_q'), a polynomial of degree K + 1,
  interpolated at K + 2 Chebyshev points of [lo, hi] (lo, hi finite) and solved by real_roots.hpp: cheaper (no
  Schur iteration), and only sign changes of det (a tangency, a pair with vanishing imaginary part, is not a root).
In both cases the null vector at each real lambda comes from a full-pivoting LU of the K x K matrix above.
Returns how many were written to lambdas (at most K + 1); when vectors is non-null it receives, per eigenvalue,
the unit null vector [x; y] (A-part first, then the K lambda columns). Returns 0 when A is rank deficient
(degenerate sample) or the pencil singular. Everything is fixed-size: no heap allocation. */
template <int N, int K>
int solveEliminatedQep(const Eigen::Matrix<double, N, N - K>& A, const Eigen::Matrix<double, N, K>& B0,
                       const Eigen::Matrix<double, N, K>& B1, const Eigen::Matrix<double, N, 1>& b2, int q,
                       double lo, double hi, double imagTol, double* lambdas, Eigen::Matrix<double, N, 1>* vectors)
{
    constexpr int M = N - K;
    typedef Eigen::Matrix<double, K + 1, K + 1> Pencil;
    Eigen::HouseholderQR<Eigen::Matrix<double, N, M>> qr(A);
    const auto& QR = qr.matrixQR();
    double dmax = 0.0, dmin = HUGE_VAL;
    for (int i = 0; i < M; ++i) {
        dmax = std::max(dmax, std::abs(QR(i, i)));
        dmin = std::min(dmin, std::abs(QR(i, i)));
    }
    if (!(dmin > 1e-12 * dmax))
        return 0;

    Eigen::Matrix<double, N, 2 * K + 1> C;
    C.template leftCols<K>() = B0;
    C.template middleCols<K>(K) = B1;
    C.col(2 * K) = b2;
    C.applyOnTheLeft(qr.householderQ().transpose());

    // G(lambda) = Nt (B0 + lambda B1 + lambda^2 b2 e_q'), whose determinant vanishes at the eigenvalues.
    const auto Cb = C.template bottomRows<K>();
    auto G = [&](double l) {
        Eigen::Matrix<double, K, K> g = Cb.template leftCols<K>() + l * Cb.template middleCols<K>(K);
        g.col(q) += (l * l) * Cb.col(2 * K);
        return g;
    };
    double real[K + 1];
    int nReal = 0;
    if (imagTol == 0) {
        constexpr int D = K + 1;
        const double mid = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
        double f[D + 1], c[D + 1], t[D];
        for (int k = 0; k <= D; ++k)
            f[k] = G(mid + half * chebyshevNode<D>(k)).determinant();
        chebyshevInterpolation<D>(f, c);
        double cmax = 0.0;
        for (double ci : c)
            cmax = std::max(cmax, std::abs(ci));
        if (!(cmax > 0) || !std::isfinite(cmax))
            return 0;
        for (double& ci : c)
            ci /= cmax;
        const int nt = realRootsInUnitInterval<D>(c, t);
        for (int k = 0; k < nt; ++k)
            real[nReal++] = mid + half * t[k];
    } else {
        Pencil P = Pencil::Zero(), Q = Pencil::Zero();
        P.template topLeftCorner<K, K>() = -Cb.template leftCols<K>();
        P(K, K) = 1.0;
        Q.template topLeftCorner<K, K>() = Cb.template middleCols<K>(K);
        Q.template topRightCorner<K, 1>() = Cb.col(2 * K);
        Q(K, q) = 1.0;

        // The pencil P v = lambda Q v as a standard eigenproblem, inverting the better conditioned of the two:
        // Q^-1 P (eigenvalues lambda) or P^-1 Q (eigenvalues 1 / lambda; P is singular when lambda = 0 is a root,
        // e.g. the equidistant lens b = 0 expanded at itself). Eigen's real QZ would do without the inverse but
        // allocates on the heap in its sweeps; the standard solver on fixed-size matrices does not.
        const Eigen::PartialPivLU<Pencil> luQ(Q), luP(P);
        // Conditioning proxy: the spread of the pivots (cheaper than rcond()).
        auto pivotRatio = [](const Eigen::PartialPivLU<Pencil>& lu) {
            const Eigen::Matrix<double, K + 1, 1> d = lu.matrixLU().diagonal().cwiseAbs();
            const double dmax = d.maxCoeff();
            return dmax > 0 ? d.minCoeff() / dmax : 0.0;
        };
        const double rq = pivotRatio(luQ), rp = pivotRatio(luP);
        if (!(std::max(rq, rp) > 1e-14))
            return 0;
        const bool inverted = rp > rq;
        const Pencil S = inverted ? Pencil(luP.solve(Q)) : Pencil(luQ.solve(P));
        // A non-finite S would make the Schur iteration fail, and EigenSolver::info() then asserts (in builds
        // without NDEBUG) instead of reporting it.
        if (!S.allFinite())
            return 0;
        Eigen::EigenSolver<Pencil> es;
        es.compute(S, false);
        if (es.info() != Eigen::Success)
            return 0;
        for (int k = 0; k < K + 1; ++k) {
            std::complex<double> l = es.eigenvalues()(k);
            if (inverted) {
                if (l == 0.0)
                    continue; // an infinite lambda
                l = 1.0 / l;
            }
            const double re = l.real(), im = l.imag();
            // A complex pair within the tolerance gives one candidate (its member with Im > 0).
            if (!std::isfinite(re) || !(re > lo && re < hi) || im < 0.0 ||
                std::abs(im) > imagTol * std::max(1.0, std::abs(re)))
                continue;
            real[nReal++] = re;
        }
    }

    int count = 0;
    for (int k = 0; k < nReal; ++k) {
        const double re = real[k];
        lambdas[count] = re;
        if (vectors) {
            // The null vector of G(lambda). Full-pivoting LU, G Pq = Pp^-1 L U with |U_ii| decreasing (cheaper than
            // an SVD: the 15-point solve 14 -> 10 us): the null vector solves U z = 0 with z_K = 1 (U_KK ~ 0),
            // y = Pq z.
            const Eigen::FullPivLU<Eigen::Matrix<double, K, K>> lu(G(re));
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
                -QR.template topLeftCorner<M, M>().template triangularView<Eigen::Upper>().solve(rhs);
            Eigen::Matrix<double, N, 1>& h = vectors[count];
            h.template head<M>() = x;
            h.template tail<K>() = y;
            const double nh = h.norm();
            if (!(nh > 0) || !std::isfinite(nh))
                continue;
            h /= nh;
        }
        ++count;
    }
    return count;
}

/** solveEliminatedQep on the QEP (M0 + lambda M1 + lambda^2 m2 e') h = 0 in its natural column order, as both
solvers build it: M1 is non-zero only in the columns lambdaCols, the quadratic term only in column lambdaCols[q],
and freeCols are the other N - K. lambdas as solveEliminatedQep; vectors (when non-null) receive h in the natural
order. */
template <int N, int K>
int solveColumnStructuredQep(const Eigen::Matrix<double, N, N>& M0, const Eigen::Matrix<double, N, N>& M1,
                             const Eigen::Matrix<double, N, 1>& m2, const int (&freeCols)[N - K],
                             const int (&lambdaCols)[K], int q, double lo, double hi, double imagTol, double* lambdas,
                             Eigen::Matrix<double, N, 1>* vectors)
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
