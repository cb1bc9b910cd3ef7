// Levenberg-Marquardt refinement of (a, b, R, t) on the inliers, with inlier re-selection.
// The residual is the pixel epipolar residual of epipolar_residual.hpp with its analytic gradient: the robust
// loop scores exactly what is minimised here.
#include "refine.hpp"
#include "division_model.hpp"
#include "recover_omni_pose.hpp"
#include "epipolar_residual.hpp"
#include "lens_covariance.hpp"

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

void lensPoseResiduals2(const PolarPoint* x1, const PolarPoint* x2, int n, double a, double b, const Matx33d& E,
                        double scale, double* res2)
{
    pairResiduals2(x1, x2, n, a, b, E.val, 1.0 / scale, res2);
}

Matx33d so3Exp(const Vec3d& w)
{
    const double th = norm(w);
    const Matx33d K(0, -w[2], w[1], w[2], 0, -w[0], -w[1], w[0], 0);
    if (th < 1e-12)
        return Matx33d::eye() + K;
    return Matx33d::eye() + (std::sin(th) / th) * K + ((1.0 - std::cos(th)) / (th * th)) * (K * K);
}

void cheiralityCut(const PolarPoint* x1, const PolarPoint* x2, int n, LensPose& m, double threshold, double scale,
                   double* res2)
{
    const double t2 = threshold * threshold, invScale = 1.0 / scale;
    // The points below the threshold with their rays (in vector lanes) and decisive parallax, those the lens maps.
    std::vector<int> idx;
    idx.reserve(n);
    for (int i = 0; i < n; ++i)
        if (res2[i] < t2)
            idx.push_back(i);
    const int nc = static_cast<int>(idx.size());
    std::vector<Vec3d> r1(nc), r2(nc);
    std::vector<double> rate(nc), decisive(nc); // decisive: sin^2 of the parallax that decides a point's side
    std::vector<uchar> ok(nc);
    rayPairsWithRate(x1, x2, idx.data(), nc, m.a, m.b, invScale, r1.data(), r2.data(), rate.data(), ok.data());
    int kept = 0;
    for (int k = 0; k < nc; ++k) {
        if (!ok[k])
            continue;
        double sinAngle, cosAngle;
        sinCosRayAngle(std::min(2.0 * threshold * rate[k], CV_PI / 2), sinAngle, cosAngle);
        idx[kept] = idx[k], r1[kept] = r1[k], r2[kept] = r2[k], decisive[kept] = sinAngle * sinAngle;
        ++kept;
    }
    idx.resize(kept), r1.resize(kept), r2.resize(kept), decisive.resize(kept);
    // The four (R, t) of E = [t]x R up to sign give the same residuals: keep the one that puts most of the decided
    // points in front (the refinement's pose may have drifted to a twin or started from one), then cut the others.
    const Matx33d half = 2.0 * (m.t * m.t.t()) - Matx33d::eye(); // the half turn about t
    // Under -t both depths change sign, so two triangulations per point score the four.
    const Matx33d Rs[2] = {m.R, half * m.R};
    int best = 0, bestFront = -1;
    std::vector<signed char> side[2]; // 1: in front under t, -1: under -t, 0: under neither, 2: undecided
    for (int v = 0; v < 2; ++v) {
        side[v].assign(idx.size(), 0);
        int front[2] = {0, 0};
        for (size_t k = 0; k < idx.size(); ++k) {
            double d1, d2;
            const Vec3d w = (Rs[v] * r1[k]).cross(r2[k]); // |w| = sin of the parallax
            if (!triangulateDepths(r1[k], r2[k], Rs[v], m.t, d1, d2) || !(w.dot(w) > decisive[k])) {
                side[v][k] = 2; // undecided: parallel rays, or a parallax the noise could give
                continue;
            }
            if (d1 > 0 && d2 > 0)
                side[v][k] = 1, ++front[0];
            else if (d1 < 0 && d2 < 0)
                side[v][k] = -1, ++front[1];
        }
        for (int sgn = 0; sgn < 2; ++sgn)
            if (front[sgn] > bestFront) {
                bestFront = front[sgn];
                best = 2 * v + sgn;
            }
    }
    m.R = Rs[best / 2];
    const signed char inFront = best % 2 ? -1 : 1;
    if (best % 2)
        m.t = -m.t;
    for (size_t k = 0; k < idx.size(); ++k)
        if (side[best / 2][k] != 2 && side[best / 2][k] != inFront)
            res2[idx[k]] = std::numeric_limits<double>::infinity();
}

