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
        return forLastCoefficients<4>(p + 4, [&] {
            return radialLimitAngle([&](double t, double& d, double& dd) { distortion(p, t, d, dd); });
        });
    }

    template <class T>
    static bool unproject(const T* p, const LensFrame<T>&, const T& u, const T& v, T ray[3])
    {
        double pd[kNumParams];
        scalarValues(p, pd);
        T mx, my;
        pinholePoint(p, u, v, mx, my);
        return radialRay([&](double t, double& d, double& dd) { distortion(pd, t, d, dd); },
                         [&](const T& t, T& d, T& dd) { distortion(p, t, d, dd); }, maxTheta(pd), mx, my, ray);
    }

    template <class T>
    static bool project(const T* p, const LensFrame<T>&, const T* ray, T& u, T& v)
    {
        double pd[kNumParams];
        scalarValues(p, pd);
        T mx, my; // d(theta) / rho -> 1 on the axis
        if (!radialPoint([&](const T& t, T& d, T& dd) { distortion(p, t, d, dd); }, maxTheta(pd), T(1), ray, mx, my))
            return false;
        pinholePixel(p, mx, my, u, v);
        return true;
    }

    static std::string checkParams(const double* p)
    {
        return focalParams(kName, p, kNumParams, paramNames());
    }
};

} // namespace lens
} // namespace omni
} // namespace cv

#endif
