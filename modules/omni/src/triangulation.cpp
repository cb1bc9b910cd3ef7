// Triangulation from unit rays of calibrated omnidirectional views (see triangulation.hpp).
#include "triangulation.hpp"

#include <cmath>
#include <vector>

namespace cv {
namespace omni {
namespace detail {

bool triangulateRays(const Vec3d* rays, const Matx33d* R, const Vec3d* t, int n, Vec4d& X)
{
    if (n < 2)
        return false;
    // Normal equations of the stacked cross-product rows: sum_k P_k' [m_k]x' [m_k]x P_k, P_k = [R_k | t_k].
    // [m]x' [m]x = I - m m' for a unit m: the component of P_k X orthogonal to the ray.
    Matx44d N = Matx44d::zeros();
    for (int k = 0; k < n; ++k) {
        const Vec3d m = rays[k] * (1.0 / norm(rays[k]));
        Matx34d P;
        for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 3; ++c)
                P(r, c) = R[k](r, c);
            P(r, 3) = t[k][r];
        }
        const Matx33d O = Matx33d::eye() - m * m.t();
        N += P.t() * O * P;
    }
    Matx41d w;
    Matx44d u, vt;
    SVD::compute(N, w, u, vt);
    if (!(w(0) > 0) || !std::isfinite(w(0)) || w(2) < 1e-14 * w(0))
        return false;
    X = Vec4d(vt(3, 0), vt(3, 1), vt(3, 2), vt(3, 3));
    int front = 0;
    for (int k = 0; k < n; ++k) {
        const Vec3d d = R[k] * Vec3d(X[0], X[1], X[2]) + t[k] * X[3];
        front += rays[k].dot(d) > 0 ? 1 : -1;
    }
    if (front < 0)
        X = -X;
    return true;
}

double rayAngleError(const Vec3d& m, const Matx33d& R, const Vec3d& t, const Vec4d& X)
{
    const Vec3d d = R * Vec3d(X[0], X[1], X[2]) + t * X[3];
    const double c = m.dot(d);
    const double s = norm(m.cross(d));
    if (!(s > 0) && !(c > 0))
        return CV_PI;
    return std::atan2(s, c);
}

double triangulationAngle(const Matx33d* R, const Vec3d* t, int n, const Vec4d& X)
{
    // World direction of observation k: from the centre C_k = -R_k' t_k to the point, i.e. the
    // direction of X_{1:3} - C_k X_4.
    std::vector<Vec3d> dirs;
    dirs.reserve(n);
    for (int k = 0; k < n; ++k) {
        const Vec3d C = -(R[k].t() * t[k]);
        Vec3d d = Vec3d(X[0], X[1], X[2]) - C * X[3];
        const double l = norm(d);
        if (l > 0)
            dirs.push_back(d * (1.0 / l));
    }
    double best = 0;
    for (size_t i = 0; i < dirs.size(); ++i)
        for (size_t j = i + 1; j < dirs.size(); ++j)
            best = std::max(best, std::atan2(norm(dirs[i].cross(dirs[j])), dirs[i].dot(dirs[j])));
    return best;
}

bool twoViewDepths(const Vec3d& p, const Vec3d& q, const Matx33d& R, const Vec3d& t, double& d1, double& d2)
{
    // Least squares of d1 (R p) - d2 q = -t.
    const Vec3d a = R * p;
    const double aa = a.dot(a), qq = q.dot(q), aq = a.dot(q);
    const double det = aa * qq - aq * aq;
    if (!(det > 1e-12 * aa * qq))
        return false;
    const double at = a.dot(t), qt = q.dot(t);
    d1 = (-at * qq + aq * qt) / det;
    d2 = (aq * -at + aa * qt) / det;
    return std::isfinite(d1) && std::isfinite(d2);
}

} // namespace detail
} // namespace omni
} // namespace cv
