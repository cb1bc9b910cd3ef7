// The real roots of a polynomial of small degree within (-1, 1), for the 9-point solver's eliminated QEP
// (qep_elimination.hpp): det of the small QEP is a polynomial of degree 6 in b, and only its real roots on the valid
// lenses matter. Cheaper than the eigenvalues of the companion pencil (no Schur iteration, no heap).
//
// Isolation by derivatives: p is monotonic between consecutive real roots of p', so the roots of p^(k) bracket
// those of p^(k-1); from the linear p^(D-1) up to p each bracket with a sign change holds exactly one root, found
// by Newton steps kept inside the bracket (bisection when a step would leave it). Exact on the polynomial given;
// a double root without a sign change (a tangency: a complex pair with vanishing imaginary part) is not reported.
#ifndef OMNI_SRC_REAL_ROOTS_HPP
#define OMNI_SRC_REAL_ROOTS_HPP

#include <opencv2/core/cvdef.h>

#include <array>
#include <cfloat>
#include <cmath>

namespace cv {
namespace omni {
namespace detail {

//! p(t) = c[0] + c[1] t + ... + c[D] t^D by Horner's rule.
template <int D>
inline double evalPolynomial(const double* c, double t)
{
    double v = c[D];
    for (int i = D - 1; i >= 0; --i)
        v = v * t + c[i];
    return v;
}

//! The k-th of the D + 1 Chebyshev points of the first kind on [-1, 1], cos(pi (k + 1/2) / (D + 1)).
template <int D>
inline double chebyshevNode(int k)
{
    return std::cos(CV_PI * (k + 0.5) / (D + 1));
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

/** The real roots of p(t) = c[0] + ... + c[D] t^D in the open interval (-1, 1), increasing, written to roots
(room for D); returns how many. A root is a sign change of p between two consecutive critical points (or the ends
of the interval), refined to about machine precision. */
template <int D>
int realRootsInUnitInterval(const double (&c)[D + 1], double* roots)
{
    static_assert(D >= 1 && D <= 12, "small degrees only");
    // Level j is the derivative of p of order D - j, of degree j; its coefficients are c[i + m] (i + m)! / i!.
    double levelRoots[D]; // the roots found at the level below, increasing
    int nLevel = 0;
    for (int j = 1; j <= D; ++j) {
        const int m = D - j;
        double d[D + 1];
        for (int i = 0; i <= j; ++i) {
            double f = 1.0;
            for (int k = i + 1; k <= i + m; ++k)
                f *= k;
            d[i] = c[i + m] * f;
        }
        auto value = [&](double t) {
            double v = d[j];
            for (int i = j - 1; i >= 0; --i)
                v = v * t + d[i];
            return v;
        };
        auto magnitude = [&](double t) { // sum |d_i| |t|^i, the scale of Horner's rounding error
            double v = std::abs(d[j]);
            for (int i = j - 1; i >= 0; --i)
                v = v * std::abs(t) + std::abs(d[i]);
            return v;
        };
        auto slope = [&](double t) {
            double v = j * d[j];
            for (int i = j - 1; i >= 1; --i)
                v = v * t + i * d[i];
            return v;
        };
        // The brackets: -1, the critical points (the roots of the level below), 1.
        double ends[D + 1];
        int nEnds = 0;
        ends[nEnds++] = -1.0;
        for (int k = 0; k < nLevel; ++k)
            ends[nEnds++] = levelRoots[k];
        ends[nEnds++] = 1.0;
        int found = 0;
        double lo = ends[0], flo = value(lo);
        for (int k = 1; k < nEnds; ++k) {
            const double hi = ends[k], fhi = value(hi);
            if (flo != 0 && fhi != 0 && (flo < 0) != (fhi < 0)) {
                // Newton from the middle, each step kept inside the bracket [a, b] that holds the sign change.
                const bool rising = flo < 0;
                double a = lo, b = hi, t = 0.5 * (lo + hi);
                for (int it = 0; it < 100; ++it) {
                    const double f = value(t);
                    // Converged when f is within the rounding error of Horner's rule (then the step is noise).
                    if (std::abs(f) <= 4 * j * DBL_EPSILON * magnitude(t))
                        break;
                    ((f < 0) == rising ? a : b) = t;
                    const double s = slope(t);
                    double next = s != 0 ? t - f / s : 0.5 * (a + b);
                    if (!(next > a && next < b))
                        next = 0.5 * (a + b);
                    const bool converged = std::abs(next - t) <= 1e-15;
                    t = next;
                    if (converged || !(b - a > 1e-15))
                        break;
                }
                levelRoots[found++] = t;
            }
            if (fhi == 0 && k < nEnds - 1) // a root on a critical point (a tangency), once
                levelRoots[found++] = hi;
            lo = hi;
            flo = fhi;
        }
        nLevel = found;
    }
    for (int k = 0; k < nLevel; ++k)
        roots[k] = levelRoots[k];
    return nLevel;
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
