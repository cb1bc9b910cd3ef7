// Levenberg-Marquardt refinement of (a, b, R, t) on the inliers, with inlier re-selection (issue 5 item 1).
// The residual is the pixel epipolar residual of epipolar_residual.hpp, differentiated with ceres::Jet (header
// only): the robust loop scores exactly what is minimised here.
#include "refine.hpp"
#include "epipolar_residual.hpp"

#include <ceres/jet.h>
#include <Eigen/Dense>

#include <cmath>
#include <limits>

namespace cv {
namespace omni {
namespace detail {

Matx33d LensPose::essential() const
{
    const Matx33d tx(0, -t[2], t[1], t[2], 0, -t[0], -t[1], t[0], 0);
    return tx * R;
}

void lensPoseResiduals2(const Vec2d* x1, const Vec2d* x2, int n, double a, double b, const Matx33d& E,
                        double scale, double* res2)
{
    for (int i = 0; i < n; ++i) {
        RayDerivative<double> p, q;
        if (!rayWithDerivative(x1[i][0], x1[i][1], a, b, scale, p) ||
            !rayWithDerivative(x2[i][0], x2[i][1], a, b, scale, q)) {
            res2[i] = std::numeric_limits<double>::infinity();
            continue;
        }
        const double r = epipolarPixelResidual(p, q, E.val);
        res2[i] = r * r;
    }
}

namespace {

using Jet = ceres::Jet<double, 7>;

void tangentBasis(const Vec3d& t, Vec3d& b1, Vec3d& b2)
{
    const Vec3d ref = std::abs(t[0]) < 0.6 ? Vec3d(1, 0, 0) : Vec3d(0, 1, 0);
    b1 = normalize(t.cross(ref));
    b2 = t.cross(b1);
}

// (a, b) must be a lens over the whole view field: theta increasing up to R and theta(R) <= pi.
bool validLens(double a, double b, double R)
{
    const double bR2 = b * R * R;
    return a > 0 && std::abs(bR2) < 1.0 && a * R / (1.0 + bR2) <= CV_PI;
}

// exp([w]x), Rodrigues' formula.
Matx33d so3Exp(const Vec3d& w)
{
    const double th = norm(w);
    const Matx33d K(0, -w[2], w[1], w[2], 0, -w[0], -w[1], w[0], 0);
    if (th < 1e-12)
        return Matx33d::eye() + K;
    return Matx33d::eye() + (std::sin(th) / th) * K + ((1.0 - std::cos(th)) / (th * th)) * (K * K);
}

double cauchy(double s, double c2) { return c2 * std::log1p(s / c2); }

// Robust cost over the listed points; +inf when the lens has no ray for one of them.
double robustCost(const Vec2d* x1, const Vec2d* x2, const std::vector<int>& pts, const LensPose& m, double scale,
                  double c2)
{
    const Matx33d E = m.essential();
    double cost = 0;
    for (int i : pts) {
        RayDerivative<double> p, q;
        if (!rayWithDerivative(x1[i][0], x1[i][1], m.a, m.b, scale, p) ||
            !rayWithDerivative(x2[i][0], x2[i][1], m.a, m.b, scale, q))
            return std::numeric_limits<double>::infinity();
        const double r = epipolarPixelResidual(p, q, E.val);
        cost += cauchy(r * r, c2);
    }
    return cost;
}

// Levenberg-Marquardt on the points pts; returns the final robust cost.
double levenbergMarquardt(const Vec2d* x1, const Vec2d* x2, const std::vector<int>& pts, LensPose& m,
                          const RefineOptions& opt)
{
    const double c2 = opt.threshold * opt.threshold;
    const int first = opt.fixLens ? 2 : 0; // parameters: a, b, omega (3), delta (2)
    const int dim = 7 - first;
    double cost = robustCost(x1, x2, pts, m, opt.scale, c2);
    if (!std::isfinite(cost))
        return cost;
    double lambda = 1e-3;
    for (int it = 0; it < opt.maxIters; ++it) {
        // Jacobian at the current point: R (omega) = (I + [omega]x) R0 and t (delta) = t0 + B delta are exact
        // to first order at omega = delta = 0, which is all a Jacobian needs.
        Vec3d b1, b2;
        tangentBasis(m.t, b1, b2);
        const Jet a(m.a, 0), b(m.b, 1);
        const Jet w[3] = {Jet(0.0, 2), Jet(0.0, 3), Jet(0.0, 4)};
        const Jet d0(0.0, 5), d1(0.0, 6);
        Jet t[3], R[9], E[9];
        for (int k = 0; k < 3; ++k)
            t[k] = m.t[k] + b1[k] * d0 + b2[k] * d1;
        const Jet W[9] = {Jet(1.0), -w[2], w[1], w[2], Jet(1.0), -w[0], -w[1], w[0], Jet(1.0)};
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c)
                R[3 * r + c] = W[3 * r] * m.R(0, c) + W[3 * r + 1] * m.R(1, c) + W[3 * r + 2] * m.R(2, c);
        const Jet tx[9] = {Jet(0.0), -t[2], t[1], t[2], Jet(0.0), -t[0], -t[1], t[0], Jet(0.0)};
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c)
                E[3 * r + c] = tx[3 * r] * R[c] + tx[3 * r + 1] * R[3 + c] + tx[3 * r + 2] * R[6 + c];

