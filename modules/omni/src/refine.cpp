// Levenberg-Marquardt refinement of (a, b, R, t) on the inliers, with inlier re-selection (issue 5 item 1).
// The residual is the pixel epipolar residual of epipolar_residual.hpp with its analytic gradient: the robust
// loop scores exactly what is minimised here.
#include "refine.hpp"
#include "epipolar_residual.hpp"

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

Matx33d skew(const Vec3d& v) { return Matx33d(0, -v[2], v[1], v[2], 0, -v[0], -v[1], v[0], 0); }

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
    // parameters: a, b, omega (3), delta (2)
    double cost = robustCost(x1, x2, pts, m, opt.scale, c2);
    if (!std::isfinite(cost))
        return cost;
    double lambda = 1e-3;
    for (int it = 0; it < opt.maxIters; ++it) {
        // Jacobian at the current point: R (omega) = (I + [omega]x) R0 and t (delta) = t0 + B delta are exact
        // to first order at omega = delta = 0, which is all a Jacobian needs: dE/domega_k = [t]x [e_k]x R0,
        // dE/ddelta_j = [b_j]x R0; the residual's gradient in E and in (a, b) is analytic
        // (epipolarPixelResidualGradient).
        Vec3d b1, b2;
        tangentBasis(m.t, b1, b2);
        const Matx33d tx(0, -m.t[2], m.t[1], m.t[2], 0, -m.t[0], -m.t[1], m.t[0], 0);
        Matx33d dEdp[5];
        for (int k = 0; k < 3; ++k) {
            Vec3d ek(0, 0, 0);
            ek[k] = 1;
            dEdp[k] = tx * skew(ek) * m.R;
        }
        dEdp[3] = skew(b1) * m.R;
        dEdp[4] = skew(b2) * m.R;
        const Matx33d E = m.essential();

        Eigen::Matrix<double, 7, 7> H = Eigen::Matrix<double, 7, 7>::Zero();
        Eigen::Matrix<double, 7, 1> g = Eigen::Matrix<double, 7, 1>::Zero();
        for (int i : pts) {
            LensRayDerivative p, q;
            if (!rayWithLensDerivative(x1[i][0], x1[i][1], m.a, m.b, opt.scale, p) ||
                !rayWithLensDerivative(x2[i][0], x2[i][1], m.a, m.b, opt.scale, q))
                continue; // cannot happen at a finite cost
            double dLens[2], dE[9];
            const double r = epipolarPixelResidualGradient(p, q, E.val, dLens, dE);
            Eigen::Matrix<double, 7, 1> J;
            J(0) = dLens[0];
            J(1) = dLens[1];
            for (int k = 0; k < 5; ++k) {
                double d = 0;
                for (int e = 0; e < 9; ++e)
                    d += dE[e] * dEdp[k].val[e];
                J(2 + k) = d;
            }
            // Iteratively reweighted Gauss-Newton for the Cauchy loss: weight rho'(r^2) = 1 / (1 + r^2 / c^2).
            const double wgt = 1.0 / (1.0 + r * r / c2);
            H.noalias() += (wgt * J) * J.transpose();
            g += (wgt * r) * J;
        }
        if (opt.fixLens) {
            // No step in (a, b): identity rows and columns with a zero gradient.
            H.topRows<2>().setZero();
            H.leftCols<2>().setZero();
            H(0, 0) = H(1, 1) = 1.0;
            g.head<2>().setZero();
        }
        const Eigen::Matrix<double, 7, 7>& Hs = H;
        const Eigen::Matrix<double, 7, 1>& gs = g;
        if (!Hs.allFinite() || !gs.allFinite())
            break;
        bool improved = false;
        for (int tries = 0; tries < 10 && !improved; ++tries) {
            Eigen::Matrix<double, 7, 7> A = Hs;
            for (int k = 0; k < 7; ++k)
                A(k, k) += lambda * std::max(Hs(k, k), 1e-12);
            const Eigen::Matrix<double, 7, 1> full = A.ldlt().solve(-gs);
            if (!full.allFinite()) {
                lambda *= 10;
                continue;
            }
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
                if (decrease < 1e-9 * (1.0 + cost) || full.lpNorm<Eigen::Infinity>() < 1e-12)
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
