// Bundle adjustment of many views of one omnidirectional camera (see opencv2/omni/bundle_adjustment.hpp): robust
// triangulation and Ceres on the reprojection error through the division model or any lens model, in a
// coarse-to-fine schedule of passes. The pieces shared with the rig's adjustment are in adjustment/.
#include "opencv2/omni/bundle_adjustment.hpp"
#include "opencv2/omni/essential.hpp"
#include "opencv2/omni/lens.hpp"

#include "adjustment/adjustment_covariance.hpp"
#include "adjustment/adjustment_params.hpp"
#include "adjustment/analytic_reprojection.hpp"
#include "adjustment/lens_block.hpp"
#include "adjustment/reprojection_error.hpp"
#include "adjustment/residual_noise.hpp"
#include "adjustment/robust_triangulation.hpp"
#include "adjustment/solver_options.hpp"
#include "ceres_logging.hpp"
#include "lens_model_choice.hpp"
#include "division_model.hpp"
#include "fov_prior_conflict.hpp"
#include "lens/lens_models.hpp"
#include "lens_covariance.hpp"

#include <opencv2/calib3d.hpp>

#include <ceres/ceres.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>

namespace cv {
namespace omni {

using detail::FixedFovManifold;
using detail::ReprojectionError;
using detail::heldModelParams;

namespace {

//! The last pass's noise-adapted threshold is at least this fraction of BundleOptions::threshold.
const double kMinFinalThresholdFraction = 0.1;
//! The prior's test deals the frames into at most this many groups for its jackknife (fovJackknifeStdDev).
const int kJackknifeGroups = 8;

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
        if (!f(s.rot[obs.frame[k]].val, s.C[obs.frame[k]].val, s.X[t].val, s.lens, s.centre, res))
            return -1;
    } else {
        lens::LensFrame<double> fr;
        fr.width = s.frameWidth;
        fr.height = s.frameHeight;
        const bool ok = lens::visitModel(s.model, [&](auto m) {
            const detail::ModelReprojectionError<decltype(m)> f(obs.pix[k], fr);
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
    return detail::cameraOfLens(cam0, s.paper, s.lens, s.centre, s.params);
}

/** Triangulates every listed track from its observations with the current state (detail::triangulateTrack); marks
the track reconstructed on success and keeps its usable observations in use. */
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
        auto rayOf = [&](int k, Vec3d& m) { return cam.pixelToRay(obs.pix[k], m); };
        auto poseOf = [&](int k, Matx33d& Rk, Vec3d& tk) {
            Rk = R[obs.frame[k]];
            tk = t[obs.frame[k]];
        };
        auto errorOf = [&](int k, const Vec4d& X) {
            s.X[tr] = X;
            s.hasX[tr] = 1;
            return observationError(s, obs, k, Ainv, cam.scale);
        };
        Vec4d X;
        std::vector<int> kept;
        s.hasX[tr] = detail::triangulateTrack(trackObs[tr], rayOf, poseOf, errorOf, threshold, minAngle, X, kept);
        for (int k : trackObs[tr])
            use[k] = 0;
        if (s.hasX[tr]) {
            s.X[tr] = X;
            for (int k : kept)
                use[k] = 1;
        }
    }
}

struct PassResult {
    int iterations = 0;
    bool solved = false; //!< Ceres' solution is usable (false: e.g. the start could not be evaluated)
    double cost = 0; //!< the final cost, sum of the (robust) squared residuals with the prior's term (no 1/2)
    int dof = 0;     //!< residuals minus parameters (3 a point, 6 a pose, the lens, less the gauge's 7)
};

/** The covariance of the adjusted lens (covarianceOfPass). */
struct LensCovariance {
    bool known = false;  //!< lensCovariance (the paper's lens) or paramCovariance (another model) holds it
    Matx22d lensCovariance; //!< of (a, b)
    Mat paramCovariance;    //!< a model other than the paper's: of all its parameters
};

/** The problem of one pass: the reprojection errors of the observations in use (lossType's loss), the gauge (refFrame
held, scaleFrame's centre on the unit sphere), the points on the unit sphere, the lens block (detail::constrainLens).
The loss and the manifolds are shared by many blocks: owned here, not by the problem. Built in place (the problem
points at its members). */
struct PassProblem {
    std::unique_ptr<ceres::LossFunction> loss;
    ceres::SphereManifold<3> sphere3;
    ceres::SphereManifold<4> sphere4;
    std::unique_ptr<ceres::Problem> problem;
    detail::LensBlock lb;
    int added = 0; //!< the observations in the problem
    int dof = 0;   //!< PassResult::dof

