// The double sphere model (Usenko, Demmel and Cremers, 3DV 2018), as Basalt and Kalibr (ds-none) write it.
#ifndef OMNI_SRC_LENS_DOUBLE_SPHERE_HPP
#define OMNI_SRC_LENS_DOUBLE_SPHERE_HPP

#include "lens_common.hpp"

namespace cv {
namespace omni {
namespace lens {

/** The weight w of the limit z > -w rho of the directions that the ds and eucm models image (w1 of ds):
alpha / (1 - alpha) for alpha <= 1/2, else (1 - alpha) / alpha. */
inline double alphaLimitWeight(double alpha)
{
    return alpha <= 0.5 ? alpha / (1 - alpha) : (1 - alpha) / alpha;
}

/** The pixel of the point (x, y) / norm through the focal lengths and principal point (pinholePixel), the last step of
the ds and eucm projections; false unless norm > 0. */
template <class T>
inline bool pixelOverNorm(const T* p, const T& x, const T& y, const T& norm, T& u, T& v)
{
    if (!(scalarOf(norm) > 0))
        return false;
    pinholePixel(p, T(x / norm), T(y / norm), u, v);
    return true;
}

/** Parameters {fx, fy, cx, cy, xi, alpha}. Projection of a point (x, y, z): d1 = |(x, y, z)|, k = xi d1 + z,
d2 = |(x, y, k)|, m = (x, y) / (alpha d2 + (1 - alpha) k), u = fx mx + cx, v = fy my + cy; defined where
z > -w2 d1, w2 = (w1 + xi) / sqrt(2 w1 xi + xi^2 + 1), w1 = alpha / (1 - alpha) for alpha <= 1/2, else
(1 - alpha) / alpha. Unprojection (closed form): r^2 = |m|^2 (at most 1 / (2 alpha - 1) for alpha > 1/2),
mz = (1 - alpha^2 r^2) / (alpha sqrt(1 - (2 alpha - 1) r^2) + 1 - alpha),
ray = (mz xi + sqrt(mz^2 + (1 - xi^2) r^2)) / (mz^2 + r^2) (mx, my, mz) - (0, 0, xi). */
struct DoubleSphereLens {
    static constexpr const char* kName = "ds";
    static constexpr int kNumParams = 6;
    static const char* const* paramNames()
    {
        static const char* const n[] = {"fx", "fy", "cx", "cy", "xi", "alpha"};
        return n;
    }

    template <class T>
    static bool unproject(const T* p, const LensFrame<T>&, const T& u, const T& v, T ray[3])
    {
        using std::sqrt;
        const T &xi = p[4], &alpha = p[5];
        T mx, my;
        pinholePoint(p, u, v, mx, my);
        const T r2 = mx * mx + my * my;
        const T s1 = T(1) - (T(2) * alpha - T(1)) * r2;
        if (!(s1 >= T(0)))
            return false;
        const T mz = (T(1) - alpha * alpha * r2) / (alpha * sqrt(s1) + T(1) - alpha);
        const T mz2 = mz * mz;
        const T s2 = mz2 + (T(1) - xi * xi) * r2;
        if (!(s2 >= T(0)) || !(scalarOf(mz2 + r2) > 0))
            return false;
        const T k = (mz * xi + sqrt(s2)) / (mz2 + r2);
        ray[0] = k * mx;
        ray[1] = k * my;
        ray[2] = k * mz - xi;
        const T n = sqrt(ray[0] * ray[0] + ray[1] * ray[1] + ray[2] * ray[2]);
        if (!(scalarOf(n) > 0))
            return false;
        for (int c = 0; c < 3; ++c)
            ray[c] /= n;
        // Only the branch the projection maps back: past the limit angle the formula folds over.
        return validDirection(p, ray);
    }

    template <class T>
    static bool validDirection(const T* p, const T* ray)
    {
        using std::sqrt;
        const double xi = scalarOf(p[4]), alpha = scalarOf(p[5]);
        const double w1 = alphaLimitWeight(alpha);
        const double w2 = (w1 + xi) / std::sqrt(2 * w1 * xi + xi * xi + 1);
        const double x = scalarOf(ray[0]), y = scalarOf(ray[1]), z = scalarOf(ray[2]);
        return z > -w2 * std::sqrt(x * x + y * y + z * z);
    }

