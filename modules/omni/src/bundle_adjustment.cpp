// Bundle adjustment of many views of one omnidirectional camera (see opencv2/omni/bundle_adjustment.hpp):
// tracks by union-find, robust triangulation, and Ceres on the reprojection error through the division model.
#include "opencv2/omni/bundle_adjustment.hpp"
#include "opencv2/omni/essential.hpp"
#include "opencv2/omni/lens.hpp"

#include "ceres_logging.hpp"
#include "division_model.hpp"
#include "fov_prior_conflict.hpp"
#include "lens/lens_models.hpp"
#include "lens_covariance.hpp"
#include "sequence_input.hpp"
#include "triangulation.hpp"

#include <opencv2/calib3d.hpp>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/SparseCholesky>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <numeric>

namespace cv {
namespace omni {

namespace {

//! The last pass's noise-adapted threshold is at least this fraction of BundleAdjustmentParams::threshold.
const double kMinFinalThresholdFraction = 0.1;
//! The prior's test deals the frames into at most this many groups for its jackknife (fovJackknifeStdDev).
const int kJackknifeGroups = 8;

// ---------------------------------------------------------------------------------------------------------
// The projection of the division model (eq. 3) through its closed-form inverse, for Ceres' automatic
// derivatives: theta = atan2(|(x, y)|, z) holds on both hemispheres, r = 2 theta / (a + sqrt(a^2 - 4 b theta^2)).

template <typename T>
void projectDivision(const T* v, const T& a, const T& b, const T* centre, const Matx22d& Ainv, double scale, T* pix)
{
    using std::atan2;
    using std::sqrt;
    const T rho2 = v[0] * v[0] + v[1] * v[1];
    const T n2 = rho2 + v[2] * v[2];
    T k;            // model radius per unit of |(x, y)|
    T dx = v[0], dy = v[1];
    if (rho2 > T(1e-20) * n2) {
        const T rho = sqrt(rho2);
        const T th = atan2(rho, v[2]);
        T disc = a * a - T(4) * b * th * th;
        // An angle the lens has no image of (b > 0, theta beyond a / (2 sqrt b)): the rim of the model.
        if (disc < T(1e-12) * a * a)
            disc = T(1e-12) * a * a;
        k = T(2) * th / ((a + sqrt(disc)) * rho);
    } else if (v[2] > T(0)) {
        // On the optical axis theta / rho -> 1 / z and r -> theta / a.
        k = T(1) / (a * v[2]);
    } else {
        // The backward axis (theta = pi) has no direction in the image: a fixed point of the image of pi.
        T disc = a * a - T(4) * b * T(CV_PI * CV_PI);
        if (disc < T(1e-12) * a * a)
            disc = T(1e-12) * a * a;
        k = T(2 * CV_PI) / (a + sqrt(disc));
        dx = T(1);
        dy = T(0);
    }
    const T x = T(scale) * k * dx, y = T(scale) * k * dy;
    pix[0] = centre[0] + T(Ainv(0, 0)) * x + T(Ainv(0, 1)) * y;
    pix[1] = centre[1] + T(Ainv(1, 0)) * x + T(Ainv(1, 1)) * y;
}

/** Reprojection error of one observation: camera rotation (angle-axis), optical centre C, homogeneous point
(X, W), lens (a, b), view-field centre. The point seen from the camera lies along R (X - C W). */
struct ReprojectionError {
    ReprojectionError(const Point2d& u, const Matx22d& Ainv, double scale) : u_(u), Ainv_(Ainv), scale_(scale) {}

    template <typename T>
    bool operator()(const T* rot, const T* C, const T* X, const T* lens, const T* centre, T* res) const
    {
        const T p[3] = {X[0] - C[0] * X[3], X[1] - C[1] * X[3], X[2] - C[2] * X[3]};
        T q[3];
        ceres::AngleAxisRotatePoint(rot, p, q);
        T pix[2];
        projectDivision(q, lens[0], lens[1], centre, Ainv_, scale_, pix);
        res[0] = pix[0] - T(u_.x);
        res[1] = pix[1] - T(u_.y);
        return true;
    }

    Point2d u_;
    Matx22d Ainv_;
    double scale_;
};

/** The field-of-view prior: (2 theta(R) - fov) / sigma in degrees, theta(R) = a R / (1 + b R^2). */
struct FovPriorError {
    FovPriorError(double R, double fovDeg, double sigmaDeg) : R_(R), fov_(fovDeg), sigma_(sigmaDeg) {}

    template <typename T>
    bool operator()(const T* lens, T* res) const
    {
        const T theta = lens[0] * T(R_) / (T(1) + lens[1] * T(R_ * R_));
        res[0] = (T(2.0 * 180.0 / CV_PI) * theta - T(fov_)) / T(sigma_);
        return true;
    }

    double R_, fov_, sigma_;
};

/** Reprojection error of one observation through a lens model M other than the paper's (the types of lens/): its parameters
are one block (the principal point among them), the frame carries the image size. */
template <class M>
struct ModelReprojectionError {
    ModelReprojectionError(const Point2d& u, const lens::LensFrame<double>& f) : u_(u), f_(f) {}

    template <typename T>
    bool operator()(const T* rot, const T* C, const T* X, const T* lens, T* res) const
    {
        const T p[3] = {X[0] - C[0] * X[3], X[1] - C[1] * X[3], X[2] - C[2] * X[3]};
        T q[3];
        ceres::AngleAxisRotatePoint(rot, p, q);
        lens::LensFrame<T> f;
        f.width = f_.width;
        f.height = f_.height;
        T u, v;
        if (!M::project(lens, f, q, u, v))
            return false;
        res[0] = u - T(u_.x);
        res[1] = v - T(u_.y);
        return true;
    }
    // For the dynamic (variable-size) parameter block of ocam.
    template <typename T>
    bool operator()(T const* const* b, T* res) const
    {
        return (*this)(b[0], b[1], b[2], b[3], res);
    }

    Point2d u_;
    lens::LensFrame<double> f_;
};

/** The field-of-view prior of a model other than the paper's: (2 mean theta over the view field's rim - fov) / sigma
in degrees, theta of kRimPoints pixels of the rim. */
template <class M>
struct ModelFovPriorError {
    static constexpr int kRimPoints = 16;
    ModelFovPriorError(const OmniCamera& c, double fovDeg, double sigmaDeg) : fov_(fovDeg), sigma_(sigmaDeg)
    {
        const Matx22d inv = c.affine.inv();
        for (int k = 0; k < kRimPoints; ++k) {
            const double phi = 2 * CV_PI * k / kRimPoints, x = c.radius * std::cos(phi), y = c.radius * std::sin(phi);
            rim_[k] = c.center + Point2d(inv(0, 0) * x + inv(0, 1) * y, inv(1, 0) * x + inv(1, 1) * y);
        }
        f_.width = c.width;
        f_.height = c.height;
    }

    template <typename T>
    bool operator()(const T* lens, T* res) const
    {
        using std::atan2;
        using std::sqrt;
        lens::LensFrame<T> f;
        f.width = f_.width;
        f.height = f_.height;
        T sum = T(0);
        for (const Point2d& px : rim_) {
            T r[3];
            if (!M::unproject(lens, f, T(px.x), T(px.y), r))
                return false;
            sum += atan2(sqrt(r[0] * r[0] + r[1] * r[1]), r[2]);
        }
        res[0] = (T(2.0 * 180.0 / CV_PI / kRimPoints) * sum - T(fov_)) / T(sigma_);
        return true;
    }
    template <typename T>
    bool operator()(T const* const* b, T* res) const
    {
        return (*this)(b[0], res);
    }