namespace {
// The residuals that select inliers: lensPoseResiduals2, with cheiralityCut when the options ask for it.
void selectionResiduals2(const PolarPoint* x1, const PolarPoint* x2, int n, LensPose& m, const RefineSettings& opt,
                         double* res2)
{
    lensPoseResiduals2(x1, x2, n, m.a, m.b, m.essential(), opt.scale, res2);
    if (opt.cheirality)
        cheiralityCut(x1, x2, n, m, opt.threshold, opt.scale, res2);
}
// Levenberg-Marquardt stops when a step lowers (or would lower) the robust cost by less than this fraction of it: 1e-6
// of the cost of ~700 noisy inliers is far below what the noise moves, and 1e-9 took two more passes over the
// points. Relative, not absolute: on exact data the whole cost is ~1e-6 px^2 while the lens, weakly observed on a
// short baseline, is still 0.02 deg off.
constexpr double kRelativeDecrease = 1e-6;

Matx33d skew(const Vec3d& v) { return Matx33d(0, -v[2], v[1], v[2], 0, -v[0], -v[1], v[0], 0); }

void tangentBasis(const Vec3d& t, Vec3d& b1, Vec3d& b2)
{
    const Vec3d ref = std::abs(t[0]) < 0.6 ? Vec3d(1, 0, 0) : Vec3d(0, 1, 0);
    b1 = normalize(t.cross(ref));
    b2 = t.cross(b1);
}

double cauchy(double s, double c2) { return c2 * std::log1p(s / c2); }

// The scale of the Cauchy loss (RefineSettings::lossScale, 0: the threshold), squared.
double cauchyScale2(const RefineSettings& opt)
{
    const double c = opt.lossScale > 0 ? opt.lossScale : opt.threshold;
    return c * c;
}

// The robust cost over the listed points and its Gauss-Newton normal equations at m, in one pass (+inf cost when
// the lens has no ray for one of them). The pose is parametrised at m: R (omega) = (I + [omega]x) R and
// t (delta) = t + b1 delta_1 + b2 delta_2 (b1, b2 tangent to the sphere at t), exact to first order at
// omega = delta = 0, which is all a Jacobian needs: dE/domega_k = [t]x [e_k]x R, dE/ddelta_j = [b_j]x R. The
// residual's gradient in E and in (a, b) is analytic (epipolarPixelResidualGradient).
// The residual of one correspondence and its derivative in the parameters (a, b, omega, delta) of linearize.
template <class T> // double or vector lanes
void poseJacobian(const T dLens[2], const T dE[9], const Matx33d* dEdp, T J[7])
{
    J[0] = dLens[0];
    J[1] = dLens[1];
    for (int k = 0; k < 5; ++k) {
        T d = T();
        for (int e = 0; e < 9; ++e)
            d += dE[e] * dEdp[k].val[e];
        J[2 + k] = d;
    }
}

double residualAndJacobian(const LensRayDerivative& p, const LensRayDerivative& q, const Matx33d& E,
                           const Matx33d* dEdp, double J[7])
{
    double dLens[2], dE[9];
    const double r = epipolarPixelResidualGradient(p, q, E.val, dLens, dE);
    poseJacobian(dLens, dE, dEdp, J);
    return r;
}

#ifdef OMNI_DOUBLE_LANES
// residualAndJacobian of the correspondences idx[0 .. L-1] side by side in the L lanes of V, the same bits; ok[l]
// false where lane l is off the common case (a point at the centre, no ray, den <= 0): the caller redoes it alone.
template <class V>
void residualAndJacobianLanes(const PolarPoint* x1, const PolarPoint* x2, const int* idx, double a, double b,
                              double invScale, const Matx33d& E, const Matx33d* dEdp, double* r, double (*J)[7],
                              bool* ok)
{
    PolarLanes<V> p1, p2;
    polarLanes(x1, idx, p1);
    polarLanes(x2, idx, p2);
    LensRayDerivativeOf<V> p, q;
    LaneMaskOf<V> good = V() == V(); // all lanes
    rayWithLensDerivativeLanes(p1, a, b, invScale, p, good);
    rayWithLensDerivativeLanes(p2, a, b, invScale, q, good);
    V e, den, dLens[2], dE[9], Jl[7];
    epipolarResidualGradientOf(p, q, E.val, e, den, dLens, dE);
    good &= den > V();
    poseJacobian(dLens, dE, dEdp, Jl);
    for (int l = 0; l < laneCount<V>(); ++l) {
        ok[l] = good[l] != 0;
        r[l] = e[l];
        for (int c = 0; c < 7; ++c)
            J[l][c] = Jl[c][l];
    }
}
#endif
#ifdef OMNI_AVX2_LANES
__attribute__((target("avx2"), flatten)) void residualAndJacobianAvx2(const PolarPoint* x1, const PolarPoint* x2,
                                                                        const int* idx, double a, double b,
                                                                        double invScale, const Matx33d& E,
                                                                        const Matx33d* dEdp, double* r,
                                                                        double (*J)[7], bool* ok)
{
    residualAndJacobianLanes<DoubleLanes4>(x1, x2, idx, a, b, invScale, E, dEdp, r, J, ok);
}
#endif

// f(k, r, J) for k = 0, 1, ... in order, with the residual r and Jacobian J (residualAndJacobian) of the
// correspondence pts[k], computed four (AVX2) or two at a time (residualAndJacobianLanes); the rare lanes off the
// common case by the scalar functions. False at the first point the lens has no ray for (f is not called for it).
template <class F>
bool forEachResidualAndJacobian(const PolarPoint* x1, const PolarPoint* x2, const std::vector<int>& pts, double a,
                                double b, double invScale, const Matx33d& E, const Matx33d* dEdp, F&& f)
{
    auto single = [&](int i, double& r, double J[7]) {
        LensRayDerivative p, q;
        if (!rayWithLensDerivative(x1[i], a, b, invScale, p) || !rayWithLensDerivative(x2[i], a, b, invScale, q))
            return false;
        r = residualAndJacobian(p, q, E, dEdp, J);
        return true;
    };
    const size_t n = pts.size();
    size_t k = 0;
#ifdef OMNI_DOUBLE_LANES
#ifdef OMNI_AVX2_LANES
    const bool avx2 = cpuHasAvx2();
#else
    const bool avx2 = false;
#endif
    const size_t lanes = avx2 ? 4 : 2;
    for (; k + lanes <= n; k += lanes) {
        double r[4], J[4][7];
        bool ok[4];
#ifdef OMNI_AVX2_LANES
        if (avx2)
            residualAndJacobianAvx2(x1, x2, &pts[k], a, b, invScale, E, dEdp, r, J, ok);
        else
#endif
            residualAndJacobianLanes<DoubleLanes>(x1, x2, &pts[k], a, b, invScale, E, dEdp, r, J, ok);
        for (size_t l = 0; l < lanes; ++l) {
            if (!ok[l] && !single(pts[k + l], r[l], J[l]))
                return false;
            f(k + l, r[l], J[l]);
        }
    }
#endif
    for (; k < n; ++k) {
        double r, J[7];
        if (!single(pts[k], r, J))
            return false;
        f(k, r, J);
    }
    return true;
}

// d(E)/d(omega_k) = [t]x [e_k]x R and d(E)/d(delta_j) = [b_j]x R at m (the parametrisation of linearize).
void essentialDerivatives(const LensPose& m, const Vec3d& b1, const Vec3d& b2, Matx33d* dEdp)
{
    const Matx33d tx = skew(m.t);
    for (int k = 0; k < 3; ++k) {
        Vec3d ek(0, 0, 0);
        ek[k] = 1;
        dEdp[k] = tx * skew(ek) * m.R;
    }
    dEdp[3] = skew(b1) * m.R;
    dEdp[4] = skew(b2) * m.R;
}

// The exact prior (RefineSettings::fovPriorSigma < 0) ties a to b: a = thetaM (1 + b R^2) / R, da/db = thetaM R
// (lens::DivisionLens::aOfViewAngle).
bool exactPrior(const RefineSettings& opt) { return opt.fovPriorSigma < 0 && !opt.fixLens; }

// The soft prior's residual rho = (2 theta(R) - 2 thetaM) / sigma (degrees over degrees) and its derivative in
// (a, b); false when the prior is off or exact.
bool fovPriorResidual(double a, double b, const RefineSettings& opt, double& rho, double J[2])
{
    if (!(opt.fovPriorSigma > 0) || opt.fixLens)
        return false;
    const double R = opt.viewRadius, w = 360.0 / CV_PI / opt.fovPriorSigma;
    double dth[2], dg[2];
    lens::DivisionLens::paramRates(R * R, R, a, b, dth, dg);
    rho = w * (lens::DivisionLens::theta(R, a, b) - opt.thetaM);
    J[0] = w * dth[0];
    J[1] = w * dth[1];
    return true;
}

// The normal equations H, g of (a, b, ...) with the field-of-view prior: its term added (soft), or the step in a
// tied to the step in b (exact: H <- T' H T, g <- T' g, T the step (db, ...) -> (thetaM R db, db, ...), a's row and
// column then the identity).
void applyFovPrior(double a, double b, const RefineSettings& opt, Eigen::Matrix<double, 7, 7>& H,
                   Eigen::Matrix<double, 7, 1>& g, double* cost)
{
    double rho, J[2];
    if (fovPriorResidual(a, b, opt, rho, J)) {
        for (int r = 0; r < 2; ++r) {
            for (int c = 0; c < 2; ++c)
                H(r, c) += J[r] * J[c];
            g(r) += J[r] * rho;
        }
        if (cost)
            *cost += rho * rho;
    } else if (exactPrior(opt)) {
        const double k = opt.thetaM * opt.viewRadius;
        H.row(1) += k * H.row(0);
        H.col(1) += k * H.col(0);
        g(1) += k * g(0);
        H.row(0).setZero();
        H.col(0).setZero();
        H(0, 0) = 1.0;
        g(0) = 0.0;
    }
}

struct Linearization {
    double cost = std::numeric_limits<double>::infinity();
    Eigen::Matrix<double, 7, 7> H; // parameters: a, b, omega (3), delta (2)
    Eigen::Matrix<double, 7, 1> g;
    Vec3d b1, b2;
};

void linearize(const PolarPoint* x1, const PolarPoint* x2, const std::vector<int>& pts, const LensPose& m,
               const RefineSettings& opt, double c2, Linearization& L)
{
    tangentBasis(m.t, L.b1, L.b2);
    Matx33d dEdp[5];
    essentialDerivatives(m, L.b1, L.b2, dEdp);
    const Matx33d E = m.essential();
    const double invScale = 1.0 / opt.scale;
    L.H.setZero();
    L.g.setZero();
    L.cost = 0;
    // H = sum w J J' by blocks of points: the rows sqrt(w) J' of kBlock points, then each entry of H's lower
    // triangle as the dot product of two contiguous columns (vectorised; point by point, the outer products took
    // most of linearize's own instructions: 84 -> 46 M under callgrind on perf_find_omni_essential's data).
    constexpr int kBlock = 32;
    Eigen::Matrix<double, kBlock, 7> block;
    int filled = 0;
    auto flush = [&] {
        block.bottomRows(kBlock - filled).setZero();
        for (int c = 0; c < 7; ++c)
            for (int k = c; k < 7; ++k)
                L.H(k, c) += block.col(k).dot(block.col(c));
        filled = 0;
    };
    auto accumulate = [&](size_t, double r, const double J[7]) {
        L.cost += cauchy(r * r, c2);
        // Iteratively reweighted Gauss-Newton for the Cauchy loss: weight rho'(r^2) = 1 / (1 + r^2 / c^2).
        const double wgt = 1.0 / (1.0 + r * r / c2);
        const Eigen::Map<const Eigen::Matrix<double, 7, 1>> j(J);
        L.g += (wgt * r) * j;
        block.row(filled++) = std::sqrt(wgt) * j.transpose();
        if (filled == kBlock)
            flush();
    };
    if (!forEachResidualAndJacobian(x1, x2, pts, m.a, m.b, invScale, E, dEdp, accumulate)) {
        L.cost = std::numeric_limits<double>::infinity();
        return;
    }
    if (filled > 0)
        flush();
    L.H.triangularView<Eigen::StrictlyUpper>() = L.H.transpose();
    applyFovPrior(m.a, m.b, opt, L.H, L.g, &L.cost);
    if (opt.fixLens) {
        // No step in (a, b): identity rows and columns with a zero gradient.
        L.H.topRows<2>().setZero();
        L.H.leftCols<2>().setZero();
        L.H(0, 0) = L.H(1, 1) = 1.0;
        L.g.head<2>().setZero();
    }
}

// Levenberg-Marquardt on the points pts; returns the final robust cost. A trial step is linearised in the same
// pass that computes its cost: steps are nearly always accepted, and the next iteration then needs no pass of
// its own.
double levenbergMarquardt(const PolarPoint* x1, const PolarPoint* x2, const std::vector<int>& pts, LensPose& m,
                          const RefineSettings& opt)
{
    const double c2 = cauchyScale2(opt);
    Linearization cur, trial;
    linearize(x1, x2, pts, m, opt, c2, cur);
    if (!std::isfinite(cur.cost))
        return cur.cost;
    double lambda = 1e-3;
    for (int it = 0; it < opt.maxIters; ++it) {
        if (!cur.H.allFinite() || !cur.g.allFinite())
            break;
        bool improved = false;
        for (int tries = 0; tries < 10 && !improved; ++tries) {
            Eigen::Matrix<double, 7, 7> A = cur.H;
            for (int k = 0; k < 7; ++k)
                A(k, k) += lambda * std::max(cur.H(k, k), 1e-12);
            const Eigen::Matrix<double, 7, 1> step = A.ldlt().solve(-cur.g);
            if (!step.allFinite()) {
                lambda *= 10;
                continue;
            }
            // Converged when the step's predicted decrease (of the Gauss-Newton model) is below the tolerance: its
            // cost would not be worth a pass over the points.
            const double predicted = -(cur.g.dot(step) + 0.5 * step.dot(cur.H * step));
            if (predicted < kRelativeDecrease * cur.cost)
                return cur.cost;
            LensPose cand = m;
            cand.b = m.b + step(1);
            cand.a = exactPrior(opt) ? aOnViewField(cand.b, opt) : m.a + step(0);
            cand.R = so3Exp(Vec3d(step(2), step(3), step(4))) * m.R;
            cand.t = normalize(m.t + cur.b1 * step(5) + cur.b2 * step(6));
            trial.cost = std::numeric_limits<double>::infinity();
            if (validLens(cand.a, cand.b, opt.viewRadius))
                linearize(x1, x2, pts, cand, opt, c2, trial);
            if (trial.cost < cur.cost) {
                const double decrease = cur.cost - trial.cost;
                m = cand;
                std::swap(cur, trial);
                lambda = std::max(lambda * 0.1, 1e-10);
                improved = true;
                if (decrease < kRelativeDecrease * cur.cost || step.lpNorm<Eigen::Infinity>() < 1e-12)
                    return cur.cost;
            } else {
                lambda *= 10;
            }
        }
        if (!improved)
            break;
    }
    return cur.cost;
}

// The leave-one-out test of the final set (RefineSettings::leaveOneOut): the residual of each listed point under
// the fit without it, r / (1 - h) to first order, h its leverage w J' H^-1 J in the Gauss-Newton normal matrix H
// of the fit, weighted as levenbergMarquardt weights it (Cauchy weights at the loss scale: with the final
// refinement's scale of 10 thresholds they are >= 0.99 and h is in effect the least-squares leverage
// J' (sum J J')^-1 J). A wrong match can sit on an epipolar curve of the fit because the fit bent to it
// (the lens and the motion trade against each other, so a point at a weakly constrained place has a leverage
// near 1): its own residual is small, the residual that the other points predict for it is not. Appends the
// points whose leave-one-out residual is not below the threshold to rejected.
void leaveOneOutRejects(const PolarPoint* x1, const PolarPoint* x2, const std::vector<int>& pts, const LensPose& m,
                        const RefineSettings& opt, std::vector<int>& rejected)
{
    const double c2 = cauchyScale2(opt);
    Vec3d b1, b2;
    tangentBasis(m.t, b1, b2);
    Matx33d dEdp[5];
    essentialDerivatives(m, b1, b2, dEdp);
    const Matx33d E = m.essential();
    const double invScale = 1.0 / opt.scale;
    std::vector<Eigen::Matrix<double, 7, 1>> J(pts.size());
    std::vector<double> r(pts.size()), w(pts.size());
    Eigen::Matrix<double, 7, 7> H = Eigen::Matrix<double, 7, 7>::Zero();
    auto add = [&](size_t k, double rk, const double Jk[7]) {
        r[k] = rk;
        J[k] = Eigen::Map<const Eigen::Matrix<double, 7, 1>>(Jk);
        if (opt.fixLens)
            J[k].head<2>().setZero();
        w[k] = 1.0 / (1.0 + r[k] * r[k] / c2);
        H.noalias() += w[k] * J[k] * J[k].transpose();
    };
    if (!forEachResidualAndJacobian(x1, x2, pts, m.a, m.b, invScale, E, dEdp, add))
        return; // the refinement keeps its set: every inlier has rays under the model it returns
    if (opt.fixLens)
        H(0, 0) = H(1, 1) = 1.0;
    Eigen::Matrix<double, 7, 1> unusedG = Eigen::Matrix<double, 7, 1>::Zero();
    applyFovPrior(m.a, m.b, opt, H, unusedG, nullptr);
    if (exactPrior(opt)) // the leverage of each point under the one-parameter lens: J <- T' J
        for (auto& Jk : J) {
            Jk(1) += opt.thetaM * opt.viewRadius * Jk(0);
            Jk(0) = 0.0;
        }
    const Eigen::LDLT<Eigen::Matrix<double, 7, 7>> ldlt(H);
    if (ldlt.info() != Eigen::Success || !H.allFinite())
        return;
    // H^-1 once (a solve per point took most of this function's time).
    const Eigen::Matrix<double, 7, 7> Hinv = ldlt.solve(Eigen::Matrix<double, 7, 7>::Identity());
    for (size_t k = 0; k < pts.size(); ++k) {
        const double h = w[k] * J[k].dot(Hinv * J[k]);
        if (!(h < 1.0) || std::abs(r[k]) >= opt.threshold * (1.0 - h))
            rejected.push_back(pts[k]);
    }
}

} // namespace