    template <class T>
    static bool project(const T* p, const LensFrame<T>&, const T* ray, T& u, T& v)
    {
        using std::sqrt;
        const T &xi = p[4], &alpha = p[5];
        const T &x = ray[0], &y = ray[1], &z = ray[2];
        const T xx = x * x + y * y;
        const T d1 = sqrt(xx + z * z);
        if (!(scalarOf(d1) > 0) || !validDirection(p, ray))
            return false;
        const T k = xi * d1 + z;
        const T d2 = sqrt(xx + k * k);
        const T norm = alpha * d2 + (T(1) - alpha) * k;
        return pixelOverNorm(p, x, y, norm, u, v);
    }

    static std::string checkParams(const double* p)
    {
        std::string e = focalParams(kName, p, kNumParams, paramNames());
        if (!e.empty())
            return e;
        if (!(p[4] > -1 && p[4] < 1))
            return "the ds lens's xi must lie in (-1, 1)";
        if (!(p[5] >= 0 && p[5] < 1))
            return "the ds lens's alpha must lie in [0, 1)";
        return "";
    }
};

/** The extended unified camera model (Khomenko, Bajard and Fournier, 2016), as Basalt and Kalibr (eucm-none) write
it. Parameters {fx, fy, cx, cy, alpha, beta}. Projection: rho = sqrt(beta (x^2 + y^2) + z^2),
m = (x, y) / (alpha rho + (1 - alpha) z), defined where z > -w rho, w = alpha / (1 - alpha) for alpha <= 1/2, else
(1 - alpha) / alpha. Unprojection: r^2 = |m|^2 (at most 1 / (beta (2 alpha - 1)) for alpha > 1/2),
mz = (1 - beta alpha^2 r^2) / (alpha sqrt(1 - (2 alpha - 1) beta r^2) + 1 - alpha), ray along (mx, my, mz). */
struct EucmLens {
    static constexpr const char* kName = "eucm";
    static constexpr int kNumParams = 6;
    static const char* const* paramNames()
    {
        static const char* const n[] = {"fx", "fy", "cx", "cy", "alpha", "beta"};
        return n;
    }

    template <class T>
    static bool validDirection(const T* p, const T* ray)
    {
        const double alpha = scalarOf(p[4]), beta = scalarOf(p[5]);
        const double w = alphaLimitWeight(alpha);
        const double x = scalarOf(ray[0]), y = scalarOf(ray[1]), z = scalarOf(ray[2]);
        return z > -w * std::sqrt(beta * (x * x + y * y) + z * z);
    }

    template <class T>
    static bool unproject(const T* p, const LensFrame<T>&, const T& u, const T& v, T ray[3])
    {
        using std::sqrt;
        const T &alpha = p[4], &beta = p[5];
        T mx, my;
        pinholePoint(p, u, v, mx, my);
        const T r2 = mx * mx + my * my;
        const T s = T(1) - (T(2) * alpha - T(1)) * beta * r2;
        if (!(s >= T(0)))
            return false;
        const T mz = (T(1) - beta * alpha * alpha * r2) / (alpha * sqrt(s) + T(1) - alpha);
        const T n = sqrt(r2 + mz * mz);
        if (!(scalarOf(n) > 0))
            return false;
        ray[0] = mx / n;
        ray[1] = my / n;
        ray[2] = mz / n;
        return validDirection(p, ray);
    }

    template <class T>
    static bool project(const T* p, const LensFrame<T>&, const T* ray, T& u, T& v)
    {
        using std::sqrt;
        const T &alpha = p[4], &beta = p[5];
        const T &x = ray[0], &y = ray[1], &z = ray[2];
        if (!validDirection(p, ray))
            return false;
        const T rho = sqrt(beta * (x * x + y * y) + z * z);
        const T norm = alpha * rho + (T(1) - alpha) * z;
        return pixelOverNorm(p, x, y, norm, u, v);
    }

    static std::string checkParams(const double* p)
    {
        std::string e = focalParams(kName, p, kNumParams, paramNames());
        if (!e.empty())
            return e;
        if (!(p[4] >= 0 && p[4] < 1))
            return "the eucm lens's alpha must lie in [0, 1)";
        if (!(p[5] > 0))
            return "the eucm lens's beta must be positive";
        return "";
    }
};

} // namespace lens
} // namespace omni
} // namespace cv

#endif