    PassProblem(State& s, const Observations& obs, const std::vector<uchar>& use, const OmniCamera& cam0,
                const Matx22d& Ainv, const BundleOptions& params, int lossType, int refFrame, int scaleFrame)
        : loss(detail::adjustmentLoss(lossType, params))
    {
        ceres::Problem::Options po;
        po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
        po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
        problem.reset(new ceres::Problem(po));
        const int K = static_cast<int>(obs.frame.size());
        std::vector<uchar> trackUsed(s.X.size(), 0), frameUsed(s.rot.size(), 0);
        for (int k = 0; k < K; ++k) {
            if (!use[k] || !s.hasX[obs.track[k]])
                continue;
            const int f = obs.frame[k];
            trackUsed[obs.track[k]] = 1;
            frameUsed[f] = 1;
            double* X = s.X[obs.track[k]].val;
            if (s.paper && params.refineCenter) {
                problem->AddResidualBlock(new ceres::AutoDiffCostFunction<ReprojectionError, 2, 3, 3, 4, 2, 2>(
                                              new ReprojectionError(obs.pix[k], Ainv, cam0.scale)),
                                          loss.get(), s.rot[f].val, s.C[f].val, X, s.lens, s.centre);
            } else if (s.paper) {
                problem->AddResidualBlock(new detail::AnalyticHeldCentreReprojection(obs.pix[k], Ainv, cam0.scale,
                                                                                   Point2d(s.centre[0], s.centre[1])),
                                          loss.get(), s.rot[f].val, s.C[f].val, X, s.lens);
            } else {
                lens::LensFrame<double> fr;
                fr.width = s.frameWidth;
                fr.height = s.frameHeight;
                problem->AddResidualBlock(
                    detail::modelReprojectionCost(s.model, static_cast<int>(s.params.size()), obs.pix[k], fr),
                    loss.get(), std::vector<double*>{s.rot[f].val, s.C[f].val, X, s.params.data()});
            }
            ++added;
        }
        if (added == 0)
            return;
        if (problem->HasParameterBlock(s.rot[refFrame].val)) {
            problem->SetParameterBlockConstant(s.rot[refFrame].val);
            problem->SetParameterBlockConstant(s.C[refFrame].val);
        }
        if (scaleFrame >= 0 && problem->HasParameterBlock(s.C[scaleFrame].val))
            problem->SetManifold(s.C[scaleFrame].val, &sphere3);
        for (size_t t = 0; t < s.X.size(); ++t)
            if (s.hasX[t] && problem->HasParameterBlock(s.X[t].val))
                problem->SetManifold(s.X[t].val, &sphere4);
        lb.paper = s.paper;
        lb.model = s.model;
        lb.ab = s.lens;
        lb.centre = s.centre;
        lb.params = &s.params;
        detail::constrainLens(*problem, lb, cam0, params);
        dof = 2 * added - 3 * static_cast<int>(std::count(trackUsed.begin(), trackUsed.end(), 1)) -
              6 * static_cast<int>(std::count(frameUsed.begin(), frameUsed.end(), 1)) + 7 - lb.freeParams -
              (params.refineCenter && s.paper ? 2 : 0);
    }
};

/** The relative decrease of the cost at which a pass that only prepares the next (the held pass, the robust pass
before the re-selection) stops: Ceres' default. The passes whose result is returned or compared run to
adjustmentSolverOptions' tolerance. */
const double kPreparingPassTolerance = 1e-4;

/** One pass of Levenberg-Marquardt on the observations in use, from s (PassProblem); functionTolerance: the relative
decrease of the cost at which it stops (0: adjustmentSolverOptions'). */
PassResult solvePass(State& s, const Observations& obs, const std::vector<uchar>& use, const OmniCamera& cam0,
                     const Matx22d& Ainv, const BundleOptions& params, int lossType, int refFrame,
                     int scaleFrame, double functionTolerance = 0)
{
    PassProblem pp(s, obs, use, cam0, Ainv, params, lossType, refFrame, scaleFrame);
    PassResult out;
    if (pp.added == 0)
        return out;
    ceres::Solver::Options so = detail::adjustmentSolverOptions(params, static_cast<int>(s.rot.size()));
    if (functionTolerance > 0)
        so.function_tolerance = functionTolerance;
    ceres::Solver::Summary summary;
    detail::quietUninitialisedGlog();
    ceres::Solve(so, pp.problem.get(), &summary);
    out.iterations = static_cast<int>(summary.iterations.size());
    out.solved = summary.IsSolutionUsable();
    out.cost = 2.0 * summary.final_cost;
    out.dof = pp.dof;
    return out;
}

/** The covariance of the lens of s, the result of a pass of these observations, params and loss: the Gauss-Newton
covariance of the lens block alone (detail::lensCovarianceOf, detail::modelParamCovariance), the poses, the points
and a free centre marginalised. Computed once, for the adjustment's result. */
LensCovariance covarianceOfPass(State& s, const Observations& obs, const std::vector<uchar>& use,
                                const OmniCamera& cam0, const Matx22d& Ainv, const BundleOptions& params,
                                int lossType, int refFrame, int scaleFrame)
{
    LensCovariance out;
    if (!params.refineLens)
        return out;
    PassProblem pp(s, obs, use, cam0, Ainv, params, lossType, refFrame, scaleFrame);
    if (pp.added == 0)
        return out;
    std::vector<double*> blocks;
    if (s.paper)
        blocks.push_back(s.centre);
    for (size_t f = 0; f < s.rot.size(); ++f) {
        blocks.push_back(s.rot[f].val);
        blocks.push_back(s.C[f].val);
    }
    for (size_t t = 0; t < s.X.size(); ++t)
        if (s.hasX[t])
            blocks.push_back(s.X[t].val);
    if (s.paper)
        out.known = detail::lensCovarianceOf(*pp.problem, pp.lb.prior, s.lens, blocks, pp.lb.manifold.get(), pp.dof,
                                             params, cam0.radius / cam0.scale, out.lensCovariance);
    else
        out.known = detail::modelParamCovariance(*pp.problem, pp.lb.prior, s.params, blocks, pp.lb.manifold.get(),
                                                 pp.dof, out.paramCovariance);
    return out;
}

/** The data's cost with the view angle held at params.fovPrior, the rest re-solved from s (the fit with the soft
prior), less freeCost (the data's minimum): the profile of the cost along the view angle at the prior's value. The
division lens holds it exactly (its one-parameter line); another model by a prior a thousand times tighter, whose
own term is taken out of the cost. -1 when the pass fails or leaves the lens invalid. */
double fovProfileDrop(const State& s, const Observations& obs, const std::vector<uchar>& use, const OmniCamera& camera,
                      const Matx22d& Ainv, const BundleOptions& params, int loss, int refFrame,
                      int scaleFrame, double freeCost, int& iterations)
{
    State held = s;
    BundleOptions pin = params;
    pin.fovPriorCheck = 0;
    double priorTerm = 0;
    try {
        if (held.paper) {
            const double R = camera.radius / camera.scale, thetaM = 0.5 * params.fovPrior * CV_PI / 180.0;
            held.lens[0] = lens::DivisionLens::aOfViewAngle(held.lens[1], R, thetaM); // onto the exact view angle's line
            if (!(held.lens[0] > 0) || !detail::validLens(held.lens[0], held.lens[1], R))
                return -1;
            pin.fovPriorSigma = -1;
            const PassResult r = solvePass(held, obs, use, camera, Ainv, pin, loss, refFrame, scaleFrame);
            iterations += r.iterations;
            return r.solved ? r.cost - freeCost : -1;
        }
        pin.fovPriorSigma = 1e-3 * params.fovPriorSigma;
        const PassResult r = solvePass(held, obs, use, camera, Ainv, pin, loss, refFrame, scaleFrame);
        iterations += r.iterations;
        if (!r.solved)
            return -1;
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
The gauge of a group that holds refFrame is the first other frame with observations, its scale left free. `groups`
receives the number of groups that fitted (the estimate's degrees of freedom are one fewer). -1 with fewer than 4
frames or when fewer than 3 groups fit. */
double fovJackknifeStdDev(const State& free, const Observations& obs, const std::vector<uchar>& use,
                          const OmniCamera& camera, const Matx22d& Ainv, const BundleOptions& noPrior, int loss,
                          int refFrame, int scaleFrame, int& iterations, int& groups)
{
    groups = 0;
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
            if (!r.solved || r.dof <= 0)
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
    groups = n;
    double mean = 0, ss = 0;
    for (double f : fovs)
        mean += f / n;
    for (double f : fovs)
        ss += (f - mean) * (f - mean);
    return std::sqrt((n - 1.0) / n * ss);
}

} // namespace

namespace {

/** What the steps of one adjustment share: the camera and parameters, the observations with their tracks, the gauge
(refFrame, the first frame with observations, whose camera is the world; scaleFrame, the first later frame away
from it, whose distance fixes the scale; -1: none), the state and the observations in use. */
struct Adjustment {
    Adjustment(const OmniCamera& camera_, const BundleOptions& params_) : camera(camera_), params(params_) {}

    const OmniCamera& camera;
    const BundleOptions& params;
    bool paper = true; // the camera's lens is the paper's (division, equidistant)
    Observations obs;
    int K = 0, F = 0, numTracks = 0; // observations, frames, tracks
    std::vector<std::vector<int>> trackObs; // the observations of each track
    std::vector<uchar> observed;            // the frame has observations
    int refFrame = 0, scaleFrame = -1;
    Matx22d Ainv;
    double minAngle = 0; // params.minTriangulationAngle, radians
    State s;
    std::vector<uchar> use; // the observations in use

    //! solvePass on the observations in use, in this adjustment's gauge
    PassResult pass(State& state, const BundleOptions& p, int lossType, double functionTolerance = 0) const
    {
        return solvePass(state, obs, use, camera, Ainv, p, lossType, refFrame, scaleFrame, functionTolerance);
    }
    double error(int k) const { return observationError(s, obs, k, Ainv, camera.scale); }
};

/** The observations (frameIds, trackIds, pixels) and the poses checked and gathered into a: their tracks, the frames
with observations and the reference frame. */
void gatherObservations(Adjustment& a, InputArray frameIds, InputArray trackIds, InputArray pixels,
                        const std::vector<Matx33d>& R_cw, const std::vector<Vec3d>& t_cw)
{
    Observations& obs = a.obs;
    obs.frame = detail::toIndexVector(frameIds, "frameIds");
    obs.track = detail::toIndexVector(trackIds, "trackIds");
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
    a.trackObs.assign(numTracks, std::vector<int>());
    a.observed.assign(F, 0);
    for (int k = 0; k < K; ++k) {
        a.trackObs[obs.track[k]].push_back(k);
        a.observed[obs.frame[k]] = 1;
    }
    a.refFrame = static_cast<int>(std::find(a.observed.begin(), a.observed.end(), 1) - a.observed.begin());
    if (std::count(a.observed.begin(), a.observed.end(), 1) < 2)
        CV_Error(Error::StsBadArg, "bundle adjustment needs observations in at least two frames");
    a.K = K;
    a.F = F;
    a.numTracks = numTracks;
}

/** The start of the adjustment: the camera's lens (with a field-of-view prior, moved onto the prior's view angle),
and the poses in the gauge, the world of the reference frame's camera (X' = R0 X + t0); also the scale frame. */
void startState(Adjustment& a, const std::vector<Matx33d>& R_cw, const std::vector<Vec3d>& t_cw)
{
    const OmniCamera& camera = a.camera;
    const BundleOptions& params = a.params;
    const int F = a.F;
    const Matx33d R0 = R_cw[a.refFrame];
    const Vec3d t0 = t_cw[a.refFrame];
    State& s = a.s;
    s.lens[0] = camera.a;
    s.lens[1] = camera.b;
    s.paper = a.paper;
    if (!a.paper) {
        lens::modelIdOf(camera.model, s.model);
        s.params = camera.params;
        s.frameWidth = camera.width;
        s.frameHeight = camera.height;
    }
    if (a.paper && params.refineLens && params.fovPriorSigma != 0) {
        // Start at the prior's field of view: on the one-parameter line of the given b
        // (lens::DivisionLens::aOfViewAngle; the exact field of view stays on it). The first pass holds the lens and selects the inliers and
        // triangulates with it: a start a few degrees off (the pairwise median on a turntable) would leave the
        // prior to pull the lens out of a valley of wrong points, which it does not do (docs/benchmarks.md,
        // "Choices in the code").
        const double R = camera.radius / camera.scale, thetaM = 0.5 * params.fovPrior * CV_PI / 180.0;
        s.lens[0] = lens::DivisionLens::aOfViewAngle(s.lens[1], R, thetaM);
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
        if (a.observed[f])
            maxC = std::max(maxC, norm(s.C[f]));
    }
    s.rot[a.refFrame] = Vec3d(0, 0, 0);
    s.C[a.refFrame] = Vec3d(0, 0, 0);
    a.scaleFrame = -1;
    for (int f = a.refFrame + 1; f < F && maxC > 0; ++f)
        if (a.observed[f] && norm(s.C[f]) > 1e-9 * maxC) {
            a.scaleFrame = f;
            break;
        }
    s.X.assign(a.numTracks, Vec4d(0, 0, 0, 0));
    s.hasX.assign(a.numTracks, 0);
}

/** The RMS error of the observations of sel that have one; count (optional) receives their number. */
double rmsError(const Adjustment& a, const std::vector<uchar>& sel, int* count)
{
    double sum = 0;
    int n = 0;
    for (int k = 0; k < a.K; ++k) {
        if (!sel[k])
            continue;
        const double e = a.error(k);
        if (e >= 0) {
            sum += e * e;
            ++n;
        }
    }
    if (count)
        *count = n;
    return n ? std::sqrt(sum / n) : 0.0;
}

/** Drops the tracks with too few usable observations. */
void pruneTracks(Adjustment& a)
{
    detail::dropShortTracks(a.trackObs, a.params.minTrackLength, a.s.hasX, a.use);
}

/** The first triangulation of every track, at the schedule's first threshold, and the tracks long enough to adjust.
A coarse-to-fine schedule of inlier thresholds: the initial poses of a chained sequence can be a degree or more off,
so the first triangulation and pass accept large errors (the robust loss bounds their weight), then the threshold
tightens to params.threshold. */
void firstTriangulation(Adjustment& a)
{
    const BundleOptions& params = a.params;
    std::vector<int> all(a.numTracks);
    std::iota(all.begin(), all.end(), 0);
    a.use.assign(a.K, 0);
    const double thrFirst = params.threshold > 0 ? 8.0 * params.threshold : DBL_MAX;
    triangulateTracks(a.s, a.obs, a.trackObs, all, a.camera, a.Ainv, thrFirst, a.minAngle, a.use);
    pruneTracks(a);
    // Nothing to adjust (e.g. pairwise matches that never link into tracks of minTrackLength views): an error,
    // not the initial estimate returned as if it were adjusted.
    if (std::find(a.use.begin(), a.use.end(), 1) == a.use.end())
        CV_Error(Error::StsError, format("bundle adjustment: no track has %d or more observations that triangulate "
                                         "within %g px with enough parallax (%d observations of %d tracks given: "
                                         "the matches of consecutive pairs must share points to form tracks)",
                                         params.minTrackLength, thrFirst, a.K, a.numTracks));
}

/** The threshold of the last pass: 3 sigma of the noise the second pass's residuals show, when that is tighter than
thrPass. Matches a few pixels off are outliers for sub-pixel features, and least squares lets them bias the short
steps of a turntable (docs/benchmarks.md, "Choices in the code"). sigma: the median residual length over 1.1774 (the
median of a 2D Gaussian error's length, the Rayleigh distribution), corrected for the fit (a track of L observations
has 2L residuals and 3 point parameters: the residuals shrink by sqrt((2L - 3) / 2L) on average). */
double lastPassThreshold(const Adjustment& a, double thrPass)
{
    std::vector<double> e;
    std::vector<int> perTrack(a.numTracks, 0);
    for (int k = 0; k < a.K; ++k)
        if (a.use[k]) {
            const double ek = a.error(k);
            if (ek >= 0) {
                e.push_back(ek);
                ++perTrack[a.obs.track[k]];
            }
        }
    const double sigma = detail::residualNoiseSigma(e, perTrack);
    if (sigma >= 0)
        thrPass = std::min(thrPass, std::max(3.0 * sigma, kMinFinalThresholdFraction * a.params.threshold));
    return thrPass;
}

/** Re-selection: every track is triangulated again with the improved lens and poses (points that the first pass left
in a wrong valley would otherwise stay there) and keeps its observations within thrPass. */
void reselect(Adjustment& a, double thrPass)
{
    std::vector<int> lost(a.numTracks);
    std::iota(lost.begin(), lost.end(), 0);
    for (int k = 0; k < a.K; ++k) {
        const double e = a.error(k);
        a.use[k] = e >= 0 && e <= thrPass;
    }
    std::vector<uchar> useLost(a.K, 0);
    triangulateTracks(a.s, a.obs, a.trackObs, lost, a.camera, a.Ainv, thrPass, a.minAngle, useLost);
    for (int t : lost)
        for (int k : a.trackObs[t])
            a.use[k] = useLost[k];
    pruneTracks(a);
}

/** The passes with the lens free, after the held one: without a threshold one pass with the robust loss on
everything; with one, a robust pass at twice the threshold and a least-squares pass at the threshold (or the noise's
3 sigma), each after a re-selection. Returns the last pass; lastLoss receives its loss, iterations its iterations. */
PassResult passSchedule(Adjustment& a, int& lastLoss, int& iterations)
{
    const BundleOptions& params = a.params;
    PassResult last;
    lastLoss = params.loss;
    if (params.threshold <= 0) {
        last = a.pass(a.s, params, params.loss);
        iterations += last.iterations;
        return last;
    }
    for (double factor : {2.0, 1.0}) {
        double thrPass = factor * params.threshold;
        if (factor == 1.0)
            thrPass = lastPassThreshold(a, thrPass);
        reselect(a, thrPass);
        // The last pass is least squares on the inliers: the maximum-likelihood estimate under Gaussian
        // noise (the robust loss down-weights good observations too).
        // The robust pass prepares the last one's re-selection: Ceres' default tolerance.
        lastLoss = factor == 1.0 ? BA_LOSS_SQUARED : params.loss;
        last = a.pass(a.s, params, lastLoss, factor == 1.0 ? 0.0 : kPreparingPassTolerance);
        iterations += last.iterations;
    }
    return last;
}

/** The test of the prior against the images (fov_prior_conflict.hpp): the last pass again without it, from its
result, on the same observations; when the conflict exceeds params.fovPriorCheck, the profile and the jackknife may
lower it, and the data's own estimate replaces the state if it still does. */
void testFovPrior(Adjustment& a, const PassResult& last, int lastLoss, BundleAdjustmentResult& out)
{
    const OmniCamera& camera = a.camera;
    const BundleOptions& params = a.params;
    const bool paper = a.paper;
    State free = a.s;
    BundleOptions noPrior = params;
    noPrior.fovPriorSigma = 0;
    const PassResult pf = a.pass(free, noPrior, lastLoss);
    out.iterations += pf.iterations;
    const double R = camera.radius / camera.scale;
    const OmniCamera freeCam = cameraOf(free, camera);
    const double fovFree = paper ? 360.0 / CV_PI * detail::divisionTheta(R, free.lens[0], free.lens[1]) : freeCam.fov;
    bool freeValid = paper ? detail::validLens(free.lens[0], free.lens[1], R) : true;
    if (!paper) {
        try {
            freeCam.validate();
        } catch (const cv::Exception&) {
            freeValid = false;
        }
    }
    if (!(pf.dof > 0 && std::isfinite(fovFree)))
        return;
    const double delta = fovFree - params.fovPrior, noise2 = pf.cost / pf.dof;
    out.fovPriorConflict = detail::fovPriorConflict(last.cost - pf.cost, delta, params.fovPriorSigma, noise2);
    if (out.fovPriorConflict > params.fovPriorCheck && freeValid) {
        // Before the prior is dropped: the profile of the data's cost at the prior's view angle itself (the
        // last pass again with the view angle held at fovPrior), which sees a valley that curves.
        const double drop = fovProfileDrop(a.s, a.obs, a.use, camera, a.Ainv, params, lastLoss, a.refFrame,
                                           a.scaleFrame, pf.cost, out.iterations);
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
        int groups = 0;
        const double sd = fovJackknifeStdDev(free, a.obs, a.use, camera, a.Ainv, noPrior, lastLoss, a.refFrame,
                                             a.scaleFrame, out.iterations, groups);
        if (sd >= 0) {
            out.fovJackknifeStdDev = sd;
            out.fovPriorConflict = std::min(out.fovPriorConflict, detail::fovPriorConflictJackknife(
                                                                      delta, sd, params.fovPriorSigma, groups));
        }
    }
    if (out.fovPriorConflict > params.fovPriorCheck && freeValid) {
        a.s = free;
        out.fovPriorDropped = true;
    }
}

/** The covariance once, of the result: the last pass's problem (without the prior when it was dropped), and the
standard deviations of the view angle and of the ray angle from it. */
void lensUncertainty(Adjustment& a, int lastLoss, BundleAdjustmentResult& out)
{
    const OmniCamera& camera = a.camera;
    BundleOptions finalParams = a.params;
    if (out.fovPriorDropped)
        finalParams.fovPriorSigma = 0;
    const LensCovariance cov =
        covarianceOfPass(a.s, a.obs, a.use, camera, a.Ainv, finalParams, lastLoss, a.refFrame, a.scaleFrame);
    out.fovStdDev = out.rayAngleStdDev = std::numeric_limits<double>::infinity();
    if (cov.known && !a.paper) {
        out.lensParamCovariance = cov.paramCovariance;
        detail::modelStdDevs(cameraOf(a.s, camera), out.lensParamCovariance, out.fovStdDev, out.rayAngleStdDev);
    } else if (cov.known) {
        out.lensCovariance = cov.lensCovariance;
        out.lensParamCovariance = Mat(cov.lensCovariance).clone();
        detail::lensStdDevs(a.s.lens[0], a.s.lens[1], camera.radius / camera.scale, out.lensCovariance, out.fovStdDev,
                            out.rayAngleStdDev);
    }
}

/** The adjusted camera, poses and points in the caller's world (X_cam = R' (R0 X + t0) + t' with t' = -R' C'), the
frames without observations as given; and every observation's error and inlier flag (within params.threshold). */
void writeResult(const Adjustment& a, const std::vector<Matx33d>& R_cw, const std::vector<Vec3d>& t_cw,
                 BundleAdjustmentResult& out)
{
    const State& s = a.s;
    const Matx33d R0 = R_cw[a.refFrame];
    const Vec3d t0 = t_cw[a.refFrame];
    out.camera = cameraOf(s, a.camera);
    out.camera.validate();
    out.R_cw.resize(a.F);
    out.t_cw.resize(a.F);
    for (int f = 0; f < a.F; ++f) {
        if (!a.observed[f]) {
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
    out.points = Mat::zeros(a.numTracks, 4, CV_64F);
    out.pointValid = Mat::zeros(a.numTracks, 1, CV_8U);
    for (int t = 0; t < a.numTracks; ++t) {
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
    const double thr = a.params.threshold > 0 ? a.params.threshold : DBL_MAX;
    out.errors.create(a.K, 1, CV_64F);
    out.inliers = Mat::zeros(a.K, 1, CV_8U);
    std::vector<uchar> fin(a.K, 0);
    for (int k = 0; k < a.K; ++k) {
        const double e = a.error(k);
        out.errors.at<double>(k) = e;
        fin[k] = e >= 0 && e <= thr;
        out.inliers.at<uchar>(k) = fin[k];
    }
    out.finalRms = rmsError(a, fin, &out.numInliers);
}

/** bundleAdjustOmni in the camera's own model. */
BundleAdjustmentResult adjustInModel(InputArray frameIds, InputArray trackIds, InputArray pixels,
                                     const OmniCamera& camera, const std::vector<Matx33d>& R_cw,
                                     const std::vector<Vec3d>& t_cw, const BundleOptions& params)
{
    camera.validate();
    Adjustment a(camera, params);
    a.paper = camera.model == "division" || camera.model == "equidistant";
    if (!a.paper && params.fovPriorSigma < 0)
        CV_Error(Error::StsBadArg, format("an exact view angle (fovPriorSigma < 0) is the division lens's one-parameter "
                                          "model; the %s lens takes a soft prior (fovPriorSigma > 0)",
                                          camera.model.c_str()));
    gatherObservations(a, frameIds, trackIds, pixels, R_cw, t_cw);
    startState(a, R_cw, t_cw);
    a.Ainv = camera.affine.inv();
    a.minAngle = params.minTriangulationAngle * CV_PI / 180.0;
    firstTriangulation(a);

    BundleAdjustmentResult out;
    out.initialRms = rmsError(a, a.use, nullptr);
    // Poses and points first, with the lens held: a start whose poses are a degree off would otherwise drag the
    // lens into a wrong valley (the scale of theta trades against the rotation angles). The pass only prepares the
    // re-selection, which triangulates every track again: it stops at Ceres' default tolerance (run to 1e-9 it
    // crawled through a hundred iterations for the last 0.3 % of the cost, most of the adjustment's time).
    BundleOptions held = params;
    held.refineLens = false;
    held.refineCenter = false;
    out.iterations += a.pass(a.s, held, params.loss, kPreparingPassTolerance).iterations;

    int lastLoss = params.loss; // the loss of the last pass with the lens free
    const PassResult last = passSchedule(a, lastLoss, out.iterations);
    if (params.refineLens && params.fovPriorSigma > 0 && params.fovPriorCheck > 0)
        testFovPrior(a, last, lastLoss, out);
    if (params.refineLens)
        lensUncertainty(a, lastLoss, out);
    writeResult(a, R_cw, t_cw, out);
    return out;
}

/** The squared errors of an adjustment over the observations of mask, truncated at the threshold, and their number
(the cost the candidates of "auto" are compared by). The candidates are compared over one mask, the observations every
one of them reconstructs: an observation one candidate leaves out would cost it the whole truncation (threshold^2, some
twenty times the noise's squared error), and a few tracks more or less (parallax, track length) outweigh the
parameters' penalty. */
double truncatedCost(const BundleAdjustmentResult& r, const std::vector<uchar>& mask, const BundleOptions& params,
                     int& K)
{
    const double thr2 = params.threshold > 0 ? params.threshold * params.threshold : DBL_MAX;
    double cost = 0;
    K = 0;
    for (int k = 0; k < r.errors.rows; ++k)
        if (mask[k]) {
            const double e = r.errors.at<double>(k);
            cost += std::min(e * e, thr2);
            ++K;
        }
    return cost;
}

/** The free lens parameters of an adjustment's camera. */
int freeLensParams(const OmniCamera& c, const BundleOptions& params)
{
    if (c.model == "division" || c.model == "equidistant")
        return 2 + (params.refineCenter ? 2 : 0);
    lens::ModelId id = lens::ModelId::Division;
    lens::modelIdOf(c.model, id);
    return static_cast<int>(c.params.size() - heldModelParams(id, c.params, params.refineCenter).size());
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
                                const std::vector<Vec3d>& t_cw, const BundleOptions& params)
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
                                        const std::vector<Vec3d>& t_cw, const BundleOptions& params)
{
    detail::checkAdjustmentParams(params);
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
    std::vector<double> bic, cost;
    for (const BundleAdjustmentResult& r : results) {
        int K;
        cost.push_back(truncatedCost(r, mask, params, K));
        bic.push_back(detail::bayesianInformationCriterion(cost.back(), 2.0 * K, freeLensParams(r.camera, params)));
    }
    return results[detail::chooseLensModel(bic, cost)];
}

} // namespace omni
} // namespace cv
