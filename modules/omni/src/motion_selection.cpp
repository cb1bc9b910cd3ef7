// selectOmniMotion: Torr's GRIC between the essential matrix, a homography of the rays and a rotation.
#include "opencv2/omni/motion_selection.hpp"
#include "division_model.hpp"
#include "epipolar_residual.hpp"
#include "essential_input.hpp"
#include "recover_omni_pose.hpp"
#include "refine.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <limits>
#include <vector>

namespace cv {
namespace omni {
namespace {

using detail::RayDerivative;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kRefits = 5;          // refits of H and R on the correspondences within the threshold
constexpr int kMaxFitPoints = 300;  // correspondences the Levenberg-Marquardt fits of the three models use at most
/** The margin by which a degenerate model's GRIC must beat E's: GRIC differences are on the scale of 2 ln(Bayes
factor), and 10 is "very strong" evidence (Kass and Raftery, JASA 1995). Below it E is kept: near the noise a
translation is imprecise, not absent (a 5 cm turntable step seen at 1 px per degree scored within 6 of a rotation
while its translation agreed with its neighbours' to a few degrees). */
constexpr double kDecisiveGric = 10.0;

inline double dot3(const double* u, const Vec3d& v) { return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]; }

/** Sampson distance in pixels of (p, q) to the transfer q ~ M p (M a homography or a rotation of rays), as the
whitened 2-vector r with |r|^2 the squared distance: f = (ur_q . h, ut_q . h), h = M p / |M p|, is zero when h
meets q; to first order its derivative with respect to q's pixel is -diag(gr_q, gt_q) and with respect to p's
pixel Jp = [ur_q ut_q]' (I - h h') M [gr ur, gt ut]_p / |M p|, so |r|^2 = f' C^-1 f, C = Jp Jp' + diag(gr_q^2,
gt_q^2), r = L' f with L L' = C^-1 (Cholesky). False where h points away from q. */
bool transferResidual(const RayDerivative& p, const RayDerivative& q, const Matx33d& M, double r[2])
{
    const Vec3d mp = M * Vec3d(p.ray[0], p.ray[1], p.ray[2]);
    const double len = norm(mp);
    if (!(len > 0))
        return false;
    const Vec3d h = mp * (1.0 / len);
    if (!(dot3(q.ray, h) > 0))
        return false;
    const double f0 = dot3(q.ur, h), f1 = dot3(q.ut, h);
    const Vec3d cols[2] = {M * Vec3d(p.ur[0], p.ur[1], p.ur[2]) * (p.gr / len),
                           M * Vec3d(p.ut[0], p.ut[1], p.ut[2]) * (p.gt / len)};
    double J[2][2];
    for (int c = 0; c < 2; ++c) {
        const Vec3d v = cols[c] - h * h.dot(cols[c]);
        J[0][c] = dot3(q.ur, v);
        J[1][c] = dot3(q.ut, v);
    }
    const double c00 = J[0][0] * J[0][0] + J[0][1] * J[0][1] + q.gr * q.gr;
    const double c01 = J[0][0] * J[1][0] + J[0][1] * J[1][1];
    const double c11 = J[1][0] * J[1][0] + J[1][1] * J[1][1] + q.gt * q.gt;
    const double det = c00 * c11 - c01 * c01;
    if (!(det > 0))
        return false;
    const double w00 = c11 / det, w01 = -c01 / det, w11 = c00 / det;
    const double l11 = std::sqrt(w00), l21 = w01 / l11, l22 = std::sqrt(std::max(0.0, w11 - l21 * l21));
    r[0] = l11 * f0 + l21 * f1;
    r[1] = l22 * f1;
    return std::isfinite(r[0]) && std::isfinite(r[1]);
}

inline double transferResidual2(const RayDerivative& p, const RayDerivative& q, const Matx33d& M)
{
    double r[2];
    return transferResidual(p, q, M, r) ? r[0] * r[0] + r[1] * r[1] : kInf;
}

/** Pixels^2 per radian^2 of a correspondence (the inverse of its mean squared angular rate): the weight that turns
the angular errors of the linear fits into approximately pixel ones. */
inline double pixelWeight(const RayDerivative& p, const RayDerivative& q)
{
    return 4.0 / (p.gr * p.gr + p.gt * p.gt + q.gr * q.gr + q.gt * q.gt);
}

/** The rotation of least weighted sum |q - R p|^2 over the used correspondences (Kabsch: the SVD of sum w q p'). */
Matx33d fitRotation(const std::vector<RayDerivative>& d1, const std::vector<RayDerivative>& d2,
                    const std::vector<uchar>& use)
{
    Matx33d M = Matx33d::zeros();
    for (size_t i = 0; i < d1.size(); ++i) {
        if (!use[i])
            continue;
        const double w = pixelWeight(d1[i], d2[i]);
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c)
                M(r, c) += w * d2[i].ray[r] * d1[i].ray[c];
    }
    Matx33d U, Vt;
    Vec3d s;
    SVD::compute(M, s, U, Vt, SVD::FULL_UV);
    const double sign = determinant(U * Vt) < 0 ? -1.0 : 1.0;
    return U * Matx33d(1, 0, 0, 0, 1, 0, 0, 0, sign) * Vt;
}

/** The homography of the rays of least weighted algebraic error |q x H p|^2 / |H0 p|^2 over the used
correspondences (the DLT; H0 the previous estimate, identity weights on the first fit), |H| = 1, with the sign
that sends most rays forward (q' H p > 0). */
Matx33d fitHomography(const std::vector<RayDerivative>& d1, const std::vector<RayDerivative>& d2,
                      const std::vector<uchar>& use, const Matx33d* H0)
{
    Matx<double, 9, 9> A = Matx<double, 9, 9>::zeros();
    for (size_t i = 0; i < d1.size(); ++i) {
        if (!use[i])
            continue;
        const Vec3d p(d1[i].ray[0], d1[i].ray[1], d1[i].ray[2]);
        const double* q = d2[i].ray;
        double w = pixelWeight(d1[i], d2[i]);
        if (H0) {
            const double l2 = ((*H0) * p).dot((*H0) * p);
            if (!(l2 > 0))
                continue;
            w /= l2;
        }
        // q x (H p): row k of the cross product as coefficients of H(r, c) (row-major).
        double rows[3][9] = {};
        for (int c = 0; c < 3; ++c) {
            rows[0][3 * 2 + c] = q[1] * p[c];
            rows[0][3 * 1 + c] = -q[2] * p[c];
            rows[1][3 * 0 + c] = q[2] * p[c];
            rows[1][3 * 2 + c] = -q[0] * p[c];
            rows[2][3 * 1 + c] = q[0] * p[c];
            rows[2][3 * 0 + c] = -q[1] * p[c];
        }
        for (int k = 0; k < 3; ++k)
            for (int r = 0; r < 9; ++r)
                for (int c = 0; c < 9; ++c)
                    A(r, c) += w * rows[k][r] * rows[k][c];
    }
    Mat values, vectors;
    eigen(Mat(A), values, vectors); // descending eigenvalues: the last row is the least
    Matx33d H;
    for (int k = 0; k < 9; ++k)
        H.val[k] = vectors.at<double>(8, k);
    double forward = 0;
    for (size_t i = 0; i < d1.size(); ++i)
        if (use[i])
            forward += dot3(d2[i].ray, H * Vec3d(d1[i].ray[0], d1[i].ray[1], d1[i].ray[2])) > 0 ? 1 : -1;
    return forward < 0 ? -H : H;
}

/** The noise level of residuals within the threshold t (their root mean square, corrected for the truncation of a
normal at t: variance ratio 1 - 2 k phi(k) / (2 Phi(k) - 1), k = t / sigma, solved by a few fixed-point steps),
clamped to [t / 10, t]; t when there are none. The mean square, not the median: GRIC's choice between E (one
residual dimension) and the rotation (two) moves with sigma^2, and the median's spread (1.17 sigma / sqrt(n))
flipped it on a pure rotation of 300 points. */
double noiseOfInliers(const std::vector<double>& e2, double t)
{
    if (e2.empty())
        return t;
    double ms = 0;
    for (double v : e2)
        ms += v;
    ms /= static_cast<double>(e2.size());
    double sigma = std::sqrt(ms);
    for (int it = 0; it < 5 && sigma > 0; ++it) {
        const double k = t / sigma;
        const double phi = std::exp(-0.5 * k * k) / std::sqrt(2.0 * CV_PI);
        const double mass = std::erf(k / std::sqrt(2.0));
        const double ratio = 1.0 - 2.0 * k * phi / mass;
        if (!(ratio > 0.05))
            break;
        sigma = std::sqrt(ms / ratio);
    }
    return std::min(t, std::max(0.1 * t, sigma));
}

/** GRIC of residuals e^2 (Torr 1998): sum min(e^2 / sigma^2, 2 (r - d)) + n d ln r + k ln(r n), r = 4. */
double gric(const std::vector<double>& e2, const std::vector<uchar>& scored, double sigma, int d, int k, int n)
{
    const double cap = 2.0 * (4 - d), s2 = sigma * sigma;
    double sum = 0;
    // Not min(e2 / s2, cap): a residual of inf (no ray, or a transfer more than 90 degrees from its ray) over the
    // sigma^2 of a 1e307 px threshold (inf) made it NaN.
    for (size_t i = 0; i < e2.size(); ++i)
        if (scored[i])
            sum += e2[i] < cap * s2 ? e2[i] / s2 : cap;
    return sum + n * d * std::log(4.0) + k * std::log(4.0 * n);
}

/** The scored correspondences in model units (as findOmniEssential: affine (u - c) / scale). */
struct ModelPoints {
    std::vector<detail::PolarPoint> x1, x2;
    std::vector<uchar> scored;          //!< selected by the mask, with rays under the camera's lens
    std::vector<RayDerivative> d1, d2;  //!< those rays (of the scored correspondences)
    double invScale = 1e-3;
    double viewRadius = 1.0; //!< radius of the view field in model units: the lens must stay valid up to it
};

/** A transfer model of rays with its own lens: q ~ M p through theta = a r / (1 + b r^2). */
struct Transfer {
    bool rotation = true; //!< M a rotation (3 parameters) or a homography (9, up to scale)
    double a = 1, b = 0;
    Matx33d M = Matx33d::eye();
};

/** Rays with their pixel derivatives under the lens (a, b) of the correspondences with use[i]; has[i] = 1 where
both rays exist. Returns whether every used correspondence has them. */
bool raysOf(const ModelPoints& c, const std::vector<uchar>& use, double a, double b, std::vector<RayDerivative>& d1,
            std::vector<RayDerivative>& d2, std::vector<uchar>& has)
{
    const size_t n = c.x1.size();
    d1.resize(n);
    d2.resize(n);
    has.assign(n, 0);
    bool all = true;
    for (size_t i = 0; i < n; ++i)
        if (use[i]) {
            has[i] = detail::rayWithDerivative(c.x1[i], a, b, c.invScale, d1[i]) &&
                     detail::rayWithDerivative(c.x2[i], a, b, c.invScale, d2[i]);
            all = all && has[i];
        }
    return all;
}

/** T moved by the parameter step x: (a, b), then the rotation exp([w]x) M or the homography M + dM (row-major). */
Transfer moved(const Transfer& T, const double* x)
{
    Transfer U = T;
    U.a += x[0];
    U.b += x[1];
    if (T.rotation) {
        U.M = detail::so3Exp(Vec3d(x[2], x[3], x[4])) * T.M;
    } else {
        for (int k = 0; k < 9; ++k)
            U.M.val[k] += x[2 + k];
    }
    return U;
}

/** Levenberg-Marquardt of (a, b, M) on the whitened transfer residuals (transferResidual) of the correspondences
with use[i], by forward differences (11 parameters at most over a few hundred points: cheap next to
findOmniEssential). Only steps that lower the cost are taken; a homography is renormalised to |M| = 1. */
void refineTransfer(const ModelPoints& c, const std::vector<uchar>& use, Transfer& T)
{
    const int P = T.rotation ? 5 : 11;
    std::vector<RayDerivative> d1, d2;
    std::vector<uchar> has;
    // The rays of the lens they were last computed for: the steps of M alone (all but two Jacobian columns, and
    // every trial step of a rotation's) keep the lens, and the rays are most of the cost.
    double rayA = NAN, rayB = NAN;
    bool raysOk = false;
    int m = 0;
    for (size_t i = 0; i < use.size(); ++i)
        m += use[i];
    auto residuals = [&](const Transfer& U, Eigen::VectorXd& r) {
        if (!(U.a == rayA && U.b == rayB)) {
            rayA = U.a;
            rayB = U.b;
            raysOk = raysOf(c, use, U.a, U.b, d1, d2, has);
        }
        if (!raysOk)
            return false;
        r.resize(2 * m);
        int k = 0;
        for (size_t i = 0; i < use.size(); ++i) {
            if (!use[i])
                continue;
            if (!transferResidual(d1[i], d2[i], U.M, &r[2 * k]))
                return false;
            ++k;
        }
        return true;
    };
    Eigen::VectorXd r, rj, rNew;
    if (!residuals(T, r))
        return;
    double cost = r.squaredNorm(), lambda = -1;
    Eigen::MatrixXd J(r.size(), P);
    for (int it = 0; it < 20; ++it) {
        for (int j = 0; j < P; ++j) {
            double x[11] = {};
            const double h = 1e-7 * (j == 0 ? std::max(1.0, std::abs(T.a)) : 1.0);
            x[j] = h;
            if (!residuals(moved(T, x), rj) || rj.size() != r.size())
                return;
            J.col(j) = (rj - r) / h;
        }
        const Eigen::MatrixXd JtJ = J.transpose() * J;
        const Eigen::VectorXd g = J.transpose() * r;
        if (lambda < 0)
            lambda = 1e-3 * JtJ.diagonal().mean();
        bool stepped = false;
        for (int tries = 0; tries < 10 && !stepped; ++tries) {
            Eigen::MatrixXd A = JtJ;
            A.diagonal().array() += lambda;
            const Eigen::VectorXd x = A.ldlt().solve(-g);
            Transfer U = moved(T, x.data());
            if (!U.rotation)
                U.M *= 1.0 / norm(U.M);
            // A step to a lens that is not one over the whole view field (theta decreasing or past pi before the
            // rim, found by fuzz_find_omni_essential: a view angle of -16 degrees) is refused as a rising cost.
            if (x.allFinite() && detail::validLens(U.a, U.b, c.viewRadius) && residuals(U, rNew) &&
                rNew.size() == r.size() && rNew.squaredNorm() < cost) {
                const double drop = cost - rNew.squaredNorm();
                T = U;
                r = rNew;
                cost = r.squaredNorm();
                lambda = std::max(1e-12, lambda * 0.3);
                stepped = true;
                if (drop < 1e-6 * cost) // as refine.cpp: far below what the noise moves
                    return;
            } else {
                lambda *= 10;
            }
        }
        if (!stepped)
            return;
    }
}

/** A transfer model of the scored correspondences: the linear fit (Kabsch or DLT) on the rays of the lens (a, b),
refitted on those within the threshold until the set is stable (at most kRefits times); then twice
Levenberg-Marquardt of the lens and the model on those within the threshold, and the set selected again. e2 gets
the squared residuals of the result over the scored correspondences. */
Transfer fitTransfer(const ModelPoints& c, bool rotation, double a, double b, double t2, std::vector<double>& e2)
{
    const int minPoints = rotation ? 2 : 4;
    Transfer T;
    T.rotation = rotation;
    T.a = a;
    T.b = b;
    // The rays of the scored correspondences under T's lens: the camera's to start with (T's lens is the camera's),
    // computed again only when the lens moved.
    std::vector<RayDerivative> d1 = c.d1, d2 = c.d2;
    std::vector<uchar> hasRay = c.scored;
    double rayA = a, rayB = b;
    auto refreshRays = [&] {
        if (T.a == rayA && T.b == rayB)
            return;
        rayA = T.a;
        rayB = T.b;
        raysOf(c, c.scored, T.a, T.b, d1, d2, hasRay);
    };
    auto fit = [&](const std::vector<uchar>& use, const Matx33d* M0) {
        return rotation ? fitRotation(d1, d2, use) : fitHomography(d1, d2, use, M0);
    };
    std::vector<uchar> use = c.scored, in;
    T.M = fit(use, nullptr);
    auto within = [&](std::vector<uchar>& flags) {
        refreshRays();
        flags.assign(c.x1.size(), 0);
        int count = 0;
        for (size_t i = 0; i < c.x1.size(); ++i) {
            e2[i] = hasRay[i] ? transferResidual2(d1[i], d2[i], T.M) : kInf;
            count += flags[i] = e2[i] < t2;
        }
        return count;
    };
    for (int it = 0; it < kRefits; ++it) {
        if (within(in) < minPoints || in == use)
            break;
        use.swap(in);
        T.M = fit(use, &T.M);
    }
    for (int round = 0; round < 2; ++round) {
        const int count = within(use);
        if (count < minPoints + 2)
            break;
        if (count > kMaxFitPoints) {
            // kMaxFitPoints of them, evenly spread: the numeric Jacobian is the cost, GRIC scores them all.
            std::vector<int> idx;
            for (int i = 0; i < static_cast<int>(use.size()); ++i)
                if (use[i])
                    idx.push_back(i);
            detail::keepEvenlySpread(idx, kMaxFitPoints);
            use.assign(use.size(), 0);
            for (int i : idx)
                use[i] = 1;
        }
        refineTransfer(c, use, T);
    }
    within(use);
    return T;
}

/** The essential matrix with its own lens, as H and R get theirs (fitTransfer), so that none of the three is judged
on a lens fitted to another (calibrateSequence's approach 3 gives E of the median lens): Levenberg-Marquardt of
(a, b, R, t) from E (either decomposition: the residual does not see the difference) and the camera's lens on E's
correspondences within the threshold (refineLensPose, least squares on that set, as findOmniEssential's final
refinement). e2: in, the squared residuals of (E, camera) over the scored correspondences; out, those of the refit
when its truncated sum is lower. */
void refitEssential(const ModelPoints& c, const Matx33d& E, const OmniCamera& camera, double threshold,
                    std::vector<double>& e2)
{
    std::vector<detail::PolarPoint> x1, x2;
    std::vector<int> at;
    std::vector<uchar> in;
    const double t2 = threshold * threshold;
    double before = 0;
    for (size_t i = 0; i < c.x1.size(); ++i)
        if (c.scored[i]) {
            x1.push_back(c.x1[i]);
            x2.push_back(c.x2[i]);
            at.push_back(static_cast<int>(i));
            in.push_back(e2[i] < t2);
            before += std::min(e2[i], t2);
        }
    if (std::count(in.begin(), in.end(), 1) < 8)
        return;
    detail::LensPose lp;
    lp.a = camera.a;
    lp.b = camera.b;
    Matx33d Rb;
    if (!detail::essentialDecompositions(E, lp.R, Rb, lp.t)) // any of the four: the residuals depend on E alone
        return;
    detail::RefineSettings options;
    options.scale = camera.scale;
    options.threshold = threshold;
    options.viewRadius = camera.radius / camera.scale;
    options.lossScale = 10.0 * threshold;
    options.maxPoints = kMaxFitPoints;
    const int m = static_cast<int>(x1.size());
    // refineLensPose returns the truncated sum of the refit over the m points (no cheirality here: neither H nor R
    // has one).
    if (!(detail::refineLensPose(x1.data(), x2.data(), m, lp, in, options) < before))
        return;
    std::vector<double> r2(m);
    detail::lensPoseResiduals2(x1.data(), x2.data(), m, lp.a, lp.b, lp.essential(), camera.scale, r2.data());
    for (int k = 0; k < m; ++k)
        e2[at[k]] = r2[k];
}

} // namespace

