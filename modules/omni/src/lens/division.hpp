// The division model of Micusik and Pajdla (CVPR 2003, eq. 3) and its equidistant special case, as lens types.
#ifndef OMNI_SRC_LENS_DIVISION_HPP
#define OMNI_SRC_LENS_DIVISION_HPP

#include "lens_common.hpp"

#include <type_traits>

namespace cv {
namespace omni {
namespace lens {

/** theta = a r / (1 + b r^2), r = |affine (u - center)| / scale (the view field's centre and affine: the paper's
frame). Parameters {a, b}. Valid where theta(r) increases (|b| r^2 < 1) and theta <= pi. Its inverse, the
projection, is r = 2 theta / (a + sqrt(a^2 - 4 b theta^2)).

This is the one definition of the division lens: its angle, its derivatives in r, a and b, its inverse and its
validity rules are the static functions below, templated on the scalar (double, the vector lanes of the robust loop,
ceres::Jet), and every user of the lens (the estimators' rays, the SIMD residuals, the refinement, the covariance,
OmniCamera) calls them. */
struct DivisionLens {
    static constexpr const char* kName = "division";
    static constexpr int kNumParams = 2;
    static const char* const* paramNames()
    {
        static const char* const n[] = {"a", "b"};
        return n;
    }

    /** The smallest view angle (radians) a lens may have at the radius of its view field: below it the rays lose
    the precision of their pixels. */
    static constexpr double kMinViewTheta = 1e-6;

    /** theta(r) = a r / (1 + b r^2) (eq. 3), r in model units. */
    template <class T, class P>
    static T theta(const T& r, const P& a, const P& b)
    {
        return a * r / (1.0 + b * r * r);
    }

    /** theta / r = a / (1 + b r^2) at the radius r (r2 = r^2): the angle per unit of radius, finite at r = 0 (where it
    is a = dtheta/dr). */
    template <class T, class P>
    static T angleOverRadius(const T& r2, const P& a, const P& b)
    {
        return a / (1.0 + b * r2);
    }

    /** theta, its derivative dtheta/dr = a (1 - b r^2) / (1 + b r^2)^2 and b r^2 at the radius r (r2 = r^2): the
    form the estimators' inner loops evaluate (one division), for any scalar T (double, vector lanes, Jets) with
    the parameters of type P (double, or T). The point's validity is inDomain(br2, th, dthdr). */
    template <class T, class P>
    static void angleAndRate(const T& r2, const T& r, const P& a, const P& b, T& br2, T& th, T& dthdr)
    {
        br2 = b * r2;
        const T iden = 1.0 / (1.0 + br2);
        th = a * r * iden;
        dthdr = a * (1.0 - br2) * (iden * iden);
    }

    /** The one validity rule of an image point under the lens (angleAndRate's br2, th, dthdr): the model has a ray
    where theta(r) increases (|b r^2| < 1 and dtheta/dr > 0, so a > 0) and 0 <= theta <= pi. ok &= the rule: a bool
    for double and Jets, a lane mask for vector lanes (every lane evaluated, no short circuit; by reference, as
    vectors cross functions here). */
    template <class T, class Mask>
    static void keepInDomain(const T& br2, const T& th, const T& dthdr, Mask& ok)
    {
        const T zero = T(), one = zero + 1.0, pi = zero + CV_PI;
        ok &= (br2 < one) & (br2 > -one) & (th <= pi) & (th >= zero) & (dthdr > zero);
    }
    template <class T>
    static bool inDomain(const T& br2, const T& th, const T& dthdr)
    {
        bool ok = true;
        keepInDomain(br2, th, dthdr, ok);
        return ok;
    }

    /** The derivatives in the parameters at the radius r (r2 = r^2): dth = dtheta/d(a, b) = (r / (1 + b r^2),
    -a r^3 / (1 + b r^2)^2), and dg = d(dtheta/dr)/d(a, b) = ((1 - b r^2) / (1 + b r^2)^2,
    a r^2 (b r^2 - 3) / (1 + b r^2)^3). */
    template <class T>
    static void paramRates(const T& r2, const T& r, double a, double b, T dth[2], T dg[2])
    {
        const T u = b * r2, iden = 1.0 / (1.0 + u);
        dth[0] = r * iden;
        dth[1] = -a * r * r2 * (iden * iden);
        dg[0] = (1.0 - u) * (iden * iden);
        dg[1] = a * r2 * (u - 3.0) * (iden * iden * iden);
    }

    /** The radius (model units) of the angle th in [0, pi]: 2 theta / (a + sqrt(a^2 - 4 b theta^2)), eq. (3)
    inverted without its cancellation, which holds for b = 0 and theta = 0 too. The root is taken without squaring
    a (a^2 under- or overflows for extreme a): hypot(a, s) for b <= 0, sqrt((a - s) (a + s)) for b > 0, with
    s = 2 theta sqrt(|b|). -1 where the lens has no such angle (b > 0 and theta past its peak a / (2 sqrt b)). */
    static double radiusOfAngle(double th, double a, double b)
    {
        const double s = 2.0 * th * std::sqrt(std::abs(b));
        double root;
        if (b <= 0) {
            root = std::hypot(a, s);
        } else {
            if (a < s)
                return -1.0;
            root = std::sqrt((a - s) * (a + s));
        }
        return 2.0 * th / (a + root);
    }

