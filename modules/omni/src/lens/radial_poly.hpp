// WoodScape's radial polynomial model (Yogamani et al., ICCV 2019): the image radius as a polynomial of the angle.
#ifndef OMNI_SRC_LENS_RADIAL_POLY_HPP
#define OMNI_SRC_LENS_RADIAL_POLY_HPP

#include "lens_common.hpp"

namespace cv {
namespace omni {
namespace lens {

/** Parameters {k1, k2, k3, k4, cx_offset, cy_offset, aspect_ratio}: rho(theta) = k1 theta + k2 theta^2 + k3 theta^3 +
k4 theta^4 pixels; a ray at angle theta in direction phi is imaged at (u, v) = (cx, cy) + rho (cos phi, aspect_ratio
sin phi), with the principal point (cx, cy) = (width / 2 + cx_offset, height / 2 + cy_offset) (cvomni's pixel
convention). Valid up to the first angle where rho stops increasing (or pi). */
struct RadialPolyLens {
    static constexpr const char* kName = "radial_poly";
    static constexpr int kNumParams = 7;
    static const char* const* paramNames()
    {
        static const char* const n[] = {"k1", "k2", "k3", "k4", "cx_offset", "cy_offset", "aspect_ratio"};
        return n;
    }

    template <class T>
    static void radius(const T* p, const T& t, T& rho, T& drho)
    {
        rho = t * (p[0] + t * (p[1] + t * (p[2] + t * p[3])));
        drho = p[0] + t * (T(2) * p[1] + t * (T(3) * p[2] + t * T(4) * p[3]));
    }

    static double maxTheta(const double* p)
    {
        return forLastCoefficients<4>(p, [&] {
            return radialLimitAngle([&](double t, double& r, double& dr) { radius(p, t, r, dr); });
        });
    }

    template <class T>
    static bool unproject(const T* p, const LensFrame<T>& f, const T& u, const T& v, T ray[3])
    {
        double pd[kNumParams];
        scalarValues(p, pd);
        return radialRay([&](double t, double& q, double& dq) { radius(pd, t, q, dq); },
                         [&](const T& t, T& q, T& dq) { radius(p, t, q, dq); }, maxTheta(pd),
                         u - (T(0.5 * f.width) + p[4]), (v - (T(0.5 * f.height) + p[5])) / p[6], ray);
    }

    template <class T>
    static bool project(const T* p, const LensFrame<T>& f, const T* ray, T& u, T& v)
    {
        double pd[kNumParams];
        scalarValues(p, pd);
        T dx, dy; // rho / n -> k1 on the axis
        if (!radialPoint([&](const T& t, T& q, T& dq) { radius(p, t, q, dq); }, maxTheta(pd), p[0], ray, dx, dy))
            return false;
        u = T(0.5 * f.width) + p[4] + dx;
        v = T(0.5 * f.height) + p[5] + p[6] * dy;
        return true;
    }

    static std::string checkParams(const double* p)
    {
        std::string e = finiteParams(kName, p, kNumParams, paramNames());
        if (!e.empty())
            return e;
        if (!(p[0] > 0))
            return "the radial_poly lens's k1 (the image radius per radian at the centre) must be positive";
        if (!(p[6] > 0))
            return "the radial_poly lens's aspect_ratio must be positive";
        return "";
    }
};

} // namespace lens
} // namespace omni
} // namespace cv

#endif
