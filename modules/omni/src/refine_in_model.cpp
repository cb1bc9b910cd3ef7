// The two-view refinement in a lens model other than the paper's (refine_in_model.hpp).
#include "refine_in_model.hpp"

#include "adjustment/lens_block.hpp"
#include "ceres_logging.hpp"
#include "lens/camera_frame.hpp"
#include "lens_model_choice.hpp"
#include "lens/lens_models.hpp"
#include "noise_scale.hpp"
#include "triangulation.hpp"

#include "opencv2/omni/lens.hpp"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <limits>

namespace cv {
namespace omni {
namespace detail {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxRounds = 6;           // refinements and re-selections until the set is stable
constexpr int kMaxThresholdPasses = 3;  // with the estimated threshold: the rounds again while it moves by > 5 %
constexpr int kMinPoints = 8;

/** The ray of a pixel and its 3 x 2 derivative in the pixel, through the lens type M with parameters p. */
template <class M>
bool rayAndRate(const std::vector<double>& p, const OmniCamera& c, const Point2d& px, Vec3d& ray, Matx32d& J)
{
    using J2 = ceres::Jet<double, 2>;
    std::vector<J2> pj(p.begin(), p.end());
    const lens::LensFrame<J2> f = lens::frameOfCamera<J2>(c);
    J2 r[3];
    if (!M::unproject(pj.data(), f, J2(px.x, 0), J2(px.y, 1), r))
        return false;
    for (int i = 0; i < 3; ++i) {
        ray[i] = r[i].a;
        J(i, 0) = r[i].v[0];
        J(i, 1) = r[i].v[1];
        if (!(std::isfinite(ray[i]) && std::isfinite(J(i, 0)) && std::isfinite(J(i, 1))))
            return false;
    }
    return true;
}

/** One correspondence at the current lens: its rays and their derivatives in the pixels. */
struct PointRate {
    Vec3d p, q;
    Matx32d J1, J2;
    bool ok = false;
};

template <class M>
std::vector<PointRate> ratesOf(const Mat& p1, const Mat& p2, const OmniCamera& c)
{
    const std::vector<double> lensParams = c.lensParams();
    std::vector<PointRate> rates(p1.rows);
    for (int i = 0; i < p1.rows; ++i) {
        PointRate& r = rates[i];
        r.ok = rayAndRate<M>(lensParams, c, Point2d(p1.at<double>(i, 0), p1.at<double>(i, 1)), r.p, r.J1) &&
               rayAndRate<M>(lensParams, c, Point2d(p2.at<double>(i, 0), p2.at<double>(i, 1)), r.q, r.J2);
    }
    return rates;
}

template <class T>
void cross3(const T* a, const T* b, T* c)
{
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

/** The pixel epipolar residual of one correspondence through the lens type M: the Sampson distance
q' E p / sqrt(|J1' E' q|^2 + |J2' E p|^2), E = [t]x R, R = exp([w]x) R0, the rays p, q from the lens parameters, the
derivatives J1, J2 of the rays in the pixels held from the start of the round. */
template <class M>
struct ModelEpipolarError {
    ModelEpipolarError(const Point2d& u1, const Point2d& u2, const PointRate& rate, const Matx33d& R0,
                       const OmniCamera& c)
        : u1_(u1), u2_(u2), J1_(rate.J1), J2_(rate.J2), R0_(R0), camera_(&c)
    {
    }

    template <typename T>
    bool operator()(const T* w, const T* t, const T* lens, T* res) const
    {
        const lens::LensFrame<T> f = lens::frameOfCamera<T>(*camera_);
        T p[3], q[3];
        if (!M::unproject(lens, f, T(u1_.x), T(u1_.y), p) || !M::unproject(lens, f, T(u2_.x), T(u2_.y), q))
            return false;
        T R0p[3];
        for (int i = 0; i < 3; ++i)
            R0p[i] = R0_(i, 0) * p[0] + R0_(i, 1) * p[1] + R0_(i, 2) * p[2];
        T Rp[3], Ep[3], qxt[3], Etq0[3], Etq[3];
        ceres::AngleAxisRotatePoint(w, R0p, Rp);
        cross3(t, Rp, Ep); // E p = t x R p
        cross3(q, t, qxt); // E' q = R' (q x t)
        const T wn[3] = {-w[0], -w[1], -w[2]};
        ceres::AngleAxisRotatePoint(wn, qxt, Etq0);
        for (int i = 0; i < 3; ++i)
            Etq[i] = R0_(0, i) * Etq0[0] + R0_(1, i) * Etq0[1] + R0_(2, i) * Etq0[2];
        const T num = q[0] * Ep[0] + q[1] * Ep[1] + q[2] * Ep[2];
        T den = T(0);
        for (int k = 0; k < 2; ++k) {
            const T g = J1_(0, k) * Etq[0] + J1_(1, k) * Etq[1] + J1_(2, k) * Etq[2];
            const T h = J2_(0, k) * Ep[0] + J2_(1, k) * Ep[1] + J2_(2, k) * Ep[2];
            den += g * g + h * h;
        }
        using std::sqrt;
        if (!(lens::scalarOf(den) > 0))
            return false;
        res[0] = num / sqrt(den);
        return true;
    }
    // For the dynamic (variable-size) lens block of ocam.
    template <typename T>
    bool operator()(T const* const* b, T* res) const
    {
        return (*this)(b[0], b[1], b[2], res);
    }

    Point2d u1_, u2_;
    Matx32d J1_, J2_;
    Matx33d R0_;
    const OmniCamera* camera_;
};

template <class M>
ceres::CostFunction* epipolarCost(int numParams, ModelEpipolarError<M>* e)
{
    if constexpr (M::kNumParams > 0) {
        return new ceres::AutoDiffCostFunction<ModelEpipolarError<M>, 1, 3, 3, M::kNumParams>(e);
    } else {
        auto* c = new ceres::DynamicAutoDiffCostFunction<ModelEpipolarError<M>, 8>(e);
        for (int b : {3, 3, numParams})
            c->AddParameterBlock(b);
        c->SetNumResiduals(1);
        return c;
    }
}

Point2d pixelAt(const Mat& p, int i) { return Point2d(p.at<double>(i, 0), p.at<double>(i, 1)); }

template <class M>
std::vector<double> residualsIn(const Mat& p1, const Mat& p2, const OmniCamera& c, const std::vector<PointRate>& rates,
                                const Matx33d& R, const Vec3d& t)
{
    const std::vector<double> lensParams = c.lensParams();
    const double w[3] = {0, 0, 0}, tv[3] = {t[0], t[1], t[2]};
    std::vector<double> r(p1.rows, kInf);
    for (int i = 0; i < p1.rows; ++i) {
        if (!rates[i].ok)
            continue;
        const ModelEpipolarError<M> e(pixelAt(p1, i), pixelAt(p2, i), rates[i], R, c);
        double v;
        if (e(w, tv, lensParams.data(), &v) && std::isfinite(v))
            r[i] = std::abs(v);
    }
    return r;
}

/** The selection: residual below the threshold, and in front of both cameras where the parallax (the angle between
R p and q) exceeds twice the threshold's angle (the threshold times the larger angular rate of the two rays): the
cheirality rule of the division refinement (cheiralityCut), on the rays of this lens. */
std::vector<uchar> selectionOf(const std::vector<double>& r, const std::vector<PointRate>& rates, const Matx33d& R,
                               const Vec3d& t, double threshold)
{
    std::vector<uchar> sel(r.size(), 0);
    for (size_t i = 0; i < r.size(); ++i) {
        if (!(r[i] < threshold))
            continue;
        const PointRate& pr = rates[i];
        double rate = 0;
        for (int k = 0; k < 2; ++k)
            rate = std::max({rate, norm(Vec3d(pr.J1(0, k), pr.J1(1, k), pr.J1(2, k))) / norm(pr.p),
                             norm(Vec3d(pr.J2(0, k), pr.J2(1, k), pr.J2(2, k))) / norm(pr.q)});
        const Vec3d Rp = R * pr.p;
        const double parallax = std::acos(std::max(-1.0, std::min(1.0, Rp.dot(pr.q) / (norm(Rp) * norm(pr.q)))));
        double d1, d2;
        if (parallax > 2.0 * threshold * rate && twoViewDepths(pr.p / norm(pr.p), pr.q / norm(pr.q), R, t, d1, d2) &&
            (d1 < 0 || d2 < 0))
            continue;
        sel[i] = 1;
    }
    return sel;
}

/** One Levenberg-Marquardt solve of (lens, R, t) on the selected points at the rates of the round. */
template <class M>
void solveRound(const Mat& p1, const Mat& p2, const std::vector<PointRate>& rates, const std::vector<uchar>& sel,
                double threshold, const OmniCamera& prior, const RefineOptions& opts, OmniCamera& c, Matx33d& R,
                Vec3d& t, int& freeParams)
{
    std::vector<double> lensParams = c.lensParams();
    double w[3] = {0, 0, 0}, tv[3] = {t[0], t[1], t[2]};
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    ceres::CauchyLoss loss(10.0 * threshold); // in effect least squares on the selected set, as the division's
    const int numParams = static_cast<int>(lensParams.size());
    for (size_t i = 0; i < sel.size(); ++i)
        if (sel[i])
            problem.AddResidualBlock(
                epipolarCost<M>(numParams,
                                new ModelEpipolarError<M>(pixelAt(p1, int(i)), pixelAt(p2, int(i)), rates[i], R, c)),
                &loss, w, tv, lensParams.data());
    ceres::SphereManifold<3> sphere;
    problem.SetManifold(tv, &sphere);
    LensBlock lb;
    lb.paper = false;
    lens::modelIdOf(c.model, lb.model);
    lb.params = &lensParams;
    BundleOptions bo;
    bo.fovPrior = prior.fov;
    bo.fovPriorSigma = opts.fovPriorSigma > 0 ? opts.fovPriorSigma : 0;
    constrainLens(problem, lb, c, bo); // c: the view field (its rim carries the prior)
    freeParams = lb.freeParams;
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = 50;
    so.function_tolerance = 1e-10;
    so.gradient_tolerance = 1e-12;
    so.parameter_tolerance = 1e-10;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    if (!summary.IsSolutionUsable())
        return;
    OmniCamera next = cameraOfLens(c, false, nullptr, nullptr, lensParams);
    try {
        next.validate();
    } catch (const cv::Exception&) {
        return; // the step left the model's lenses: keep the round's start
    }
    c = next;
    double Rw[9];
    ceres::AngleAxisToRotationMatrix(w, ceres::RowMajorAdapter3x3(Rw));
    R = Matx33d(Rw) * R;
    t = Vec3d(tv[0], tv[1], tv[2]);
}

/** The rounds of refinement and selection in the model M from the camera c (already in M), and the threshold's passes. */
template <class M>
TwoViewInModel refineIn(const Mat& p1, const Mat& p2, OmniCamera c, Matx33d R, Vec3d t, double threshold,
                        bool autoThreshold, const OmniCamera& prior, const RefineOptions& opts)
{
    TwoViewInModel out;
    int freeParams = 0;
    for (int pass = 0; pass < kMaxThresholdPasses; ++pass) {
        std::vector<uchar> last;
        for (int round = 0; round < kMaxRounds; ++round) {
            const std::vector<PointRate> rates = ratesOf<M>(p1, p2, c);
            const std::vector<uchar> sel = selectionOf(residualsIn<M>(p1, p2, c, rates, R, t), rates, R, t, threshold);
            if (sel == last || std::count(sel.begin(), sel.end(), 1) < kMinPoints)
                break;
            solveRound<M>(p1, p2, rates, sel, threshold, prior, opts, c, R, t, freeParams);
            last = sel;
        }
        if (!autoThreshold)
            break;
        const std::vector<PointRate> rates = ratesOf<M>(p1, p2, c);
        double next;
        const double sigma = estimateNoiseScale(residualsIn<M>(p1, p2, c, rates, R, t), threshold, freeParams + 5, next);
        if (!(sigma > 0) || !(std::abs(next - threshold) > 0.05 * threshold))
            break;
        threshold = next;
    }
    const std::vector<PointRate> rates = ratesOf<M>(p1, p2, c);
    out.residuals = residualsIn<M>(p1, p2, c, rates, R, t);
    out.inliers = selectionOf(out.residuals, rates, R, t, threshold);
    double unused;
    out.noiseSigma = std::max(0.0, estimateNoiseScale(out.residuals, threshold, freeParams + 5, unused));
    out.camera = c;
    out.R = R;
    out.t = t;
    out.threshold = threshold;
    out.freeParams = freeParams;
    return out;
}

/** The refinement in the named model (not the paper's) from a camera of any model: converted, then refined; ds through
eucm (the ds lens nearest a division lens lies where the fit stalls on the bound of xi, as in the bundle adjustment). */
TwoViewInModel refineAs(const Mat& p1, const Mat& p2, const OmniCamera& from, const Matx33d& R, const Vec3d& t,
                        double threshold, bool autoThreshold, const std::string& model, const OmniCamera& prior,
                        const RefineOptions& opts)
{
    if (model == "ds" && from.model != "ds" && from.model != "eucm") {
        const TwoViewInModel e = refineAs(p1, p2, from, R, t, threshold, autoThreshold, "eucm", prior, opts);
        return refineAs(p1, p2, e.camera, e.R, e.t, threshold, autoThreshold, "ds", prior, opts);
    }
    OmniCamera c = from;
    if (from.model != model)
        convertCamera(from, model, c);
    lens::ModelId id = lens::ModelId::Division;
    lens::modelIdOf(model, id);
    return lens::visitModel(id, [&](auto m) {
        return refineIn<decltype(m)>(p1, p2, c, R, t, threshold, autoThreshold, prior, opts);
    });
}

/** The squared residuals over the points of mask, truncated at the threshold, and their number. */
double truncatedCost(const std::vector<double>& r, const std::vector<uchar>& mask, double threshold, int& n)
{
    double cost = 0;
    n = 0;
    for (size_t i = 0; i < r.size(); ++i)
        if (mask[i]) {
            cost += std::min(r[i] * r[i], threshold * threshold);
            ++n;
        }
    return cost;
}

} // namespace

std::vector<double> epipolarResidualsInModel(const Mat& p1, const Mat& p2, const OmniCamera& camera, const Matx33d& R,
                                             const Vec3d& t)
{
    lens::ModelId id = lens::ModelId::Division;
    if (!lens::modelIdOf(camera.model, id))
        CV_Error(Error::StsBadArg, format("unknown lens model '%s'", camera.model.c_str()));
    return lens::visitModel(id, [&](auto m) {
        using M = decltype(m);
        return residualsIn<M>(p1, p2, camera, ratesOf<M>(p1, p2, camera), R, t);
    });
}

TwoViewInModel refineTwoViewInModel(const Mat& p1, const Mat& p2, const OmniCamera& camera, const Matx33d& R,
                                    const Vec3d& t, double threshold, bool autoThreshold, const std::string& model,
                                    const OmniCamera& prior, const RefineOptions& opts)
{
    quietUninitialisedGlog();
    if (model != "auto")
        return refineAs(p1, p2, camera, R, t, threshold, autoThreshold, model, prior, opts);
    // "auto": the division estimate and the richer models from it (ds from eucm's result).
    TwoViewInModel division;
    division.camera = camera;
    division.R = R;
    division.t = t;
    division.threshold = threshold;
    division.freeParams = 2;
    division.residuals = epipolarResidualsInModel(p1, p2, camera, R, t); // inliers left empty: the caller's
    std::vector<TwoViewInModel> candidates{division};
    int eucm = -1;
    for (const char* m : {"kb", "radial_poly", "eucm", "ds"}) {
        const bool fromEucm = std::string(m) == "ds";
        if (fromEucm && eucm < 0)
            continue;
        const TwoViewInModel& from = candidates[fromEucm ? eucm : 0];
        try {
            candidates.push_back(refineAs(p1, p2, from.camera, from.R, from.t, threshold, autoThreshold, m, prior, opts));
            if (!fromEucm && std::string(m) == "eucm")
                eucm = static_cast<int>(candidates.size()) - 1;
        } catch (const cv::Exception&) {
            // a model that cannot hold this lens is not a candidate
        }
    }
    std::vector<uchar> mask(p1.rows, 1);
    for (const TwoViewInModel& c : candidates)
        for (int i = 0; i < p1.rows; ++i)
            mask[i] = mask[i] && std::isfinite(c.residuals[i]);
    std::vector<double> bic, cost;
    for (const TwoViewInModel& c : candidates) {
        int n;
        cost.push_back(truncatedCost(c.residuals, mask, threshold, n));
        bic.push_back(bayesianInformationCriterion(cost.back(), n, c.freeParams));
    }
    return candidates[chooseLensModel(bic, cost)];
}

} // namespace detail
} // namespace omni
} // namespace cv
