// Self-calibration of a rig (calibrateRig, opencv2/omni/rig.hpp): the checks, the initialisation, the tracks of the
// views, the adjustment in the division lens and then in each camera's model; the cameras no pair links to camera 0
// calibrated alone.
#include "opencv2/omni/rig.hpp"
#include "opencv2/omni/lens.hpp"
#include "opencv2/omni/sequence.hpp"

#include "rig_adjustment.hpp"
#include "rig_initialisation.hpp"

#include "../adjustment/adjustment_params.hpp"
#include "../adjustment/loose_matches.hpp"
#include "../lens/lens_models.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace cv {
namespace omni {

namespace {

//! Degrees: the soft field-of-view prior of the first adjustment of a rig seen at instants only (see calibrateLinked).
const double kStartFovSigma = 1.0;

using detail::RigInput;
using detail::RigPairEstimate;

/** The lens model camera c is adjusted in ("division" for empty and "equidistant"). */
std::string targetModel(const RigCalibrationParams& params, int c)
{
    std::string m = params.lensModels.empty() || params.lensModels[c].empty() ? params.adjustment.lensModel
                                                                              : params.lensModels[c];
    if (m.empty() || m == "equidistant")
        m = "division";
    return m;
}

/** The matches of pair k that the adjustment may use: those within a loose epipolar threshold of the pair's motion
through the initial lenses (looseEpipolarAngle of the first camera's); for a pair without parallax, of its
rotation. */
Mat looseMatches(const RigInput& in, int k, const RigPairEstimate& e, const std::vector<OmniCamera>& lenses,
                 double threshold)
{
    const RigPair& p = in.pairs[k];
    Mat mask = Mat::zeros(p.points1.rows, 1, CV_8U);
    if (!e.valid)
        return mask;
    const OmniCamera& c1 = lenses[p.camera1];
    const double ang = detail::looseEpipolarAngle(c1, threshold);
    const Matx33d Tx(0, -e.t[2], e.t[1], e.t[2], 0, -e.t[0], -e.t[1], e.t[0], 0);
    const Matx33d E = Tx * e.R;
    for (int n = 0; n < p.points1.rows; ++n) {
        Vec3d m1, m2;
        if (!in.usable[k].at<uchar>(n) ||
            !c1.pixelToRay(Point2d(p.points1.at<double>(n, 0), p.points1.at<double>(n, 1)), m1) ||
            !lenses[p.camera2].pixelToRay(Point2d(p.points2.at<double>(n, 0), p.points2.at<double>(n, 1)), m2))
            continue;
        bool ok;
        if (e.translation) {
            // the sine of the angle between m2 and the epipolar plane of m1
            const Vec3d nrm = E * m1;
            ok = norm(nrm) > 0 && std::abs(m2.dot(nrm)) / norm(nrm) < std::sin(ang);
        } else {
            ok = norm((e.R * m1).cross(m2)) < std::sin(ang) && (e.R * m1).dot(m2) > 0;
        }
        mask.at<uchar>(n) = ok;
    }
    return mask;
}

/** Per pair, the index of every match's observation on either side in obs (-1: none), by the pixel in its view. */
void matchObservations(const RigInput& in, const detail::RigObservations& obs, double tol,
                       std::vector<std::vector<Vec2i>>& at)
{
    std::map<int, std::vector<std::pair<Point2d, int>>> byView;
    for (size_t k = 0; k < obs.camera.size(); ++k)
        byView[in.view(obs.camera[k], obs.frame[k])].push_back({obs.pix[k], static_cast<int>(k)});
    using Entry = std::pair<Point2d, int>;
    for (auto& v : byView)
        std::sort(v.second.begin(), v.second.end(),
                  [](const Entry& a, const Entry& b) { return a.first.x < b.first.x; });
    auto find = [&](int view, const Point2d& u) {
        auto it = byView.find(view);
        if (it == byView.end())
            return -1;
        const auto& list = it->second;
        auto lo = std::lower_bound(list.begin(), list.end(), u.x - tol,
                                   [](const std::pair<Point2d, int>& a, double x) { return a.first.x < x; });
        for (; lo != list.end() && lo->first.x <= u.x + tol; ++lo)
            if (std::abs(lo->first.y - u.y) <= tol)
                return lo->second;
        return -1;
    };
    at.resize(in.pairs.size());
    for (size_t k = 0; k < in.pairs.size(); ++k) {
        const RigPair& p = in.pairs[k];
        at[k].assign(p.points1.rows, Vec2i(-1, -1));
        for (int n = 0; n < p.points1.rows; ++n) {
            const Point2d u1(p.points1.at<double>(n, 0), p.points1.at<double>(n, 1));
            const Point2d u2(p.points2.at<double>(n, 0), p.points2.at<double>(n, 1));
            at[k][n] = Vec2i(find(in.view(p.camera1, p.frame1), u1), find(in.view(p.camera2, p.frame2), u2));
        }
    }
}

/** The lenses converted into the models of stage (ds reached through eucm: see bundleAdjustOmni's lensModel). */
std::vector<OmniCamera> convertedLenses(const std::vector<OmniCamera>& from, const std::vector<std::string>& stage,
                                        const std::vector<std::string>& names, bool shared)
{
    std::vector<OmniCamera> out(from.size());
    for (size_t c = 0; c < from.size(); ++c) {
        const size_t src = shared ? 0 : c;
        if (from[src].model == stage[src]) {
            out[c] = from[src];
        } else {
            try {
                convertCamera(from[src], stage[src], out[c]);
            } catch (const cv::Exception&) {
                // No lens of the model is valid over the view field near this one: from the equidistant lens of the
                // view field's view angle instead.
                OmniCamera eq = OmniCamera::fromViewField(from[src].center, from[src].radius, from[src].fov,
                                                          from[src].scale);
                eq.affine = from[src].affine;
                eq.width = from[src].width;
                eq.height = from[src].height;
                try {
                    convertCamera(eq, stage[src], out[c]);
                } catch (const cv::Exception& e) {
                    CV_Error(Error::StsError, format("camera '%s': its lens cannot be converted into the %s model: %s",
                                                     names[c].c_str(), stage[src].c_str(), e.err.c_str()));
                }
            }
        }
        if (shared) { // the shared lens with this camera's view field
            OmniCamera v = from[c];
            v.model = out[c].model;
            v.params = out[c].params;
            v.a = out[c].a;
            v.b = out[c].b;
            out[c] = v;
        }
    }
    return out;
}

/** The squared reprojection errors truncated at the threshold (3 px where none), those not reconstructed counted at
it. */
double truncatedCost(const detail::RigAdjustment& a, double threshold)
{
    const double thr = threshold > 0 ? threshold : 3.0;
    double cost = 0;
    for (double e : a.errors)
        cost += e >= 0 && e < thr ? e * e : thr * thr;
    return cost;
}

/** The linked cameras' rig on its way through the calibration: the initial lenses and poses, the observations of
the tracks over their views. */
struct LinkedRig {
    const RigInput& in;
    const std::vector<uchar>& linked;
    const RigCalibrationParams& params;
    std::vector<OmniCamera> lenses;
    detail::RigPoses poses;
    detail::RigObservations obs;
};

/** Tracks over the views of the linked cameras at posed frames, from the pairs' loose matches (looseMatches). */
detail::RigObservations rigObservations(const LinkedRig& rig, const std::vector<RigPairEstimate>& est)
{
    const RigInput& in = rig.in;
    const int F = in.numFrames;
    std::vector<Mat> P1, P2, masks;
    Mat pairViews(0, 2, CV_32S);
    for (size_t k = 0; k < in.pairs.size(); ++k) {
        const RigPair& p = in.pairs[k];
        if (!rig.linked[p.camera1] || !rig.linked[p.camera2] || rig.poses.frameRoot[p.frame1] < 0 ||
            rig.poses.frameRoot[p.frame2] < 0)
            continue;
        P1.push_back(p.points1);
        P2.push_back(p.points2);
        masks.push_back(looseMatches(in, static_cast<int>(k), est[k], rig.lenses, rig.params.adjustment.threshold));
        pairViews.push_back(Mat(Matx<int, 1, 2>(in.view(p.camera1, p.frame1), in.view(p.camera2, p.frame2))));
    }
    Mat vid, tid, pix;
    const int numTracks = buildTracks(P1, P2, pairViews, masks, vid, tid, pix, rig.params.adjustment.trackTolerance);
    detail::RigObservations obs;
    obs.numTracks = numTracks;
    for (int k = 0; k < vid.rows; ++k) {
        obs.camera.push_back(vid.at<int>(k) / F);
        obs.frame.push_back(vid.at<int>(k) % F);
        obs.track.push_back(tid.at<int>(k));
        obs.pix.emplace_back(pix.at<double>(k, 0), pix.at<double>(k, 1));
    }
    if (numTracks == 0)
        CV_Error(Error::StsError, "calibrateRig: the matches of the linked cameras form no track");
    return obs;
}

/** Whether a linked camera has a pair of its own frames with translation: the rig moves. */
bool rigMoves(const LinkedRig& rig, const std::vector<RigPairEstimate>& est)
{
    const RigInput& in = rig.in;
    bool motion = false;
    for (size_t k = 0; k < in.pairs.size(); ++k)
        motion = motion || (est[k].valid && est[k].translation && in.pairs[k].camera1 == in.pairs[k].camera2 &&
                            rig.linked[in.pairs[k].camera1]);
    return motion;
}

/** The adjustments of the rig from its initial lenses and poses: in the division lens, then in each camera's model
(ds through eucm); adds their iterations to out. */
detail::RigAdjustment adjustLinked(const LinkedRig& rig, bool motion, RigCalibration& out)
{
    const RigInput& in = rig.in;
    const RigCalibrationParams& params = rig.params;
    const int C = static_cast<int>(in.cameras.size());
    // Instants only: over the short baselines between the cameras the lens's scale of theta trades against the
    // parallax, and without the motion of the rig the adjustment can settle in a valley where the cameras' offsets are
    // mirrored and many observations no longer fit (docs/benchmarks.md, "Choices in the code"). The first adjustment
    // therefore holds the view angle near each view
    // field's (a soft prior of kStartFovSigma), in every lens model, and the result is adjusted again with the
    // caller's prior (none by default) from there; the better of the two is kept.
    std::vector<double> priors; // every camera's view field's view angle
    for (const OmniCamera& c : in.cameras)
        priors.push_back(c.fov);
    BundleOptions rigAdjustment = params.adjustment; // with the rig's track rules
    rigAdjustment.minTrackLength = params.minTrackLength;
    rigAdjustment.minTriangulationAngle = params.minTriangulationAngle;
    BundleOptions first = rigAdjustment;
    const bool continuation = !motion && first.fovPriorSigma == 0 && first.refineLens;
    if (continuation)
        first.fovPriorSigma = kStartFovSigma;
    detail::RigAdjustment adj = detail::adjustRig(rig.obs, rig.lenses, rig.poses, priors, first, params.sharedLens);
    out.iterations += adj.iterations;
    // The other lens models, from the adjusted division lenses (ds through eucm).
    std::vector<std::string> target(C), stage(C);
    bool other = false, ds = false;
    for (int c = 0; c < C; ++c) {
        target[c] = targetModel(params, c);
        stage[c] = target[c] == "ds" ? "eucm" : target[c];
        other = other || (rig.linked[c] && target[c] != "division");
        ds = ds || (rig.linked[c] && target[c] == "ds");
    }
    if (other) {
        adj = detail::adjustRig(rig.obs, convertedLenses(adj.cameras, stage, in.names, params.sharedLens), adj.poses,
                                priors, first, params.sharedLens);
        out.iterations += adj.iterations;
    }
    if (ds) {
        adj = detail::adjustRig(rig.obs, convertedLenses(adj.cameras, target, in.names, params.sharedLens), adj.poses,
                                priors, first, params.sharedLens);
        out.iterations += adj.iterations;
    }
    if (continuation) {
        // Without the start's prior, kept where it explains the observations better (the squared errors truncated at
        // the threshold, those not reconstructed counted at it): from there too the adjustment can walk into the
        // valley.
        const detail::RigAdjustment free = detail::adjustRig(rig.obs, adj.cameras, adj.poses, priors, rigAdjustment,
                                                             params.sharedLens);
        out.iterations += free.iterations;
        if (truncatedCost(free, params.adjustment.threshold) <= truncatedCost(adj, params.adjustment.threshold))
            adj = free;
    }
    return adj;
}

/** The linked cameras of out from the adjustment: lens, pose in the rig, uncertainties, inliers and RMS (each
camera's and the rig's). */
void storeCameras(const LinkedRig& rig, const detail::RigAdjustment& adj, RigCalibration& out)
{
    const int C = static_cast<int>(rig.in.cameras.size());
    const detail::RigObservations& obs = rig.obs;
    double sum = 0;
    for (int c = 0; c < C; ++c) {
        if (!rig.linked[c])
            continue;
        RigCameraCalibration& rc = out.cameras[c];
        rc.camera = adj.cameras[c];
        rc.R_cr = adj.poses.R_cr[c];
        rc.t_cr = adj.poses.t_cr[c];
        rc.extrinsicKnown = true;
        rc.fovStdDev = adj.fovStdDev[c];
        rc.rayAngleStdDev = adj.rayAngleStdDev[c];
        rc.lensParamCovariance = adj.lensParamCovariance[c];
        rc.rotationStdDev = adj.rotationStdDev[c];
        rc.translationDirectionStdDev = adj.translationDirectionStdDev[c];
        double sc = 0;
        for (size_t k = 0; k < obs.camera.size(); ++k)
            if (obs.camera[k] == c && adj.inliers[k]) {
                ++rc.numInliers;
                sc += adj.errors[k] * adj.errors[k];
            }
        sum += sc;
        out.numInliers += rc.numInliers;
        rc.finalRms = rc.numInliers ? std::sqrt(sc / rc.numInliers) : 0;
    }
    out.finalRms = out.numInliers ? std::sqrt(sum / out.numInliers) : 0;
}

/** The frames of out from the adjustment; posed: those of the first frame's component (its root is the world). */
void storeFrames(const LinkedRig& rig, const detail::RigAdjustment& adj, RigCalibration& out)
{
    const int F = rig.in.numFrames;
    int world = -1; // the root of the first frame's component: the world
    for (int f = 0; f < F && world < 0; ++f)
        world = rig.poses.frameRoot[f];
    for (int f = 0; f < F; ++f) {
        out.R_rw[f] = adj.poses.R_rw[f];
        out.t_rw[f] = adj.poses.t_rw[f];
        out.framePosed[f] = rig.poses.frameRoot[f] >= 0 && rig.poses.frameRoot[f] == world;
    }
}

/** Every match of a linked pair whose two observations are of one reconstructed track: its error (the larger of the
two) and whether both are inliers. */
void storeMatchErrors(const LinkedRig& rig, const detail::RigAdjustment& adj, RigCalibration& out)
{
    const RigInput& in = rig.in;
    const detail::RigObservations& obs = rig.obs;
    std::vector<std::vector<Vec2i>> at;
    matchObservations(in, obs, rig.params.adjustment.trackTolerance, at);
    for (size_t k = 0; k < in.pairs.size(); ++k) {
        const RigPair& p = in.pairs[k];
        if (!rig.linked[p.camera1] || !rig.linked[p.camera2])
            continue;
        for (int n = 0; n < p.points1.rows; ++n) {
            const int o1 = at[k][n][0], o2 = at[k][n][1];
            if (o1 < 0 || o2 < 0 || obs.track[o1] != obs.track[o2] || adj.errors[o1] < 0 || adj.errors[o2] < 0)
                continue;
            out.errors[k].at<double>(n) = std::max(adj.errors[o1], adj.errors[o2]);
            out.inliers[k].at<uchar>(n) = adj.inliers[o1] && adj.inliers[o2];
        }
    }
}

/** The calibration of the linked cameras (linked) as one rig: out's cameras, frames, errors and inliers. */
void calibrateLinked(const RigInput& in, std::vector<RigPairEstimate>& est, const std::vector<uchar>& linked,
                     const RigCalibrationParams& params, RigCalibration& out)
{
    LinkedRig rig{in, linked, params, detail::initialLenses(in, est, params.sharedLens), {}, {}};
    detail::reestimateMotions(in, rig.lenses, est, params.robust);
    rig.poses = detail::initialRigPoses(in, est, linked, params.baseline);
    rig.obs = rigObservations(rig, est);
    const detail::RigAdjustment adj = adjustLinked(rig, rigMoves(rig, est), out);
    storeCameras(rig, adj, out);
    storeFrames(rig, adj, out);
    storeMatchErrors(rig, adj, out);
}

/** Camera c's pairs of its own frames over time with minPairMatches or more usable matches: their usable matches
(P1, P2), their indices in the input (which) and frames (pf). Throws where there is none. */
void ownPairs(const RigInput& in, int c, const RigCalibrationParams& params, std::vector<Mat>& P1,
              std::vector<Mat>& P2, std::vector<int>& which, Mat& pf)
{
    for (size_t k = 0; k < in.pairs.size(); ++k) {
        const RigPair& p = in.pairs[k];
        if (p.camera1 != c || p.camera2 != c)
            continue;
        Mat q1, q2;
        for (int n = 0; n < p.points1.rows; ++n)
            if (in.usable[k].at<uchar>(n)) {
                q1.push_back(p.points1.row(n));
                q2.push_back(p.points2.row(n));
            }
        if (q1.rows < params.minPairMatches)
            continue;
        P1.push_back(q1);
        P2.push_back(q2);
        which.push_back(static_cast<int>(k));
        pf.push_back(Mat(Matx<int, 1, 2>(p.frame1, p.frame2)));
    }
    if (P1.empty())
        CV_Error(Error::StsBadArg,
                 format("camera '%s' shares no pair of one instant with the cameras linked to camera '%s' and has no "
                        "pair of its own frames over time with %d or more usable matches: it cannot be calibrated",
                        in.names[c].c_str(), in.names[0].c_str(), params.minPairMatches));
}

/** The errors of the matches of the pairs which: the observations of their (frame, pixel) in the adjustment r
(frame ids fid, track ids tid, pixels pix), where both are of one track and reconstructed. */
void storeAloneMatchErrors(const RigInput& in, const std::vector<int>& which, const Mat& fid, const Mat& tid,
                           const Mat& pix, const BundleAdjustmentResult& r, RigCalibration& out)
{
    std::map<std::pair<int, std::pair<double, double>>, int> obsAt;
    for (int k = 0; k < fid.rows; ++k)
        obsAt[{fid.at<int>(k), {pix.at<double>(k, 0), pix.at<double>(k, 1)}}] = k;
    for (size_t i = 0; i < which.size(); ++i) {
        const RigPair& p = in.pairs[which[i]];
        for (int n = 0; n < p.points1.rows; ++n) {
            auto a = obsAt.find({p.frame1, {p.points1.at<double>(n, 0), p.points1.at<double>(n, 1)}});
            auto b = obsAt.find({p.frame2, {p.points2.at<double>(n, 0), p.points2.at<double>(n, 1)}});
            if (a == obsAt.end() || b == obsAt.end() || tid.at<int>(a->second) != tid.at<int>(b->second))
                continue;
            const double e1 = r.errors.at<double>(a->second), e2 = r.errors.at<double>(b->second);
            if (e1 < 0 || e2 < 0)
                continue;
            out.errors[which[i]].at<double>(n) = std::max(e1, e2);
            out.inliers[which[i]].at<uchar>(n) = r.inliers.at<uchar>(a->second) && r.inliers.at<uchar>(b->second);
        }
    }
}

/** Camera c calibrated from its own frames alone (calibrateSequence, bundleAdjustSequence); with rigFrame, it is the
rig's frame (camera 0 of a rig no other camera links to): the frames' poses are its own. */
void calibrateAlone(const RigInput& in, int c, bool rigFrame, const RigCalibrationParams& params, RigCalibration& out)
{
    std::vector<Mat> P1, P2;
    std::vector<int> which;
    Mat pf(0, 2, CV_32S);
    ownPairs(in, c, params, P1, P2, which, pf);
    const OmniCamera& v = in.cameras[c];
    OmniCamera prior = OmniCamera::fromViewField(v.center, v.radius, v.fov, v.scale);
    prior.affine = v.affine;
    prior.width = v.width;
    prior.height = v.height;
    SequenceParams sp;
    sp.robust = params.robust;
    sp.essential = params.essential;
    const SequenceCalibration seq = calibrateSequence(P1, P2, prior, SEQUENCE_MEDIAN_RANSAC, pf, sp);
    BundleOptions bp = params.adjustment;
    bp.fovPrior = v.fov;
    const std::string model = targetModel(params, c);
    bp.lensModel = model == "division" ? std::string() : model;
    Mat fid, tid, pix;
    const BundleAdjustmentResult r = bundleAdjustSequence(P1, P2, seq, pf, bp, fid, tid, pix);
    out.iterations += r.iterations;
    RigCameraCalibration& rc = out.cameras[c];
    rc.camera = r.camera;
    rc.extrinsicKnown = rigFrame;
    rc.fovStdDev = r.fovStdDev;
    rc.rayAngleStdDev = r.rayAngleStdDev;
    rc.lensParamCovariance = r.lensParamCovariance;
    const double inf = std::numeric_limits<double>::infinity();
    rc.rotationStdDev = rc.translationDirectionStdDev = rigFrame ? 0 : inf;
    rc.numInliers = r.numInliers;
    rc.finalRms = r.finalRms;
    if (rigFrame) {
        out.numInliers = r.numInliers;
        out.finalRms = r.finalRms;
        for (int f = 0; f < in.numFrames && f < static_cast<int>(r.R_cw.size()); ++f) {
            out.framePosed[f] = f < static_cast<int>(seq.posed.size()) && seq.posed[f];
            out.R_rw[f] = r.R_cw[f];
            out.t_rw[f] = r.t_cw[f];
        }
    }
    storeAloneMatchErrors(in, which, fid, tid, pix, r, out);
}

} // namespace

RigCalibration calibrateRig(const std::vector<RigCamera>& cameras, const std::vector<RigPair>& pairs,
                            const RigCalibrationParams& params)
{
    const RigInput in = detail::checkRigInput(cameras, pairs, params);
    BundleOptions checked = params.adjustment;
    checked.fovPrior = in.cameras[0].fov; // each camera's own prior (checked as a camera)
    detail::checkAdjustmentParams(checked);
    const int C = static_cast<int>(in.cameras.size()), F = in.numFrames;
    for (int c = 0; c < C; ++c) {
        const std::string m = targetModel(params, c);
        lens::ModelId id;
        if (m != "auto" && !lens::modelIdOf(m, id))
            CV_Error(Error::StsBadArg, format("camera '%s': lens model '%s' is not a lens model (division, kb, ds, eucm, "
                                              "mei, ocam, radial_poly, or auto)", in.names[c].c_str(), m.c_str()));
        if (params.adjustment.fovPriorSigma < 0 && m != "division")
            CV_Error(Error::StsBadArg, format("camera '%s': an exact view angle (fovPriorSigma < 0) is the division lens's "
                                              "one-parameter model; the %s lens takes a soft prior (fovPriorSigma > 0)",
                                              in.names[c].c_str(), m.c_str()));
        if (params.sharedLens && targetModel(params, c) != targetModel(params, 0))
            CV_Error(Error::StsBadArg, format("sharedLens: camera '%s' asks for the %s model but camera '%s' for %s",
                                              in.names[c].c_str(), m.c_str(), in.names[0].c_str(),
                                              targetModel(params, 0).c_str()));
        if (params.sharedLens && m != "division" &&
            (in.cameras[c].width != in.cameras[0].width || in.cameras[c].height != in.cameras[0].height))
            CV_Error(Error::StsBadArg, format("sharedLens in the %s model: camera '%s' has %d x %d images but camera "
                                              "'%s' %d x %d (the model's principal point is shared)", m.c_str(),
                                              in.names[c].c_str(), in.cameras[c].width, in.cameras[c].height,
                                              in.names[0].c_str(), in.cameras[0].width, in.cameras[0].height));
    }
    // Every camera needs a pair to be calibrated from.
    std::vector<int> usablePairs(C, 0);
    for (size_t k = 0; k < in.pairs.size(); ++k)
        if (countNonZero(in.usable[k]) >= params.minPairMatches) {
            ++usablePairs[in.pairs[k].camera1];
            if (in.pairs[k].camera2 != in.pairs[k].camera1)
                ++usablePairs[in.pairs[k].camera2];
        }
    for (int c = 0; c < C; ++c)
        if (usablePairs[c] == 0)
            CV_Error(Error::StsBadArg,
                     format("camera '%s' has no pair with %d or more usable matches: it overlaps no other camera at one "
                            "instant and has no pairs of its own frames over time", in.names[c].c_str(),
                            params.minPairMatches));

    RigCalibration out;
    out.cameras.resize(C);
    for (int c = 0; c < C; ++c) {
        out.cameras[c].name = in.names[c];
        out.cameras[c].camera = in.cameras[c];
    }
    out.R_rw.assign(F, Matx33d::eye());
    out.t_rw.assign(F, Vec3d(0, 0, 0));
    out.framePosed.assign(F, 0);
    for (const RigPair& p : in.pairs) {
        out.inliers.push_back(Mat::zeros(p.points1.rows, 1, CV_8U));
        out.errors.push_back(Mat(p.points1.rows, 1, CV_64F, Scalar(-1)));
    }

    std::vector<RigPairEstimate> est;
    std::vector<uchar> linked(C, 0);
    if (C > 1) {
        est = detail::estimateRigPairs(in, params);
        linked = detail::camerasLinkedToFirst(in, est);
    }
    const int numLinked = static_cast<int>(std::count(linked.begin(), linked.end(), 1));
    for (int c = 0; c < C; ++c)
        if (linked[c] && targetModel(params, c) == "auto" && numLinked >= 2)
            CV_Error(Error::StsBadArg, format("camera '%s': the lens model 'auto' is for a camera calibrated alone; "
                                              "name the model of a camera of the rig", in.names[c].c_str()));
    if (numLinked >= 2)
        calibrateLinked(in, est, linked, params, out);
    for (int c = 0; c < C; ++c)
        if (numLinked < 2 || !linked[c])
            calibrateAlone(in, c, c == 0, params, out);
    return out;
}

} // namespace omni
} // namespace cv
