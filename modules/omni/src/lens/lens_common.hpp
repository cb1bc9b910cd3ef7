// What every lens model shares: the image frame the paper's models are written in (the view field's centre, affine
// and scale), the scalar part of an automatic-differentiation number, and the safe radial inversion.
#ifndef OMNI_SRC_LENS_LENS_COMMON_HPP
#define OMNI_SRC_LENS_LENS_COMMON_HPP

#include <opencv2/core/matx.hpp>

#include <cmath>
#include <string>

namespace cv {
namespace omni {
namespace lens {

/** The value of a number of any of the scalar types the models are templated on: double, or an automatic
differentiation number (ceres::Jet: its member a, recursively). */
inline double scalarOf(double x) { return x; }
template <class J>
inline auto scalarOf(const J& j) -> decltype(scalarOf(j.a))
{
    return scalarOf(j.a);
}

/** The values (scalarOf) of the first N parameters. */
template <int N, class T>
inline void scalarValues(const T* p, double (&pd)[N])
{
    for (int k = 0; k < N; ++k)
        pd[k] = scalarOf(p[k]);
}

/** The image frame of the paper's models (division, equidistant): x = affine (u - center) / scale, the view
field's centre and affine; and the image size (radial_poly's principal point is relative to its centre). */
template <class T>
struct LensFrame {
    T cx = T(0), cy = T(0); //!< the view field's centre, pixels
    Matx22d affine = Matx22d::eye();
    Matx22d affineInv = Matx22d::eye();
    double scale = 1000.0;
    double width = 0, height = 0; //!< image size in pixels (0: unknown)