    Point2d rim_[kRimPoints];
    lens::LensFrame<double> f_;
    double fov_, sigma_;
};

/** The parameters of a model the adjustment holds: the principal point unless it is refined, mei's skew, ocam's
coefficient count, its shear and its world2cam polynomial (which the projection does not use). */
std::vector<int> heldModelParams(lens::ModelId id, const std::vector<double>& p, bool refineCentre)
{
    std::vector<int> held;
    switch (id) {
    case lens::ModelId::KannalaBrandt:
    case lens::ModelId::DoubleSphere:
    case lens::ModelId::Eucm:
        if (!refineCentre)
            held = {2, 3};
        break;
    case lens::ModelId::Mei:
        held = {3};
        if (!refineCentre)
            held.insert(held.end(), {4, 5});
        break;
    case lens::ModelId::Ocam: {
        held = {3, 4, 5};
        if (!refineCentre)
            held.insert(held.end(), {0, 1});
        for (int k = 6 + static_cast<int>(p[5]); k < static_cast<int>(p.size()); ++k)
            held.push_back(k);
        break;
    }
    case lens::ModelId::RadialPoly:
        if (!refineCentre)
            held = {4, 5};
        break;
    default:
        break;
    }
    std::sort(held.begin(), held.end());
    return held;
}

/** A range a model's parameter must stay in (the ranges its checkParams accepts). */
struct ParamBound {
    int index;
    double lo, hi;
};

/** The ranges of a model's parameters while the adjustment moves them (Ceres projects every step onto them): positive
focal lengths, ds's xi in (-1, 1) and alpha in [0, 1), eucm's alpha in [0, 1) and beta > 0, mei's xi >= 0,
radial_poly's k1 and aspect ratio positive. Without them a weakly determined direction (ds's xi, alpha and focal
length trade against each other over a wide field) walks out of the model. */
std::vector<ParamBound> modelParamBounds(lens::ModelId id)
{
    const double eps = 1e-6, big = std::numeric_limits<double>::max();
    switch (id) {
    case lens::ModelId::KannalaBrandt: return {{0, eps, big}, {1, eps, big}};
    case lens::ModelId::DoubleSphere: return {{0, eps, big}, {1, eps, big}, {4, -1 + eps, 1 - eps}, {5, 0, 1 - eps}};
    case lens::ModelId::Eucm: return {{0, eps, big}, {1, eps, big}, {4, 0, 1 - eps}, {5, eps, big}};
    case lens::ModelId::Mei: return {{0, 0, big}, {1, eps, big}, {2, eps, big}};
    case lens::ModelId::RadialPoly: return {{0, eps, big}, {6, eps, big}};
    default: return {};
    }
}

/** The hard field-of-view constraint: the lens (a, b) moves on the line a = (1 + b R^2) theta_m / R, the
paper's one-parameter model, with one degree of freedom along (theta_m R, 1). */
class FixedFovManifold : public ceres::Manifold {
public:
    FixedFovManifold(double R, double thetaM)
    {
        const double dx = thetaM * R, dy = 1.0, n = std::sqrt(dx * dx + dy * dy);
        dir_[0] = dx / n;
        dir_[1] = dy / n;
    }
    int AmbientSize() const override { return 2; }
    int TangentSize() const override { return 1; }
    bool Plus(const double* x, const double* delta, double* xPlusDelta) const override
    {
        xPlusDelta[0] = x[0] + delta[0] * dir_[0];
        xPlusDelta[1] = x[1] + delta[0] * dir_[1];
        return true;
    }
    bool PlusJacobian(const double*, double* jacobian) const override
    {
        jacobian[0] = dir_[0];
        jacobian[1] = dir_[1];
        return true;
    }
    bool Minus(const double* y, const double* x, double* yMinusX) const override
    {
        yMinusX[0] = (y[0] - x[0]) * dir_[0] + (y[1] - x[1]) * dir_[1];
        return true;
    }
    bool MinusJacobian(const double*, double* jacobian) const override
    {
        jacobian[0] = dir_[0];
        jacobian[1] = dir_[1];
        return true;
    }

private:
    double dir_[2];
};

/** Union-find with path halving. */
struct DisjointSets {
    explicit DisjointSets(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
    int find(int x)
    {
        while (parent[x] != x)
            x = parent[x] = parent[parent[x]];
        return x;
    }
    void unite(int x, int y)
    {
        x = find(x);
        y = find(y);
        if (x != y)
            parent[std::max(x, y)] = std::min(x, y);
    }
    std::vector<int> parent;
};

std::vector<int> toIndexVector(InputArray arr, const char* what)
{
    Mat m = arr.getMat();
    if (m.empty())
        return {};
    if (m.dims != 2 || m.channels() != 1 || (m.rows != 1 && m.cols != 1))
        CV_Error(Error::StsBadSize, format("%s must be a K x 1 array of integers (got %d x %d with %d channels)",
                                           what, m.rows, m.cols, m.channels()));
    Mat d;
    m.reshape(1, static_cast<int>(m.total())).convertTo(d, CV_64F);
    std::vector<int> out(d.rows);
    for (int k = 0; k < d.rows; ++k) {
        const double v = d.at<double>(k);
        if (!(std::isfinite(v) && v == std::floor(v) && v >= 0 && v < 2147483647.0))
            CV_Error(Error::StsBadArg, format("%s[%d] must be a non-negative integer (got %g)", what, k, v));
        out[k] = static_cast<int>(v);
    }
    return out;
}

/** The state of the adjustment, in the gauge frame (the world of the reference frame's camera). */
struct State {
    double lens[2];          // the paper's lens (a, b)
    double centre[2];
    bool paper = true;       // the lens is the paper's (division, equidistant); otherwise params of model
    lens::ModelId model = lens::ModelId::Division;
    std::vector<double> params;
    double frameWidth = 0, frameHeight = 0; // the image size (radial_poly's principal point is relative to it)
    std::vector<Vec3d> rot;  // angle-axis of R_cw
    std::vector<Vec3d> C;    // optical centres
    std::vector<Vec4d> X;    // homogeneous points
    std::vector<uchar> hasX; // the track is reconstructed
};

struct Observations {
    std::vector<int> frame, track;
    std::vector<Point2d> pix;
};

double observationError(const State& s, const Observations& obs, int k, const Matx22d& Ainv, double scale)
{
    const int t = obs.track[k];
    if (!s.hasX[t])
        return -1;
    double res[2];
    if (s.paper) {
        const ReprojectionError f(obs.pix[k], Ainv, scale);
        f(s.rot[obs.frame[k]].val, s.C[obs.frame[k]].val, s.X[t].val, s.lens, s.centre, res);
    } else {
        lens::LensFrame<double> fr;
        fr.width = s.frameWidth;
        fr.height = s.frameHeight;
        const bool ok = lens::visitModel(s.model, [&](auto m) {
            const ModelReprojectionError<decltype(m)> f(obs.pix[k], fr);
            return f(s.rot[obs.frame[k]].val, s.C[obs.frame[k]].val, s.X[t].val, s.params.data(), res);
        });
        if (!ok)
            return -1;
    }
    const double e = std::hypot(res[0], res[1]);
    return std::isfinite(e) ? e : -1;
}

/** The camera of a state: cam0's view field with the state's lens (fov: the lens's view angle, at the rim). */
OmniCamera cameraOf(const State& s, const OmniCamera& cam0)
{
    if (s.paper) {
        OmniCamera c = detail::cameraWithLens(cam0, s.lens[0], s.lens[1]);
        c.model = cam0.model;
        c.center = Point2d(s.centre[0], s.centre[1]);
        return c;
    }
    OmniCamera c = cam0;
    c.params = s.params;
    const Matx22d inv = c.affine.inv();
    double sum = 0;
    const int K = 64;
    for (int k = 0; k < K; ++k) {
        const double phi = 2 * CV_PI * k / K, x = c.radius * std::cos(phi), y = c.radius * std::sin(phi);
        Vec3d r;
        if (!c.pixelToRay(c.center + Point2d(inv(0, 0) * x + inv(0, 1) * y, inv(1, 0) * x + inv(1, 1) * y), r))
            return c; // no ray on the rim: the caller's validate() says so
        sum += std::atan2(std::hypot(r[0], r[1]), r[2]);
    }
    c.fov = std::min(359.999, 2.0 * sum / K * 180.0 / CV_PI);
    return c;
}

/** Triangulates every listed track from its observations with the current state, dropping the worst
observation while it is above the threshold (down to two); marks the track reconstructed on success. */
void triangulateTracks(State& s, const Observations& obs, const std::vector<std::vector<int>>& trackObs,
                       const std::vector<int>& which, const OmniCamera& cam0, const Matx22d& Ainv, double threshold,
                       double minAngle, std::vector<uchar>& use)
{
    const OmniCamera cam = cameraOf(s, cam0);
    std::vector<Matx33d> R(s.rot.size());
    std::vector<Vec3d> t(s.rot.size());
    for (size_t f = 0; f < s.rot.size(); ++f) {
        Rodrigues(s.rot[f], R[f]);
        t[f] = -(R[f] * s.C[f]);
    }
    for (int tr : which) {
        std::vector<int> act;
        std::vector<Vec3d> rays;
        for (int k : trackObs[tr]) {
            Vec3d m;
            if (cam.pixelToRay(obs.pix[k], m)) {
                act.push_back(k);
                rays.push_back(m);
            }
        }
        s.hasX[tr] = 0;
        while (act.size() >= 2) {
            std::vector<Matx33d> Rs;
            std::vector<Vec3d> ts;
            for (int k : act) {
                Rs.push_back(R[obs.frame[k]]);
                ts.push_back(t[obs.frame[k]]);
            }
            Vec4d X;
            if (!detail::triangulateRays(rays.data(), Rs.data(), ts.data(), static_cast<int>(act.size()), X))
                break;
            s.X[tr] = X;
            s.hasX[tr] = 1;
            int worst = -1;
            double worstErr = -1;
            bool bad = false;
            for (size_t i = 0; i < act.size(); ++i) {
                const double e = observationError(s, obs, act[i], Ainv, cam.scale);
                if (e < 0 || e > worstErr) {
                    worstErr = e < 0 ? DBL_MAX : e;
                    worst = static_cast<int>(i);
                }
                // The point must be in front of every ray that sees it.
                if (rays[i].dot(Rs[i] * Vec3d(X[0], X[1], X[2]) + ts[i] * X[3]) <= 0)
                    bad = true;
            }
            // Too little parallax: the depth is not determined and its near-singular block would spoil the
            // reduced camera system (a point at infinity carries the lens and rotations, but also no depth).
            if (detail::triangulationAngle(Rs.data(), ts.data(), static_cast<int>(act.size()), X) < minAngle) {
                s.hasX[tr] = 0;
                break;
            }
            if (worstErr <= threshold && !bad)
                break;
            s.hasX[tr] = 0;
            if (act.size() == 2)
                break;
            act.erase(act.begin() + worst);
            rays.erase(rays.begin() + worst);
        }
        if (s.hasX[tr]) {
            for (int k : trackObs[tr])
                use[k] = 0;
            for (int k : act)
                use[k] = 1;
        } else {
            for (int k : trackObs[tr])
                use[k] = 0;
        }
    }
}

struct PassResult {
    int iterations = 0;
    double cost = 0; //!< the final cost, sum of the (robust) squared residuals with the prior's term (no 1/2)
    int dof = 0;     //!< residuals minus parameters (3 a point, 6 a pose, the lens, less the gauge's 7)
    bool lensCovarianceKnown = false; //!< lensCovariance holds the covariance of (a, b) (when asked for)
    Matx22d lensCovariance;
    Mat paramCovariance; //!< a model other than the paper's: the covariance of all its parameters (when known)
};

/** The covariance of the lens (a, b) at the solution of problem: sigma^2 (J'J)^-1's lens block over the reprojection
residuals alone (the poses, the points and a free centre marginalised; an exact prior's manifold gives its rank-one
ambient covariance), sigma^2 their cost over dof; then the soft prior's information added (withFovPriorInformation).
The prior's residual block is removed from problem. J is Ceres' Jacobian of the free blocks in the order of blocks (the lens first), J'J
factored by a sparse LDL' (the same bits on every run: Ceres' Covariance orders the blocks by their addresses).
False when J'J is singular to working precision (the images leave the lens, or the motion, undetermined). */
bool lensCovarianceOf(ceres::Problem& problem, ceres::ResidualBlockId prior, double* lens,
                      const std::vector<double*>& blocks, const ceres::Manifold* lensManifold, int dof,
                      const BundleAdjustmentParams& params, double R, Matx22d& cov)
{
    if (prior)
        problem.RemoveResidualBlock(prior);
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks.push_back(lens);
    for (double* b : blocks)
        if (b != lens && problem.HasParameterBlock(b) && !problem.IsParameterBlockConstant(b))
            eo.parameter_blocks.push_back(b);
    double cost = 0;
    ceres::CRSMatrix J;
    if (dof <= 0 || !problem.Evaluate(eo, &cost, nullptr, nullptr, &J))
        return false;
    const Eigen::Map<const Eigen::SparseMatrix<double, Eigen::RowMajor, int>> Jm(
        J.num_rows, J.num_cols, static_cast<int>(J.values.size()), J.rows.data(), J.cols.data(), J.values.data());
    const Eigen::SparseMatrix<double> H = Jm.transpose() * Jm;
    const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(H);
    if (ldlt.info() != Eigen::Success)
        return false;
    if (!detail::definiteToWorkingPrecision(ldlt.vectorD(),
                                            Eigen::VectorXd(ldlt.permutationP() * Eigen::VectorXd(H.diagonal()))))
        return false;
    const int k = lensManifold ? lensManifold->TangentSize() : 2;
    const Eigen::MatrixXd X = ldlt.solve(Eigen::MatrixXd::Identity(H.rows(), k));
    const double noise2 = 2.0 * cost / dof;
    if (k == 2) {
        cov = Matx22d(X(0, 0), X(0, 1), X(1, 0), X(1, 1)) * noise2;
    } else {
        double dir[2];
        lensManifold->PlusJacobian(lens, dir);
        cov = Matx22d(dir[0] * dir[0], dir[0] * dir[1], dir[1] * dir[0], dir[1] * dir[1]) * (X(0, 0) * noise2);
    }
    if (prior)
        cov = detail::withFovPriorInformation(cov, lens[0], lens[1], R, params.fovPriorSigma);
    return detail::usableCovariance(cov);
}

// The cost functions of a model other than the paper's, by its type (fixed-size blocks, or dynamic for ocam).
ceres::CostFunction* modelReprojectionCost(const State& s, const Point2d& u, const lens::LensFrame<double>& fr)
{
    return lens::visitModel(s.model, [&](auto m) -> ceres::CostFunction* {
        using M = decltype(m);
        if constexpr (M::kNumParams > 0) {
            return new ceres::AutoDiffCostFunction<ModelReprojectionError<M>, 2, 3, 3, 4, M::kNumParams>(
                new ModelReprojectionError<M>(u, fr));
        } else {
            auto* c = new ceres::DynamicAutoDiffCostFunction<ModelReprojectionError<M>, 8>(
                new ModelReprojectionError<M>(u, fr));
            for (int b : {3, 3, 4, static_cast<int>(s.params.size())})
                c->AddParameterBlock(b);
            c->SetNumResiduals(2);
            return c;
        }
    });
}

ceres::CostFunction* modelFovPriorCost(const State& s, const OmniCamera& cam0, const BundleAdjustmentParams& params)
{
    return lens::visitModel(s.model, [&](auto m) -> ceres::CostFunction* {
        using M = decltype(m);
        auto* f = new ModelFovPriorError<M>(cam0, params.fovPrior, params.fovPriorSigma);
        if constexpr (M::kNumParams > 0) {
            return new ceres::AutoDiffCostFunction<ModelFovPriorError<M>, 1, M::kNumParams>(f);
        } else {
            auto* c = new ceres::DynamicAutoDiffCostFunction<ModelFovPriorError<M>, 8>(f);
            c->AddParameterBlock(static_cast<int>(s.params.size()));
            c->SetNumResiduals(1);
            return c;
        }
    });
}

/** The covariance of all the parameters of a model other than the paper's (held ones: 0), as lensCovarianceOf: the
Gauss-Newton covariance of the free parameters (the tangent space of manifold, or all) over the reprojection residuals,
poses and points marginalised, sigma^2 their cost over dof, the soft prior's information added. */
bool modelParamCovariance(ceres::Problem& problem, ceres::ResidualBlockId prior, std::vector<double>& lens,
                          const std::vector<double*>& blocks, const ceres::Manifold* manifold, int dof, Mat& cov)
{
    const int n = static_cast<int>(lens.size());
    const int kt = manifold ? manifold->TangentSize() : n;
    Eigen::MatrixXd P = Eigen::MatrixXd::Identity(n, kt); // tangent -> ambient
    if (manifold) {
        std::vector<double> J(static_cast<size_t>(n) * kt);
        manifold->PlusJacobian(lens.data(), J.data());
        for (int r = 0; r < n; ++r)
            for (int c = 0; c < kt; ++c)
                P(r, c) = J[static_cast<size_t>(r) * kt + c];
    }
    Eigen::VectorXd jp = Eigen::VectorXd::Zero(kt); // the prior's gradient in the tangent space
    bool withPrior = false;
    if (prior) {
        ceres::Problem::EvaluateOptions eo;
        eo.residual_blocks = {prior};
        eo.parameter_blocks = {lens.data()};
        ceres::CRSMatrix Jp;
        double c0 = 0;
        if (problem.Evaluate(eo, &c0, nullptr, nullptr, &Jp) && Jp.num_rows == 1) {
            for (int k = Jp.rows[0]; k < Jp.rows[1]; ++k)
                jp(Jp.cols[k]) = Jp.values[k];
            withPrior = true;
        }
        problem.RemoveResidualBlock(prior);
    }
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks.push_back(lens.data());
    for (double* b : blocks)
        if (problem.HasParameterBlock(b) && !problem.IsParameterBlockConstant(b))
            eo.parameter_blocks.push_back(b);
    double cost = 0;
    ceres::CRSMatrix J;
    if (dof <= 0 || problem.IsParameterBlockConstant(lens.data()) || !problem.Evaluate(eo, &cost, nullptr, nullptr, &J))
        return false;
    const Eigen::Map<const Eigen::SparseMatrix<double, Eigen::RowMajor, int>> Jm(
        J.num_rows, J.num_cols, static_cast<int>(J.values.size()), J.rows.data(), J.cols.data(), J.values.data());
    const Eigen::SparseMatrix<double> H = Jm.transpose() * Jm;
    const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(H);
    if (ldlt.info() != Eigen::Success ||
        !detail::definiteToWorkingPrecision(ldlt.vectorD(),
                                            Eigen::VectorXd(ldlt.permutationP() * Eigen::VectorXd(H.diagonal()))))
        return false;
    const Eigen::MatrixXd X = ldlt.solve(Eigen::MatrixXd::Identity(H.rows(), kt));
    Eigen::MatrixXd St = X.topRows(kt) * (2.0 * cost / dof);
    St = 0.5 * (St + St.transpose());
    if (withPrior) { // Sherman-Morrison: the prior bears on the lens alone
        const Eigen::VectorXd Sj = St * jp;
        St -= Sj * Sj.transpose() / (1.0 + jp.dot(Sj));
    }
    const Eigen::MatrixXd S = P * St * P.transpose();
    if (!S.allFinite())
        return false;
    cov.create(n, n, CV_64F);
    for (int r = 0; r < n; ++r)
        for (int c = 0; c < n; ++c)
            cov.at<double>(r, c) = S(r, c);
    return true;
}

/** Degrees: the standard deviations of the view angle (twice the mean angle over the rim) and the largest of the ray
angle over the view field, of a camera of a model other than the paper's whose parameters have covariance cov, to
first order (central differences of the ray angles in the parameters). */
void modelStdDevs(const OmniCamera& c, const Mat& cov, double& fovStd, double& rayStd)
{
    const int n = static_cast<int>(c.params.size());
    const Matx22d inv = c.affine.inv();
    std::vector<Point2d> px;
    const int spokes = 16, radii = 8;
    for (int j = 1; j <= radii; ++j)
        for (int k = 0; k < spokes; ++k) {
            const double t = static_cast<double>(j) / radii, phi = 2 * CV_PI * k / spokes;
            const double x = c.radius * t * std::cos(phi), y = c.radius * t * std::sin(phi);
            px.push_back(c.center + Point2d(inv(0, 0) * x + inv(0, 1) * y, inv(1, 0) * x + inv(1, 1) * y));
        }
    auto angles = [&](const OmniCamera& cam, std::vector<double>& a) {
        a.resize(px.size());
        for (size_t i = 0; i < px.size(); ++i) {
            Vec3d r;
            if (!cam.pixelToRay(px[i], r))
                return false;
            a[i] = std::atan2(std::hypot(r[0], r[1]), r[2]);
        }
        return true;
    };
    Mat G = Mat::zeros(static_cast<int>(px.size()), n, CV_64F);
    for (int k = 0; k < n; ++k) {
        if (cov.at<double>(k, k) <= 0)
            continue;
        const double h = 1e-4 * std::sqrt(cov.at<double>(k, k));
        OmniCamera cp = c, cm = c;
        cp.params[k] += h;
        cm.params[k] -= h;
        std::vector<double> ap, am;
        if (!angles(cp, ap) || !angles(cm, am))
            continue;
        for (size_t i = 0; i < px.size(); ++i)
            G.at<double>(static_cast<int>(i), k) = (ap[i] - am[i]) / (2 * h);
    }
    const Mat V = G * cov * G.t();
    rayStd = 0;
    for (int i = 0; i < V.rows; ++i)
        rayStd = std::max(rayStd, std::sqrt(std::max(V.at<double>(i, i), 0.0)));
    Mat rim = Mat::zeros(1, n, CV_64F); // the mean angle over the outermost ring
    for (int k = 0; k < spokes; ++k)
        rim += G.row((radii - 1) * spokes + k) / spokes;
    const Mat vr = rim * cov * rim.t();
    fovStd = 2.0 * std::sqrt(std::max(vr.at<double>(0, 0), 0.0)) * 180.0 / CV_PI;
    rayStd *= 180.0 / CV_PI;
}

PassResult solvePass(State& s, const Observations& obs, const std::vector<uchar>& use, const OmniCamera& cam0,
                     const Matx22d& Ainv, const BundleAdjustmentParams& params, int lossType, int refFrame,
                     int scaleFrame, bool wantLensCovariance = false)
{
    // The loss and the manifolds are shared by many blocks: owned here, not by the problem.
    std::unique_ptr<ceres::LossFunction> loss;
    if (lossType == BA_LOSS_HUBER)
        loss.reset(new ceres::HuberLoss(params.lossScale));
    else if (lossType == BA_LOSS_CAUCHY)
        loss.reset(new ceres::CauchyLoss(params.lossScale));
    ceres::SphereManifold<3> sphere3;
    ceres::SphereManifold<4> sphere4;
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);

