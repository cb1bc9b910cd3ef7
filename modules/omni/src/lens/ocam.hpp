// Scaramuzza's omnidirectional model (Scaramuzza, Martinelli and Siegwart, ICVS 2006), as OCamCalib's ocam_model
// holds it.
#ifndef OMNI_SRC_LENS_OCAM_HPP
#define OMNI_SRC_LENS_OCAM_HPP

#include "lens_common.hpp"


namespace cv {
namespace omni {
namespace lens {

/** Parameters {xc, yc, c, d, e, N, pol_0 .. pol_{N-1}, invpol_0 .. invpol_{M-1}} (a variable number). (xc, yc) is
the centre as (row, column), pixels; [c d; e 1] the affine of the sensor. A pixel (u, v) = (column, row) has the
point p = [c d; e 1]^-1 (v - xc, u - yc) and the direction (p, pol(|p|)) in OCamCalib's frame (x along the rows, y
along the columns, z = pol(rho), pol_0 < 0: towards the scene is -z); in cvomni's frame the ray is
(p_y, p_x, -pol(|p|)) normalised. Valid where the angle to the axis grows with rho: rho pol'(rho) - pol(rho) > 0.
The projection solves rho cos(theta) + pol(rho) sin(theta) = 0 exactly (Newton's method from invpol, the
world2cam polynomial of elevation atan(z / |(x, y)|), which OCamCalib fits as an approximate inverse and this
model keeps for the file). */
struct OcamLens {
    static constexpr const char* kName = "ocam";
    static constexpr int kNumParams = -1; //!< variable
    static const char* const* paramNames()
    {
        static const char* const n[] = {"xc", "yc", "c", "d", "e", "N"};
        return n;
    }

    //! The most parameters an ocam lens may have (6 + pol + invpol).
    static constexpr int kMaxParams = 6 + 64;

    template <class T>
    static int polCount(const T* p)
    {
        return static_cast<int>(scalarOf(p[5]));
    }

    //! z = pol(rho) and dz/drho, pol's coefficients from p[6].
    template <class T>
    static void pol(const T* p, const T& rho, T& z, T& dz)
    {
        const int n = polCount(p);
        z = T(0);
        dz = T(0);
        for (int k = n - 1; k >= 0; --k) {
            dz = dz * rho + z;
            z = z * rho + p[6 + k];
        }
    }

    template <class T>
    static void scalarParams(const T* p, double* pd)
    {
        const int n = 6 + polCount(p);
        for (int k = 0; k < n; ++k)
            pd[k] = scalarOf(p[k]);
    }

    //! The radius (OCamCalib's units, pixels after the affine) where the angle stops increasing, scanned up to limit.
    static double maxRho(const double* p, double limit)
    {
        return firstStationaryAngle(
            [&](double rho) {
                double z, dz;
                pol(p, rho, z, dz);
                return rho * dz - z;
            },
            limit);
    }

    static double rhoLimit(double width, double height) { return 2.0 * std::max(1000.0, std::max(width, height)); }

    template <class T>
    static bool unproject(const T* p, const LensFrame<T>& f, const T& u, const T& v, T ray[3])
    {
        using std::sqrt;
        const T &xc = p[0], &yc = p[1], &c = p[2], &d = p[3], &e = p[4];
        const T invdet = T(1) / (c - d * e);
        const T r = v - xc, s = u - yc;
        const T xp = invdet * (r - d * s);
        const T yp = invdet * (-e * r + c * s);
        const T r2 = xp * xp + yp * yp;
        const T rho = scalarOf(r2) > 0 ? T(sqrt(r2)) : T(0);
        T z, dz;
        pol(p, rho, z, dz);
        if (!(scalarOf(rho) * scalarOf(dz) - scalarOf(z) > 0))
            return false;
        const T n = sqrt(rho * rho + z * z);
        if (!(scalarOf(n) > 0))
            return false;
        ray[0] = yp / n;
        ray[1] = xp / n;
        ray[2] = -z / n;
        double pd[kMaxParams];
        scalarParams(p, pd);
        return scalarOf(rho) <= maxRho(pd, rhoLimit(f.width, f.height));
    }