    /** a of the one-parameter lens whose view angle at the radius R (model units) is thetaM (the paper's
    field-of-view prior, section 2.1 ad ii): theta(R) = thetaM, a = (1 + b R^2) thetaM / R; da/db = thetaM R. */
    template <class P>
    static P aOfViewAngle(const P& b, double R, double thetaM)
    {
        return (1.0 + b * R * R) * thetaM / R;
    }
    /** da/db = thetaM R on the line of aOfViewAngle: the one direction (da, db) = (thetaM R, 1) db along which the view
    angle at R stays thetaM. */
    static double aOfViewAngleRate(double R, double thetaM) { return thetaM * R; }

    /** Why (a, b) is not a lens over the whole view field of radius R (model units), or Ok: the one validity rule
    of a lens, shared by OmniCamera::validate and every estimator. */
    enum class FieldProblem { Ok, BadA, BadB, NotMonotonic, TooNarrow, PastPi };
    static FieldProblem fieldProblem(double a, double b, double R)
    {
        if (!(std::isfinite(a) && a > 0))
            return FieldProblem::BadA;
        if (!std::isfinite(b))
            return FieldProblem::BadB;
        if (!(std::abs(b * R * R) < 1.0))
            return FieldProblem::NotMonotonic; // theta(r) increasing up to R
        const double thetaR = theta(R, a, b);
        if (!(thetaR >= kMinViewTheta))
            return FieldProblem::TooNarrow;
        if (!(thetaR <= CV_PI * (1 + 1e-12))) // a lens reaching pi at the rim, up to rounding, is one
            return FieldProblem::PastPi;
        return FieldProblem::Ok;
    }
    static bool validOverField(double a, double b, double R) { return fieldProblem(a, b, R) == FieldProblem::Ok; }

    template <class T>
    static bool unproject(const T* p, const LensFrame<T>& f, const T& u, const T& v, T ray[3])
    {
        using std::sqrt;
        T x, y;
        f.toModel(u, v, x, y);
        const T r2 = x * x + y * y;
        if (!(scalarOf(r2) > 0)) {
            if (!inDomain(T(0), T(0), p[0])) // theta = 0, dtheta/dr = a at the centre
                return false;
            ray[0] = T(0), ray[1] = T(0), ray[2] = T(1);
            return true;
        }
        const T r = sqrt(r2);
        T br2, theta, dthdr;
        angleAndRate(r2, r, p[0], p[1], br2, theta, dthdr);
        if (!inDomain(br2, theta, dthdr))
            return false;
        rayOfAngle(x, y, r, theta, ray);
        return true;
    }

    /** The radius (model units) of the angle th for any scalar T (double, ceres::Jet): false where the lens has no
    such angle, by radiusOfAngle's rule on the values (the one rule, OmniCamera::rayToPixel's), and, for Jets, at the
    peak itself (b > 0, theta = a / (2 sqrt b)), where the radius has no derivative. A double is radiusOfAngle's;
    a Jet is 2 theta / (a + sqrt(a^2 - 4 b theta^2)), the same value, whose derivatives exist at b = 0 (those of
    radiusOfAngle's sqrt|b| do not). */
    template <class T, class P>
    static bool radiusOfAngle(const T& th, const P& a, const P& b, T& r)
    {
        using std::sqrt;
        const double rd = radiusOfAngle(scalarOf(th), scalarOf(a), scalarOf(b));
        if (!(rd >= 0))
            return false;
        if constexpr (std::is_same<T, double>::value) {
            r = rd;
        } else {
            const T disc = a * a - 4.0 * b * th * th;
            if (!(scalarOf(disc) > 0))
                return false;
            r = 2.0 * th / (a + sqrt(disc));
        }
        return true;
    }

    /** Ray -> pixel for any scalar T (double, ceres::Jet: the bundle adjustments' reprojection): the ray's angle
    theta = atan2(|(x, y)|, z) on both hemispheres, its radius by radiusOfAngle (the one validity rule), towards
    (x, y). On the axis theta / |(x, y)| -> 1 / z and r -> theta / a, which carries the derivatives there. False for a
    null ray, an angle the lens has no image of, and the backward axis (no direction in the image). */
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
            T r;
            if (!radiusOfAngle(atan2(rho, ray[2]), p[0], p[1], r))
                return false;
            k = r / rho;
        } else if (scalarOf(ray[2]) > 0) {
            k = T(1) / (p[0] * ray[2]);
        } else {
            return false;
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