    const int K = static_cast<int>(obs.frame.size());
    int added = 0;
    std::vector<uchar> trackUsed(s.X.size(), 0), frameUsed(s.rot.size(), 0);
    for (int k = 0; k < K; ++k) {
        if (!use[k] || !s.hasX[obs.track[k]])
            continue;
        const int f = obs.frame[k];
        trackUsed[obs.track[k]] = 1;
        frameUsed[f] = 1;
        if (s.paper) {
            auto* cost = new ceres::AutoDiffCostFunction<ReprojectionError, 2, 3, 3, 4, 2, 2>(
                new ReprojectionError(obs.pix[k], Ainv, cam0.scale));
            problem.AddResidualBlock(cost, loss.get(), s.rot[f].val, s.C[f].val, s.X[obs.track[k]].val, s.lens,
                                     s.centre);
        } else {
            lens::LensFrame<double> fr;
            fr.width = s.frameWidth;
            fr.height = s.frameHeight;
            problem.AddResidualBlock(modelReprojectionCost(s, obs.pix[k], fr), loss.get(),
                                     std::vector<double*>{s.rot[f].val, s.C[f].val, s.X[obs.track[k]].val,
                                                          s.params.data()});
        }
        ++added;
    }
    PassResult out;
    if (added == 0)
        return out;
    if (problem.HasParameterBlock(s.rot[refFrame].val)) {
        problem.SetParameterBlockConstant(s.rot[refFrame].val);
        problem.SetParameterBlockConstant(s.C[refFrame].val);
    }
    if (scaleFrame >= 0 && problem.HasParameterBlock(s.C[scaleFrame].val))
        problem.SetManifold(s.C[scaleFrame].val, &sphere3);
    for (size_t t = 0; t < s.X.size(); ++t)
        if (s.hasX[t] && problem.HasParameterBlock(s.X[t].val))
            problem.SetManifold(s.X[t].val, &sphere4);
    const double Rrim = cam0.radius / cam0.scale;
    FixedFovManifold fixedFov(Rrim, 0.5 * params.fovPrior * CV_PI / 180.0);
    ceres::ResidualBlockId prior = nullptr;
    std::unique_ptr<ceres::Manifold> heldManifold;
    int heldCount = 0;
    if (!s.paper) {
        // A model with its own principal point: its parameters are one block, some of them held.
        double* lensBlock = s.params.data();
        const int n = static_cast<int>(s.params.size());
        const std::vector<int> held = heldModelParams(s.model, s.params, params.refineCenter);
        if (!params.refineLens || static_cast<int>(held.size()) >= n) {
            problem.SetParameterBlockConstant(lensBlock);
            heldCount = n;
        } else {
            heldCount = static_cast<int>(held.size());
            if (!held.empty()) {
                heldManifold.reset(new ceres::SubsetManifold(n, held));
                problem.SetManifold(lensBlock, heldManifold.get());
            }
            for (const ParamBound& b : modelParamBounds(s.model)) {
                problem.SetParameterLowerBound(lensBlock, b.index, std::min(b.lo, s.params[b.index]));
                problem.SetParameterUpperBound(lensBlock, b.index, std::max(b.hi, s.params[b.index]));
            }
            if (params.fovPriorSigma > 0)
                prior = problem.AddResidualBlock(modelFovPriorCost(s, cam0, params), nullptr,
                                                 std::vector<double*>{lensBlock});
        }
    } else if (!params.refineLens) {
        problem.SetParameterBlockConstant(s.lens);
    } else if (params.fovPriorSigma < 0) {
        // The field of view is exact: a follows from b (the start is on the line, see bundleAdjustOmni).
        problem.SetManifold(s.lens, &fixedFov);
    } else {
        if (params.fovPriorSigma > 0)
            prior = problem.AddResidualBlock(new ceres::AutoDiffCostFunction<FovPriorError, 1, 2>(
                                                 new FovPriorError(Rrim, params.fovPrior, params.fovPriorSigma)),
                                             nullptr, s.lens);
        // Keep the lens valid over the view field: a > 0 and |b| R^2 < 1 (camera.hpp).
        const double R = cam0.radius / cam0.scale;
        problem.SetParameterLowerBound(s.lens, 0, 1e-6);
        problem.SetParameterLowerBound(s.lens, 1, -0.999 / (R * R));
        problem.SetParameterUpperBound(s.lens, 1, 0.999 / (R * R));
    }
    if (s.paper && !params.refineCenter) // the other models hold their principal point in their own block (above)
        problem.SetParameterBlockConstant(s.centre);

