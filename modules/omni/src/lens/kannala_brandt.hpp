// The Kannala-Brandt model (Kannala and Brandt, PAMI 2006) with four coefficients, as OpenCV's fisheye module,
// Basalt's kb4 and Kalibr's pinhole-equi write it, valid past 90 degrees.
#ifndef OMNI_SRC_LENS_KANNALA_BRANDT_HPP
#define OMNI_SRC_LENS_KANNALA_BRANDT_HPP

#include "lens_common.hpp"

namespace cv {
namespace omni {
namespace lens {

/** Parameters {fx, fy, cx, cy, k1, k2, k3, k4}: m = ((u - cx) / fx, (v - cy) / fy), |m| = d(theta) =
theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8), the ray along m at angle theta. Valid up to the first
angle where d stops increasing (or pi). */
struct KannalaBrandtLens {
    static constexpr const char* kName = "kb";
    static constexpr int kNumParams = 8;
    static const char* const* paramNames()
    {
        static const char* const n[] = {"fx", "fy", "cx", "cy", "k1", "k2", "k3", "k4"};
        return n;
    }

    template <class T>
    static void distortion(const T* p, const T& t, T& d, T& dd)
    {
        const T t2 = t * t;
        d = t * (T(1) + t2 * (p[4] + t2 * (p[5] + t2 * (p[6] + t2 * p[7]))));
        dd = T(1) + t2 * (T(3) * p[4] + t2 * (T(5) * p[5] + t2 * (T(7) * p[6] + t2 * T(9) * p[7])));
    }

    static double maxTheta(const double* p)
    {
        return firstStationaryAngle([&](double t) {
            double d, dd;
            distortion(p, t, d, dd);
            return dd;
        });
    }

    template <class T>
    static bool unproject(const T* p, const LensFrame<T>&, const T& u, const T& v, T ray[3])
    {
        using std::sqrt;
        const T mx = (u - p[2]) / p[0], my = (v - p[3]) / p[1];
        const T r2 = mx * mx + my * my;
        if (!(scalarOf(r2) > 0)) {
            ray[0] = T(0), ray[1] = T(0), ray[2] = T(1);
            return true;
        }
        const T r = sqrt(r2);
        double pd[kNumParams];
        for (int k = 0; k < kNumParams; ++k)
            pd[k] = scalarOf(p[k]);
        T theta;
        if (!invertRadial([&](double t, double& d, double& dd) { distortion(pd, t, d, dd); },
                          [&](const T& t, T& d, T& dd) { distortion(p, t, d, dd); }, r, maxTheta(pd), theta))
            return false;
        rayOfAngle(mx, my, r, theta, ray);
        return true;
    }

    template <class T>
    static bool project(const T* p, const LensFrame<T>&, const T* ray, T& u, T& v)
    {
        using std::atan2;
        using std::sqrt;
        const T rho2 = ray[0] * ray[0] + ray[1] * ray[1];
        const T n2 = rho2 + ray[2] * ray[2];
        if (!(scalarOf(n2) > 0))
            return false;
        double pd[kNumParams];
        for (int k = 0; k < kNumParams; ++k)
            pd[k] = scalarOf(p[k]);
        T mx, my;
        if (scalarOf(rho2) > 1e-20 * scalarOf(n2)) {
            const T rho = sqrt(rho2);
            const T theta = atan2(rho, ray[2]);
            if (!(scalarOf(theta) <= maxTheta(pd)))
                return false;
            T d, dd;
            distortion(p, theta, d, dd);
            mx = d * ray[0] / rho;
            my = d * ray[1] / rho;
        } else if (scalarOf(ray[2]) > 0) {
            mx = ray[0] / ray[2]; // d(theta) / rho -> 1 / z on the axis
            my = ray[1] / ray[2];
        } else {
            return false;
        }
        u = p[0] * mx + p[2];
        v = p[1] * my + p[3];
        return true;
    }

    static std::string checkParams(const double* p)
    {
        std::string e = finiteParams(kName, p, kNumParams, paramNames());
        if (e.empty() && !(p[0] > 0 && p[1] > 0))
            e = "the kb lens's focal lengths fx, fy must be positive";
        return e;
    }
};

} // namespace lens
} // namespace omni
} // namespace cv

#endif
