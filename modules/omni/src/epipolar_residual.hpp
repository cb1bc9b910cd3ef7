// The epipolar residual in pixels that the robust loop scores and the refinement minimises: the Oliensis
// angle (Micusik and Pajdla, CVPR 2003, eqs. 9-10) converted to pixels through the lens's local derivative at
// each ray (the Sampson distance in the image). Templated on the scalar so the refinement differentiates the very same formula
// (ceres::Jet), and the robust loop evaluates it in double.
#ifndef OMNI_SRC_EPIPOLAR_RESIDUAL_HPP
#define OMNI_SRC_EPIPOLAR_RESIDUAL_HPP

#include <opencv2/core/cvdef.h>

#include <cmath>

namespace cv {
namespace omni {
namespace detail {

/** The angle theta and dtheta/dr (radians per model unit) of a centred, scaled image point (x, y) at radius r;
false where the model has no ray (theta(r) not increasing, or theta outside [0, pi]). Shared by the two below. */
template <class T>
inline bool lensAngleAndRate(double x, double y, const T& a, const T& b, double& r, T& th, T& dthdr)
{
    const double r2 = x * x + y * y;
    const T br2 = b * r2;
    if (!(br2 < 1.0 && br2 > -1.0))
        return false;
    r = std::sqrt(r2);
    const T den = 1.0 + br2;
    th = a * r / den;
    if (!(th <= CV_PI && th >= 0.0))
        return false;
    dthdr = a * (1.0 - br2) / (den * den);
    return dthdr > 0.0;
}

/** Unit ray of a centred, scaled image point (x, y) (model units) under the lens (a, b), and
pxPerRad = dr/dtheta in pixels per radian at that radius (scale: pixels per model unit). Returns false where
the model has no ray (as modelPointToRay: theta(r) not increasing, or theta outside [0, pi]).
theta = a r / (1 + b r^2),  dtheta/dr = a (1 - b r^2) / (1 + b r^2)^2. */
template <class T>
inline bool rayAndPixelsPerRadian(double x, double y, const T& a, const T& b, double scale, T ray[3], T& pxPerRad)
{
    using std::cos;
    using std::sin;
    double r;
    T th, dthdr;
    if (!lensAngleAndRate(x, y, a, b, r, th, dthdr))
        return false;
    pxPerRad = scale / dthdr;
    if (r == 0.0) {
        ray[0] = T(0.0);
        ray[1] = T(0.0);
        ray[2] = T(1.0);
        return true;
    }
    const T s = sin(th) / r;
    ray[0] = s * x;
    ray[1] = s * y;
    ray[2] = cos(th);
    return true;
}

/** A ray and its derivative with respect to the image point, in pixels: moving the image point by one pixel
radially turns the ray by gr radians along ur, tangentially by gt radians along ut (ur, ut: unit vectors
orthogonal to the ray). gr = (dtheta/dr) / scale, gt = sin(theta) / (r scale): the lens is anisotropic, past
90 degrees the tangential rate is about half the radial one. */
template <class T>
struct RayDerivative {
    T ray[3];
    T ur[3], ut[3];
    T gr, gt;
};

/** As rayAndPixelsPerRadian, with the derivative of the ray with respect to the pixel. */
template <class T>
inline bool rayWithDerivative(double x, double y, const T& a, const T& b, double scale, RayDerivative<T>& d)
{
    using std::cos;
    using std::sin;
    double r;
    T th, dthdr;
    if (!lensAngleAndRate(x, y, a, b, r, th, dthdr))
        return false;
    d.gr = dthdr / scale;
    if (r == 0.0) {
        d.ray[0] = T(0.0), d.ray[1] = T(0.0), d.ray[2] = T(1.0);
        d.ur[0] = T(1.0), d.ur[1] = T(0.0), d.ur[2] = T(0.0);
        d.ut[0] = T(0.0), d.ut[1] = T(1.0), d.ut[2] = T(0.0);
        d.gt = d.gr;
        return true;
    }
    const double ex = x / r, ey = y / r;
    const T st = sin(th), ct = cos(th);
    d.ray[0] = st * ex, d.ray[1] = st * ey, d.ray[2] = ct;
    d.ur[0] = ct * ex, d.ur[1] = ct * ey, d.ur[2] = -st;
    d.ut[0] = T(-ey), d.ut[1] = T(ex), d.ut[2] = T(0.0);
    d.gt = st / (r * scale);
    return true;
}

/** Signed pixel residual of one correspondence: the Sampson (first-order) distance in pixels of the pair
(u1, u2) to the epipolar constraint q(u2)' E p(u1) = 0,
  e = c / sqrt(|J_p' E' q|^2 + |J_q' E p|^2),  c = q' E p,
with J the 3 x 2 derivative of the ray with respect to the pixel (RayDerivative). It is the Oliensis angle
(eqs. 9-10: c^2 / (|E'q|^2 + |Ep|^2) to first order) with each ray's share converted to pixels through the
lens's local derivative, radially and tangentially. Smooth in E and in the lens. */
template <class T>
inline T epipolarPixelResidual(const RayDerivative<T>& p, const RayDerivative<T>& q, const T E[9])
{
    using std::sqrt;
    T Ep[3], Etq[3];
    for (int r = 0; r < 3; ++r) {
        Ep[r] = E[3 * r] * p.ray[0] + E[3 * r + 1] * p.ray[1] + E[3 * r + 2] * p.ray[2];
        Etq[r] = E[r] * q.ray[0] + E[3 + r] * q.ray[1] + E[6 + r] * q.ray[2];
    }
    const T c = q.ray[0] * Ep[0] + q.ray[1] * Ep[1] + q.ray[2] * Ep[2];
    const T p1 = p.gr * (p.ur[0] * Etq[0] + p.ur[1] * Etq[1] + p.ur[2] * Etq[2]);
    const T p2 = p.gt * (p.ut[0] * Etq[0] + p.ut[1] * Etq[1]);
    const T q1 = q.gr * (q.ur[0] * Ep[0] + q.ur[1] * Ep[1] + q.ur[2] * Ep[2]);
    const T q2 = q.gt * (q.ut[0] * Ep[0] + q.ut[1] * Ep[1]);
    const T den = p1 * p1 + p2 * p2 + q1 * q1 + q2 * q2;
    if (!(den > 0.0))
        return T(0.0);
    return c / sqrt(den);
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