        Eigen::Matrix<double, 7, 7> H = Eigen::Matrix<double, 7, 7>::Zero();
        Eigen::Matrix<double, 7, 1> g = Eigen::Matrix<double, 7, 1>::Zero();
        for (int i : pts) {
            RayDerivative<Jet> p, q;
            if (!rayWithDerivative(x1[i][0], x1[i][1], a, b, opt.scale, p) ||
                !rayWithDerivative(x2[i][0], x2[i][1], a, b, opt.scale, q))
                continue; // cannot happen at a finite cost
            const Jet r = epipolarPixelResidual(p, q, E);
            // Iteratively reweighted Gauss-Newton for the Cauchy loss: weight rho'(r^2) = 1 / (1 + r^2 / c^2).
            const double wgt = 1.0 / (1.0 + r.a * r.a / c2);
            H.selfadjointView<Eigen::Lower>().rankUpdate(r.v, wgt);
            g += wgt * r.a * r.v;
        }
        H.triangularView<Eigen::StrictlyUpper>() = H.transpose();
        const Eigen::MatrixXd Hs = H.block(first, first, dim, dim);
        const Eigen::VectorXd gs = g.segment(first, dim);
        if (!Hs.allFinite() || !gs.allFinite())
            break;
        bool improved = false;
        for (int tries = 0; tries < 10 && !improved; ++tries) {
            Eigen::MatrixXd A = Hs;
            for (int k = 0; k < dim; ++k)
                A(k, k) += lambda * std::max(Hs(k, k), 1e-12);
            const Eigen::VectorXd step = A.ldlt().solve(-gs);
            if (!step.allFinite()) {
                lambda *= 10;
                continue;
            }
            Eigen::Matrix<double, 7, 1> full = Eigen::Matrix<double, 7, 1>::Zero();
            full.segment(first, dim) = step;
            LensPose cand = m;
            cand.a = m.a + full(0);
            cand.b = m.b + full(1);
            cand.R = so3Exp(Vec3d(full(2), full(3), full(4))) * m.R;
            cand.t = normalize(m.t + b1 * full(5) + b2 * full(6));
            const double c = validLens(cand.a, cand.b, opt.viewRadius)
                                 ? robustCost(x1, x2, pts, cand, opt.scale, c2)
                                 : std::numeric_limits<double>::infinity();
            if (c < cost) {
                const double decrease = cost - c;
                m = cand;
                cost = c;
                lambda = std::max(lambda * 0.1, 1e-10);
                improved = true;
                if (decrease < 1e-9 * (1.0 + cost) || step.lpNorm<Eigen::Infinity>() < 1e-12)
                    return cost;
            } else {
                lambda *= 10;
            }
        }
        if (!improved)
            break;
    }
    return cost;
}

} // namespace

double refineLensPose(const Vec2d* x1, const Vec2d* x2, int n, LensPose& model, std::vector<uchar>& inlier,
                      const RefineOptions& opt)
{
    CV_Assert(static_cast<int>(inlier.size()) == n && opt.threshold > 0 && opt.scale > 0);
    const double t2 = opt.threshold * opt.threshold;
    std::vector<double> res2(n);
    std::vector<int> pts;
    bool fresh = false; // res2 holds the residuals of the current model
    for (int round = 0; round < std::max(opt.maxRounds, 1); ++round) {
        pts.clear();
        for (int i = 0; i < n; ++i)
            if (inlier[i])
                pts.push_back(i);
        if (pts.size() < 8)
            break;
        if (opt.maxPoints > 0 && static_cast<int>(pts.size()) > opt.maxPoints) {
            std::vector<int> sub(opt.maxPoints);
            for (int k = 0; k < opt.maxPoints; ++k)
                sub[k] = pts[static_cast<size_t>(k) * pts.size() / opt.maxPoints];
            pts.swap(sub);
        }
        levenbergMarquardt(x1, x2, pts, model, opt);
        // Re-selection over all points under the refined model.
        lensPoseResiduals2(x1, x2, n, model.a, model.b, model.essential(), opt.scale, res2.data());
        fresh = true;
        int changed = 0;
        int count = 0;
        for (int i = 0; i < n; ++i) {
            const uchar in = res2[i] < t2 ? 1 : 0;
            count += in;
            changed += in != inlier[i] ? 1 : 0;
        }
        if (count < 8)
            break;
        for (int i = 0; i < n; ++i)
            inlier[i] = res2[i] < t2 ? 1 : 0;
        // Another round only when the set moved by more than 0.5 % of it: refitting a set that gained or lost a
        // point or two at the threshold moves the estimate far less than the noise, and costs a full LM run.
        if (changed * 200 <= count)
            break;
    }
    if (!fresh)
        lensPoseResiduals2(x1, x2, n, model.a, model.b, model.essential(), opt.scale, res2.data());
    double score = 0;
    for (int i = 0; i < n; ++i)
        score += std::min(res2[i], t2);
    return score;
}

} // namespace detail
} // namespace omni
} // namespace cv
