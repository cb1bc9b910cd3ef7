// The reprojection error of bundleAdjustOmni through the paper's division lens with the view-field centre held, with
// its derivatives written out (Ceres' automatic derivatives carry twelve numbers through every operation of the
// residual, a large part of the adjustment's time).
#ifndef OMNI_SRC_ADJUSTMENT_ANALYTIC_REPROJECTION_HPP
#define OMNI_SRC_ADJUSTMENT_ANALYTIC_REPROJECTION_HPP

#include "reprojection_error.hpp"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <cmath>

namespace cv {
namespace omni {
namespace detail {

/** SO(3)'s left Jacobian at the angle-axis phi (row-major): exp(phi + d) = exp(J d) exp(phi) to first order, so that
d(R(phi) p)/d phi = -[R(phi) p]x J. */
inline void so3LeftJacobian(const double* phi, double* J)
{
    const double t2 = phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2];
    double c1, c2;
    if (t2 < 1e-10) { // the series: the closed form loses its digits to cancellation
        c1 = 0.5 - t2 / 24.0;
        c2 = 1.0 / 6.0 - t2 / 120.0;
    } else {
        const double t = std::sqrt(t2);
        c1 = (1.0 - std::cos(t)) / t2;
        c2 = (t - std::sin(t)) / (t2 * t);
    }
    const double K[9] = {0, -phi[2], phi[1], phi[2], 0, -phi[0], -phi[1], phi[0], 0};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            double K2 = 0;
            for (int k = 0; k < 3; ++k)
                K2 += K[3 * i + k] * K[3 * k + j];
            J[3 * i + j] = (i == j ? 1.0 : 0.0) + c1 * K[3 * i + j] + c2 * K2;
        }
}

/** HeldCentreReprojectionError (blocks: rotation 3, centre C 3, homogeneous point 4, lens (a, b) 2) with analytic
derivatives. The residual is HeldCentreReprojectionError's own, evaluated in doubles; the derivatives are those of its
formula: q = R (X - C W), theta = atan2(|q_xy|, q_z), r = 2 theta / (a + sqrt(a^2 - 4 b theta^2)), the pixel
centre + scale A^-1 r q_xy / |q_xy|. Near the optical axis (|q_xy| / |q| below 1e-6, where theta / |q_xy| is a ratio of
small numbers) the automatic derivatives of the same functor are used. */
class AnalyticHeldCentreReprojection : public ceres::SizedCostFunction<2, 3, 3, 4, 2> {
public:
    AnalyticHeldCentreReprojection(const Point2d& u, const Matx22d& Ainv, double scale, const Point2d& centre)
        : f_(u, Ainv, scale, centre), autodiff_(new HeldCentreReprojectionError(u, Ainv, scale, centre))
    {
    }