bool lensPoseCovariance(const PolarPoint* x1, const PolarPoint* x2, int n, const LensPose& model,
                        const std::vector<uchar>& inlier, const RefineSettings& options, Matx22d& cov)
{
    CV_Assert(static_cast<int>(inlier.size()) == n && options.threshold > 0 && options.scale > 0);
    std::vector<int> pts;
    for (int i = 0; i < n; ++i)
        if (inlier[i])
            pts.push_back(i);
    const bool exact = exactPrior(options);
    const int params = exact ? 6 : 7;
    if (static_cast<int>(pts.size()) < std::max(8, params + 1))
        return false;
    // Least squares on the pixel residuals alone: a Cauchy scale far above them (weights 1 to 1e-12), no soft prior.
    RefineSettings ls = options;
    ls.lossScale = 1e6 * options.threshold;
    ls.fovPriorSigma = exact ? options.fovPriorSigma : 0.0;
    Linearization L;
    linearize(x1, x2, pts, model, ls, cauchyScale2(ls), L);
    if (!std::isfinite(L.cost) || !L.H.allFinite())
        return false;
    const Eigen::LDLT<Eigen::Matrix<double, 7, 7>> ldlt(L.H);
    if (ldlt.info() != Eigen::Success ||
        !definiteToWorkingPrecision(ldlt.vectorD(), Eigen::Matrix<double, 7, 1>(ldlt.transpositionsP() * L.H.diagonal())))
        return false;
    const Eigen::Matrix<double, 7, 7> Hinv = ldlt.solve(Eigen::Matrix<double, 7, 7>::Identity());
    const double noise2 = L.cost / (static_cast<double>(pts.size()) - params);
    if (exact) {
        // applyFovPrior tied a to b: the step in b carries a's, da/db = thetaM R.
        const double k = options.thetaM * options.viewRadius, vb = Hinv(1, 1) * noise2;
        cov = Matx22d(k * k * vb, k * vb, k * vb, vb);
    } else {
        cov = Matx22d(Hinv(0, 0), Hinv(0, 1), Hinv(1, 0), Hinv(1, 1)) * noise2;
        if (options.fovPriorSigma > 0 && !options.fixLens)
            cov = withFovPriorInformation(cov, model.a, model.b, options.viewRadius, options.fovPriorSigma);
    }
    return usableCovariance(cov);
}