    ceres::Solver::Options so;
    const int frames = static_cast<int>(s.rot.size());
    // Sparse Schur when a sparse library is there (the dense Cholesky of the reduced camera system fails on
    // near-singular steps and makes Levenberg-Marquardt reject them).
    if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) ||
        ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE))
        so.linear_solver_type = ceres::SPARSE_SCHUR;
    else
        so.linear_solver_type = frames > 40 ? ceres::ITERATIVE_SCHUR : ceres::DENSE_SCHUR;
    so.max_num_iterations = params.maxIterations;
    so.function_tolerance = 1e-9;
    so.gradient_tolerance = 1e-12;
    so.parameter_tolerance = 1e-10;
    so.num_threads = std::max(1, params.numThreads);
    so.logging_type = ceres::SILENT;
    so.minimizer_progress_to_stdout = false;
    ceres::Solver::Summary summary;
    detail::quietUninitialisedGlog();
    ceres::Solve(so, &problem, &summary);
    out.iterations = static_cast<int>(summary.iterations.size());
    out.cost = 2.0 * summary.final_cost;
    const int lensParams = !s.paper ? static_cast<int>(s.params.size()) - heldCount
                           : !params.refineLens            ? 0
                           : params.fovPriorSigma < 0      ? 1
                                                           : 2;
    out.dof = 2 * added - 3 * static_cast<int>(std::count(trackUsed.begin(), trackUsed.end(), 1)) -
              6 * static_cast<int>(std::count(frameUsed.begin(), frameUsed.end(), 1)) + 7 - lensParams -
              (params.refineCenter && s.paper ? 2 : 0);
    if (wantLensCovariance && params.refineLens && !s.paper) {
        std::vector<double*> blocks;
        for (size_t f = 0; f < s.rot.size(); ++f) {
            blocks.push_back(s.rot[f].val);
            blocks.push_back(s.C[f].val);
        }
        for (size_t t = 0; t < s.X.size(); ++t)
            if (s.hasX[t])
                blocks.push_back(s.X[t].val);
        out.lensCovarianceKnown = modelParamCovariance(problem, prior, s.params, blocks, heldManifold.get(), out.dof,
                                                      out.paramCovariance);
    } else if (wantLensCovariance && params.refineLens) {
        std::vector<double*> blocks{s.centre};
        for (size_t f = 0; f < s.rot.size(); ++f) {
            blocks.push_back(s.rot[f].val);
            blocks.push_back(s.C[f].val);
        }
        for (size_t t = 0; t < s.X.size(); ++t)
            if (s.hasX[t])
                blocks.push_back(s.X[t].val);
        out.lensCovarianceKnown =
            lensCovarianceOf(problem, prior, s.lens, blocks, params.fovPriorSigma < 0 ? &fixedFov : nullptr, out.dof,
                             params, Rrim, out.lensCovariance);
    }
    return out;
}

/** The data's cost with the view angle held at params.fovPrior, the rest re-solved from s (the fit with the soft
prior), less freeCost (the data's minimum): the profile of the cost along the view angle at the prior's value. The
division lens holds it exactly (its one-parameter line); another model by a prior a thousand times tighter, whose
own term is taken out of the cost. -1 when the pass fails or leaves the lens invalid. */
double fovProfileDrop(const State& s, const Observations& obs, const std::vector<uchar>& use, const OmniCamera& camera,
                      const Matx22d& Ainv, const BundleAdjustmentParams& params, int loss, int refFrame,
                      int scaleFrame, double freeCost, int& iterations)
{
    State held = s;
    BundleAdjustmentParams pin = params;
    pin.fovPriorCheck = 0;
    double priorTerm = 0;
    try {
        if (held.paper) {
            const double R = camera.radius / camera.scale, thetaM = 0.5 * params.fovPrior * CV_PI / 180.0;
            held.lens[0] = (1.0 + held.lens[1] * R * R) * thetaM / R; // onto the line of the exact view angle
            if (!(held.lens[0] > 0) || !detail::validLens(held.lens[0], held.lens[1], R))
                return -1;
            pin.fovPriorSigma = -1;
            const PassResult r = solvePass(held, obs, use, camera, Ainv, pin, loss, refFrame, scaleFrame);
            iterations += r.iterations;
            return r.cost - freeCost;
        }
        pin.fovPriorSigma = 1e-3 * params.fovPriorSigma;
        const PassResult r = solvePass(held, obs, use, camera, Ainv, pin, loss, refFrame, scaleFrame);
        iterations += r.iterations;
        const OmniCamera c = cameraOf(held, camera);
        c.validate();
        priorTerm = std::pow((c.fov - params.fovPrior) / pin.fovPriorSigma, 2);
        return r.cost - priorTerm - freeCost;
    } catch (const cv::Exception&) {
        return -1;
    }
}

/** The delete-a-group jackknife of the data's view angle (degrees): the frames dealt into G = min(frames,
kJackknifeGroups) groups (frame f in group f mod G), the fit without the prior (noPrior) again from `free` without each
group's observations, and sqrt((G - 1) / G sum_g (fov_g - mean)^2). It assumes the frames exchangeable, not the
pixel errors independent: it sees what the frames disagree on (a weakly determined lens, errors shared within a frame).
The gauge of a group that holds refFrame is the first other frame with observations, its scale left free. -1 with
fewer than 4 frames or when fewer than 3 groups fit. */
double fovJackknifeStdDev(const State& free, const Observations& obs, const std::vector<uchar>& use,
                          const OmniCamera& camera, const Matx22d& Ainv, const BundleAdjustmentParams& noPrior, int loss,
                          int refFrame, int scaleFrame, int& iterations)
{
    const int numFrames = static_cast<int>(free.rot.size());
    if (numFrames < 4)
        return -1;
    const int G = std::min(numFrames, kJackknifeGroups);
    const double R = camera.radius / camera.scale;
    std::vector<double> fovs;
    for (int g = 0; g < G; ++g) {
        std::vector<uchar> sub(use);
        std::vector<uchar> observed(static_cast<size_t>(numFrames), 0);
        for (size_t k = 0; k < sub.size(); ++k) {
            if (obs.frame[k] % G == g)
                sub[k] = 0;
            else if (sub[k])
                observed[static_cast<size_t>(obs.frame[k])] = 1;
        }
        int ref = refFrame, scale = scaleFrame;
        if (refFrame % G == g) {
            ref = static_cast<int>(std::find(observed.begin(), observed.end(), 1) - observed.begin());
            scale = -1;
            if (ref >= numFrames)
                continue;
        } else if (scaleFrame >= 0 && scaleFrame % G == g) {
            scale = -1;
        }
        State st = free;
        try {
            const PassResult r = solvePass(st, obs, sub, camera, Ainv, noPrior, loss, ref, scale);
            iterations += r.iterations;
            if (r.dof <= 0)
                continue;
            const double fov = st.paper ? 360.0 / CV_PI * detail::divisionTheta(R, st.lens[0], st.lens[1])
                                        : cameraOf(st, camera).fov;
            if (std::isfinite(fov))
                fovs.push_back(fov);
        } catch (const cv::Exception&) {
        }
    }
    const int n = static_cast<int>(fovs.size());
    if (n < 3)
        return -1;
    double mean = 0, ss = 0;
    for (double f : fovs)
        mean += f / n;
    for (double f : fovs)
        ss += (f - mean) * (f - mean);
    return std::sqrt((n - 1.0) / n * ss);
}

