// The real roots of a polynomial of small degree within (-1, 1), for the lens solvers' eliminated QEPs
// (qep_elimination.hpp): det of the small QEP is a polynomial of degree 6 in b (9 points) or 7 in a (15 points), and
// only its roots on the valid lenses matter. Cheaper than the eigenvalues of the companion pencil (no Schur
// iteration, no heap).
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
#include <complex>

namespace cv {
namespace omni {
namespace detail {

//! p(t) = c[0] + c[1] t + ... + c[degree] t^degree by Horner's rule.
inline double evalPolynomial(const double* c, int degree, double t)
{
    double v = c[degree];
    for (int i = degree - 1; i >= 0; --i)
        v = v * t + c[i];
    return v;
}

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

/** The real roots of p(t) = c[0] + ... + c[D] t^D in the open interval (-1, 1), increasing, written to roots
(room for D); returns how many. A root is a sign change of p between two consecutive critical points (or the ends
of the interval), refined to about machine precision. critical (optional, room for D - 1): the critical points of p
in (-1, 1) (the real roots of p' found on the way), increasing, their count in *nCritical. */
template <int D>
int realRootsInUnitInterval(const double (&c)[D + 1], double* roots, double* critical = nullptr,
                            int* nCritical = nullptr)
{
    static_assert(D >= 1 && D <= 12, "small degrees only");
    // Level j is the derivative of p of order D - j, of degree j; its coefficients are c[i + m] (i + m)! / i!.
    double levelRoots[D]; // the roots found at the level below, increasing
    int nLevel = 0;
    for (int j = 1; j <= D; ++j) {
        if (j == D && critical) {
            for (int k = 0; k < nLevel; ++k)
                critical[k] = levelRoots[k];
            *nCritical = nLevel;
        }
        const int m = D - j;
        double d[D + 1];
        for (int i = 0; i <= j; ++i) {
            double f = 1.0;
            for (int k = i + 1; k <= i + m; ++k)
                f *= k;
            d[i] = c[i + m] * f;
        }
        auto valueAndSlope = [&](double t, double& v, double& dv) {
            v = d[j];
            dv = 0.0;
            for (int i = j - 1; i >= 0; --i) {
                dv = dv * t + v;
                v = v * t + d[i];
            }
        };
        auto magnitude = [&](double t) { // sum |d_i| |t|^i, the scale of Horner's rounding error
            double v = std::abs(d[j]);
            for (int i = j - 1; i >= 0; --i)
                v = v * std::abs(t) + std::abs(d[i]);
            return v;
        };
        // The critical points need only bracket the roots of the level above (a tangency is not reported anyway,
        // and nearlyRealPair refines its start); the roots of p go to the rounding of its evaluation.
        const double tol = j < D ? 1e-8 : 1e-15;
        // The brackets: -1, the critical points (the roots of the level below), 1.
        double ends[D + 1];
        int nEnds = 0;
        ends[nEnds++] = -1.0;
        for (int k = 0; k < nLevel; ++k)
            ends[nEnds++] = levelRoots[k];
        ends[nEnds++] = 1.0;
        int found = 0;
        double lo = ends[0], flo = evalPolynomial(d, j, lo);
        for (int k = 1; k < nEnds; ++k) {
            const double hi = ends[k], fhi = evalPolynomial(d, j, hi);
            if (flo != 0 && fhi != 0 && (flo < 0) != (fhi < 0)) {
                // Newton from the secant's root, each step kept inside the bracket [a, b] that holds the sign
                // change.
                const bool rising = flo < 0;
                double a = lo, b = hi, t = lo - flo * (hi - lo) / (fhi - flo);
                if (!(t > a && t < b))
                    t = 0.5 * (a + b);
                // Converged when f is within the rounding error of Horner's rule (then the step is noise).
                const double noise = 4 * j * DBL_EPSILON * magnitude(t);
                for (int it = 0; it < 100; ++it) {
                    double f, s;
                    valueAndSlope(t, f, s);
                    if (std::abs(f) <= noise)
                        break;
                    ((f < 0) == rising ? a : b) = t;
                    double next = s != 0 ? t - f / s : 0.5 * (a + b);
                    if (!(next > a && next < b))
                        next = 0.5 * (a + b);
                    const bool converged = std::abs(next - t) <= tol;
                    t = next;
                    if (converged || !(b - a > tol))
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