    bool Evaluate(double const* const* p, double* res, double** jac) const override
    {
        if (!f_(p[0], p[1], p[2], p[3], res))
            return false;
        if (!jac)
            return true;
        const double *rot = p[0], *C = p[1], *X = p[2], *ab = p[3];
        const double pw[3] = {X[0] - C[0] * X[3], X[1] - C[1] * X[3], X[2] - C[2] * X[3]};
        double q[3];
        ceres::AngleAxisRotatePoint(rot, pw, q);
        const double rho2 = q[0] * q[0] + q[1] * q[1], n2 = rho2 + q[2] * q[2];
        if (!(rho2 > 1e-12 * n2))
            return autodiff_.Evaluate(p, res, jac);
        const double rho = std::sqrt(rho2), th = std::atan2(rho, q[2]);
        const double a = ab[0], b = ab[1];
        const double disc = a * a - 4.0 * b * th * th;
        if (!(disc > 0)) // the peak of theta(r): no derivative there (the automatic derivatives fail there too)
            return false;
        const double D = std::sqrt(disc), s = a + D;
        const double r = 2.0 * th / s;
        // dr/dtheta, dr/da, dr/db
        const double drdth = 2.0 / s + 8.0 * b * th * th / (s * s * D);
        const double drda = -2.0 * th / (s * s) * (1.0 + a / D);
        const double drdb = 4.0 * th * th * th / (s * s * D);
        // m = r q_xy / rho; dm/dq (2 x 3)
        const double ex = q[0] / rho, ey = q[1] / rho;
        const double dthdq[3] = {q[2] / n2 * ex, q[2] / n2 * ey, -rho / n2};
        const double k = r / rho;
        double dm[2][3];
        const double e[2] = {ex, ey};
        for (int i = 0; i < 2; ++i)
            for (int j = 0; j < 3; ++j) {
                double v = drdth * dthdq[j] * e[i];
                if (j < 2)
                    v += k * ((i == j ? 1.0 : 0.0) - e[i] * e[j]);
                dm[i][j] = v;
            }
        // the pixel: scale A^-1 m
        const Matx22d& Ai = f_.e_.Ainv_;
        const double sc = f_.e_.scale_;
        const double P[2][2] = {{sc * Ai(0, 0), sc * Ai(0, 1)}, {sc * Ai(1, 0), sc * Ai(1, 1)}};
        double dq[2][3]; // d residual / d q
        for (int i = 0; i < 2; ++i)
            for (int j = 0; j < 3; ++j)
                dq[i][j] = P[i][0] * dm[0][j] + P[i][1] * dm[1][j];
        double R[9]; // column-major
        ceres::AngleAxisToRotationMatrix(rot, R);
        auto Rij = [&](int i, int j) { return R[i + 3 * j]; };
        double dp[2][3]; // d residual / d pw = dq R
        for (int i = 0; i < 2; ++i)
            for (int j = 0; j < 3; ++j)
                dp[i][j] = dq[i][0] * Rij(0, j) + dq[i][1] * Rij(1, j) + dq[i][2] * Rij(2, j);
        if (jac[0]) { // d q / d rot = -[q]x J_l(rot)
            double J[9];
            so3LeftJacobian(rot, J);
            const double Q[9] = {0, -q[2], q[1], q[2], 0, -q[0], -q[1], q[0], 0};
            for (int i = 0; i < 2; ++i) {
                double dqQ[3];
                for (int j = 0; j < 3; ++j)
                    dqQ[j] = -(dq[i][0] * Q[j] + dq[i][1] * Q[3 + j] + dq[i][2] * Q[6 + j]);
                for (int j = 0; j < 3; ++j)
                    jac[0][3 * i + j] = dqQ[0] * J[j] + dqQ[1] * J[3 + j] + dqQ[2] * J[6 + j];
            }
        }
        if (jac[1])
            for (int i = 0; i < 2; ++i)
                for (int j = 0; j < 3; ++j)
                    jac[1][3 * i + j] = -X[3] * dp[i][j];
        if (jac[2])
            for (int i = 0; i < 2; ++i) {
                for (int j = 0; j < 3; ++j)
                    jac[2][4 * i + j] = dp[i][j];
                jac[2][4 * i + 3] = -(dp[i][0] * C[0] + dp[i][1] * C[1] + dp[i][2] * C[2]);
            }
        if (jac[3]) {
            const double dmda[2] = {drda * ex, drda * ey}, dmdb[2] = {drdb * ex, drdb * ey};
            for (int i = 0; i < 2; ++i) {
                jac[3][2 * i] = P[i][0] * dmda[0] + P[i][1] * dmda[1];
                jac[3][2 * i + 1] = P[i][0] * dmdb[0] + P[i][1] * dmdb[1];
            }
        }
        return true;
    }

private:
    HeldCentreReprojectionError f_;
    ceres::AutoDiffCostFunction<HeldCentreReprojectionError, 2, 3, 3, 4, 2> autodiff_;
};

} // namespace detail
} // namespace omni
} // namespace cv

#endif