void checkParams(const BundleAdjustmentParams& p)
{
    if (p.loss != BA_LOSS_SQUARED && p.loss != BA_LOSS_HUBER && p.loss != BA_LOSS_CAUCHY)
        CV_Error(Error::StsBadArg, format("loss must be BA_LOSS_SQUARED, BA_LOSS_HUBER or BA_LOSS_CAUCHY (got %d)",
                                          p.loss));
    if (!(p.lossScale > 0 && std::isfinite(p.lossScale)))
        CV_Error(Error::StsOutOfRange, format("lossScale must be positive (got %g)", p.lossScale));
    if (!std::isfinite(p.threshold))
        CV_Error(Error::StsOutOfRange, "threshold must be finite");
    if (p.maxIterations < 1)
        CV_Error(Error::StsOutOfRange, format("maxIterations must be >= 1 (got %d)", p.maxIterations));
    if (p.minTrackLength < 2)
        CV_Error(Error::StsOutOfRange, format("minTrackLength must be >= 2 (got %d)", p.minTrackLength));
    if (!(p.minTriangulationAngle >= 0 && p.minTriangulationAngle < 90))
        CV_Error(Error::StsOutOfRange, format("minTriangulationAngle must be in [0, 90) degrees (got %g)",
                                              p.minTriangulationAngle));
    if (!(p.trackTolerance >= 0 && std::isfinite(p.trackTolerance)))
        CV_Error(Error::StsOutOfRange, format("trackTolerance must be >= 0 (got %g)", p.trackTolerance));
    if (!(std::isfinite(p.fovPriorCheck) && p.fovPriorCheck >= 0))
        CV_Error(Error::StsOutOfRange, format("fovPriorCheck must be >= 0 and finite, in standard deviations (0: the "
                                              "prior is never tested) (got %g)", p.fovPriorCheck));
    if (!std::isfinite(p.fovPriorSigma))
        CV_Error(Error::StsOutOfRange, "fovPriorSigma must be finite (0: no prior, > 0: degrees, < 0: exact)");
    if (!p.lensModel.empty() && p.lensModel != "auto") {
        lens::ModelId id;
        if (!lens::modelIdOf(p.lensModel, id))
            CV_Error(Error::StsBadArg, format("lensModel '%s' is not a lens model (division, kb, ds, eucm, mei, ocam, "
                                              "radial_poly, or auto)", p.lensModel.c_str()));
    }
    if (p.fovPriorSigma != 0 && !(p.fovPrior > 0 && p.fovPrior < 360))
        CV_Error(Error::StsOutOfRange, format("fovPrior must be the field of view in (0, 360) degrees when "
                                              "fovPriorSigma is set (got fovPrior %g, fovPriorSigma %g)",
                                              p.fovPrior, p.fovPriorSigma));
}

} // namespace

int buildTracks(InputArrayOfArrays points1, InputArrayOfArrays points2, InputArray pairFrames,
                InputArrayOfArrays masks, OutputArray frameIds, OutputArray trackIds, OutputArray pixels,
                double tolerance)
{
    std::vector<Mat> P1, P2;
    detail::toPointListPairs(points1, points2, P1, P2);
    if (!(tolerance >= 0 && std::isfinite(tolerance)))
        CV_Error(Error::StsOutOfRange, format("tolerance must be >= 0 (got %g)", tolerance));
    const int numPairs = static_cast<int>(P1.size());
    const std::vector<Vec2i> frames = detail::pairFrameIndices(pairFrames, numPairs);
    std::vector<Mat> M;
    if (!masks.empty()) {
        if (masks.kind() != _InputArray::STD_VECTOR_MAT && masks.kind() != _InputArray::STD_VECTOR_VECTOR &&
            masks.kind() != _InputArray::STD_ARRAY_MAT)
            CV_Error(Error::StsBadArg, "masks must be a list of arrays, one per pair");
        masks.getMatVector(M);
        if (static_cast<int>(M.size()) != numPairs)
            CV_Error(Error::StsUnmatchedSizes,
                     format("masks has %d arrays but there are %d pairs", static_cast<int>(M.size()), numPairs));
    }
    // Nodes: one per (pair, match, side).
    std::vector<int> nodeFrame;
    std::vector<Point2d> nodePix;
    std::vector<std::pair<int, int>> links;
    for (int k = 0; k < numPairs; ++k) {
        Mat mk;
        if (!M.empty() && !M[k].empty()) {
            if (static_cast<int>(M[k].total()) != P1[k].rows)
                CV_Error(Error::StsUnmatchedSizes, format("masks[%d] has %d entries but pair %d has %d matches", k,
                                                          static_cast<int>(M[k].total()), k, P1[k].rows));
            M[k].reshape(1, static_cast<int>(M[k].total())).convertTo(mk, CV_8U);
        }
        for (int n = 0; n < P1[k].rows; ++n) {
            if (!mk.empty() && !mk.at<uchar>(n))
                continue;
            const int a = static_cast<int>(nodeFrame.size());
            nodeFrame.push_back(frames[k][0]);
            nodePix.emplace_back(P1[k].at<double>(n, 0), P1[k].at<double>(n, 1));
            nodeFrame.push_back(frames[k][1]);
            nodePix.emplace_back(P2[k].at<double>(n, 0), P2[k].at<double>(n, 1));
            links.emplace_back(a, a + 1);
        }
    }
    const int N = static_cast<int>(nodeFrame.size());
    DisjointSets sets(N);
    for (const auto& l : links)
        sets.unite(l.first, l.second);
    // One frame's observations that agree within tolerance are one point: sweep in (frame, u) order.
    std::vector<int> order(N);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int x, int y) {
        return nodeFrame[x] != nodeFrame[y] ? nodeFrame[x] < nodeFrame[y] : nodePix[x].x < nodePix[y].x;
    });
    for (int i = 0; i < N; ++i)
        for (int j = i + 1; j < N; ++j) {
            const int x = order[i], y = order[j];
            if (nodeFrame[y] != nodeFrame[x] || nodePix[y].x - nodePix[x].x > tolerance)
                break;
            if (std::abs(nodePix[y].y - nodePix[x].y) <= tolerance)
                sets.unite(x, y);
        }
    // Components -> tracks: one observation per frame, or the track is inconsistent and dropped.
    std::map<int, std::vector<int>> comp;
    for (int i = 0; i < N; ++i)
        comp[sets.find(i)].push_back(i);
    std::vector<int> outFrame, outTrack;
    std::vector<Point2d> outPix;
    int numTracks = 0;
    for (auto& c : comp) {
        std::map<int, Point2d> perFrame;
        bool consistent = true;
        for (int i : c.second) {
            auto it = perFrame.find(nodeFrame[i]);
            if (it == perFrame.end())
                perFrame.emplace(nodeFrame[i], nodePix[i]);
            else if (std::abs(it->second.x - nodePix[i].x) > tolerance ||
                     std::abs(it->second.y - nodePix[i].y) > tolerance)
                consistent = false;
        }
        if (!consistent || perFrame.size() < 2)
            continue;
        for (const auto& fp : perFrame) {
            outFrame.push_back(fp.first);
            outTrack.push_back(numTracks);
            outPix.push_back(fp.second);
        }
        ++numTracks;
    }
    const int K = static_cast<int>(outFrame.size());
    if (frameIds.needed())
        Mat(K, 1, CV_32S, outFrame.data()).copyTo(frameIds);
    if (trackIds.needed())
        Mat(K, 1, CV_32S, outTrack.data()).copyTo(trackIds);
    if (pixels.needed())
        Mat(K, 2, CV_64F, reinterpret_cast<double*>(outPix.data())).copyTo(pixels);
    return numTracks;
}

