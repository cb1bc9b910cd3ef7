// Bundle adjustment of a calibrated sequence (bundleAdjustSequence, opencv2/omni/bundle_adjustment.hpp): the tracks
// of its pairs' matches, two starts (the sequence's lens, and the prior's equidistant lens), the better adjustment.
#include "opencv2/omni/bundle_adjustment.hpp"
#include "opencv2/omni/essential.hpp"

#include "adjustment_params.hpp"
#include "loose_matches.hpp"

#include "../sequence_input.hpp"
#include "../triangulation.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <map>

namespace cv {
namespace omni {

namespace {

/** A start of the sequence's adjustment: a lens and the pairwise motions with it. */
struct SequenceStart {
    OmniCamera camera;
    std::vector<SequencePair> pairs;
};

/** The matches of pair k the adjustment may use with a start: those within a loose epipolar threshold of the
pair's E through the start's lens (detail::looseEpipolarAngle). */
void addLooseMatches(const Mat& p1, const Mat& p2, const SequencePair& p, const OmniCamera& cam, double threshold,
                     Mat& mask)
{
    if (!p.valid)
        return;
    Mat r1, r2, v1, v2, err;
    cam.pixelsToRays(p1, r1, v1);
    cam.pixelsToRays(p2, r2, v2);
    omniEpipolarError(r1, r2, Mat(p.E), err);
    const double ang = detail::looseEpipolarAngle(cam, threshold);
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

/** The pairs' frames (pairFrames), checked against the initial calibration's pairs and poses; F: its number of
frames. */
std::vector<Vec2i> checkedPairFrames(const SequenceCalibration& initial, InputArray pairFrames, int numPairs, int& F)
{
    if (static_cast<int>(initial.pairs.size()) != numPairs)
        CV_Error(Error::StsUnmatchedSizes, format("initial has %d pairs but %d pairs of point arrays are given",
                                                  static_cast<int>(initial.pairs.size()), numPairs));
    const std::vector<Vec2i> frames = detail::pairFrameIndices(pairFrames, numPairs);
    F = static_cast<int>(initial.R_cw.size());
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
    return frames;
}

/** Two starts: the sequence's estimate, and the prior's equidistant lens with the motions re-estimated with it.
Forward and U-shaped paths leave the pairwise lens unobservable (their epipolar lines are radial, and every radial
model keeps them), so their median lens can be far off and its motions with it; the adjustment from there stays in a
wrong valley (docs/benchmarks.md, "Choices in the code"). The start whose result explains the observations better (truncated squared error) wins. With
the lens held (refineLens = false) only the first start is used. */
std::vector<SequenceStart> adjustmentStarts(const std::vector<Mat>& P1, const std::vector<Mat>& P2,
                                            const SequenceCalibration& initial, const BundleOptions& params,
                                            double thr)
{
    std::vector<SequenceStart> starts(1);
    starts[0].camera = initial.camera;
    starts[0].pairs = initial.pairs;
    SequenceStart eq;
    if (params.refineLens && equidistantStart(P1, P2, initial, params.fovPriorSigma != 0 ? params.fovPrior : initial.camera.fov, thr, eq))
        starts.push_back(eq);
    return starts;
}

/** The pairs' frames and the tracks of the sequence: the observations (frame, track, pixel) of its matches. */
struct SequenceTracks {
    std::vector<Vec2i> frames; // per pair
    int F = 0;                 // frames
    Mat fid, tid, pix;
};

/** The tracks of every pair's matches that some start keeps (addLooseMatches). */
void buildSequenceTracks(const std::vector<Mat>& P1, const std::vector<Mat>& P2,
                         const std::vector<SequenceStart>& starts, const BundleOptions& params,
                         SequenceTracks& tr)
{
    const int numPairs = static_cast<int>(P1.size());
    std::vector<Mat> masks(numPairs);
    for (int k = 0; k < numPairs; ++k) {
        masks[k] = Mat::zeros(P1[k].rows, 1, CV_8U);
        for (const SequenceStart& st : starts)
            addLooseMatches(P1[k], P2[k], st.pairs[k], st.camera, params.threshold, masks[k]);
    }
    buildTracks(P1, P2, tr.frames, masks, tr.fid, tr.tid, tr.pix, params.trackTolerance);
}

/** The adjustment from one start: its poses, the observations of its posed frames, its result and cost. */
struct StartAdjustment {
    std::vector<Matx33d> R;
    std::vector<Vec3d> t;
    Mat fid, tid, pix;
    BundleAdjustmentResult result;
    double cost = 0;
};

/** The poses of start st (startPoses) and the observations of its posed frames: observations of frames without a
pose cannot enter. */
StartAdjustment posedObservations(const SequenceStart& st, const SequenceTracks& tr)
{
    StartAdjustment a;
    const std::vector<uchar> posed = startPoses(st, tr.frames, tr.F, tr.fid, tr.tid, tr.pix, a.R, a.t);
    std::vector<int> keep;
    for (int k = 0; k < tr.fid.rows; ++k)
        if (posed[tr.fid.at<int>(k)])
            keep.push_back(k);
    const int n = static_cast<int>(keep.size());
    a.fid = Mat(n, 1, CV_32S);
    a.tid = Mat(n, 1, CV_32S);
    a.pix = Mat(n, 2, CV_64F);
    for (int i = 0; i < n; ++i) {
        a.fid.at<int>(i) = tr.fid.at<int>(keep[i]);
        a.tid.at<int>(i) = tr.tid.at<int>(keep[i]);
        a.pix.at<double>(i, 0) = tr.pix.at<double>(keep[i], 0);
        a.pix.at<double>(i, 1) = tr.pix.at<double>(keep[i], 1);
    }
    return a;
}

/** bundleAdjustOmni from start st over a's observations, and its cost: the truncated squared error over all tracked
observations (those left out count as outliers). Throws where it cannot adjust. */
void adjustFromStart(const SequenceStart& st, const SequenceTracks& tr, const BundleOptions& params,
                     double thr, StartAdjustment& a)
{
    const int n = a.fid.rows;
    if (n == 0)
        CV_Error(Error::StsError, "no track of the sequence is seen in two posed frames");
    a.result = bundleAdjustOmni(a.fid, a.tid, a.pix, st.camera, a.R, a.t, params);
    double cost = thr * thr * (tr.fid.rows - n);
    for (int i = 0; i < n; ++i) {
        const double e = a.result.errors.at<double>(i);
        cost += e >= 0 && e < thr ? e * e : thr * thr;
    }
    a.cost = cost;
}

} // namespace

BundleAdjustmentResult bundleAdjustSequence(InputArrayOfArrays points1, InputArrayOfArrays points2,
                                            const SequenceCalibration& initial, InputArray pairFrames,
                                            const BundleOptions& params, OutputArray frameIdsOut,
                                            OutputArray trackIdsOut, OutputArray pixelsOut)
{
    detail::checkAdjustmentParams(params);
    std::vector<Mat> P1, P2;
    detail::toPointListPairs(points1, points2, P1, P2);
    SequenceTracks tr;
    tr.frames = checkedPairFrames(initial, pairFrames, static_cast<int>(P1.size()), tr.F);
    const double thr = params.threshold > 0 ? params.threshold : 3.0;
    const std::vector<SequenceStart> starts = adjustmentStarts(P1, P2, initial, params, thr);
    buildSequenceTracks(P1, P2, starts, params, tr);

    BundleAdjustmentResult best;
    Mat bestF, bestT, bestP;
    double bestCost = DBL_MAX;
    std::string firstError;
    for (const SequenceStart& st : starts) {
        StartAdjustment a = posedObservations(st, tr);
        try {
            adjustFromStart(st, tr, params, thr, a);
            if (a.cost < bestCost) {
                bestCost = a.cost;
                best = a.result;
                bestF = a.fid;
                bestT = a.tid;
                bestP = a.pix;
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