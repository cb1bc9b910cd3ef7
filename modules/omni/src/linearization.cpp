// The linearised ray of eq. (7) and the rows of D1, D2, D3 of eq. (8) (Micusik and Pajdla, CVPR 2003), for the
// two-parameter lens (15 unknowns h) and the one-parameter lens with the field-of-view prior (9 unknowns F).
// The table after eq. (8) is missing from the published text: the rows here are derived again by expanding
// q' F p with the linearised rays (linearization.hpp writes them out).
#include "linearization.hpp"
#include "epipolar_residual.hpp"

#include <cmath>

namespace cv {
namespace omni {
namespace detail {

namespace {

// The expansion lens at the radius r: theta = g = k r with k = a / (1 + b r^2) (the division lens,
// lens::DivisionLens::angleAndRate and angleOverRadius, and its validity rule, inDomain; and g < pi, where
// f = r cot(g) is infinite).
// Writes cos(theta) and k sinc(theta) = sin(theta) / r, which stays finite at r = 0, so that f = cos(theta) / (k sinc)
// and r^2 / sin^2(theta) = 1 / (k sinc)^2 hold at the centre as well (sin and cos by sinCosRayAngle, the
// residual's: libm's took most of the time here).
inline bool lensAt(double r, double a, double b, double& cosg, double& ksinc)
{
    double br2, g, dgdr;
    lens::DivisionLens::angleAndRate(r * r, r, a, b, br2, g, dgdr);
    if (!lens::DivisionLens::inDomain(br2, g, dgdr) || !(g < CV_PI))
        return false;
    const double k = lens::DivisionLens::angleOverRadius(r * r, a, b);
    double sing;
    sinCosRayAngle(g, sing, cosg);
    ksinc = k * (g < 1e-4 ? 1.0 - g * g / 6.0 : sing / g); // sinc(g), exact to rounding near 0 too
    return ksinc > 0.0 && std::isfinite(ksinc);
}

inline bool finiteRay(const LinearizedRay& p)
{
    return std::isfinite(p.w) && std::isfinite(p.s) && std::isfinite(p.t);
}

// The entries F11..F33 of a row of the QEP: the coefficients of lambda^0 (d1), lambda (d2) and lambda^2 (d3) in
// q' F p when the rays are (u, v, w + lambda c) of p and (U, V, W + lambda C) of q (lambda = a with c = s in the
// two-parameter model, lambda = b with c = t in the one-parameter one). d2 and d3 only where lambda enters; their
// other entries are the caller's.
inline void epipolarEntries(const LinearizedRay& p, double c, const LinearizedRay& q, double C, double* d1,
                            double* d2, double* d3)
{
    const double x = p.u, y = p.v, w = p.w;
    const double X = q.u, Y = q.v, W = q.w;
    d1[0] = X * x;  d1[1] = X * y;  d1[2] = X * w;
    d1[3] = Y * x;  d1[4] = Y * y;  d1[5] = Y * w;
    d1[6] = W * x;  d1[7] = W * y;  d1[8] = W * w;
    d2[2] = X * c;
    d2[5] = Y * c;
    d2[6] = C * x;
    d2[7] = C * y;
    d2[8] = C * w + W * c;
    d3[8] = C * c;
}

// D1, D2, D3 (n x cols) of the sample: row k from linearize(x, ray) of both points of correspondence idx[k] (k without
// idx) and row(p, q, d1, d2, d3). False when a point has no ray at the expansion point.
template <class Linearize, class Row>
bool buildQep(const Vec2d* x1, const Vec2d* x2, const int* idx, int n, int cols, const Linearize& linearize,
              const Row& row, Mat& D1, Mat& D2, Mat& D3)
{
    CV_Assert(x1 && x2 && n >= 0);
    D1.create(n, cols, CV_64F);
    D2.create(n, cols, CV_64F);
    D3.create(n, cols, CV_64F);
    for (int k = 0; k < n; ++k) {
        const int i = idx ? idx[k] : k;
        LinearizedRay p, q;
        if (!linearize(x1[i], p) || !linearize(x2[i], q))
            return false;
        row(p, q, D1.ptr<double>(k), D2.ptr<double>(k), D3.ptr<double>(k));
    }
    return true;
}

} // namespace

bool rayDepth(double r, double a, double b, double& f)
{
    double cosg, ks;
    if (!lensAt(r, a, b, cosg, ks))
        return false;
    f = cosg / ks;
    return std::isfinite(f);
}

bool linearizeTwoParameter(const Vec2d& x, double a0, double b0, LinearizedRay& p)
{
    const double r2 = x[0] * x[0] + x[1] * x[1];
    const double r = std::sqrt(r2);
    double cosg, ks;
    if (!lensAt(r, a0, b0, cosg, ks))
        return false;
    const double q = 1.0 + b0 * r2;
    const double f = cosg / ks;
    // df/dg = -r / sin^2 g, and dg/d(a, b) = (r / (1 + b0 r^2), -a0 r^3 / (1 + b0 r^2)^2) (the lens's
    // lens::DivisionLens::paramRates), written with k sinc g so that it holds at r = 0.
    const double fa = -1.0 / (q * ks * ks);
    const double fb = -(a0 * r2 / q) * fa;
    p.u = x[0];
    p.v = x[1];
    p.s = fa;
    p.t = fb;
    p.w = f - a0 * fa - b0 * fb;
    return finiteRay(p);
}

bool linearizeOneParameter(const Vec2d& x, double R, double thetaM, double b0, LinearizedRay& p)
{
    const double r2 = x[0] * x[0] + x[1] * x[1];
    const double r = std::sqrt(r2);
    const double a0 = lens::DivisionLens::aOfViewAngle(b0, R, thetaM);
    double cosg, ks;
    if (!lensAt(r, a0, b0, cosg, ks))
        return false;
    const double q = 1.0 + b0 * r2;
    const double f = cosg / ks;
    // g(b) = theta_m (1 + b R^2) r / (R (1 + b r^2)): dg/db = (theta_m / R) r (R^2 - r^2) / (1 + b r^2)^2, and
    // df/db = -(r / sin^2 g) dg/db = -(theta_m / R) (R^2 - r^2) / ((1 + b r^2)^2 (k sinc)^2).
    const double fb = -(thetaM / R) * (R * R - r2) / (q * q * ks * ks);
    p.u = x[0];
    p.v = x[1];
    p.s = 0.0;
    p.t = fb;
    p.w = f - b0 * fb;
    return finiteRay(p);
}

void qepRowTwoParameter(const LinearizedRay& p, const LinearizedRay& q, double d1[15], double d2[15],
                        double d3[15])
{
    const double x = p.u, y = p.v, w = p.w, s = p.s, t = p.t;
    const double X = q.u, Y = q.v, W = q.w, S = q.s, T = q.t;
    for (int k = 0; k < 15; ++k)
        d2[k] = d3[k] = 0.0;
    epipolarEntries(p, s, q, S, d1, d2, d3);
    d1[9] = X * t;  d1[10] = Y * t; d1[11] = T * x; d1[12] = T * y;
    d1[13] = W * t + T * w;         d1[14] = T * t;
    d2[13] = S * t + T * s;
}

void qepRowOneParameter(const LinearizedRay& p, const LinearizedRay& q, double d1[9], double d2[9], double d3[9])
{
    for (int k = 0; k < 9; ++k)
        d2[k] = d3[k] = 0.0;
    epipolarEntries(p, p.t, q, q.t, d1, d2, d3);
}

Vec<double, 15> qepUnknownsTwoParameter(const Matx33d& F, double b)
{
    Vec<double, 15> h;
    for (int k = 0; k < 9; ++k)
        h[k] = F.val[k];
    h[9] = b * F(0, 2);
    h[10] = b * F(1, 2);
    h[11] = b * F(2, 0);
    h[12] = b * F(2, 1);
    h[13] = b * F(2, 2);
    h[14] = b * b * F(2, 2);
    return h;
}

bool buildQepTwoParameter(const Vec2d* x1, const Vec2d* x2, const int* idx, int n, double a0, double b0, Mat& D1,
                          Mat& D2, Mat& D3)
{
    return buildQep(
        x1, x2, idx, n, 15, [&](const Vec2d& x, LinearizedRay& p) { return linearizeTwoParameter(x, a0, b0, p); },
        qepRowTwoParameter, D1, D2, D3);
}

bool buildQepOneParameter(const Vec2d* x1, const Vec2d* x2, const int* idx, int n, double R, double thetaM,
                          double b0, Mat& D1, Mat& D2, Mat& D3)
{
    return buildQep(
        x1, x2, idx, n, 9, [&](const Vec2d& x, LinearizedRay& p) { return linearizeOneParameter(x, R, thetaM, b0, p); },
        qepRowOneParameter, D1, D2, D3);
}

} // namespace detail
} // namespace omni
} // namespace cv