namespace {

/** bundleAdjustOmni in the camera's own model. */
BundleAdjustmentResult adjustInModel(InputArray frameIds, InputArray trackIds, InputArray pixels,
                                     const OmniCamera& camera, const std::vector<Matx33d>& R_cw,
                                     const std::vector<Vec3d>& t_cw, const BundleAdjustmentParams& params)
{
    camera.validate();
    const bool paper = camera.model == "division" || camera.model == "equidistant";
    if (!paper && params.fovPriorSigma < 0)
        CV_Error(Error::StsBadArg, format("an exact view angle (fovPriorSigma < 0) is the division lens's one-parameter "
                                          "model; the %s lens takes a soft prior (fovPriorSigma > 0)",
                                          camera.model.c_str()));
    Observations obs;
    obs.frame = toIndexVector(frameIds, "frameIds");
    obs.track = toIndexVector(trackIds, "trackIds");
    const Mat px = toPoints2d(pixels, "pixels");
    const int K = static_cast<int>(obs.frame.size());
    if (K == 0)
        CV_Error(Error::StsBadArg, "bundle adjustment needs observations (frameIds is empty)");
    if (static_cast<int>(obs.track.size()) != K || px.rows != K)
        CV_Error(Error::StsUnmatchedSizes, format("frameIds, trackIds and pixels must have the same length (got %d, "
                                                  "%d and %d)", K, static_cast<int>(obs.track.size()), px.rows));
    if (R_cw.size() != t_cw.size())
        CV_Error(Error::StsUnmatchedSizes, format("R_cw has %d poses but t_cw has %d", static_cast<int>(R_cw.size()),
                                                  static_cast<int>(t_cw.size())));
    const int F = static_cast<int>(R_cw.size());
    for (int f = 0; f < F; ++f) {
        const Matx33d D = R_cw[f] * R_cw[f].t() - Matx33d::eye();
        if (!(norm(D, NORM_INF) < 1e-6) || !(determinant(R_cw[f]) > 0) ||
            !(std::isfinite(t_cw[f][0]) && std::isfinite(t_cw[f][1]) && std::isfinite(t_cw[f][2])))
            CV_Error(Error::StsBadArg, format("pose %d is not a finite rotation and translation", f));
    }
    int numTracks = 0;
    for (int k = 0; k < K; ++k) {
        if (obs.frame[k] >= F)
            CV_Error(Error::StsBadArg, format("frameIds[%d] = %d but only %d poses are given", k, obs.frame[k], F));
        numTracks = std::max(numTracks, obs.track[k] + 1);
        obs.pix.emplace_back(px.at<double>(k, 0), px.at<double>(k, 1));
    }
    std::vector<std::vector<int>> trackObs(numTracks);
    std::vector<uchar> observed(F, 0);
    for (int k = 0; k < K; ++k) {
        trackObs[obs.track[k]].push_back(k);
        observed[obs.frame[k]] = 1;
    }
    const int refFrame = static_cast<int>(std::find(observed.begin(), observed.end(), 1) - observed.begin());
    if (std::count(observed.begin(), observed.end(), 1) < 2)
        CV_Error(Error::StsBadArg, "bundle adjustment needs observations in at least two frames");

    // Gauge: the world of the reference frame's camera, X' = R0 X + t0.
    const Matx33d R0 = R_cw[refFrame];
    const Vec3d t0 = t_cw[refFrame];
    State s;
    s.lens[0] = camera.a;
    s.lens[1] = camera.b;
    s.paper = paper;
    if (!paper) {
        lens::modelIdOf(camera.model, s.model);
        s.params = camera.params;
        s.frameWidth = camera.width;
        s.frameHeight = camera.height;
    }
    if (paper && params.refineLens && params.fovPriorSigma != 0) {
        // Start at the prior's field of view: on the one-parameter line a = (1 + b R^2) theta_m / R with the given
        // b (the exact field of view stays on it). The first pass holds the lens and selects the inliers and
        // triangulates with it: a start a few degrees off (the pairwise median on a turntable) would leave the
        // prior to pull the lens out of a valley of wrong points, which it does not do (docs/benchmarks.md,
        // "Choices in the code").
        const double R = camera.radius / camera.scale, thetaM = 0.5 * params.fovPrior * CV_PI / 180.0;
        s.lens[0] = (1.0 + s.lens[1] * R * R) * thetaM / R;
        if (!(s.lens[0] > 0))
            CV_Error(Error::StsBadArg, format("the exact field of view %g deg with the initial b = %g gives a "
                                              "non-positive a", params.fovPrior, camera.b));
    }
    s.centre[0] = camera.center.x;
    s.centre[1] = camera.center.y;
    s.rot.resize(F);
    s.C.resize(F);
    double maxC = 0;
    for (int f = 0; f < F; ++f) {
        const Matx33d Rf = R_cw[f] * R0.t();
        const Vec3d tf = t_cw[f] - Rf * t0;
        Rodrigues(Rf, s.rot[f]);
        s.C[f] = -(Rf.t() * tf);
        if (observed[f])
            maxC = std::max(maxC, norm(s.C[f]));
    }
    s.rot[refFrame] = Vec3d(0, 0, 0);
    s.C[refFrame] = Vec3d(0, 0, 0);
    int scaleFrame = -1;
    for (int f = refFrame + 1; f < F && maxC > 0; ++f)
        if (observed[f] && norm(s.C[f]) > 1e-9 * maxC) {
            scaleFrame = f;
            break;
        }
    s.X.assign(numTracks, Vec4d(0, 0, 0, 0));
    s.hasX.assign(numTracks, 0);

    const Matx22d Ainv = camera.affine.inv();
    const double thr = params.threshold > 0 ? params.threshold : DBL_MAX;
    std::vector<int> all(numTracks);
    std::iota(all.begin(), all.end(), 0);
    std::vector<uchar> use(K, 0);
    // A coarse-to-fine schedule of inlier thresholds: the initial poses of a chained sequence can be a degree or
    // more off, so the first triangulation and pass accept large errors (the robust loss bounds their weight),
    // then the threshold tightens to params.threshold.
    const double minAngle = params.minTriangulationAngle * CV_PI / 180.0;
    const double thrFirst = params.threshold > 0 ? 8.0 * params.threshold : DBL_MAX;
    triangulateTracks(s, obs, trackObs, all, camera, Ainv, thrFirst, minAngle, use);

    auto rms = [&](const std::vector<uchar>& sel, int* count) {
        double sum = 0;
        int n = 0;
        for (int k = 0; k < K; ++k) {
            if (!sel[k])
                continue;
            const double e = observationError(s, obs, k, Ainv, camera.scale);
            if (e >= 0) {
                sum += e * e;
                ++n;
            }
        }
        if (count)
            *count = n;
        return n ? std::sqrt(sum / n) : 0.0;
    };
    // Drop tracks with too few usable observations.
    auto pruneTracks = [&]() {
        for (int t = 0; t < numTracks; ++t) {
            int n = 0;
            for (int k : trackObs[t])
                n += use[k];
            if (n < params.minTrackLength) {
                s.hasX[t] = 0;
                for (int k : trackObs[t])
                    use[k] = 0;
            }
        }
    };
    pruneTracks();
    // Nothing to adjust (e.g. pairwise matches that never link into tracks of minTrackLength views): an error,
    // not the initial estimate returned as if it were adjusted.
    if (std::find(use.begin(), use.end(), 1) == use.end())
        CV_Error(Error::StsError, format("bundle adjustment: no track has %d or more observations that triangulate "
                                         "within %g px with enough parallax (%d observations of %d tracks given: "
                                         "the matches of consecutive pairs must share points to form tracks)",
                                         params.minTrackLength, thrFirst, K, numTracks));

    BundleAdjustmentResult out;
    out.initialRms = rms(use, nullptr);
    // Poses and points first, with the lens held: a start whose poses are a degree off would otherwise drag the
    // lens into a wrong valley (the scale of theta trades against the rotation angles).
    BundleAdjustmentParams held = params;
    held.refineLens = false;
    held.refineCenter = false;
    out.iterations += solvePass(s, obs, use, camera, Ainv, held, params.loss, refFrame, scaleFrame).iterations;

    PassResult last; // the last pass with the lens free, and its loss
    int lastLoss = params.loss;
    if (params.threshold <= 0) {
        // One pass with the robust loss on everything.
        last = solvePass(s, obs, use, camera, Ainv, params, params.loss, refFrame, scaleFrame, true);
        out.iterations += last.iterations;
    } else {
        for (double factor : {2.0, 1.0}) {
            // Re-selection: every track is triangulated again with the improved lens and poses (points that the
            // first pass left in a wrong valley would otherwise stay there) and keeps its observations within
            // the threshold of this pass.
            double thrPass = factor * params.threshold;
            if (factor == 1.0) {
                // The last pass keeps the observations within 3 sigma of the noise the second pass's residuals
                // show, when that is tighter than the threshold: matches a few pixels off are outliers for
                // sub-pixel features, and least squares lets them bias the short steps of a turntable
                // (docs/benchmarks.md, "Choices in the code"). sigma: the median residual length
                // over 1.1774 (the median of a 2D Gaussian error's length, the Rayleigh distribution), corrected
                // for the fit (a track of L observations has 2L residuals and 3 point parameters: the residuals
                // shrink by sqrt((2L - 3) / 2L) on average).
                std::vector<double> e;
                std::vector<int> perTrack(numTracks, 0);
                for (int k = 0; k < K; ++k)
                    if (use[k]) {
                        const double ek = observationError(s, obs, k, Ainv, camera.scale);
                        if (ek >= 0) {
                            e.push_back(ek);
                            ++perTrack[obs.track[k]];
                        }
                    }
                double measurements = 0, dof = 0;
                for (int L : perTrack)
                    if (L >= 2) {
                        measurements += 2.0 * L;
                        dof += 2.0 * L - 3.0;
                    }
                if (e.size() >= 10 && dof > 0) {
                    std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
                    const double sigma = e[e.size() / 2] / 1.1774 / std::sqrt(dof / measurements);
                    thrPass = std::min(thrPass, std::max(3.0 * sigma, kMinFinalThresholdFraction * params.threshold));
                }
            }
            std::vector<int> lost(numTracks);
            std::iota(lost.begin(), lost.end(), 0);
            for (int k = 0; k < K; ++k) {
                const double e = observationError(s, obs, k, Ainv, camera.scale);
                use[k] = e >= 0 && e <= thrPass;
            }
            std::vector<uchar> useLost(K, 0);
            triangulateTracks(s, obs, trackObs, lost, camera, Ainv, thrPass, minAngle, useLost);
            for (int t : lost)
                for (int k : trackObs[t])
                    use[k] = useLost[k];
            pruneTracks();
            // The last pass is least squares on the inliers: the maximum-likelihood estimate under Gaussian
            // noise (the robust loss down-weights good observations too).
            lastLoss = factor == 1.0 ? BA_LOSS_SQUARED : params.loss;
            last = solvePass(s, obs, use, camera, Ainv, params, lastLoss, refFrame, scaleFrame, factor == 1.0);
            out.iterations += last.iterations;
        }
    }
    if (params.refineLens && params.fovPriorSigma > 0 && params.fovPriorCheck > 0) {
        // The test of the prior against the images (fov_prior_conflict.hpp): the last pass again without it, from
        // its result, on the same observations.
        State free = s;
        BundleAdjustmentParams noPrior = params;
        noPrior.fovPriorSigma = 0;
        const PassResult pf = solvePass(free, obs, use, camera, Ainv, noPrior, lastLoss, refFrame, scaleFrame, true);
        out.iterations += pf.iterations;
        const double R = camera.radius / camera.scale;
        const OmniCamera freeCam = cameraOf(free, camera);
        const double fovFree =
            paper ? 360.0 / CV_PI * detail::divisionTheta(R, free.lens[0], free.lens[1]) : freeCam.fov;
        bool freeValid = paper ? detail::validLens(free.lens[0], free.lens[1], R) : true;
        if (!paper) {
            try {
                freeCam.validate();
            } catch (const cv::Exception&) {
                freeValid = false;
            }
        }
        if (pf.dof > 0 && std::isfinite(fovFree)) {
            const double delta = fovFree - params.fovPrior, noise2 = pf.cost / pf.dof;
            out.fovPriorConflict = detail::fovPriorConflict(last.cost - pf.cost, delta, params.fovPriorSigma, noise2);
            if (out.fovPriorConflict > params.fovPriorCheck && freeValid) {
                // Before the prior is dropped: the profile of the data's cost at the prior's view angle itself (the
                // last pass again with the view angle held at fovPrior), which sees a valley that curves.
                const double drop = fovProfileDrop(s, obs, use, camera, Ainv, params, lastLoss, refFrame, scaleFrame,
                                                   pf.cost, out.iterations);
                if (drop >= 0) {
                    out.fovPriorConflict = detail::fovPriorConflictProfile(drop, delta, params.fovPriorSigma, noise2,
                                                                           &out.fovProfileStdDev);
                    out.fovPriorProfiled = true;
                }
            }
            if (out.fovPriorConflict > params.fovPriorCheck && freeValid) {
                // Before the prior is dropped: how much the frames disagree on the data's view angle (the jackknife),
                // which sees a lens the motion leaves weakly determined where the curvature and the profile, both
                // resting on independent pixel errors, do not.
                const double sd = fovJackknifeStdDev(free, obs, use, camera, Ainv, noPrior, lastLoss, refFrame,
                                                     scaleFrame, out.iterations);
                if (sd >= 0) {
                    out.fovJackknifeStdDev = sd;
                    out.fovPriorConflict = std::min(
                        out.fovPriorConflict, std::abs(delta) / std::hypot(sd, params.fovPriorSigma));
                }
            }
            if (out.fovPriorConflict > params.fovPriorCheck && freeValid) {
                s = free;
                out.fovPriorDropped = true;
                last.lensCovarianceKnown = pf.lensCovarianceKnown;
                last.lensCovariance = pf.lensCovariance;
                last.paramCovariance = pf.paramCovariance;
            }
        }
    }

    if (params.refineLens) {
        out.fovStdDev = out.rayAngleStdDev = std::numeric_limits<double>::infinity();
        if (last.lensCovarianceKnown && !paper) {
            out.lensParamCovariance = last.paramCovariance;
            modelStdDevs(cameraOf(s, camera), out.lensParamCovariance, out.fovStdDev, out.rayAngleStdDev);
        } else if (last.lensCovarianceKnown) {
            out.lensCovariance = last.lensCovariance;
            out.lensParamCovariance = Mat(last.lensCovariance).clone();
            detail::lensStdDevs(s.lens[0], s.lens[1], camera.radius / camera.scale, out.lensCovariance,
                                out.fovStdDev, out.rayAngleStdDev);
        }
    }
    // Results in the caller's world: X_cam = R' (R0 X + t0) + t' with t' = -R' C'.
    out.camera = cameraOf(s, camera);
    out.camera.validate();
    out.R_cw.resize(F);
    out.t_cw.resize(F);
    for (int f = 0; f < F; ++f) {
        if (!observed[f]) {
            out.R_cw[f] = R_cw[f];
            out.t_cw[f] = t_cw[f];
            continue;
        }
        Matx33d Rf;
        Rodrigues(s.rot[f], Rf);
        const Vec3d tf = -(Rf * s.C[f]);
        out.R_cw[f] = Rf * R0;
        out.t_cw[f] = Rf * t0 + tf;
    }
    out.points = Mat::zeros(numTracks, 4, CV_64F);
    out.pointValid = Mat::zeros(numTracks, 1, CV_8U);
    for (int t = 0; t < numTracks; ++t) {
        if (!s.hasX[t])
            continue;
        const Vec4d& Xp = s.X[t];
        const Vec3d Xw = R0.t() * (Vec3d(Xp[0], Xp[1], Xp[2]) - t0 * Xp[3]);
        Vec4d X(Xw[0], Xw[1], Xw[2], Xp[3]);
        X *= 1.0 / norm(X);
        for (int c = 0; c < 4; ++c)
            out.points.at<double>(t, c) = X[c];
        out.pointValid.at<uchar>(t) = 1;
    }
    out.errors.create(K, 1, CV_64F);
    out.inliers = Mat::zeros(K, 1, CV_8U);
    std::vector<uchar> fin(K, 0);
    for (int k = 0; k < K; ++k) {
        const double e = observationError(s, obs, k, Ainv, camera.scale);
        out.errors.at<double>(k) = e;
        fin[k] = e >= 0 && e <= thr;
        out.inliers.at<uchar>(k) = fin[k];
    }
    out.finalRms = rms(fin, &out.numInliers);
    return out;
}

/** The Bayesian information criterion of an adjustment over the observations of mask: 2K ln(cost / 2K) + k ln(2K), the
cost the squared errors truncated at the threshold, K the observations, k the free lens parameters. The candidates of
"auto" are compared over one mask, the observations every one of them reconstructs: an observation one candidate
leaves out would cost it the whole truncation (threshold^2, some twenty times the noise's squared error), and a few
tracks more or less (parallax, track length) outweigh the parameters' penalty. */
double informationCriterion(const BundleAdjustmentResult& r, const std::vector<uchar>& mask,
                            const BundleAdjustmentParams& params)
{
    const double thr2 = params.threshold > 0 ? params.threshold * params.threshold : DBL_MAX;
    double cost = 0;
    int K = 0;
    for (int k = 0; k < r.errors.rows; ++k)
        if (mask[k]) {
            const double e = r.errors.at<double>(k);
            cost += std::min(e * e, thr2);
            ++K;
        }
    lens::ModelId id = lens::ModelId::Division;
    lens::modelIdOf(r.camera.model, id);
    const bool paper = r.camera.model == "division" || r.camera.model == "equidistant";
    const int k = paper ? 2 + (params.refineCenter ? 2 : 0)
                        : static_cast<int>(r.camera.params.size() -
                                           heldModelParams(id, r.camera.params, params.refineCenter).size());
    const double n = 2.0 * std::max(K, 1);
    return n * std::log(std::max(cost, 1e-300) / n) + k * std::log(n);
}

} // namespace

