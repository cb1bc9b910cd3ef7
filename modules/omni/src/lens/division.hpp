// The division model of Micusik and Pajdla (CVPR 2003, eq. 3) and its equidistant special case, as lens types.
#ifndef OMNI_SRC_LENS_DIVISION_HPP
#define OMNI_SRC_LENS_DIVISION_HPP

#include "lens_common.hpp"

namespace cv {
namespace omni {
namespace lens {

/** theta = a r / (1 + b r^2), r = |affine (u - center)| / scale (the view field's centre and affine: the paper's
frame). Parameters {a, b}. Valid where theta(r) increases (|b| r^2 < 1) and theta <= pi. Its inverse, the
projection, is r = 2 theta / (a + sqrt(a^2 - 4 b theta^2)). */
struct DivisionLens {
    static constexpr const char* kName = "division";
    static constexpr int kNumParams = 2;
    static const char* const* paramNames()
    {
        static const char* const n[] = {"a", "b"};
        return n;
    }

    template <class T>
    static bool unproject(const T* p, const LensFrame<T>& f, const T& u, const T& v, T ray[3])
    {
        using std::sqrt;
        T x, y;
        f.toModel(u, v, x, y);
        const T r2 = x * x + y * y;
        const T br2 = p[1] * r2;
        if (!(br2 < T(1) && br2 > T(-1)))
            return false;
        if (!(scalarOf(r2) > 0)) {
            ray[0] = T(0), ray[1] = T(0), ray[2] = T(1);
            return true;
        }
        const T r = sqrt(r2);
        const T theta = p[0] * r / (T(1) + br2);
        if (!(theta >= T(0) && theta <= T(CV_PI)))
            return false;
        rayOfAngle(x, y, r, theta, ray);
        return true;
    }

    template <class T>
    static bool project(const T* p, const LensFrame<T>& f, const T* ray, T& u, T& v)
    {
        using std::atan2;
        using std::sqrt;
        const T rho2 = ray[0] * ray[0] + ray[1] * ray[1];
        const T n2 = rho2 + ray[2] * ray[2];
        if (!(scalarOf(n2) > 0))
            return false;
        T k; // model radius per unit of |(x, y)|
        if (scalarOf(rho2) > 1e-20 * scalarOf(n2)) {
            const T rho = sqrt(rho2);
            const T th = atan2(rho, ray[2]);
            const T disc = p[0] * p[0] - T(4) * p[1] * th * th;
            if (!(disc > T(0)))
                return false;
            const T r = T(2) * th / (p[0] + sqrt(disc));
            if (!(p[1] * r * r < T(1) && p[1] * r * r > T(-1)))
                return false;
            k = r / rho;
        } else if (scalarOf(ray[2]) > 0) {
            k = T(1) / (p[0] * ray[2]); // on the axis theta / rho -> 1 / z
        } else {
            return false; // the backward axis has no direction in the image
        }
        f.fromModel(k * ray[0], k * ray[1], u, v);
        return true;
    }

    static std::string checkParams(const double* p)
    {
        std::string e = finiteParams(kName, p, kNumParams, paramNames());
        if (e.empty() && !(p[0] > 0))
            e = "the division lens's a must be positive";
        return e;
    }
};

/** theta = a r, r = |affine (u - center)| / scale: the division model with b = 0. Parameters {a}. */
struct EquidistantLens {
    static constexpr const char* kName = "equidistant";
    static constexpr int kNumParams = 1;
    static const char* const* paramNames()
    {
        static const char* const n[] = {"a"};
        return n;
    }

    template <class T>
    static bool unproject(const T* p, const LensFrame<T>& f, const T& u, const T& v, T ray[3])
    {
        const T ab[2] = {p[0], T(0)};
        return DivisionLens::unproject(ab, f, u, v, ray);
    }
    template <class T>
    static bool project(const T* p, const LensFrame<T>& f, const T* ray, T& u, T& v)
    {
        const T ab[2] = {p[0], T(0)};
        return DivisionLens::project(ab, f, ray, u, v);
    }
    static std::string checkParams(const double* p)
    {
        std::string e = finiteParams(kName, p, kNumParams, paramNames());
        if (e.empty() && !(p[0] > 0))
            e = "the equidistant lens's a must be positive";
        return e;
    }
};

} // namespace lens
} // namespace omni
} // namespace cv

#endif