double fovPriorCost(double a, double b, const RefineSettings& options)
{
    double rho, J[2];
    return fovPriorResidual(a, b, options, rho, J) ? rho * rho : 0.0;
}

namespace {

/** What the steps of refineLensPose share: the points, the model and inlier set being refined, and the selection
residuals (squared) of all points. */
struct RefineRun {
    const PolarPoint* x1;
    const PolarPoint* x2;
    int n;
    LensPose& model;
    std::vector<uchar>& inlier;
    const RefineSettings& opt;
    double t2;                 //!< the threshold squared
    std::vector<double> res2;  //!< of every point
    std::vector<int> pts;      //!< the inliers' indices, after collectInliers
    bool fresh = false;        //!< res2 holds the residuals of the current model

    void collectInliers()
    {
        pts.clear();
        for (int i = 0; i < n; ++i)
            if (inlier[i])
                pts.push_back(i);
    }
    void reselect()
    {
        selectionResiduals2(x1, x2, n, model, opt, res2.data());
        fresh = true;
    }
};

/** A loss scale above the threshold is no guard against gross outliers: the start set keeps only its points with
residual below the threshold under the start model, so that every point the fit sees is bounded. */
void boundStartSet(RefineRun& r)
{
    int count = 0;
    for (int i = 0; i < r.n; ++i)
        count += r.inlier[i] && r.res2[i] < r.t2 ? 1 : 0;
    if (count >= 8)
        for (int i = 0; i < r.n; ++i)
            r.inlier[i] = r.inlier[i] && r.res2[i] < r.t2 ? 1 : 0;
}

/** Rounds of a fit to the inliers and a re-selection over all points under the refined model. */
void refitRounds(RefineRun& r)
{
    for (int round = 0; round < std::max(r.opt.maxRounds, 1); ++round) {
        r.collectInliers();
        if (r.pts.size() < 8)
            break;
        keepEvenlySpread(r.pts, r.opt.maxPoints);
        levenbergMarquardt(r.x1, r.x2, r.pts, r.model, r.opt);
        // Re-selection over all points under the refined model.
        r.reselect();
        int changed = 0;
        int count = 0;
        for (int i = 0; i < r.n; ++i) {
            const uchar in = r.res2[i] < r.t2 ? 1 : 0;
            count += in;
            changed += in != r.inlier[i] ? 1 : 0;
        }
        if (count < 8)
            break;
        for (int i = 0; i < r.n; ++i)
            r.inlier[i] = r.res2[i] < r.t2 ? 1 : 0;
        // Another round only when the set moved by more than 0.5 % of it: refitting a set that gained or lost a
        // point or two at the threshold moves the estimate far less than the noise, and costs a full LM run.
        if (changed * 200 <= count)
            break;
    }
}

/** The leave-one-out test of the final set, refit without the points it rejects (which then stay out: their own
residual is below the threshold by construction). */
void leaveOneOutPasses(RefineRun& r)
{
    for (int pass = 0; r.opt.leaveOneOut && pass < kLeaveOneOutPasses; ++pass) {
        r.collectInliers();
        std::vector<int> rejected;
        leaveOneOutRejects(r.x1, r.x2, r.pts, r.model, r.opt, rejected);
        if (rejected.empty() || r.pts.size() < rejected.size() + 8)
            break;
        for (int i : rejected)
            r.inlier[i] = 0;
        r.collectInliers();
        levenbergMarquardt(r.x1, r.x2, r.pts, r.model, r.opt);
        r.reselect();
        int count = 0;
        for (int i : r.pts)
            count += r.res2[i] < r.t2 ? 1 : 0;
        if (count < 8)
            break;
        for (int i : r.pts)
            r.inlier[i] = r.res2[i] < r.t2 ? 1 : 0;
    }
}

} // namespace

