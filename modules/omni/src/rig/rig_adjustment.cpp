// The bundle adjustment of a rig held rigid (rig_adjustment.hpp).
#include "rig_adjustment.hpp"

#include "../adjustment/adjustment_covariance.hpp"
#include "../adjustment/lens_block.hpp"
#include "../adjustment/reprojection_error.hpp"
#include "../adjustment/residual_noise.hpp"
#include "../adjustment/robust_triangulation.hpp"
#include "../adjustment/solver_options.hpp"
#include "../ceres_logging.hpp"
#include "../lens/lens_models.hpp"
#include "../lens_covariance.hpp"

#include <opencv2/calib3d.hpp>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cfloat>
#include <limits>
#include <memory>
#include <numeric>

namespace cv {
namespace omni {
namespace detail {

namespace {

//! The last pass's noise-adapted threshold is at least this fraction of BundleOptions::threshold.
const double kMinFinalThresholdFraction = 0.1;

/** The state of the adjustment: lens blocks (one per camera, or one shared), the cameras' poses in the rig (angle-axis
and centre in the rig), the rig's poses (angle-axis and centre in the world), homogeneous points. */
struct RigState {
    bool shared = false;
    std::vector<OmniCamera> base;            // per camera: the view field and the model
    std::vector<double> fovPrior;            // per camera: the prior's view angle, degrees
    std::vector<uchar> paper;                // per lens block
    std::vector<lens::ModelId> model;        // per lens block
    std::vector<std::array<double, 2>> ab;   // per lens block: the paper's (a, b)
    std::vector<std::vector<double>> params; // per lens block: another model's parameters
    std::vector<std::array<double, 2>> centre; // per camera: the paper's view-field centre
    std::vector<Vec3d> rotC, CC, rotF, CF;
    std::vector<uchar> cameraPosed, frameFixed;
    std::vector<Vec4d> X;
    std::vector<uchar> hasX;
    int scaleCamera = -1;
    int lensOf(int c) const { return shared ? 0 : c; }
};

OmniCamera cameraOf(const RigState& s, int c)
{
    const int l = s.lensOf(c);
    return cameraOfLens(s.base[c], s.paper[l], s.ab[l].data(), s.centre[c].data(), s.params[l]);
}

double observationError(const RigState& s, const RigObservations& obs, int k)
{
    const int t = obs.track[k], c = obs.camera[k], f = obs.frame[k], l = s.lensOf(c);
    if (!s.hasX[t])
        return -1;
    double res[2];
    if (s.paper[l]) {
        const RigReprojectionError e(obs.pix[k], s.base[c].affine.inv(), s.base[c].scale);
        if (!e(s.rotF[f].val, s.CF[f].val, s.rotC[c].val, s.CC[c].val, s.X[t].val, s.ab[l].data(), s.centre[c].data(),
               res))
            return -1;
    } else {
        lens::LensFrame<double> fr;
        fr.width = s.base[c].width;
        fr.height = s.base[c].height;
        const bool ok = lens::visitModel(s.model[l], [&](auto m) {
            const RigModelReprojectionError<decltype(m)> e(obs.pix[k], fr);
            return e(s.rotF[f].val, s.CF[f].val, s.rotC[c].val, s.CC[c].val, s.X[t].val, s.params[l].data(), res);
        });
        if (!ok)
            return -1;
    }
    const double e = std::hypot(res[0], res[1]);
    return std::isfinite(e) ? e : -1;
}

/** World-to-camera pose of camera c at frame f: R = R_c R_f, t = -R_c (R_f C_f + C_c). */
void viewPose(const RigState& s, int c, int f, Matx33d& R, Vec3d& t)
{
    Matx33d Rc, Rf;
    Rodrigues(s.rotC[c], Rc);
    Rodrigues(s.rotF[f], Rf);
    R = Rc * Rf;
    t = -(Rc * (Rf * s.CF[f] + s.CC[c]));
}

void triangulateAll(RigState& s, const RigObservations& obs, const std::vector<std::vector<int>>& trackObs,
                    double threshold, double minAngle, std::vector<uchar>& use)
{
    std::vector<OmniCamera> cams;
    for (size_t c = 0; c < s.base.size(); ++c)
        cams.push_back(cameraOf(s, static_cast<int>(c)));
    for (int tr = 0; tr < obs.numTracks; ++tr) {
        auto rayOf = [&](int k, Vec3d& m) { return cams[obs.camera[k]].pixelToRay(obs.pix[k], m); };
        auto poseOf = [&](int k, Matx33d& R, Vec3d& t) { viewPose(s, obs.camera[k], obs.frame[k], R, t); };
        auto errorOf = [&](int k, const Vec4d& X) {
            s.X[tr] = X;
            s.hasX[tr] = 1;
            return observationError(s, obs, k);
        };
        Vec4d X;
        std::vector<int> kept;
        s.hasX[tr] = triangulateTrack(trackObs[tr], rayOf, poseOf, errorOf, threshold, minAngle, X, kept);
        for (int k : trackObs[tr])
            use[k] = 0;
        if (s.hasX[tr]) {
            s.X[tr] = X;
            for (int k : kept)
                use[k] = 1;
        }
    }
}

/** Degrees: the largest standard deviation of the rotation R(w) over its axes, the covariance cov of the angle-axis w
carried to the rotation's own small angles log(R(w)' R(w + dw)) (numerically). */
double rotationStdDev(const Vec3d& w, const Eigen::Matrix3d& cov)
{
    Matx33d R0;
    Rodrigues(w, R0);
    Eigen::Matrix3d J;
    const double h = 1e-4; // above the small-angle cut of Rodrigues (a sine of 1e-5)
    for (int i = 0; i < 3; ++i) {
        Vec3d wp = w;
        wp[i] += h;
        Matx33d Rp;
        Rodrigues(wp, Rp);
        Vec3d d;
        Rodrigues(Matx33d(R0.t() * Rp), d);
        for (int r = 0; r < 3; ++r)
            J(r, i) = d[r] / h;
    }
    const Eigen::Matrix3d S = J * cov * J.transpose();
    const double m = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(S).eigenvalues().maxCoeff();
    return std::sqrt(std::max(m, 0.0)) * 180.0 / CV_PI;
}

/** Degrees: the largest standard deviation of the direction of C, whose covariance is cov. */
double directionStdDev(const Vec3d& C, const Eigen::Matrix3d& cov)
{
    const double n = norm(C);
    if (!(n > 0))
        return std::numeric_limits<double>::infinity();
    const Eigen::Vector3d u(C[0] / n, C[1] / n, C[2] / n);
    const Eigen::Matrix3d Q = Eigen::Matrix3d::Identity() - u * u.transpose();
    const Eigen::Matrix3d S = Q * cov * Q / (n * n);
    const double m = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(S).eigenvalues().maxCoeff();
    return std::sqrt(std::max(m, 0.0)) * 180.0 / CV_PI;
}

/** The mirror of the rig: every centre and every point's W negated leaves every reprojection error as it is (the
direction R (X - C W) does not change), so an adjustment can reach it from a start whose translations are poor. The
points of the true rig are in front (W > 0): where most are not, the state is mirrored back. */
void keepPointsInFront(RigState& s)
{
    int sign = 0;
    for (size_t t = 0; t < s.X.size(); ++t)
        if (s.hasX[t] && std::abs(s.X[t][3]) > 1e-9)
            sign += s.X[t][3] > 0 ? 1 : -1;
    if (sign >= 0)
        return;
    for (Vec3d& C : s.CC)
        C = -C;
    for (Vec3d& C : s.CF)
        C = -C;
    for (Vec4d& X : s.X)
        X[3] = -X[3];
}

struct RigPass {
    int iterations = 0;
    double cost = 0;
};

/** The parameters of one camera or lens block at their solution: the uncertainties asked for. */
struct RigUncertainty {
    std::vector<double> fovStd, rayStd, rotStd, dirStd;
    std::vector<Mat> lensCov;
};

/** The problem an uncertainty is read from: the solution's state, its lens blocks, and every block that can be free
(free). */
struct UncertaintyProblem {
    ceres::Problem& problem;
    RigState& s;
    std::vector<LensBlock>& lbs;
    const BundleOptions& params;
    int dof;
    std::vector<double*> free;