OmniMotionSelection selectOmniMotion(InputArray E_, InputArray points1, InputArray points2, const OmniCamera& camera,
                                     double threshold, InputArray mask_)
{
    detail::requirePaperLens(camera, "selectOmniMotion");
    const Matx33d E = detail::essentialArgument(E_);
    if (!(norm(E) > 0))
        CV_Error(Error::StsBadArg, "E must not be zero");
    if (!(threshold > 0) || !std::isfinite(threshold))
        CV_Error(Error::StsOutOfRange, format("threshold must be a finite number of pixels > 0 (got %g)", threshold));
    camera.validate();
    Mat p1, p2;
    detail::pointPairArguments(points1, points2, p1, p2);
    const int n = p1.rows;
    std::vector<uchar> scored = detail::maskArgument(mask_, n);

    // The correspondences in model units (as findOmniEssential: affine (u - c) / scale) and their rays.
    ModelPoints c;
    c.x1 = detail::polarPointsOf(camera, p1);
    c.x2 = detail::polarPointsOf(camera, p2);
    c.invScale = 1.0 / camera.scale;
    c.viewRadius = camera.radius / camera.scale;
    raysOf(c, scored, camera.a, camera.b, c.d1, c.d2, c.scored);
    scored = c.scored;
    const int numPoints = static_cast<int>(std::count(scored.begin(), scored.end(), 1));
    if (numPoints < 8)
        CV_Error(Error::StsBadArg,
                 format("selectOmniMotion needs at least 8 correspondences that the mask selects and the lens maps "
                        "in both views (got %d of %d)", numPoints, n));

    OmniMotionSelection out;
    out.numPoints = numPoints;
    const double t2 = threshold * threshold;
    std::vector<double> eE(n, kInf), eH(n, kInf), eR(n, kInf);
    for (int i = 0; i < n; ++i)
        if (scored[i]) {
            const double e = detail::epipolarPixelResidual(c.d1[i], c.d2[i], E.val);
            eE[i] = e * e;
        }
    refitEssential(c, E, camera, threshold, eE);
    std::vector<double> inlier2; // E's residuals^2 within the threshold
    for (int i = 0; i < n; ++i)
        if (scored[i] && eE[i] < t2)
            inlier2.push_back(eE[i]);
    out.sigma = noiseOfInliers(inlier2, threshold);
    const double sigma = out.sigma;

    const Transfer rotation = fitTransfer(c, true, camera.a, camera.b, t2, eR);
    const Transfer homography = fitTransfer(c, false, camera.a, camera.b, t2, eH);
    out.R = rotation.M;
    out.H = homography.M;
    out.cameraR = detail::cameraWithLens(camera, rotation.a, rotation.b);
    out.cameraH = detail::cameraWithLens(camera, homography.a, homography.b);

    auto count = [&](const std::vector<double>& e2) {
        int c = 0;
        for (int i = 0; i < n; ++i)
            c += scored[i] && e2[i] < t2;
        return c;
    };
    out.inliersE = count(eE);
    out.inliersH = count(eH);
    out.inliersR = count(eR);
    out.gricE = gric(eE, scored, sigma, 3, 5, numPoints);
    out.gricH = gric(eH, scored, sigma, 2, 8, numPoints);
    out.gricR = gric(eR, scored, sigma, 2, 3, numPoints);
    // A degenerate model needs decisive evidence against E; between H and R the lower GRIC wins (a rotation is
    // also a homography, with 5 parameters fewer).
    out.motion = OMNI_MOTION_GENERAL;
    const double degenerate = std::min(out.gricH, out.gricR);
    if (degenerate < out.gricE - kDecisiveGric)
        out.motion = out.gricR <= out.gricH ? OMNI_MOTION_ROTATION : OMNI_MOTION_PLANAR;
    return out;
}

} // namespace omni
} // namespace cv