double refineLensPose(const PolarPoint* x1, const PolarPoint* x2, int n, LensPose& model, std::vector<uchar>& inlier,
                      const RefineSettings& opt, double* startScore)
{
    CV_Assert(static_cast<int>(inlier.size()) == n && opt.threshold > 0 && opt.scale > 0);
    CV_Assert(std::isfinite(opt.fovPriorSigma) && (opt.fovPriorSigma == 0 || opt.thetaM > 0));
    if (exactPrior(opt))
        model.a = aOnViewField(model.b, opt);
    RefineRun r{x1, x2, n, model, inlier, opt, opt.threshold * opt.threshold, std::vector<double>(n), {}};
    if (startScore || opt.lossScale > opt.threshold)
        selectionResiduals2(x1, x2, n, model, opt, r.res2.data());
    if (startScore) {
        *startScore = 0;
        for (int i = 0; i < n; ++i)
            *startScore += std::min(r.res2[i], r.t2);
    }
    if (opt.lossScale > opt.threshold)
        boundStartSet(r);
    refitRounds(r);
    leaveOneOutPasses(r);
    if (!r.fresh)
        selectionResiduals2(x1, x2, n, model, opt, r.res2.data());
    double score = 0;
    for (int i = 0; i < n; ++i)
        score += std::min(r.res2[i], r.t2);
    return score;
}

} // namespace detail
} // namespace omni
} // namespace cv