    /** The blocks lead, then every other block of free that the problem holds free. */
    std::vector<double*> others(const std::vector<double*>& lead) const
    {
        std::vector<double*> b = lead;
        for (double* p : free)
            if (std::find(lead.begin(), lead.end(), p) == lead.end() && problem.HasParameterBlock(p) &&
                !problem.IsParameterBlockConstant(p))
                b.push_back(p);
        return b;
    }
};

/** Every block of the state that can be free: the centres, the cameras' and the frames' poses, the lenses, the
points. */
std::vector<double*> freeBlocks(RigState& s, std::vector<LensBlock>& lbs)
{
    std::vector<double*> free;
    for (size_t c = 0; c < s.base.size(); ++c)
        free.push_back(s.centre[c].data());
    for (size_t c = 0; c < s.rotC.size(); ++c) {
        free.push_back(s.rotC[c].val);
        free.push_back(s.CC[c].val);
    }
    for (size_t f = 0; f < s.rotF.size(); ++f) {
        free.push_back(s.rotF[f].val);
        free.push_back(s.CF[f].val);
    }
    for (LensBlock& lb : lbs)
        free.push_back(lb.data());
    for (size_t t = 0; t < s.X.size(); ++t)
        if (s.hasX[t])
            free.push_back(s.X[t].val);
    return free;
}

/** The priors' gradients (ambient, for the lens blocks of another model than the paper's), then the priors out of the
problem. */
std::vector<Eigen::VectorXd> removePriors(ceres::Problem& problem, const RigState& s, std::vector<LensBlock>& lbs)
{
    const int L = static_cast<int>(lbs.size());
    std::vector<Eigen::VectorXd> priorGrad(L);
    for (int l = 0; l < L; ++l) {
        if (!lbs[l].prior)
            continue;
        if (!s.paper[l]) {
            const ceres::CostFunction* f = problem.GetCostFunctionForResidualBlock(lbs[l].prior);
            const int n = static_cast<int>(s.params[l].size());
            double r = 0;
            std::vector<double> g(n);
            double* jac[1] = {g.data()};
            const double* par[1] = {s.params[l].data()};
            if (f->Evaluate(par, &r, jac))
                priorGrad[l] = Eigen::Map<Eigen::VectorXd>(g.data(), n);
        }
        problem.RemoveResidualBlock(lbs[l].prior);
    }
    return priorGrad;
}

/** Sherman-Morrison: the covariance cov with the information g g' of a prior that bears on the lens alone added. */
void addPriorInformation(Mat& cov, const Eigen::VectorXd& g)
{
    Eigen::MatrixXd S(cov.rows, cov.cols);
    for (int r = 0; r < cov.rows; ++r)
        for (int c = 0; c < cov.cols; ++c)
            S(r, c) = cov.at<double>(r, c);
    const Eigen::VectorXd Sg = S * g;
    S -= Sg * Sg.transpose() / (1.0 + g.dot(Sg));
    for (int r = 0; r < cov.rows; ++r)
        for (int c = 0; c < cov.cols; ++c)
            cov.at<double>(r, c) = S(r, c);
}

/** Lens block l's covariance and standard deviations (view angle, ray angle); they stay infinite and cov empty where
the marginal cannot be had. */
void lensUncertainty(const UncertaintyProblem& up, int l, const Eigen::VectorXd& priorGrad, double& fovStd,
                     double& rayStd, Mat& cov)
{
    RigState& s = up.s;
    const BundleOptions& params = up.params;
    const OmniCamera& v = s.base[l];
    if (s.paper[l]) {
        std::vector<double*> rest = up.others({s.ab[l].data()});
        rest.erase(rest.begin());
        const double R = v.radius / v.scale;
        Matx22d c2;
        if (lensCovarianceOf(up.problem, nullptr, s.ab[l].data(), rest, up.lbs[l].manifold.get(), up.dof, params, R,
                             c2)) {
            if (params.fovPriorSigma > 0)
                c2 = withFovPriorInformation(c2, s.ab[l][0], s.ab[l][1], R, params.fovPriorSigma);
            lensStdDevs(s.ab[l][0], s.ab[l][1], R, c2, fovStd, rayStd);
            cov = Mat(c2).clone();
        }
    } else {
        std::vector<double*> rest = up.others({s.params[l].data()});
        rest.erase(rest.begin());
        if (modelParamCovariance(up.problem, nullptr, s.params[l], rest, up.lbs[l].manifold.get(), up.dof, cov)) {
            if (priorGrad.size() > 0)
                addPriorInformation(cov, priorGrad);
            modelStdDevs(cameraOf(s, l), cov, fovStd, rayStd);
        }
    }
}

/** Every camera's lens uncertainties (of its lens block); 0 where the lenses are held. */
void lensUncertainties(const UncertaintyProblem& up, const std::vector<uchar>& lensUsed,
                       const std::vector<Eigen::VectorXd>& priorGrad, RigUncertainty& u)
{
    const int C = static_cast<int>(up.s.base.size()), L = static_cast<int>(up.lbs.size());
    const double inf = std::numeric_limits<double>::infinity();
    for (int l = 0; l < L && up.params.refineLens; ++l) {
        if (!lensUsed[l] || up.problem.IsParameterBlockConstant(up.lbs[l].data()))
            continue;
        double fovStd = inf, rayStd = inf;
        Mat cov;
        lensUncertainty(up, l, priorGrad[l], fovStd, rayStd, cov);
        for (int c = 0; c < C; ++c)
            if (up.s.lensOf(c) == l) {
                u.fovStd[c] = fovStd;
                u.rayStd[c] = rayStd;
                u.lensCov[c] = cov;
            }
    }
    if (!up.params.refineLens)
        for (int c = 0; c < C; ++c)
            u.fovStd[c] = u.rayStd[c] = 0;
}

/** Every camera's rotation and centre-direction uncertainties in the rig (camera 0, the rig's frame: 0). */
void extrinsicUncertainties(const UncertaintyProblem& up, RigUncertainty& u)
{
    RigState& s = up.s;
    ceres::Problem& problem = up.problem;
    const int C = static_cast<int>(s.base.size()), dof = up.dof;
    u.rotStd[0] = u.dirStd[0] = 0;
    for (int c = 1; c < C; ++c) {
        if (!s.cameraPosed[c] || !problem.HasParameterBlock(s.rotC[c].val))
            continue;
        const int kc = problem.ParameterBlockTangentSize(s.CC[c].val);
        double cost = 0;
        Eigen::MatrixXd X;
        if (!normalInverseColumns(problem, up.others({s.rotC[c].val, s.CC[c].val}), 3 + kc, dof, cost, X))
            continue;
        const Eigen::MatrixXd S = X.topRows(3 + kc) * (2.0 * cost / dof);
        u.rotStd[c] = rotationStdDev(s.rotC[c], S.topLeftCorner(3, 3));
        Eigen::Matrix3d SC;
        if (kc == 3) {
            SC = S.bottomRightCorner(3, 3);
        } else {
            Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor> P(3, kc);
            problem.GetManifold(s.CC[c].val)->PlusJacobian(s.CC[c].val, P.data());
            SC = P * S.bottomRightCorner(kc, kc) * P.transpose();
        }
        u.dirStd[c] = directionStdDev(s.CC[c], SC);
    }
}

/** The uncertainties at the solution of problem (see RigCameraCalibration): the priors' residuals are taken out of J
(their information is added to each lens's marginal, Sherman-Morrison, as bundleAdjustOmni does), the noise from the
reprojection residuals' cost over dof. */
void rigUncertainty(ceres::Problem& problem, RigState& s, std::vector<LensBlock>& lbs,
                    const std::vector<uchar>& lensUsed, const BundleOptions& params, int dof, RigUncertainty& u)
{
    const int C = static_cast<int>(s.base.size());
    const double inf = std::numeric_limits<double>::infinity();
    u.fovStd.assign(C, inf);
    u.rayStd.assign(C, inf);
    u.rotStd.assign(C, inf);
    u.dirStd.assign(C, inf);
    u.lensCov.assign(C, Mat());
    const std::vector<Eigen::VectorXd> priorGrad = removePriors(problem, s, lbs);
    const UncertaintyProblem up{problem, s, lbs, params, dof, freeBlocks(s, lbs)};
    lensUncertainties(up, lensUsed, priorGrad, u);
    extrinsicUncertainties(up, u);
}

/** The reprojection residuals of the observations of use whose points are reconstructed (the paper's lens or
another model's per lens block), robust through loss; lensUsed: the lens blocks they reach. Returns their number. */
int addReprojectionResiduals(ceres::Problem& problem, RigState& s, const RigObservations& obs,
                             const std::vector<uchar>& use, ceres::LossFunction* loss, std::vector<uchar>& lensUsed)
{
    const int K = static_cast<int>(obs.camera.size());
    int added = 0;
    for (int k = 0; k < K; ++k) {
        if (!use[k] || !s.hasX[obs.track[k]])
            continue;
        const int c = obs.camera[k], f = obs.frame[k], l = s.lensOf(c);
        double* X = s.X[obs.track[k]].val;
        lensUsed[l] = 1;
        if (s.paper[l]) {
            auto* cost = new ceres::AutoDiffCostFunction<RigReprojectionError, 2, 3, 3, 3, 3, 4, 2, 2>(
                new RigReprojectionError(obs.pix[k], s.base[c].affine.inv(), s.base[c].scale));
            problem.AddResidualBlock(cost, loss, std::vector<double*>{s.rotF[f].val, s.CF[f].val, s.rotC[c].val,
                                                                      s.CC[c].val, X, s.ab[l].data(),
                                                                      s.centre[c].data()});
        } else {
            lens::LensFrame<double> fr;
            fr.width = s.base[c].width;
            fr.height = s.base[c].height;
            problem.AddResidualBlock(
                rigModelReprojectionCost(s.model[l], static_cast<int>(s.params[l].size()), obs.pix[k], fr), loss,
                std::vector<double*>{s.rotF[f].val, s.CF[f].val, s.rotC[c].val, s.CC[c].val, X, s.params[l].data()});
        }
        ++added;
    }
    return added;
}

/** The gauge of the rig: camera 0 is the rig's frame (held), the scale camera's centre on the unit sphere, the
frames at the roots of their components held, the homogeneous points on the unit sphere. */
void holdGauge(ceres::Problem& problem, RigState& s, ceres::Manifold* sphere3, ceres::Manifold* sphere4)
{
    if (problem.HasParameterBlock(s.rotC[0].val)) {
        problem.SetParameterBlockConstant(s.rotC[0].val);
        problem.SetParameterBlockConstant(s.CC[0].val);
    }
    if (s.scaleCamera > 0 && problem.HasParameterBlock(s.CC[s.scaleCamera].val))
        problem.SetManifold(s.CC[s.scaleCamera].val, sphere3);
    for (size_t f = 0; f < s.rotF.size(); ++f)
        if (s.frameFixed[f] && problem.HasParameterBlock(s.rotF[f].val)) {
            problem.SetParameterBlockConstant(s.rotF[f].val);
            problem.SetParameterBlockConstant(s.CF[f].val);
        }
    for (size_t t = 0; t < s.X.size(); ++t)
        if (s.hasX[t] && problem.HasParameterBlock(s.X[t].val))
            problem.SetManifold(s.X[t].val, sphere4);
}

/** The lens blocks of the state, each used one constrained as the parameters ask (constrainLens, with its camera's
view-angle prior); every camera's centre of the paper's lens held unless refineCenter. */
std::vector<LensBlock> constrainLenses(ceres::Problem& problem, RigState& s, const BundleOptions& params,
                                       const std::vector<uchar>& lensUsed)
{
    const int C = static_cast<int>(s.base.size()), L = static_cast<int>(s.paper.size());
    std::vector<LensBlock> lbs(L);
    for (int l = 0; l < L; ++l) {
        lbs[l].paper = s.paper[l];
        lbs[l].model = s.model[l];
        lbs[l].ab = s.ab[l].data();
        lbs[l].centre = s.centre[l].data();
        lbs[l].params = &s.params[l];
        if (!lensUsed[l])
            continue;
        BundleOptions p = params;
        p.fovPrior = s.fovPrior[l];
        constrainLens(problem, lbs[l], s.base[l], p);
    }
    for (int c = 0; c < C; ++c) // every camera's centre of the paper's lens (constrainLens holds its block's own)
        if (s.paper[s.lensOf(c)] && !params.refineCenter && problem.HasParameterBlock(s.centre[c].data()))
            problem.SetParameterBlockConstant(s.centre[c].data());
    return lbs;
}

/** The number of the problem's free parameters (tangent sizes of its blocks not held). */
int freeParameterCount(const ceres::Problem& problem)
{
    int freeParams = 0;
    std::vector<double*> blocks;
    problem.GetParameterBlocks(&blocks);
    for (double* b : blocks)
        if (!problem.IsParameterBlockConstant(b))
            freeParams += problem.ParameterBlockTangentSize(b);
    return freeParams;
}

/** One pass of Levenberg-Marquardt over the observations of use; with uncertainty, the uncertainties at its
solution. */
RigPass solveRigPass(RigState& s, const RigObservations& obs, const std::vector<uchar>& use,
                     const BundleOptions& params, int lossType, RigUncertainty* uncertainty = nullptr)
{
    std::unique_ptr<ceres::LossFunction> loss(adjustmentLoss(lossType, params));
    ceres::SphereManifold<3> sphere3;
    ceres::SphereManifold<4> sphere4;
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    std::vector<uchar> lensUsed(s.paper.size(), 0);
    const int added = addReprojectionResiduals(problem, s, obs, use, loss.get(), lensUsed);
    RigPass out;
    if (added == 0)
        return out;
    holdGauge(problem, s, &sphere3, &sphere4);
    std::vector<LensBlock> lbs = constrainLenses(problem, s, params, lensUsed);

    ceres::Solver::Options so = adjustmentSolverOptions(params, static_cast<int>(s.rotC.size() * s.rotF.size()));
    ceres::Solver::Summary summary;
    quietUninitialisedGlog();
    ceres::Solve(so, &problem, &summary);
    out.iterations = static_cast<int>(summary.iterations.size());
    out.cost = 2.0 * summary.final_cost;
    if (uncertainty)
        rigUncertainty(problem, s, lbs, lensUsed, params, 2 * added - freeParameterCount(problem), *uncertainty);
    return out;
}

/** The state at the start of the adjustment: the lenses of cameras (one block per camera, or camera 0's shared), the
poses of start, no point reconstructed yet. */
RigState startState(const std::vector<OmniCamera>& cameras, const RigPoses& start, const std::vector<double>& fovPriors,
                    bool shared, int numTracks)
{
    const int C = static_cast<int>(cameras.size()), F = static_cast<int>(start.R_rw.size());
    RigState s;
    s.shared = shared;
    s.base = cameras;
    s.fovPrior = fovPriors;
    const int L = shared ? 1 : C;
    for (int l = 0; l < L; ++l) {
        const OmniCamera& c = cameras[l];
        const bool paper = c.model == "division" || c.model == "equidistant";
        lens::ModelId id = lens::ModelId::Division;
        if (!paper)
            lens::modelIdOf(c.model, id);
        s.paper.push_back(paper);
        s.model.push_back(id);
        s.ab.push_back({c.a, c.b});
        s.params.push_back(paper ? std::vector<double>() : c.params);
    }
    for (int c = 0; c < C; ++c) {
        s.centre.push_back({cameras[c].center.x, cameras[c].center.y});
        Vec3d w;
        Rodrigues(start.R_cr[c], w);
        s.rotC.push_back(w);
        s.CC.push_back(-(start.R_cr[c].t() * start.t_cr[c]));
    }
    s.cameraPosed = start.cameraPosed;
    s.scaleCamera = C > 1 && s.cameraPosed[1] ? 1 : -1;
    for (int c = 1; c < C && s.scaleCamera < 0; ++c)
        if (s.cameraPosed[c])
            s.scaleCamera = c;
    for (int f = 0; f < F; ++f) {
        Vec3d w;
        Rodrigues(start.R_rw[f], w);
        s.rotF.push_back(w);
        s.CF.push_back(-(start.R_rw[f].t() * start.t_rw[f]));
        s.frameFixed.push_back(start.frameRoot[f] == f);
    }
    s.X.assign(numTracks, Vec4d(0, 0, 0, 0));
    s.hasX.assign(numTracks, 0);
    return s;
}

/** The adjustment under way: the state, the observations of every track, and those the passes use. */
struct RigRun {
    RigState& s;
    const RigObservations& obs;
    const BundleOptions& params;
    std::vector<std::vector<int>> trackObs;
    std::vector<uchar> use;
    double minAngle;
};

/** Every track triangulated again within threshold; a track with fewer than minTrackLength observations left is
dropped. */
void triangulateTracks(RigRun& run, double threshold)
{
    triangulateAll(run.s, run.obs, run.trackObs, threshold, run.minAngle, run.use);
    dropShortTracks(run.trackObs, run.params.minTrackLength, run.s.hasX, run.use);
}

/** The threshold of the pass at factor times the caller's; the last (factor 1): within 3 sigma of the noise the
observations in use show, when tighter, and at least kMinFinalThresholdFraction of the caller's. */
double passThreshold(const RigRun& run, double factor)
{
    const BundleOptions& params = run.params;
    double thrPass = factor * params.threshold;
    if (factor == 1.0) {
        std::vector<double> e;
        std::vector<int> perTrack(run.obs.numTracks, 0);
        for (size_t k = 0; k < run.use.size(); ++k)
            if (run.use[k]) {
                const double ek = observationError(run.s, run.obs, static_cast<int>(k));
                if (ek >= 0) {
                    e.push_back(ek);
                    ++perTrack[run.obs.track[k]];
                }
            }
        const double sigma = residualNoiseSigma(e, perTrack);
        if (sigma >= 0)
            thrPass = std::min(thrPass, std::max(3.0 * sigma, kMinFinalThresholdFraction * params.threshold));
    }
    return thrPass;
}

/** The passes after the first triangulation: one with the lenses held, then (without a threshold) one free pass, or
(with one) as bundleAdjustOmni: every track triangulated again, the observations within this pass's threshold, least
squares in the last. The uncertainties at the last pass's solution into unc; returns the iterations. */
int adjustInPasses(RigRun& run, RigUncertainty& unc)
{
    RigState& s = run.s;
    const BundleOptions& params = run.params;
    int iterations = 0;
    BundleOptions held = params;
    held.refineLens = false;
    held.refineCenter = false;
    keepPointsInFront(s);
    iterations += solveRigPass(s, run.obs, run.use, held, params.loss).iterations;
    keepPointsInFront(s);
    if (params.threshold <= 0) {
        iterations += solveRigPass(s, run.obs, run.use, params, params.loss, &unc).iterations;
    } else {
        for (double factor : {2.0, 1.0}) {
            triangulateTracks(run, passThreshold(run, factor));
            keepPointsInFront(s);
            const bool last = factor == 1.0;
            iterations +=
                solveRigPass(s, run.obs, run.use, params, last ? BA_LOSS_SQUARED : params.loss, last ? &unc : nullptr)
                    .iterations;
        }
    }
    return iterations;
}

/** The adjustment's result from the state at its solution: the cameras, the poses (start's frame roots), the
uncertainties, every observation's error and whether it is within thr. */
RigAdjustment resultOf(const RigState& s, const RigObservations& obs, const RigPoses& start, const RigUncertainty& unc,
                       double thr)
{
    const int C = static_cast<int>(s.base.size()), F = static_cast<int>(start.R_rw.size());
    const int K = static_cast<int>(obs.camera.size());
    RigAdjustment out;
    for (int c = 0; c < C; ++c) {
        out.cameras.push_back(cameraOf(s, c));
        out.cameras.back().validate();
    }
    out.poses = start;
    for (int c = 0; c < C; ++c) {
        Rodrigues(s.rotC[c], out.poses.R_cr[c]);
        out.poses.t_cr[c] = -(out.poses.R_cr[c] * s.CC[c]);
    }
    for (int f = 0; f < F; ++f) {
        Rodrigues(s.rotF[f], out.poses.R_rw[f]);
        out.poses.t_rw[f] = -(out.poses.R_rw[f] * s.CF[f]);
    }
    out.fovStdDev = unc.fovStd;
    out.rayAngleStdDev = unc.rayStd;
    out.rotationStdDev = unc.rotStd;
    out.translationDirectionStdDev = unc.dirStd;
    out.lensParamCovariance = unc.lensCov;
    out.errors.resize(K);
    out.inliers.assign(K, 0);
    for (int k = 0; k < K; ++k) {
        out.errors[k] = observationError(s, obs, k);
        out.inliers[k] = out.errors[k] >= 0 && out.errors[k] <= thr;
    }
    return out;
}

} // namespace

RigAdjustment adjustRig(const RigObservations& obs, const std::vector<OmniCamera>& cameras, const RigPoses& start,
                        const std::vector<double>& fovPriors, const BundleOptions& params, bool shared)
{
    const int K = static_cast<int>(obs.camera.size());
    RigState s = startState(cameras, start, fovPriors, shared, obs.numTracks);
    RigRun run{s, obs, params, std::vector<std::vector<int>>(obs.numTracks), std::vector<uchar>(K, 0),
               params.minTriangulationAngle * CV_PI / 180.0};
    for (int k = 0; k < K; ++k)
        run.trackObs[obs.track[k]].push_back(k);

    const double thr = params.threshold > 0 ? params.threshold : DBL_MAX;
    const double thrFirst = params.threshold > 0 ? 8.0 * params.threshold : DBL_MAX;
    triangulateTracks(run, thrFirst);
    if (std::find(run.use.begin(), run.use.end(), 1) == run.use.end())
        CV_Error(Error::StsError, format("rig bundle adjustment: no track has %d or more observations that triangulate "
                                         "within %g px with enough parallax (%d observations of %d tracks)",
                                         params.minTrackLength, thrFirst, K, obs.numTracks));
    RigUncertainty unc;
    const int iterations = adjustInPasses(run, unc);
    RigAdjustment out = resultOf(s, obs, start, unc, thr);
    out.iterations = iterations;
    return out;
}

} // namespace detail
} // namespace omni
} // namespace cv
