// The unified model with radial-tangential distortion (Mei and Rives, ICRA 2007), as OpenCV's omnidir module and
// Kalibr's omni-radtan write it.
#ifndef OMNI_SRC_LENS_MEI_HPP
#define OMNI_SRC_LENS_MEI_HPP

#include "lens_common.hpp"

namespace cv {
namespace omni {
namespace lens {

/** Parameters {xi, fx, fy, s, cx, cy, k1, k2, p1, p2}. A point X goes to the unit sphere, Xs = X / |X|, then to the
plane from (0, 0, -xi): x = (Xs_x, Xs_y) / (Xs_z + xi); radial-tangential distortion with r^2 = |x|^2:
xd = x (1 + k1 r^2 + k2 r^4) + (2 p1 x y + p2 (r^2 + 2 x^2), p1 (r^2 + 2 y^2) + 2 p2 x y); pixel
u = fx xd + s yd + cx, v = fy yd + cy. Defined for the directions with cos(theta) > max(-xi, -1 / xi), where the
radius sin(theta) / (cos(theta) + xi) increases with theta. Unprojection inverts the distortion by Newton's method
and lifts x to the sphere: Xs = (xi + sqrt(1 + (1 - xi^2) r^2)) / (r^2 + 1) (x, y, 1) - (0, 0, xi). */
struct MeiLens {
    static constexpr const char* kName = "mei";
    static constexpr int kNumParams = 10;
    static const char* const* paramNames()
    {
        static const char* const n[] = {"xi", "fx", "fy", "s", "cx", "cy", "k1", "k2", "p1", "p2"};
        return n;
    }

    template <class T>
    static void distort(const T* p, const T& x, const T& y, T& xd, T& yd)
    {
        const T r2 = x * x + y * y;
        const T rad = T(1) + r2 * (p[6] + r2 * p[7]);
        xd = x * rad + T(2) * p[8] * x * y + p[9] * (r2 + T(2) * x * x);
        yd = y * rad + p[8] * (r2 + T(2) * y * y) + T(2) * p[9] * x * y;
    }

    //! cos(theta) of the rim of the directions the model maps one to one
    static double minCosTheta(double xi) { return std::max(-xi, xi > 0 ? -1.0 / xi : -1.0); }

    template <class T>
    static bool unproject(const T* p, const LensFrame<T>&, const T& u, const T& v, T ray[3])
    {
        using std::sqrt;
        const T yd = (v - p[5]) / p[2];
        const T xd = (u - p[4] - p[3] * yd) / p[1];
        double pd[kNumParams];
        scalarValues(p, pd);
        // Newton on distort(x) = xd in double, from x = xd, then one step in T (exact derivatives at the root).
        const double tx = scalarOf(xd), ty = scalarOf(yd);
        double x = tx, y = ty;
        bool converged = false;
        for (int it = 0; it < 50; ++it) {
            double fx, fy, J[4];
            jacobian(pd, x, y, fx, fy, J);
            const double ex = fx - tx, ey = fy - ty;
            const double det = J[0] * J[3] - J[1] * J[2];
            if (!(std::abs(det) > 1e-300))
                return false;
            const double dx = (J[3] * ex - J[1] * ey) / det, dy = (-J[2] * ex + J[0] * ey) / det;
            x -= dx;
            y -= dy;
            if (!(std::isfinite(x) && std::isfinite(y)))
                return false;
            if (std::abs(dx) + std::abs(dy) <= 1e-15 * (1 + std::abs(x) + std::abs(y))) {
                converged = true;
                break;
            }
        }
        double fx, fy, J[4];
        jacobian(pd, x, y, fx, fy, J);
        if (!converged && !(std::abs(fx - tx) + std::abs(fy - ty) <= 1e-12 * (1 + std::abs(tx) + std::abs(ty))))
            return false;
        const double det = J[0] * J[3] - J[1] * J[2];
        if (!(det > 0))
            return false; // the distortion folds over here
        T X = T(x), Y = T(y), dxT, dyT;
        distort(p, X, Y, dxT, dyT);
        const T ex = dxT - xd, ey = dyT - yd;
        X = X - (T(J[3]) * ex - T(J[1]) * ey) / T(det);
        Y = Y - (T(-J[2]) * ex + T(J[0]) * ey) / T(det);
        const T &xi = p[0];
        const T r2 = X * X + Y * Y;
        const T s = T(1) + (T(1) - xi * xi) * r2;
        if (!(s >= T(0)))
            return false;
        const T fac = (xi + sqrt(s)) / (r2 + T(1));
        ray[0] = fac * X;
        ray[1] = fac * Y;
        ray[2] = fac - xi;
        const T n = sqrt(ray[0] * ray[0] + ray[1] * ray[1] + ray[2] * ray[2]);
        if (!(scalarOf(n) > 0))
            return false;
        for (int c = 0; c < 3; ++c)
            ray[c] /= n;
        return scalarOf(ray[2]) > minCosTheta(pd[0]);
    }

    template <class T>
    static bool project(const T* p, const LensFrame<T>&, const T* ray, T& u, T& v)
    {
        using std::sqrt;
        const T n = sqrt(ray[0] * ray[0] + ray[1] * ray[1] + ray[2] * ray[2]);
        if (!(scalarOf(n) > 0))
            return false;
        const T zs = ray[2] / n;
        if (!(scalarOf(zs) > minCosTheta(scalarOf(p[0]))))
            return false;
        const T den = zs + p[0];
        const T x = ray[0] / n / den, y = ray[1] / n / den;
        T xd, yd;
        distort(p, x, y, xd, yd);
        double J[4], fx, fy;
        double pd[kNumParams];
        scalarValues(p, pd);
        jacobian(pd, scalarOf(x), scalarOf(y), fx, fy, J);
        if (!(J[0] * J[3] - J[1] * J[2] > 0))
            return false; // the distortion folds over: no one-to-one image
        u = p[1] * xd + p[3] * yd + p[4];
        v = p[2] * yd + p[5];
        return true;
    }

    static void jacobian(const double* p, double x, double y, double& xd, double& yd, double J[4])
    {
        distort(p, x, y, xd, yd);
        const double r2 = x * x + y * y, rad = 1 + r2 * (p[6] + r2 * p[7]);
        const double drad = p[6] + 2 * r2 * p[7]; // d rad / d r2
        J[0] = rad + 2 * x * x * drad + 2 * p[8] * y + 6 * p[9] * x;
        J[1] = 2 * x * y * drad + 2 * p[8] * x + 2 * p[9] * y;
        J[2] = 2 * x * y * drad + 2 * p[8] * x + 2 * p[9] * y;
        J[3] = rad + 2 * y * y * drad + 6 * p[8] * y + 2 * p[9] * x;
    }

    static std::string checkParams(const double* p)
    {
        std::string e = finiteParams(kName, p, kNumParams, paramNames());
        if (!e.empty())
            return e;
        if (!(p[0] >= 0))
            return "the mei lens's xi must be >= 0";
        if (!(p[1] > 0 && p[2] > 0))
            return "the mei lens's focal lengths fx, fy must be positive";
        return "";
    }
};

} // namespace lens
} // namespace omni
} // namespace cv

#endif