namespace {

/** The adjustment in the target model from a camera of any model: the camera converted into it (convertCamera), then
adjusted. ds goes through eucm: its xi, alpha and focal length trade against each other, and the ds lens nearest a
division lens lies between the two basins real lenses fall in (xi near 0, and xi past its bound 1), where the
adjustment stalls on the bound of xi (docs/benchmarks.md, "Choices in the code"). The adjusted eucm lens is close to
the right basin (ds with xi = 0 is eucm with beta = 1). */
BundleAdjustmentResult adjustAs(InputArray frameIds, InputArray trackIds, InputArray pixels, const OmniCamera& from,
                                const std::string& target, const std::vector<Matx33d>& R_cw,
                                const std::vector<Vec3d>& t_cw, const BundleAdjustmentParams& params)
{
    if (target == "ds" && from.model != "ds" && from.model != "eucm") {
        const BundleAdjustmentResult eucm = adjustAs(frameIds, trackIds, pixels, from, "eucm", R_cw, t_cw, params);
        BundleAdjustmentResult r =
            adjustAs(frameIds, trackIds, pixels, eucm.camera, "ds", eucm.R_cw, eucm.t_cw, params);
        r.initialRms = eucm.initialRms;
        r.iterations += eucm.iterations;
        return r;
    }
    OmniCamera c = from;
    if (target != from.model)
        convertCamera(from, target, c);
    return adjustInModel(frameIds, trackIds, pixels, c, R_cw, t_cw, params);
}

} // namespace

BundleAdjustmentResult bundleAdjustOmni(InputArray frameIds, InputArray trackIds, InputArray pixels,
                                        const OmniCamera& camera, const std::vector<Matx33d>& R_cw,
                                        const std::vector<Vec3d>& t_cw, const BundleAdjustmentParams& params)
{
    checkParams(params);
    camera.validate();
    OmniCamera start = camera;
    if (start.model == "equidistant")
        start.model = "division"; // the adjustment frees b
    const std::string target = params.lensModel.empty() ? start.model : params.lensModel;
    if (target != "auto")
        return adjustAs(frameIds, trackIds, pixels, start, target, R_cw, t_cw, params);
    // "auto": the division lens first, then the richer models from it (ds from eucm's result, see adjustAs), the one
    // of the least information criterion over the observations all of them reconstruct.
    std::vector<BundleAdjustmentResult> results{
        adjustAs(frameIds, trackIds, pixels, start, "division", R_cw, t_cw, params)};
    int eucm = -1;
    for (const char* model : {"kb", "radial_poly", "eucm", "ds"}) {
        const bool fromEucm = std::string(model) == "ds";
        if (fromEucm && eucm < 0)
            continue; // eucm could not hold the lens
        const BundleAdjustmentResult& from = results[fromEucm ? eucm : 0];
        try {
            results.push_back(
                adjustAs(frameIds, trackIds, pixels, from.camera, model, from.R_cw, from.t_cw, params));
            if (std::string(model) == "eucm")
                eucm = static_cast<int>(results.size()) - 1;
        } catch (const cv::Exception&) {
            // a model that cannot hold this lens is not a candidate
        }
    }
    std::vector<uchar> mask(results[0].errors.rows, 1);
    for (const BundleAdjustmentResult& r : results)
        for (int k = 0; k < r.errors.rows; ++k)
            mask[k] = mask[k] && r.errors.at<double>(k) >= 0;
    size_t best = 0;
    double bestScore = DBL_MAX;
    for (size_t c = 0; c < results.size(); ++c) {
        const double score = informationCriterion(results[c], mask, params);
        if (score < bestScore) {
            bestScore = score;
            best = c;
        }
    }
    return results[best];
}