    template <class T>
    static bool project(const T* p, const LensFrame<T>& f, const T* ray, T& u, T& v)
    {
        using std::atan2;
        using std::cos;
        using std::sin;
        using std::sqrt;
        // OCamCalib's frame: x = cvomni's y, y = cvomni's x, z = -cvomni's z.
        const T ox = ray[1], oy = ray[0], oz = -ray[2];
        const T nxy = sqrt(ox * ox + oy * oy);
        double pd[kMaxParams];
        scalarParams(p, pd);
        const double rhoMax = maxRho(pd, rhoLimit(f.width, f.height));
        T xp, yp;
        if (scalarOf(nxy) > 1e-12 * std::abs(scalarOf(oz))) {
            const T theta = atan2(nxy, -oz); // angle to the optical axis
            const T ct = cos(theta), st = sin(theta);
            // g(rho) = rho cos(theta) + pol(rho) sin(theta) increases with rho where the model is valid.
            auto gD = [&](double rho, double& g, double& dg) {
                double z, dz;
                pol(pd, rho, z, dz);
                const double cth = scalarOf(ct), sth = scalarOf(st);
                g = rho * cth + z * sth;
                dg = cth + dz * sth;
            };
            double g0, g1, dg;
            gD(0.0, g0, dg);
            gD(rhoMax, g1, dg);
            if (!(g0 <= 0 && g1 >= 0))
                return false;
            // Bisection bracket with Newton steps, in double.
            double lo = 0, hi = rhoMax, rho = 0.5 * (lo + hi);
            for (int it = 0; it < 200; ++it) {
                double g;
                gD(rho, g, dg);
                (g > 0 ? hi : lo) = rho;
                double next = dg > 0 ? rho - g / dg : 0.5 * (lo + hi);
                if (!(next > lo && next < hi))
                    next = 0.5 * (lo + hi);
                if (std::abs(next - rho) <= 1e-14 * std::max(1.0, rho)) {
                    rho = next;
                    break;
                }
                rho = next;
            }
            // One Newton step in T for the derivatives.
            T z, dz;
            const T rt = T(rho);
            pol(p, rt, z, dz);
            const T g = rt * ct + z * st, dgT = ct + dz * st;
            const T rhoT = rt - g / dgT;
            xp = rhoT * ox / nxy;
            yp = rhoT * oy / nxy;
        } else if (scalarOf(oz) < 0) {
            xp = T(0), yp = T(0); // the optical axis
        } else {
            return false;
        }
        const T &xc = p[0], &yc = p[1], &c = p[2], &d = p[3], &e = p[4];
        v = xp * c + yp * d + xc; // row
        u = xp * e + yp + yc;     // column
        return true;
    }

    static std::string checkParams(const double* p, int count)
    {
        if (count < 7)
            return "the ocam lens needs at least 7 parameters (xc, yc, c, d, e, N and N >= 1 coefficients of pol)";
        std::string e = finiteParams(kName, p, 6, paramNames());
        if (!e.empty())
            return e;
        const double N = p[5];
        if (count > kMaxParams)
            return "the ocam lens takes at most " + std::to_string(kMaxParams) + " parameters (got " +
                   std::to_string(count) + ")";
        if (!(N >= 1 && N == std::floor(N) && 6 + N <= count))
            return "the ocam lens's N (the number of coefficients of pol) must be an integer in [1, " +
                   std::to_string(count - 6) + "]";
        for (int k = 6; k < count; ++k)
            if (!std::isfinite(p[k]))
                return "the ocam lens's " + std::string(k < 6 + N ? "pol" : "invpol") + " coefficient " +
                       std::to_string(k < 6 + N ? k - 6 : k - 6 - static_cast<int>(N)) + " must be finite";
        if (!(std::abs(p[2] - p[3] * p[4]) > 1e-12))
            return "the ocam lens's affine [c d; e 1] must be invertible (c - d e != 0)";
        if (!(p[6] < 0))
            return "the ocam lens's pol_0 must be negative (OCamCalib's convention: the scene lies towards -z)";
        return "";
    }
};

} // namespace lens
} // namespace omni
} // namespace cv

#endif
