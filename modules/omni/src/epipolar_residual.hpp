// The epipolar residual in pixels that the robust loop scores and the refinement minimises: the Oliensis
// angle (Micusik and Pajdla, CVPR 2003, eqs. 9-10) converted to pixels through the lens's radial derivative
// dr/dtheta at each ray. Templated on the scalar so the refinement differentiates the very same formula
// (ceres::Jet), and the robust loop evaluates it in double.
#ifndef OMNI_SRC_EPIPOLAR_RESIDUAL_HPP
#define OMNI_SRC_EPIPOLAR_RESIDUAL_HPP

#include <opencv2/core/cvdef.h>

#include <cmath>

namespace cv {
namespace omni {
namespace detail {

/** Unit ray of a centred, scaled image point (x, y) (model units) under the lens (a, b), and
pxPerRad = dr/dtheta in pixels per radian at that radius (scale: pixels per model unit). Returns false where
the model has no ray (as modelPointToRay: theta(r) not increasing, or theta outside [0, pi]).
theta = a r / (1 + b r^2),  dtheta/dr = a (1 - b r^2) / (1 + b r^2)^2. */
template <class T>
inline bool rayAndPixelsPerRadian(double x, double y, const T& a, const T& b, double scale, T ray[3], T& pxPerRad)
{
    using std::cos;
    using std::sin;
    const double r2 = x * x + y * y;
    const T br2 = b * r2;
    if (!(br2 < 1.0 && br2 > -1.0))
        return false;
    const double r = std::sqrt(r2);
    const T den = 1.0 + br2;
    const T th = a * r / den;
    if (!(th <= CV_PI && th >= 0.0))
        return false;
    const T dthdr = a * (1.0 - br2) / (den * den);
    if (!(dthdr > 0.0))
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

/** Signed pixel residual of one correspondence: sign(q'Ep) sqrt(eps K), eps the Oliensis error (eqs. 9-10),
K = 2 / (1/k_p^2 + 1/k_q^2) with k = dr/dtheta (px/rad) at each ray. eps is the least sum of squared sines
that moves both rays onto a pair of epipolar planes; if the two rays share the move equally the least
total image displacement is sqrt(eps K). E must be an essential matrix with singular values (1, 1, 0).
Written as c sqrt(2K / (A + sqrt(A^2 - 4 c^2))), c = q'Ep, which is smooth at c = 0. */
template <class T>
inline T epipolarPixelResidual(const T p[3], const T q[3], const T E[9], const T& kp, const T& kq)
{
    using std::sqrt;
    T Ep[3], Etq[3];
    for (int r = 0; r < 3; ++r) {
        Ep[r] = E[3 * r] * p[0] + E[3 * r + 1] * p[1] + E[3 * r + 2] * p[2];
        Etq[r] = E[r] * q[0] + E[3 + r] * q[1] + E[6 + r] * q[2];
    }
    const T c = q[0] * Ep[0] + q[1] * Ep[1] + q[2] * Ep[2];
    const T A = Ep[0] * Ep[0] + Ep[1] * Ep[1] + Ep[2] * Ep[2] + Etq[0] * Etq[0] + Etq[1] * Etq[1] + Etq[2] * Etq[2];
    T disc = A * A - 4.0 * c * c;
    if (disc < 0.0)
        disc = T(0.0);
    const T K = 2.0 / (1.0 / (kp * kp) + 1.0 / (kq * kq));
    const T den = A + sqrt(disc);
    if (!(den > 0.0))
        return T(0.0);
    return c * sqrt(2.0 * K / den);
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