namespace {

/** A start of the sequence's adjustment: a lens and the pairwise motions with it. */
struct SequenceStart {
    OmniCamera camera;
    std::vector<SequencePair> pairs;
};

/** The matches of pair k the adjustment may use with a start: those within a loose epipolar threshold of the
pair's E (4 x threshold pixels through the start's lens). The pair's own inliers were selected with the pairwise
lens, whose error grows to the rim: its tight mask would drop the periphery, which carries the information on
the lens. */
void addLooseMatches(const Mat& p1, const Mat& p2, const SequencePair& p, const OmniCamera& cam, double threshold,
                     Mat& mask)
{
    if (!p.valid)
        return;
    Mat r1, r2, v1, v2, err;
    cam.pixelsToRays(p1, r1, v1);
    cam.pixelsToRays(p2, r2, v2);
    omniEpipolarError(r1, r2, Mat(p.E), err);
    const double ang =
        std::min(0.5 * CV_PI, 4.0 * std::max(threshold, 1.0) * cam.a * (1.0 + std::abs(cam.b) * 0.25) / cam.scale);
    const double thr2 = std::pow(std::sin(ang), 2);
    for (int n = 0; n < p1.rows; ++n)
        if (v1.at<uchar>(n) && v2.at<uchar>(n) && err.at<double>(n) < thr2)
            mask.at<uchar>(n) = 1;
}

/** Poses of a start: the chained trajectory; for consecutive pairs the unit steps are first rescaled so that
neighbouring pairs agree on the depth of the points they share in their common frame,
s_k = s_{k-1} median(d_{k-1} / d_k) (the scale of a step, unobservable from two views, follows from three). */
std::vector<uchar> startPoses(const SequenceStart& st, const std::vector<Vec2i>& frames, int F, const Mat& fid,
                              const Mat& tid, const Mat& pix, std::vector<Matx33d>& R, std::vector<Vec3d>& t)
{
    const int numPairs = static_cast<int>(st.pairs.size());
    bool consecutive = numPairs >= 2;
    for (int k = 0; k < numPairs; ++k)
        consecutive = consecutive && frames[k] == Vec2i(k, k + 1) && st.pairs[k].valid;
    if (!consecutive)
        return chainRelativePoses(st.pairs, F, R, t);
    std::map<std::pair<int, int>, Point2d> at; // pixel of every (track, frame)
    for (int k = 0; k < fid.rows; ++k)
        at[{tid.at<int>(k), fid.at<int>(k)}] = Point2d(pix.at<double>(k, 0), pix.at<double>(k, 1));
    const int numTracks = tid.rows ? *std::max_element(tid.ptr<int>(), tid.ptr<int>() + tid.rows) + 1 : 0;
    std::vector<SequencePair> scaled = st.pairs;
    double s = 1.0;
    for (int k = 1; k < numPairs; ++k) {
        const SequencePair& a = st.pairs[k - 1]; // frames k-1, k
        const SequencePair& b = st.pairs[k];     // frames k, k+1
        // No depths through a pair without parallax (and the chaining keeps its centre): the scale carries over.
        const bool parallax = a.motion != OMNI_MOTION_ROTATION && b.motion != OMNI_MOTION_ROTATION;
        std::vector<double> ratios;
        for (int tr = 0; parallax && tr < numTracks; ++tr) {
            auto i0 = at.find({tr, k - 1}), i1 = at.find({tr, k}), i2 = at.find({tr, k + 1});
            if (i0 == at.end() || i1 == at.end() || i2 == at.end())
                continue;
            Vec3d m0, m1, m2;
            if (!st.camera.pixelToRay(i0->second, m0) || !st.camera.pixelToRay(i1->second, m1) ||
                !st.camera.pixelToRay(i2->second, m2))
                continue;
            double d0, dPrev, dNext, d2;
            // Enough parallax in both pairs for the depths to mean something (about 1 degree).
            if (norm((a.R * m0).cross(m1)) < 0.017 || norm((b.R * m1).cross(m2)) < 0.017)
                continue;
            if (!detail::twoViewDepths(m0, m1, a.R, a.t, d0, dPrev) ||
                !detail::twoViewDepths(m1, m2, b.R, b.t, dNext, d2))
                continue;
            if (d0 > 0 && dPrev > 0 && dNext > 0 && d2 > 0)
                ratios.push_back(dPrev / dNext);
        }
        if (ratios.size() >= 5) {
            std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
            const double r = ratios[ratios.size() / 2];
            if (std::isfinite(r) && r > 1e-3 && r < 1e3)
                s *= r;
        }
        scaled[k].t = b.t * s;
    }
    return chainRelativePoses(scaled, F, R, t);
}

/** The second start: the prior's equidistant lens (b = 0, the view angle fovDeg at the view-field radius) and the
motion of every pair re-estimated with it (findEssentialWithLens + recoverOmniPose). */
bool equidistantStart(const std::vector<Mat>& P1, const std::vector<Mat>& P2, const SequenceCalibration& initial,
                      double fovDeg, double threshold, SequenceStart& st)
{
    const OmniCamera& c = initial.camera;
    if (!(fovDeg > 0 && fovDeg < 360))
        return false;
    st.camera = OmniCamera::fromViewField(c.center, c.radius, fovDeg, c.scale);
    st.camera.affine = c.affine;
    st.camera.width = c.width; // radial_poly's principal point is relative to the image centre
    st.camera.height = c.height;
    st.pairs = initial.pairs;
    int valid = 0;
    for (size_t k = 0; k < P1.size(); ++k) {
        SequencePair& p = st.pairs[k];
        p.valid = false;
        if (p.motion == OMNI_MOTION_ROTATION) {
            // no parallax: the initial estimate's rotation (its unit t is not measured and the chaining ignores it)
            p.valid = initial.pairs[k].valid;
            valid += p.valid;
            continue;
        }
        try {
            Mat mask, Rm, tm;
            const Mat E = findEssentialWithLens(P1[k], P2[k], st.camera, OMNI_RANSAC, 0.999, threshold, 10000, mask,
                                                static_cast<uint64_t>(k));
            if (E.empty() || recoverOmniPose(E, P1[k], P2[k], st.camera, Rm, tm, mask) < 15)
                continue;
            Rm.convertTo(Rm, CV_64F);
            tm.convertTo(tm, CV_64F);
            p.E = Matx33d(E.ptr<double>());
            p.R = Matx33d(Rm.ptr<double>());
            p.t = Vec3d(tm.ptr<double>());
            p.t *= 1.0 / norm(p.t);
            p.valid = true;
            ++valid;
        } catch (const cv::Exception&) {
            // a pair the start cannot estimate is not used by it
        }
    }
    return valid > 0;
}

} // namespace

BundleAdjustmentResult bundleAdjustSequence(InputArrayOfArrays points1, InputArrayOfArrays points2,
                                            const SequenceCalibration& initial, InputArray pairFrames,
                                            const BundleAdjustmentParams& params, OutputArray frameIdsOut,
                                            OutputArray trackIdsOut, OutputArray pixelsOut)
{
    checkParams(params);
    std::vector<Mat> P1, P2;
    detail::toPointListPairs(points1, points2, P1, P2);
    const int numPairs = static_cast<int>(P1.size());
    if (static_cast<int>(initial.pairs.size()) != numPairs)
        CV_Error(Error::StsUnmatchedSizes, format("initial has %d pairs but %d pairs of point arrays are given",
                                                  static_cast<int>(initial.pairs.size()), numPairs));
    const std::vector<Vec2i> frames = detail::pairFrameIndices(pairFrames, numPairs);
    const int F = static_cast<int>(initial.R_cw.size());
    if (static_cast<int>(initial.t_cw.size()) != F || static_cast<int>(initial.posed.size()) != F)
        CV_Error(Error::StsUnmatchedSizes, "initial.R_cw, initial.t_cw and initial.posed must have the same length");
    for (int k = 0; k < numPairs; ++k) {
        const SequencePair& p = initial.pairs[k];
        if (p.i != frames[k][0] || p.j != frames[k][1])
            CV_Error(Error::StsBadArg, format("pair %d of initial is (%d, %d) but pairFrames says (%d, %d)", k, p.i,
                                              p.j, frames[k][0], frames[k][1]));
        if (p.i >= F || p.j >= F)
            CV_Error(Error::StsBadArg, format("pair %d refers to frame %d but initial has %d poses", k,
                                              std::max(p.i, p.j), F));
    }

    // Two starts: the sequence's estimate, and the prior's equidistant lens with the motions re-estimated with it.
    // Forward and U-shaped paths leave the pairwise lens unobservable (their epipolar lines are radial, and every
    // radial model keeps them), so their median lens can be far off and its motions with it; the adjustment from
    // there stays in a wrong valley (docs/benchmarks.md, "Choices in the code"). The start whose result explains
    // the observations better
    // (truncated squared error) wins. With the lens held (refineLens = false) only the first start is used.
    std::vector<SequenceStart> starts(1);
    starts[0].camera = initial.camera;
    starts[0].pairs = initial.pairs;
    const double thr = params.threshold > 0 ? params.threshold : 3.0;
    SequenceStart eq;
    if (params.refineLens && equidistantStart(P1, P2, initial, params.fovPriorSigma != 0 ? params.fovPrior : initial.camera.fov, thr, eq))
        starts.push_back(eq);
    std::vector<Mat> masks(numPairs);
    for (int k = 0; k < numPairs; ++k) {
        masks[k] = Mat::zeros(P1[k].rows, 1, CV_8U);
        for (const SequenceStart& st : starts)
            addLooseMatches(P1[k], P2[k], st.pairs[k], st.camera, params.threshold, masks[k]);
    }
    Mat fid, tid, pix;
    buildTracks(P1, P2, frames, masks, fid, tid, pix, params.trackTolerance);

    BundleAdjustmentResult best;
    Mat bestF, bestT, bestP;
    double bestCost = DBL_MAX;
    std::string firstError;
    for (const SequenceStart& st : starts) {
        std::vector<Matx33d> R;
        std::vector<Vec3d> t;
        const std::vector<uchar> posed = startPoses(st, frames, F, fid, tid, pix, R, t);
        // Observations of frames without a pose cannot enter.
        std::vector<int> keep;
        for (int k = 0; k < fid.rows; ++k)
            if (posed[fid.at<int>(k)])
                keep.push_back(k);
        const int n = static_cast<int>(keep.size());
        Mat f2(n, 1, CV_32S), t2(n, 1, CV_32S), p2(n, 2, CV_64F);
        for (int i = 0; i < n; ++i) {
            f2.at<int>(i) = fid.at<int>(keep[i]);
            t2.at<int>(i) = tid.at<int>(keep[i]);
            p2.at<double>(i, 0) = pix.at<double>(keep[i], 0);
            p2.at<double>(i, 1) = pix.at<double>(keep[i], 1);
        }
        try {
            if (n == 0)
                CV_Error(Error::StsError, "no track of the sequence is seen in two posed frames");
            BundleAdjustmentResult r = bundleAdjustOmni(f2, t2, p2, st.camera, R, t, params);
            // Truncated squared error over all tracked observations (those left out count as outliers).
            double cost = thr * thr * (fid.rows - n);
            for (int i = 0; i < n; ++i) {
                const double e = r.errors.at<double>(i);
                cost += e >= 0 && e < thr ? e * e : thr * thr;
            }
            if (cost < bestCost) {
                bestCost = cost;
                best = r;
                bestF = f2;
                bestT = t2;
                bestP = p2;
            }
        } catch (const cv::Exception& e) {
            if (firstError.empty())
                firstError = e.what();
        }
    }
    if (bestCost == DBL_MAX)
        CV_Error(Error::StsError, firstError);
    if (frameIdsOut.needed())
        bestF.copyTo(frameIdsOut);
    if (trackIdsOut.needed())
        bestT.copyTo(trackIdsOut);
    if (pixelsOut.needed())
        bestP.copyTo(pixelsOut);
    return best;
}

} // namespace omni
} // namespace cv