    void toModel(const T& u, const T& v, T& x, T& y) const
    {
        const T du = u - cx, dv = v - cy;
        x = (affine(0, 0) * du + affine(0, 1) * dv) / scale;
        y = (affine(1, 0) * du + affine(1, 1) * dv) / scale;
    }
    void fromModel(const T& x, const T& y, T& u, T& v) const
    {
        u = cx + scale * (affineInv(0, 0) * x + affineInv(0, 1) * y);
        v = cy + scale * (affineInv(1, 0) * x + affineInv(1, 1) * y);
    }
};

/** The unit ray of a point at radius r (> 0) in direction (x, y) / r of the image plane, at angle theta to the
optical axis. */
template <class T>
inline void rayOfAngle(const T& x, const T& y, const T& r, const T& theta, T ray[3])
{
    using std::cos;
    using std::sin;
    const T s = sin(theta) / r;
    ray[0] = s * x;
    ray[1] = s * y;
    ray[2] = cos(theta);
}

/** The angle theta in [0, thetaMax] at which an increasing radial map rho(theta) (rho(0) = 0) reaches rho:
Newton's method safeguarded by bisection, in double, then one Newton step in T, which carries the derivatives of
the root exactly (the implicit function theorem: d theta = -(d rho(theta) - d rho) / rho'(theta)). rhoOf(t, r, dr)
evaluates rho and its derivative in theta at t: rhoD with the parameters' values (double), rhoT with the
parameters as T. False when rho exceeds rho(thetaMax). */
template <class T, class RhoD, class RhoT>
inline bool invertRadial(const RhoD& rhoD, const RhoT& rhoT, const T& rho, double thetaMax, T& theta)
{
    const double target = scalarOf(rho);
    double hiRho, d;
    rhoD(thetaMax, hiRho, d);
    if (!(target >= 0) || !(target <= hiRho))
        return false;
    double lo = 0, hi = thetaMax, t = thetaMax * target / hiRho;
    for (int it = 0; it < 100; ++it) {
        double r, dr;
        rhoD(t, r, dr);
        const double f = r - target;
        if (f > 0)
            hi = t;
        else
            lo = t;
        double next = dr > 0 ? t - f / dr : 0.5 * (lo + hi);
        if (!(next > lo && next < hi))
            next = 0.5 * (lo + hi);
        if (std::abs(next - t) <= 1e-15 * std::max(1.0, t)) {
            t = next;
            break;
        }
        t = next;
        if (hi - lo <= 1e-15 * std::max(1.0, t))
            break;
    }
    T r, dr;
    const T tt = T(t);
    rhoT(tt, r, dr);
    if (!(scalarOf(dr) > 0))
        return false;
    theta = tt - (r - rho) / dr;
    return true;
}

/** Pixel -> ray of a radially symmetric model rho(theta) (kb, radial_poly): the image-plane point (x, y) at radius
r = |(x, y)| has the ray at the angle theta where rho(theta) = r (invertRadial, up to thetaMax), towards (x, y).
rhoD and rhoT as invertRadial's. False past rho(thetaMax). */
template <class T, class RhoD, class RhoT>
inline bool radialRay(const RhoD& rhoD, const RhoT& rhoT, double thetaMax, const T& x, const T& y, T ray[3])
{
    using std::sqrt;
    const T r2 = x * x + y * y;
    if (!(scalarOf(r2) > 0)) {
        ray[0] = T(0), ray[1] = T(0), ray[2] = T(1);
        return true;
    }
    const T r = sqrt(r2);
    T theta;
    if (!invertRadial(rhoD, rhoT, r, thetaMax, theta))
        return false;
    rayOfAngle(x, y, r, theta, ray);
    return true;
}

/** Ray -> image-plane point of a radially symmetric model: (x, y) = rho(theta) (ray_x, ray_y) / |(ray_x, ray_y)|,
theta the ray's angle to the axis; on the axis rho'(0) (ray_x, ray_y) / ray_z (slope0 = rho'(0)), which carries the
derivatives there. rhoT(theta, rho, drho) as invertRadial's. False for a null ray, one past thetaMax or one straight
backwards. */
template <class T, class RhoT>
inline bool radialPoint(const RhoT& rhoT, double thetaMax, const T& slope0, const T* ray, T& x, T& y)
{
    using std::atan2;
    using std::sqrt;
    const T n2 = ray[0] * ray[0] + ray[1] * ray[1];
    if (!(scalarOf(n2 + ray[2] * ray[2]) > 0))
        return false;
    if (scalarOf(n2) > 1e-20 * scalarOf(n2 + ray[2] * ray[2])) {
        const T n = sqrt(n2);
        const T theta = atan2(n, ray[2]);
        if (!(scalarOf(theta) <= thetaMax))
            return false;
        T rho, drho;
        rhoT(theta, rho, drho);
        x = rho * ray[0] / n;
        y = rho * ray[1] / n;
        return true;
    }
    if (!(scalarOf(ray[2]) > 0))
        return false;
    x = slope0 * ray[0] / ray[2];
    y = slope0 * ray[1] / ray[2];
    return true;
}

/** The first angle in (0, pi] where an odd-polynomial-like radial map stops increasing (its derivative drho/dtheta
reaches 0), or pi: scanned on a grid, then bisected. drhoOf(t) is the derivative at t. */
template <class DRho>
inline double firstStationaryAngle(const DRho& drhoOf, double limit = CV_PI)
{
    const int steps = 256;
    double prev = 0;
    for (int k = 1; k <= steps; ++k) {
        const double t = limit * k / steps;
        if (!(drhoOf(t) > 0)) {
            double lo = prev, hi = t;
            for (int it = 0; it < 60; ++it) {
                const double mid = 0.5 * (lo + hi);
                (drhoOf(mid) > 0 ? lo : hi) = mid;
            }
            return lo;
        }
        prev = t;
    }
    return limit;
}

/** The angle where a radial map rho(theta) stops increasing (firstStationaryAngle of its derivative), rhoD(t, rho,
drho) evaluating it and its derivative at t. */
template <class RhoD>
inline double radialLimitAngle(const RhoD& rhoD)
{
    return firstStationaryAngle([&](double t) {
        double rho, drho;
        rhoD(t, rho, drho);
        return drho;
    });
}

/** f() for the N coefficients p, remembered for the last coefficients seen on this thread at this call site (f's type):
a model's limit angle is a scan of its curve, and every pixel of an adjustment or a render asks it of the same
coefficients. The same value as f() itself, whatever was asked before. */
template <int N, class F>
inline double forLastCoefficients(const double* p, const F& f)
{
    thread_local double key[N];
    thread_local double value = 0;
    thread_local bool have = false;
    bool same = have;
    for (int k = 0; k < N && same; ++k)
        same = key[k] == p[k];
    if (same)
        return value;
    value = f();
    for (int k = 0; k < N; ++k)
        key[k] = p[k];
    have = true;
    return value;
}

/** The pixel (u, v) of the point (mx, my) of the normalised image plane through the focal lengths and principal point
p = {fx, fy, cx, cy, ...} (the first parameters of the kb, ds and eucm models). */
template <class T>
inline void pinholePixel(const T* p, const T& mx, const T& my, T& u, T& v)
{
    u = p[0] * mx + p[2];
    v = p[1] * my + p[3];
}

/** The point (mx, my) of the normalised image plane at the pixel (u, v): pinholePixel's inverse. */
template <class T>
inline void pinholePoint(const T* p, const T& u, const T& v, T& mx, T& my)
{
    mx = (u - p[2]) / p[0];
    my = (v - p[3]) / p[1];
}

/** "" when every value is finite, else the message naming the first that is not. */
inline std::string finiteParams(const char* model, const double* p, int n, const char* const* names)
{
    for (int k = 0; k < n; ++k)
        if (!std::isfinite(p[k]))
            return std::string("the ") + model + " lens's parameter " + names[k] + " must be finite";
    return "";
}

/** finiteParams, then the message when the focal lengths p[0] = fx, p[1] = fy are not both positive. */
inline std::string focalParams(const char* model, const double* p, int n, const char* const* names)
{
    std::string e = finiteParams(model, p, n, names);
    if (e.empty() && !(p[0] > 0 && p[1] > 0))
        e = std::string("the ") + model + " lens's focal lengths fx, fy must be positive";
    return e;
}

} // namespace lens
} // namespace omni
} // namespace cv

#endif
