// The real roots of a polynomial of small degree within (-1, 1), for the lens solvers' eliminated QEPs
// (qep_elimination.hpp): det of the small QEP is a polynomial of degree 6 in b (9 points) or 7 in a (15 points), and
// only its roots on the valid lenses matter. Cheaper than the eigenvalues of the companion pencil (no Schur
// iteration, no heap).
//
// Isolation by Descartes' rule of signs on the Bernstein basis, with halving (de Casteljau) until each interval has
// at most one sign change; each root found by Newton steps kept inside its bracket. Exact on the polynomial given;
// a double root without a sign change (a tangency: a complex pair with vanishing imaginary part) is not reported.
#ifndef OMNI_SRC_REAL_ROOTS_HPP
#define OMNI_SRC_REAL_ROOTS_HPP

#include <opencv2/core/cvdef.h>

#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>
#include <complex>

namespace cv {
namespace omni {
namespace detail {

//! The k-th of the D + 1 Chebyshev points of the first kind on [-1, 1], cos(pi (k + 1/2) / (D + 1)) (computed once).
template <int D>
inline double chebyshevNode(int k)
{
    static const std::array<double, D + 1> nodes = [] {
        std::array<double, D + 1> x{};
        for (int j = 0; j <= D; ++j)
            x[j] = std::cos(CV_PI * (j + 0.5) / (D + 1));
        return x;
    }();
    return nodes[k];
}

/** The monomial coefficients c[0..D] of the polynomial of degree D through the values f[k] at chebyshevNode<D>(k),
k = 0..D: its Chebyshev coefficients by the discrete cosine transform, then the monomials of T_0..T_D (well
conditioned for small D: |T_D coefficients| <= 2^(D-1)). */
template <int D>
inline void chebyshevInterpolation(const double (&f)[D + 1], double (&c)[D + 1])
{
    // W maps the values to the monomial coefficients, computed once.
    static const std::array<std::array<double, D + 1>, D + 1> W = [] {
        std::array<std::array<double, D + 1>, D + 1> T{}, w{}; // T[j][i]: coefficient of t^i in T_j
        T[0][0] = 1.0;
        if (D >= 1)
            T[1][1] = 1.0;
        for (int j = 2; j <= D; ++j)
            for (int i = 0; i <= j; ++i)
                T[j][i] = (i > 0 ? 2.0 * T[j - 1][i - 1] : 0.0) - T[j - 2][i];
        for (int k = 0; k <= D; ++k)
            for (int j = 0; j <= D; ++j) {
                // Chebyshev coefficient j of the value at node k, times the monomials of T_j.
                const double a = (j == 0 ? 1.0 : 2.0) / (D + 1) * std::cos(CV_PI * j * (k + 0.5) / (D + 1));
                for (int i = 0; i <= j; ++i)
                    w[i][k] += a * T[j][i];
            }
        return w;
    }();
    for (int i = 0; i <= D; ++i) {
        double v = 0.0;
        for (int k = 0; k <= D; ++k)
            v += W[i][k] * f[k];
        c[i] = v;
    }
}

namespace real_roots_impl {

constexpr int kMaxDepth = 40; //!< the finest subdivision: 2^-40 of (-1, 1)

//! Bernstein coefficients on [-1, 1] of the monomials: B[j][i] is coefficient j of t^i (computed once).
template <int D>
const std::array<std::array<double, D + 1>, D + 1>& bernsteinOfMonomials()
{
    static const std::array<std::array<double, D + 1>, D + 1> B = [] {
        double C[D + 1][D + 1] = {}; // binomials
        for (int n = 0; n <= D; ++n) {
            C[n][0] = 1.0;
            for (int k = 1; k <= n; ++k)
                C[n][k] = C[n - 1][k - 1] + (k < n ? C[n - 1][k] : 0.0);
        }
        std::array<std::array<double, D + 1>, D + 1> b{};
        // t = 2 s - 1: t^i = sum_k C(i, k) 2^k (-1)^(i - k) s^k, and s^k = sum_{j >= k} C(j, k) / C(D, k) B_j(s).
        for (int i = 0; i <= D; ++i)
            for (int k = 0; k <= i; ++k) {
                const double q = C[i][k] * std::ldexp(1.0, k) * ((i - k) % 2 ? -1.0 : 1.0);
                for (int j = k; j <= D; ++j)
                    b[j][i] += q * C[j][k] / C[D][k];
            }
        return b;
    }();
    return B;
}

//! Sign changes of b[0..n-1], zeros skipped.
inline int signChanges(const double* b, int n)
{
    int v = 0;
    double last = 0.0;
    for (int i = 0; i < n; ++i)
        if (b[i] != 0) {
            v += last != 0 && (b[i] < 0) != (last < 0) ? 1 : 0;
            last = b[i];
        }
    return v;
}

//! The one root of p(t) = c[0] + ... + c[D] t^D in (lo, hi), where p changes sign (plo = p(lo), phi = p(hi)): Newton
//! from the secant's root, each step kept inside the bracket that holds the sign change (bisection when a step would
//! leave it), until p is within the rounding error of Horner's rule.
template <int D>
double rootInBracket(const double (&c)[D + 1], double lo, double hi, double plo, double phi)
{
    const bool rising = plo < 0;
    double a = lo, b = hi, t = lo - plo * (hi - lo) / (phi - plo);
    if (!(t > a && t < b))
        t = 0.5 * (a + b);
    double magnitude = std::abs(c[D]); // sum |c_i| |t|^i: the scale of Horner's rounding error
    for (int i = D - 1; i >= 0; --i)
        magnitude = magnitude * std::abs(t) + std::abs(c[i]);
    const double noise = 4 * D * DBL_EPSILON * magnitude;
    for (int it = 0; it < 100; ++it) {
        double f = c[D], s = 0.0;
        for (int i = D - 1; i >= 0; --i) {
            s = s * t + f;
            f = f * t + c[i];
        }
        if (std::abs(f) <= noise)
            break;
        ((f < 0) == rising ? a : b) = t;
        double next = s != 0 ? t - f / s : 0.5 * (a + b);
        if (!(next > a && next < b))
            next = 0.5 * (a + b);
        const bool converged = std::abs(next - t) <= 1e-15;
        t = next;
        if (converged || !(b - a > 1e-15))
            break;
    }
    return t;
}

//! Isolation on [lo, hi] with the Bernstein coefficients b there: appends the roots in (lo, hi), increasing.
template <int D>
void isolate(const double (&c)[D + 1], const double (&b)[D + 1], double lo, double hi, int depth, double* roots,
             int& found)
{
    // Descartes' rule on the Bernstein basis: the sign changes of b bound the roots in (lo, hi) and have their parity.
    const int v = signChanges(b, D + 1);
    if (v == 0)
        return;
    if (v == 1 || depth == kMaxDepth) {
        // Exactly one root (or, below the resolution of the subdivision, a sign change or none).
        if (b[0] != 0 && b[D] != 0 && (b[0] < 0) != (b[D] < 0))
            roots[found++] = rootInBracket<D>(c, lo, hi, b[0], b[D]);
        return;
    }
    // De Casteljau at the midpoint: the coefficients of both halves; their common end is p(mid).
    double left[D + 1], right[D + 1], w[D + 1];
    std::copy(b, b + D + 1, w);
    for (int k = 0; k <= D; ++k) {
        left[k] = w[0];
        right[D - k] = w[D - k];
        for (int j = 0; j < D - k; ++j)
            w[j] = 0.5 * (w[j] + w[j + 1]);
    }
    const double mid = 0.5 * (lo + hi);
    isolate<D>(c, left, lo, mid, depth + 1, roots, found);
    if (left[D] == 0)
        roots[found++] = mid;
    isolate<D>(c, right, mid, hi, depth + 1, roots, found);
}

} // namespace real_roots_impl

/** The real roots of p(t) = c[0] + ... + c[D] t^D in the open interval (-1, 1), increasing, written to roots
(room for D); returns how many. Isolation by Descartes' rule on the Bernstein basis: the coefficients of p on an
interval, with no sign change, mean no root there, with one, exactly one (refined by rootInBracket); with more the
interval is halved (de Casteljau), down to 2^-kMaxDepth of (-1, 1), where a sign change of p between its ends is a
root and none is not (a tangency, or a complex pair that close to the axis). It replaced an isolation by derivatives
(the roots of p^(k) bracket those of p^(k-1)) that took 40 % of the 9-point solve: on that solver's polynomials of
the speed benchmark's data it finds the same roots in less than half the time, and perf_lens_solvers' 9-point solve
went from 4.6-5.1 to 3.4-4.5 us with the same candidates. critical (optional, room for D - 1): the critical points
of p in (-1, 1) (the real roots of p'), increasing, their count in *nCritical. */
template <int D>
int realRootsInUnitInterval(const double (&c)[D + 1], double* roots, double* critical = nullptr,
                            int* nCritical = nullptr)
{
    static_assert(D >= 1 && D <= 12, "small degrees only");
    using namespace real_roots_impl;
    const auto& B = bernsteinOfMonomials<D>();
    double b[D + 1];
    for (int j = 0; j <= D; ++j) {
        double v = 0.0;
        for (int i = 0; i <= D; ++i)
            v += B[j][i] * c[i];
        b[j] = v;
    }
    int found = 0;
    isolate<D>(c, b, -1.0, 1.0, 0, roots, found);
    if (critical) {
        *nCritical = 0;
        if constexpr (D >= 2) {
            double dc[D];
            for (int i = 0; i < D; ++i)
                dc[i] = (i + 1) * c[i + 1];
            *nCritical = realRootsInUnitInterval<D - 1>(dc, critical);
        }
    }
    return found;
}

/** A complex root near the real axis close to t0, a critical point of p where |p| has a local minimum above zero
(p(t0) p''(t0) > 0): there p ~ k ((t - x)^2 + y^2) for a pair x +- i y, so y^2 ~ 2 p(t0) / p''(t0). Newton's method in
the complex plane from t0 + i sqrt(2 p(t0) / p''(t0)) refines it. Returns false when t0 is no such minimum or
Newton does not converge; else z (Im z > 0). */
template <int D>
bool nearlyRealPair(const double (&c)[D + 1], double t0, std::complex<double>& z)
{
    double p = c[D], dp = 0.0, ddp = 0.0; // p, p', p''/2 at t0 by Horner
    for (int i = D - 1; i >= 0; --i) {
        ddp = ddp * t0 + dp;
        dp = dp * t0 + p;
        p = p * t0 + c[i];
    }
    if (!(p * ddp > 0))
        return false;
    z = std::complex<double>(t0, std::sqrt(p / ddp));
    for (int it = 0; it < 30; ++it) {
        std::complex<double> v = c[D], dv = 0.0;
        for (int i = D - 1; i >= 0; --i) {
            dv = dv * z + v;
            v = v * z + c[i];
        }
        if (dv == 0.0)
            return false;
        const std::complex<double> step = v / dv;
        z -= step;
        if (!(std::isfinite(z.real()) && std::isfinite(z.imag())))
            return false;
        if (std::abs(step) <= 1e-14 * std::max(1.0, std::abs(z))) {
            if (z.imag() < 0)
                z = std::conj(z);
            return true;
        }
    }
    return false;
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
