// The epipolar residual in pixels that the robust loop scores and the refinement minimises: the Oliensis
// angle (Micusik and Pajdla, CVPR 2003, eqs. 9-10) converted to pixels through the lens's local derivative at
// each ray (the Sampson distance in the image), and its analytic gradient for the refinement, so that the robust loop
// scores exactly what the refinement minimises.
#ifndef OMNI_SRC_EPIPOLAR_RESIDUAL_HPP
#define OMNI_SRC_EPIPOLAR_RESIDUAL_HPP

#include "lens/division.hpp"

#include <opencv2/core/cvdef.h>
#include <opencv2/core/matx.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#if defined(__x86_64__) || defined(__SSE2__)
#include <immintrin.h>
#endif

namespace cv {
namespace omni {
namespace detail {

/** sin and cos of an angle in [0, pi] (every ray angle of the model), without the argument reduction of the
library's sincos: with u = theta - pi/2 in [-pi/2, pi/2], sin theta = cos u and cos theta = -sin u, each by a
polynomial of degree 8 in u^2 (for sin u, u times one) fitted on [0, (pi/2)^2] with double coefficients
(scripts/fit_ray_angle_sincos.py: off by 4e-18 and 4e-19 in exact arithmetic). Within 4e-16 of std::sin and std::cos
(test_epipolar), as the Taylor series to u^20 and u^21 that they replaced (two terms more each). About a fifth of
the robust loop's time went into the library's sincos. */
template <class T> // double, or vector lanes (the same arithmetic in every lane)
inline void sinCosRayAngle(const T& theta, T& s, T& c)
{
    const T u = theta - CV_PI / 2, u2 = u * u;
    // Horner in u^2, highest degree first.
    static const double kc[9] = {4.610553272855442e-14,  -1.1463065914762553e-11, 2.087656885285851e-09,
                                 -2.7557316549668987e-07, 2.4801587279449574e-05, -0.0013888888888787681,
                                 0.04166666666666444,     -0.49999999999999983,   1.0};
    static const double ks[9] = {2.7222513990157356e-15, -7.643097271161346e-13,  1.605894391970652e-10,
                                 -2.5052106959886534e-08, 2.7557319212127685e-06, -0.00019841269841215254,
                                 0.008333333333333212,    -0.16666666666666666,   1.0};
    T cu = kc[0] * u2 + kc[1];
    T su = ks[0] * u2 + ks[1];
    for (int k = 2; k < 9; ++k) {
        cu = cu * u2 + kc[k];
        su = su * u2 + ks[k];
    }
    s = cu;
    c = -su * u;
}

#if defined(__GNUC__)
/** Doubles computed side by side (GCC / Clang vector extension: element-wise IEEE arithmetic, as the scalar code;
the build has no FMA contraction, so every lane rounds as the scalar expression does): two in SSE2 registers (any
x86-64), and four in AVX registers in the functions compiled for AVX2 (target attribute; called only when the CPU
has it). The lane-generic templates below take and give vectors by reference only (a vector returned by value from
a function not compiled for AVX changes the ABI), and the AVX2 entry points inline them (flatten). */
typedef double DoubleLanes __attribute__((vector_size(16)));
#define OMNI_DOUBLE_LANES 1
#if defined(__x86_64__)
typedef double DoubleLanes4 __attribute__((vector_size(32)));
#define OMNI_AVX2_LANES 1
#endif

template <class V>
using LaneMaskOf = decltype(V() < V()); //!< per lane all ones (true) or 0
template <class V>
constexpr int laneCount()
{
    return static_cast<int>(sizeof(V) / sizeof(double));
}

inline void sqrtOf(const DoubleLanes& v, DoubleLanes& s)
{
#ifdef __SSE2__
    s = _mm_sqrt_pd(v);
#else
    s = DoubleLanes{std::sqrt(v[0]), std::sqrt(v[1])};
#endif
}
#ifdef OMNI_AVX2_LANES
__attribute__((target("avx2"))) inline void sqrtOf(const DoubleLanes4& v, DoubleLanes4& s) { s = _mm256_sqrt_pd(v); }

//! whether the CPU runs the AVX2 functions (checked once)
inline bool cpuHasAvx2()
{
    static const bool has = __builtin_cpu_supports("avx2");
    return has;
}
#endif
#endif
inline void sqrtOf(double v, double& s) { s = std::sqrt(v); }

/** A centred, scaled image point (model units) with what the ray functions need of it that does not depend on
the lens: the robust loop evaluates every point under hundreds of lenses, so this is computed once per point. */
struct PolarPoint {
    double x = 0, y = 0;
    double r2 = 0, r = 0; //!< radius^2 and radius
    double ir = 0;        //!< 1 / r (0 at the centre)
};

inline PolarPoint polarOf(double x, double y)
{
    PolarPoint p;
    p.x = x;
    p.y = y;
    p.r2 = x * x + y * y;
    p.r = std::sqrt(p.r2);
    p.ir = p.r > 0.0 ? 1.0 / p.r : 0.0;
    return p;
}

/** The angle theta and dtheta/dr (radians per model unit) of an image point under the division lens (a, b)
(lens::DivisionLens::angleAndRate); false where the lens has no ray (lens::DivisionLens::inDomain). Shared by the ray
functions below. */
inline bool lensAngleAndRate(const PolarPoint& p, double a, double b, double& th, double& dthdr)
{
    double br2;
    lens::DivisionLens::angleAndRate(p.r2, p.r, a, b, br2, th, dthdr);
    return lens::DivisionLens::inDomain(br2, th, dthdr);
}

/** Unit ray of a centred, scaled image point (model units, polarOf) under the lens (a, b). Returns false where the
model has no ray (theta(r) not increasing, or theta outside [0, pi]); OmniCamera::pixelToRay is this ray.
theta = a r / (1 + b r^2) (lens::DivisionLens), its sine and cosine by sinCosRayAngle. */
inline bool rayOfPoint(const PolarPoint& p, double a, double b, double ray[3])
{
    double th, dthdr;
    if (!lensAngleAndRate(p, a, b, th, dthdr))
        return false;
    if (p.r == 0.0) {
        ray[0] = 0.0;
        ray[1] = 0.0;
        ray[2] = 1.0;
        return true;
    }
    double st, ct;
    sinCosRayAngle(th, st, ct);
    const double s = st / p.r;
    ray[0] = s * p.x;
    ray[1] = s * p.y;
    ray[2] = ct;
    return true;
}

/** The rays of the correspondences idx[0 .. n-1] (0 .. n-1 when idx is null) under the lens (a, b) into r1, r2;
false when the lens has no ray for one of them. */
inline bool raysOfPairs(const PolarPoint* x1, const PolarPoint* x2, const int* idx, int n, double a, double b,
                        Vec3d* r1, Vec3d* r2)
{
    for (int k = 0; k < n; ++k) {
        const int i = idx ? idx[k] : k;
        if (!rayOfPoint(x1[i], a, b, r1[k].val) || !rayOfPoint(x2[i], a, b, r2[k].val))
            return false;
    }
    return true;
}

/** A ray and its derivative with respect to the image point, in pixels: moving the image point by one pixel
radially turns the ray by gr radians along ur, tangentially by gt radians along ut (ur, ut: unit vectors
orthogonal to the ray). gr = (dtheta/dr) / scale, gt = sin(theta) / (r scale): the lens is anisotropic, past
90 degrees the tangential rate is about half the radial one. */
template <class T>
struct RayDerivativeOf {
    T ray[3];
    T ur[3], ut[3];
    T gr, gt;
};
using RayDerivative = RayDerivativeOf<double>;

/** The ray and its derivative off the image centre (r > 0, ir = 1 / r), from theta and dtheta/dr. */
template <class T>
inline void offCentreRay(const T& x, const T& y, const T& ir, const T& th, const T& dthdr, double invScale,
                         RayDerivativeOf<T>& d)
{
    d.gr = dthdr * invScale;
    const T ex = x * ir, ey = y * ir;
    T st, ct;
    sinCosRayAngle(th, st, ct);
    d.ray[0] = st * ex, d.ray[1] = st * ey, d.ray[2] = ct;
    d.ur[0] = ct * ex, d.ur[1] = ct * ey, d.ur[2] = -st;
    d.ut[0] = -ey, d.ut[1] = ex, d.ut[2] = T();
    d.gt = st * ir * invScale;
}

/** As rayOfPoint, with the derivative of the ray with respect to the pixel; invScale = 1 / scale. */
inline bool rayWithDerivative(const PolarPoint& p, double a, double b, double invScale, RayDerivative& d)
{
    double th, dthdr;
    if (!lensAngleAndRate(p, a, b, th, dthdr))
        return false;
    if (p.r == 0.0) {
        d.gr = dthdr * invScale;
        d.ray[0] = 0.0, d.ray[1] = 0.0, d.ray[2] = 1.0;
        d.ur[0] = 1.0, d.ur[1] = 0.0, d.ur[2] = 0.0;
        d.ut[0] = 0.0, d.ut[1] = 1.0, d.ut[2] = 0.0;
        d.gt = d.gr;
        return true;
    }
    offCentreRay(p.x, p.y, p.ir, th, dthdr, invScale, d);
    return true;
}

inline bool rayWithDerivative(double x, double y, double a, double b, double scale, RayDerivative& d)
{
    return rayWithDerivative(polarOf(x, y), a, b, 1.0 / scale, d);
}

/** The numerator c = q' E p and the squared denominator den of epipolarPixelResidual (below). */
template <class T>
inline void epipolarResidualTerms(const RayDerivativeOf<T>& p, const RayDerivativeOf<T>& q, const double E[9], T& c,
                                  T& den)
{
    T Ep[3], Etq[3];
    for (int r = 0; r < 3; ++r) {
        Ep[r] = E[3 * r] * p.ray[0] + E[3 * r + 1] * p.ray[1] + E[3 * r + 2] * p.ray[2];
        Etq[r] = E[r] * q.ray[0] + E[3 + r] * q.ray[1] + E[6 + r] * q.ray[2];
    }
    c = q.ray[0] * Ep[0] + q.ray[1] * Ep[1] + q.ray[2] * Ep[2];
    const T p1 = p.gr * (p.ur[0] * Etq[0] + p.ur[1] * Etq[1] + p.ur[2] * Etq[2]);
    const T p2 = p.gt * (p.ut[0] * Etq[0] + p.ut[1] * Etq[1]);
    const T q1 = q.gr * (q.ur[0] * Ep[0] + q.ur[1] * Ep[1] + q.ur[2] * Ep[2]);
    const T q2 = q.gt * (q.ut[0] * Ep[0] + q.ut[1] * Ep[1]);
    den = p1 * p1 + p2 * p2 + q1 * q1 + q2 * q2;
}

/** Signed pixel residual of one correspondence: the Sampson (first-order) distance in pixels of the pair
(u1, u2) to the epipolar constraint q(u2)' E p(u1) = 0,
  e = c / sqrt(|J_p' E' q|^2 + |J_q' E p|^2),  c = q' E p,
with J the 3 x 2 derivative of the ray with respect to the pixel (RayDerivative). It is the Oliensis angle
(eqs. 9-10: c^2 / (|E'q|^2 + |Ep|^2) to first order) with each ray's share converted to pixels through the
lens's local derivative, radially and tangentially. Smooth in E and in the lens. */
inline double epipolarPixelResidual(const RayDerivative& p, const RayDerivative& q, const double E[9])
{
    double c, den;
    epipolarResidualTerms(p, q, E, c, den);
    if (!(den > 0.0))
        return 0.0;
    return c / std::sqrt(den);
}

#ifdef OMNI_DOUBLE_LANES
/** PolarPoints side by side. */
template <class V>
struct PolarLanes {
    V x, y, r2, r, ir;
};

/** The points x[idx[l]] (x[l] when idx is null) in the lanes of p. */
template <class V>
inline void polarLanes(const PolarPoint* x, const int* idx, PolarLanes<V>& p)
{
    constexpr int L = laneCount<V>();
    double f[5][L];
    for (int l = 0; l < L; ++l) {
        const PolarPoint& q = x[idx ? idx[l] : l];
        f[0][l] = q.x, f[1][l] = q.y, f[2][l] = q.r2, f[3][l] = q.r, f[4][l] = q.ir;
    }
    std::memcpy(&p.x, f[0], sizeof(V));
    std::memcpy(&p.y, f[1], sizeof(V));
    std::memcpy(&p.r2, f[2], sizeof(V));
    std::memcpy(&p.r, f[3], sizeof(V));
    std::memcpy(&p.ir, f[4], sizeof(V));
}

#ifdef OMNI_AVX2_LANES
/** polarLanes for four lanes, with the same values: x, y, r2, r of a point are contiguous, so four loads and a 4 x 4
transpose in registers (the scalar stores and vector loads of the generic form stalled on store forwarding: about a
third of pairResiduals2Avx2's cycles under perf). */
__attribute__((target("avx2"))) inline void polarLanes(const PolarPoint* x, const int* idx,
                                                        PolarLanes<DoubleLanes4>& p)
{
    static_assert(sizeof(PolarPoint) == 5 * sizeof(double) && offsetof(PolarPoint, y) == sizeof(double) &&
                      offsetof(PolarPoint, r2) == 2 * sizeof(double) && offsetof(PolarPoint, r) == 3 * sizeof(double),
                  "PolarPoint: x, y, r2, r, ir in this order");
    const PolarPoint& a = x[idx ? idx[0] : 0];
    const PolarPoint& b = x[idx ? idx[1] : 1];
    const PolarPoint& c = x[idx ? idx[2] : 2];
    const PolarPoint& d = x[idx ? idx[3] : 3];
    const __m256d pa = _mm256_loadu_pd(&a.x), pb = _mm256_loadu_pd(&b.x), pc = _mm256_loadu_pd(&c.x),
                  pd = _mm256_loadu_pd(&d.x);
    const __m256d ab0 = _mm256_unpacklo_pd(pa, pb), ab1 = _mm256_unpackhi_pd(pa, pb); // (a.x b.x a.r2 b.r2), (a.y ..)
    const __m256d cd0 = _mm256_unpacklo_pd(pc, pd), cd1 = _mm256_unpackhi_pd(pc, pd);
    p.x = DoubleLanes4(_mm256_permute2f128_pd(ab0, cd0, 0x20));
    p.y = DoubleLanes4(_mm256_permute2f128_pd(ab1, cd1, 0x20));
    p.r2 = DoubleLanes4(_mm256_permute2f128_pd(ab0, cd0, 0x31));
    p.r = DoubleLanes4(_mm256_permute2f128_pd(ab1, cd1, 0x31));
    p.ir = DoubleLanes4(_mm256_set_pd(d.ir, c.ir, b.ir, a.ir));
}
#endif

/** rayWithDerivative of points in lanes, for the common case only: ok is cleared in the lanes off it (no ray, or at
the centre), which hold garbage, for the scalar functions to redo. */
template <class V>
inline void rayLanes(const PolarLanes<V>& p, double a, double b, double invScale, RayDerivativeOf<V>& d,
                     LaneMaskOf<V>& ok)
{
    V br2, th, dthdr;
    lens::DivisionLens::angleAndRate(p.r2, p.r, a, b, br2, th, dthdr);
    offCentreRay(p.x, p.y, p.ir, th, dthdr, invScale, d);
    lens::DivisionLens::keepInDomain(br2, th, dthdr, ok);
    ok &= p.r != V();
}
#endif

/** The squared epipolarPixelResidual of the correspondence (x1, x2) under the lens (a, b) and E; +inf where the lens
has no ray for one of the points. */
inline double pairResidual2(const PolarPoint& x1, const PolarPoint& x2, double a, double b, const double E[9],
                            double invScale)
{
    RayDerivative p, q;
    if (!rayWithDerivative(x1, a, b, invScale, p) || !rayWithDerivative(x2, a, b, invScale, q))
        return std::numeric_limits<double>::infinity();
    const double r = epipolarPixelResidual(p, q, E);
    return r * r;
}

#ifdef OMNI_DOUBLE_LANES
/** pairResiduals2 of the first n - n % laneCount<V>() correspondences, in lanes of V; returns how many. The
correspondences are (x1[idx[k]], x2[idx[k]]) for k < n, or (x1[k], x2[k]) when idx is null. */
template <class V>
inline int pairResiduals2Lanes(const PolarPoint* x1, const PolarPoint* x2, const int* idx, int n, double a,
                               double b, const double E[9], double invScale, double* res2)
{
    constexpr int L = laneCount<V>();
    int i = 0;
    for (; i + L <= n; i += L) {
        PolarLanes<V> p1, p2;
        polarLanes(idx ? x1 : x1 + i, idx ? idx + i : nullptr, p1);
        polarLanes(idx ? x2 : x2 + i, idx ? idx + i : nullptr, p2);
        RayDerivativeOf<V> d1, d2;
        LaneMaskOf<V> ok = V() == V(); // all lanes
        rayLanes(p1, a, b, invScale, d1, ok);
        rayLanes(p2, a, b, invScale, d2, ok);
        V c, den, root;
        epipolarResidualTerms(d1, d2, E, c, den);
        ok &= den > V();
        sqrtOf(den, root);
        const V e = c / root;
        const V e2 = e * e;
        bool all = true;
        for (int l = 0; l < L; ++l)
            all = all && ok[l];
        if (all) { // the common case, stored as one vector
            std::memcpy(res2 + i, &e2, sizeof(V));
            continue;
        }
        for (int l = 0; l < L; ++l) {
            const int j = idx ? idx[i + l] : i + l;
            res2[i + l] = ok[l] ? e2[l] : pairResidual2(x1[j], x2[j], a, b, E, invScale);
        }
    }
    return i;
}
#endif
#ifdef OMNI_AVX2_LANES
__attribute__((target("avx2"), flatten)) inline int pairResiduals2Avx2(const PolarPoint* x1, const PolarPoint* x2,
                                                                         const int* idx, int n, double a, double b,
                                                                         const double E[9], double invScale,
                                                                         double* res2)
{
    return pairResiduals2Lanes<DoubleLanes4>(x1, x2, idx, n, a, b, E, invScale, res2);
}
#endif

/** pairResidual2 of the n correspondences (x1[idx[k]], x2[idx[k]]) into res2[k] (idx null: (x1[k], x2[k])), bit for
bit: four (AVX2) or two at a time in vector lanes, the lanes off the common case (a point at the centre, no ray,
den <= 0: rare) again by pairResidual2. The robust loop's scoring and early rejection and the refinement's inlier
selection spend most of their time here. */
inline void pairResiduals2At(const PolarPoint* x1, const PolarPoint* x2, const int* idx, int n, double a, double b,
                             const double E[9], double invScale, double* res2)
{
    int k = 0;
#ifdef OMNI_AVX2_LANES
    if (cpuHasAvx2())
        k = pairResiduals2Avx2(x1, x2, idx, n, a, b, E, invScale, res2);
    else
#endif
#ifdef OMNI_DOUBLE_LANES
        k = pairResiduals2Lanes<DoubleLanes>(x1, x2, idx, n, a, b, E, invScale, res2);
#endif
    for (; k < n; ++k) {
        const int j = idx ? idx[k] : k;
        res2[k] = pairResidual2(x1[j], x2[j], a, b, E, invScale);
    }
}

/** The rays of the correspondence (x1, x2) under the lens (a, b) and the largest of their pixel rates (gr, gt of
both: radians per pixel), what the cheirality test needs of it; false where the lens has no ray for one of them. */
inline bool rayPairWithRate(const PolarPoint& x1, const PolarPoint& x2, double a, double b, double invScale,
                            Vec3d& r1, Vec3d& r2, double& rate)
{
    RayDerivative p, q;
    if (!rayWithDerivative(x1, a, b, invScale, p) || !rayWithDerivative(x2, a, b, invScale, q))
        return false;
    r1 = Vec3d(p.ray);
    r2 = Vec3d(q.ray);
    rate = std::max(std::max(p.gr, p.gt), std::max(q.gr, q.gt));
    return true;
}

#ifdef OMNI_DOUBLE_LANES
/** rayPairWithRate of the correspondences idx[0 .. n - n % laneCount<V>() - 1] in lanes of V (the lanes off the common
case by rayPairWithRate); returns how many. */
template <class V>
inline int rayPairsWithRateLanes(const PolarPoint* x1, const PolarPoint* x2, const int* idx, int n, double a,
                                 double b, double invScale, Vec3d* r1, Vec3d* r2, double* rate, unsigned char* ok)
{
    constexpr int L = laneCount<V>();
    int i = 0;
    for (; i + L <= n; i += L) {
        PolarLanes<V> p1, p2;
        polarLanes(x1, idx + i, p1);
        polarLanes(x2, idx + i, p2);
        RayDerivativeOf<V> d1, d2;
        LaneMaskOf<V> good = V() == V(); // all lanes
        rayLanes(p1, a, b, invScale, d1, good);
        rayLanes(p2, a, b, invScale, d2, good);
        for (int l = 0; l < L; ++l) {
            const int k = i + l;
            if (!good[l]) {
                ok[k] = rayPairWithRate(x1[idx[k]], x2[idx[k]], a, b, invScale, r1[k], r2[k], rate[k]);
                continue;
            }
            r1[k] = Vec3d(d1.ray[0][l], d1.ray[1][l], d1.ray[2][l]);
            r2[k] = Vec3d(d2.ray[0][l], d2.ray[1][l], d2.ray[2][l]);
            rate[k] = std::max(std::max(d1.gr[l], d1.gt[l]), std::max(d2.gr[l], d2.gt[l]));
            ok[k] = 1;
        }
    }
    return i;
}
#endif
#ifdef OMNI_AVX2_LANES
__attribute__((target("avx2"), flatten)) inline int rayPairsWithRateAvx2(const PolarPoint* x1, const PolarPoint* x2,
                                                                           const int* idx, int n, double a, double b,
                                                                           double invScale, Vec3d* r1, Vec3d* r2,
                                                                           double* rate, unsigned char* ok)
{
    return rayPairsWithRateLanes<DoubleLanes4>(x1, x2, idx, n, a, b, invScale, r1, r2, rate, ok);
}
#endif

/** rayPairWithRate of the correspondences idx[0 .. n-1] into r1[k], r2[k], rate[k], ok[k] (its result), bit for bit:
four (AVX2) or two at a time in vector lanes, as pairResiduals2At. */
inline void rayPairsWithRate(const PolarPoint* x1, const PolarPoint* x2, const int* idx, int n, double a, double b,
                             double invScale, Vec3d* r1, Vec3d* r2, double* rate, unsigned char* ok)
{
    int k = 0;
#ifdef OMNI_AVX2_LANES
    if (cpuHasAvx2())
        k = rayPairsWithRateAvx2(x1, x2, idx, n, a, b, invScale, r1, r2, rate, ok);
    else
#endif
#ifdef OMNI_DOUBLE_LANES
        k = rayPairsWithRateLanes<DoubleLanes>(x1, x2, idx, n, a, b, invScale, r1, r2, rate, ok);
#endif
    for (; k < n; ++k)
        ok[k] = rayPairWithRate(x1[idx[k]], x2[idx[k]], a, b, invScale, r1[k], r2[k], rate[k]);
}

//! pairResiduals2At of the first n correspondences, (x1[i], x2[i]) into res2[i].
inline void pairResiduals2(const PolarPoint* x1, const PolarPoint* x2, int n, double a, double b, const double E[9],
                           double invScale, double* res2)
{
    pairResiduals2At(x1, x2, nullptr, n, a, b, E, invScale, res2);
}

/** A ray with its derivative with respect to the pixel (RayDerivative) and with respect to the lens (a, b):
d ray / d(a, b)[k] = ur dth[k], d ur / d(a, b)[k] = -ray dth[k], and the rates gr, gt change by dgr[k], dgt[k]
(ut does not depend on the lens): dth and dgr / invScale are lens::DivisionLens::paramRates. */
template <class T>
struct LensRayDerivativeOf {
    RayDerivativeOf<T> d;
    T dth[2], dgr[2], dgt[2];
};
using LensRayDerivative = LensRayDerivativeOf<double>;

/** The lens derivatives of LensRayDerivative (dth, dgr) at radius r (r2 = r^2), and dgt off the centre (ir = 1 / r,
l.d.ray computed). */
template <class T>
inline void lensRates(const T& r2, const T& r, double a, double b, double invScale, LensRayDerivativeOf<T>& l)
{
    T dg[2];
    lens::DivisionLens::paramRates(r2, r, a, b, l.dth, dg);
    l.dgr[0] = dg[0] * invScale;
    l.dgr[1] = dg[1] * invScale;
}

template <class T>
inline void tangentialRatesOffCentre(const T& ir, double invScale, LensRayDerivativeOf<T>& l)
{
    const T k = l.d.ray[2] * invScale * ir; // d gt / d theta = cos(theta) / (r scale)
    l.dgt[0] = k * l.dth[0];
    l.dgt[1] = k * l.dth[1];
}

/** rayWithDerivative with the lens derivatives of LensRayDerivative (for the analytic Jacobian of the
refinement). */
inline bool rayWithLensDerivative(const PolarPoint& p, double a, double b, double invScale, LensRayDerivative& l)
{
    if (!rayWithDerivative(p, a, b, invScale, l.d))
        return false;
    lensRates(p.r2, p.r, a, b, invScale, l);
    if (p.r == 0.0) {
        // theta = 0 for every lens, and gt = gr there.
        l.dgt[0] = l.dgr[0];
        l.dgt[1] = l.dgr[1];
    } else {
        tangentialRatesOffCentre(p.ir, invScale, l);
    }
    return true;
}

#ifdef OMNI_DOUBLE_LANES
/** rayWithLensDerivative of points in lanes, for the common case only (as rayLanes). */
template <class V>
inline void rayWithLensDerivativeLanes(const PolarLanes<V>& p, double a, double b, double invScale,
                                       LensRayDerivativeOf<V>& l, LaneMaskOf<V>& ok)
{
    rayLanes(p, a, b, invScale, l.d, ok);
    lensRates(p.r2, p.r, a, b, invScale, l);
    tangentialRatesOffCentre(p.ir, invScale, l);
}
#endif

template <class T>
inline void dot3(const T* u, const T* v, T& d)
{
    d = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
}

/** epipolarPixelResidualGradient (below) without the check of den: e, den and the gradient, the same arithmetic for
double and vector lanes. */
template <class T>
inline void epipolarResidualGradientOf(const LensRayDerivativeOf<T>& lp, const LensRayDerivativeOf<T>& lq,
                                       const double E[9], T& e, T& den, T dLens[2], T dE[9])
{
    const RayDerivativeOf<T>& p = lp.d;
    const RayDerivativeOf<T>& q = lq.d;
    T Ep[3], Etq[3];
    for (int r = 0; r < 3; ++r) {
        Ep[r] = E[3 * r] * p.ray[0] + E[3 * r + 1] * p.ray[1] + E[3 * r + 2] * p.ray[2];
        Etq[r] = E[r] * q.ray[0] + E[3 + r] * q.ray[1] + E[6 + r] * q.ray[2];
    }
    T c, P1, P2, Q1, Q2;
    dot3(q.ray, Ep, c);
    dot3(p.ur, Etq, P1), dot3(p.ut, Etq, P2), dot3(q.ur, Ep, Q1), dot3(q.ut, Ep, Q2);
    const T p1 = p.gr * P1, p2 = p.gt * P2, q1 = q.gr * Q1, q2 = q.gt * Q2;
    den = p1 * p1 + p2 * p2 + q1 * q1 + q2 * q2;
    T root;
    sqrtOf(den, root);
    const T s = 1.0 / root;
    e = c * s;
    const T k = e * s;
    // de = s (dc - k (p1 dp1 + p2 dp2 + q1 dq1 + q2 dq2)).
    // E: dc = q_r p_c, dp1 = gr_p q_r ur_p,c, dp2 = gt_p q_r ut_p,c, dq1 = gr_q ur_q,r p_c, dq2 = gt_q ut_q,r p_c.
    T u[3], v[3];
    for (int i = 0; i < 3; ++i) {
        u[i] = p.ray[i] - k * (p1 * p.gr * p.ur[i] + p2 * p.gt * p.ut[i]);
        v[i] = k * (q1 * q.gr * q.ur[i] + q2 * q.gt * q.ut[i]);
    }
    for (int r = 0; r < 3; ++r)
        for (int cc = 0; cc < 3; ++cc)
            dE[3 * r + cc] = s * (q.ray[r] * u[cc] - v[r] * p.ray[cc]);
    // The lens, forward: dray = ur dth, dur = -ray dth, dgr, dgt.
    T Eur[3], Etur[3]; // E ur_p, E' ur_q
    for (int r = 0; r < 3; ++r) {
        Eur[r] = E[3 * r] * p.ur[0] + E[3 * r + 1] * p.ur[1] + E[3 * r + 2] * p.ur[2];
        Etur[r] = E[r] * q.ur[0] + E[3 + r] * q.ur[1] + E[6 + r] * q.ur[2];
    }
    T cP, cQ, P1p, P1q, P2q, Q1q, Q1p, Q2p;
    dot3(q.ray, Eur, cP), dot3(q.ur, Ep, cQ); // dc / dth_p, dc / dth_q
    dot3(p.ray, Etq, P1p), dot3(p.ur, Etur, P1q), dot3(p.ut, Etur, P2q);
    dot3(q.ray, Ep, Q1q), dot3(q.ur, Eur, Q1p), dot3(q.ut, Eur, Q2p);
    P1p = -P1p, Q1q = -Q1q;
    for (int j = 0; j < 2; ++j) {
        const T tp = lp.dth[j], tq = lq.dth[j];
        const T dc = cP * tp + cQ * tq;
        const T dp1 = lp.dgr[j] * P1 + p.gr * (P1p * tp + P1q * tq);
        const T dp2 = lp.dgt[j] * P2 + p.gt * (P2q * tq);
        const T dq1 = lq.dgr[j] * Q1 + q.gr * (Q1q * tq + Q1p * tp);
        const T dq2 = lq.dgt[j] * Q2 + q.gt * (Q2p * tp);
        dLens[j] = s * (dc - k * (p1 * dp1 + p2 * dp2 + q1 * dq1 + q2 * dq2));
    }
}

/** epipolarPixelResidual of (p, q, E) and its gradient: dLens = d e / d(a, b), dE[3 r + c] = d e / d E(r, c)
(the hand-written derivative of the formula; checked against central differences in test_epipolar). */
inline double epipolarPixelResidualGradient(const LensRayDerivative& lp, const LensRayDerivative& lq,
                                            const double E[9], double dLens[2], double dE[9])
{
    double e, den;
    epipolarResidualGradientOf(lp, lq, E, e, den, dLens, dE);
    if (!(den > 0.0)) {
        dLens[0] = dLens[1] = 0.0;
        for (int k = 0; k < 9; ++k)
            dE[k] = 0.0;
        return 0.0;
    }
    return e;
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
