// The lens, the motions and the trajectory from the correspondences of the pairs: the paper's sequence approach
// (calibrateSequence), the bundle adjustment of lens, poses and points (bundleAdjustSequence, >= 3 posed frames),
// and the lens's uncertainty.
#include "pipeline/pipeline.hpp"

#include "opencv2/omni/bundle_adjustment.hpp"
#include "opencv2/omni/io.hpp"
#include "opencv2/omni/lens.hpp"
#include "opencv2/omni/motion_selection.hpp"

#include <algorithm>
#include <cmath>

namespace cv {
namespace omni {
namespace pipeline {

namespace {

/** The bundle adjustment is kept only where its inlier observations are at least this fraction of the two
observations of every inlier match of the pairs. */
const double kMinBundleObservationFraction = 0.05;

const char* approachName(int a)
{
    switch (a) {
    case SEQUENCE_PER_PAIR: return "approach 1: a, b and E per pair";
    case SEQUENCE_MEDIAN: return "approach 2: median a, b, then E per pair";
    default: return "approach 3: 9-then-15-point RANSAC per pair, median a, b, then E per pair";
    }
}

/** The lens in words: "a A, b B" for the paper's models, "MODEL P1, P2, ..." (its parameters) for the others. */
std::string lensText(const OmniCamera& c)
{
    if (c.model == "division" || c.model == "equidistant")
        return "a " + fmt("%.5f", c.a) + ", b " + fmt("%.5f", c.b);
    std::string s = c.model;
    for (size_t k = 0; k < c.params.size(); ++k)
        s += (k ? ", " : " ") + fmt("%.6g", c.params[k]);
    return s;
}

Mat pairFrameMatrix(const Matches& m)
{
    Mat pairFrames(static_cast<int>(m.frames.size()), 2, CV_32S);
    for (size_t k = 0; k < m.frames.size(); ++k) {
        pairFrames.at<int>(static_cast<int>(k), 0) = m.frames[k][0];
        pairFrames.at<int>(static_cast<int>(k), 1) = m.frames[k][1];
    }
    return pairFrames;
}

/** Every pair's lens and motion reported; throws when none is valid. */
void reportPairs(const SequenceCalibration& seq, const std::vector<Frame>& frames, Reporter& reporter)
{
    int nValid = 0;
    for (size_t k = 0; k < seq.pairs.size(); ++k) {
        const SequencePair& p = seq.pairs[k];
        const std::string names = frames[p.i].name() + " - " + frames[p.j].name();
        if (!p.valid) {
            reporter.warn("pair " + names + ": no lens and motion found; the pair is not used");
            continue;
        }
        ++nValid;
        const double angle = std::acos(std::min(1.0, std::max(-1.0, (trace(p.R) - 1.0) / 2.0))) * 180 / CV_PI;
        reporter.item(static_cast<int>(k + 1), static_cast<int>(seq.pairs.size()),
                      names + ": a " + fmt("%.4f", p.a) + ", b " + fmt("%.4f", p.b) + ", rotation " +
                          fmt("%.2f", angle) + " deg, " + std::to_string(p.inliers) + " inliers");
        if (p.motion == OMNI_MOTION_ROTATION)
            reporter.warn("pair " + names + ": no parallax above the noise (a rotation, or too short a "
                          "baseline): its translation is not observable, and the trajectory keeps the centre over it");
        else if (p.motion == OMNI_MOTION_PLANAR)
            reporter.warn("pair " + names + ": the matches lie on one plane, which leaves the lens and the "
                          "motion of the pair ambiguous");
    }
    if (nValid == 0)
        fail("the calibration failed: no pair of images gave a lens and a motion");
}

/** The paper's sequence approach over the matched pairs (calibrateSequence). */
SequenceCalibration estimateSequence(const Matches& m, const Mat& pairFrames, const OmniCamera& camera0,
                                     const CalibrateImagesParams& params, const std::vector<Frame>& frames,
                                     Reporter& reporter)
{
    SequenceParams sp;
    sp.robust = params.robust;
    // fov as the prior of every pair's refinement too: with two images there is no bundle adjustment, and in a
    // sequence the pairs' median lens starts it.
    sp.essential.fovPriorSigma = params.fovSigma;
    reporter.stage(std::string("estimating the lens and the motions (") + approachName(params.approach) + ")");
    const auto t0 = std::chrono::steady_clock::now();
    SequenceCalibration seq;
    try {
        seq = calibrateSequence(m.points1, m.points2, camera0, params.approach, pairFrames, sp);
    } catch (const Exception& e) {
        fail("the calibration failed: no pair of images gave a lens and a motion (" + e.err +
             "). Are the images of one rigid scene, taken by one lens of the given --fov?");
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    reportPairs(seq, frames, reporter);
    reporter.stage("lens: a " + fmt("%.5f", seq.camera.a) + ", b " + fmt("%.5f", seq.camera.b) + ", view angle " +
                   fmt("%.2f", seq.camera.fov) + " deg at the radius (" + fmt("%.1f", secs) + " s)");
    reporter.stage("noise of the matches: " + fmt("%.3f", seq.noiseSigma) +
                   " px (median over the pairs), inlier threshold " + fmt("%.3f", seq.threshold) + " px" +
                   (params.robust.threshold == THRESHOLD_AUTO ? " (estimated)" : " (--threshold)"));
    return seq;
}

/** The lens's standard deviations; priorSigma > 0: the soft prior of that sigma is in them. */
void reportLensStd(const CalibrateImagesResult& res, double priorSigma, Reporter& reporter)
{
    if (!std::isfinite(res.fovStdDev)) {
        reporter.warn("the images leave the lens undetermined (the normal equations of its fit are singular): the "
                      "motion cannot calibrate it; give --fov with --fov-sigma, or images with more rotation and "
                      "translation");
        return;
    }
    reporter.stage("lens uncertainty (one standard deviation): view angle " + fmt("%.2f", res.camera.fov) + " +- " +
                   fmt("%.3f", res.fovStdDev) + " deg, theta at most +- " + fmt("%.3f", res.rayAngleStdDev) +
                   " deg over the view field");
    // The prior acts on the view angle alone, so 1 / sd^2 = 1 / sd_images^2 + 1 / sigma^2: the images' own
    // share. Below half of the information, the view angle is mostly the prior's.
    if (priorSigma > 0 && res.fovStdDev > std::sqrt(0.5) * priorSigma) {
        const double info = 1.0 / (res.fovStdDev * res.fovStdDev) - 1.0 / (priorSigma * priorSigma);
        reporter.warn("the images determine the view angle only to +- " +
                      (info > 0 ? fmt("%.2f", 1.0 / std::sqrt(info)) : std::string("(nothing)")) +
                      " deg on their own: the lens rests mostly on --fov (--fov-sigma " + fmt("%g", priorSigma) +
                      "); images with more rotation, or translation across the view, calibrate it better");
    }
}

/** The pairwise motions from the adjusted poses (unit translation, as calib.json has it). */
void pairsFromPoses(CalibrateImagesResult& res)
{
    for (SequencePair& p : res.pairs) {
        const Matx33d Ri = res.frames[p.i].R_cw, Rj = res.frames[p.j].R_cw;
        const Matx33d R = Rj * Ri.t();
        Vec3d t = res.frames[p.j].t_cw - R * res.frames[p.i].t_cw;
        const double n = norm(t);
        if (n > 0)
            t *= 1.0 / n;
        else
            t = p.t; // the same centre: keep the pair's unit t (a rotation pair's)
        p.R = R;
        p.t = t;
    }
}

/** Bundle adjustment of the lens, the posed frames and the scene points; on failure the pairwise estimate stays. */
void bundleAdjust(const Matches& m, const Mat& pairFrames, const SequenceCalibration& seq,
                  const CalibrateImagesParams& params, CalibrateImagesResult& res, Reporter& reporter)
{
    const int numPosed = static_cast<int>(std::count_if(res.frames.begin(), res.frames.end(),
                                                        [](const CalibratedFrame& f) { return f.posed; }));
    if (numPosed < 3) {
        reporter.stage("bundle adjustment skipped: it needs at least 3 posed frames (" + std::to_string(numPosed) +
                       " here)");
        return;
    }
    reporter.stage("bundle adjustment of the lens, " + std::to_string(numPosed) + " poses and the scene points");
    try {
        BundleOptions bp;
        bp.threshold = std::max(3.0, 3.0 * seq.threshold);
        // fov is a prior of the lens, not exact: on turntables and short sequences the images alone leave the
        // scale of theta weakly observed.
        bp.fovPrior = params.fov;
        bp.fovPriorSigma = params.fovSigma;
        bp.fovPriorCheck = params.fovCheck;
        bp.lensModel = params.lensModel;
        bp.numThreads = 1;  // one thread: the same seed gives the same bits (parallel sums are not associative)
        const auto t1 = std::chrono::steady_clock::now();
        BundleAdjustmentResult ba = bundleAdjustSequence(m.points1, m.points2, seq, pairFrames, bp);
        ba.camera.validate();
        if (!std::isfinite(ba.finalRms) || ba.numInliers <= 0)
            throw Exception(Error::StsError, "no inliers or a non-finite error", "", "", 0);
        // Without parallax (a rotation, or too short a baseline) the adjustment triangulates almost none of the
        // matches, and a lens fitted to those few is worse than the pairs' lens from all of them.
        int pairInliers = 0;
        for (const SequencePair& p : seq.pairs)
            if (p.valid)
                pairInliers += p.inliers;
        if (ba.numInliers < kMinBundleObservationFraction * 2.0 * pairInliers)
            throw Exception(Error::StsError,
                            "it reconstructs " + std::to_string(ba.numInliers) + " observations of the pairs' " +
                                std::to_string(pairInliers) +
                                " inlier matches: the motion has too little parallax for the scene points",
                            "", "", 0);
        res.camera = ba.camera;
        for (size_t f = 0; f < ba.R_cw.size() && f < res.frames.size(); ++f)
            if (res.frames[f].posed) {
                res.frames[f].R_cw = ba.R_cw[f];
                res.frames[f].t_cw = ba.t_cw[f];
            }
        res.bundleAdjusted = true;
        res.haveLensStd = true;
        res.fovStdDev = ba.fovStdDev;
        res.rayAngleStdDev = ba.rayAngleStdDev;
        pairsFromPoses(res);
        const double secsBa = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
        if (ba.fovPriorDropped)
            reporter.warn("the images give a view angle of " + fmt("%.2f", ba.camera.fov) + " deg at the radius, " +
                          fmt("%.1f", ba.fovPriorConflict) + " standard deviations from --fov " +
                          fmt("%.2f", params.fov) + " (--fov-sigma " + fmt("%g", params.fovSigma) +
                          "): the prior was not used; check --fov" +
                          (ba.fovPriorProfiled ? " (the images alone: " + fmt("%.2f", ba.camera.fov) + " +- " +
                                                     fmt("%.2f", ba.fovProfileStdDev) +
                                                     " deg along the profile of the cost" +
                                                     (std::isfinite(ba.fovJackknifeStdDev)
                                                          ? ", +- " + fmt("%.2f", ba.fovJackknifeStdDev) +
                                                                " over the frames"
                                                          : std::string()) +
                                                     ")"
                                               : std::string()));
        reporter.stage("adjusted lens: " + lensText(res.camera) + ", reprojection RMS " + fmt("%.3f", ba.initialRms) +
                       " -> " + fmt("%.3f", ba.finalRms) + " px over " + std::to_string(ba.numInliers) +
                       " observations (" + fmt("%.1f", secsBa) + " s)");
        reportLensStd(res, ba.fovPriorDropped ? 0.0 : params.fovSigma, reporter);
    } catch (const Exception& e) {
        reporter.warn("the bundle adjustment failed (" + e.err + "); keeping the pairwise estimate");
    }
}

/** One pair (two images): the uncertainty of its lens from its inliers (omniLensUncertainty). */
void pairUncertainty(const Matches& m, const SequenceCalibration& seq, const CalibrateImagesParams& params,
                     CalibrateImagesResult& res, Reporter& reporter)
{
    const SequencePair& p = res.pairs[0];
    size_t pairIndex = 0; // of p among the matched pairs
    while (!seq.pairs[pairIndex].valid)
        ++pairIndex;
    try {
        const OmniLensUncertainty u = omniLensUncertainty(m.points1[pairIndex], m.points2[pairIndex], res.camera, p.R,
                                                          p.t, p.mask, params.fovSigma);
        res.haveLensStd = true;
        res.fovStdDev = u.fovStdDev;
        res.rayAngleStdDev = u.rayAngleStdDev;
        reportLensStd(res, params.fovSigma, reporter);
    } catch (const Exception& e) {
        reporter.warn("no uncertainty of the lens (" + e.err + ")");
    }
}

} // namespace

CalibrateImagesResult calibrateMatches(const Matches& m, const ViewField& vf, const CalibrateImagesParams& params,
                                       const std::vector<Frame>& frames, Size size, Reporter& reporter)
{
    OmniCamera camera0 = vf.camera(params.fov);
    // The image size: radial_poly's principal point is relative to the image centre.
    camera0.width = size.width;
    camera0.height = size.height;
    const Mat pairFrames = pairFrameMatrix(m);
    const SequenceCalibration seq = estimateSequence(m, pairFrames, camera0, params, frames, reporter);

    CalibrateImagesResult res;
    res.camera = seq.camera;
    res.viewField = vf;
    res.imageSize = size;
    res.numInputFrames = static_cast<int>(frames.size());
    res.numPairsMatched = m.numPairsMatched;
    res.noiseSigma = seq.noiseSigma;
    res.threshold = seq.threshold;
    // Frames after the last usable pair are not in the sequence at all: every frame gets an entry.
    for (size_t f = 0; f < frames.size(); ++f) {
        CalibratedFrame cf;
        cf.path = frames[f].path;
        cf.name = frames[f].name();
        cf.index = frames[f].index;
        if (f < seq.posed.size() && seq.posed[f]) {
            cf.posed = true;
            cf.R_cw = seq.R_cw[f];
            cf.t_cw = seq.t_cw[f];
        }
        res.frames.push_back(cf);
    }
    for (const SequencePair& p : seq.pairs)
        if (p.valid)
            res.pairs.push_back(p);

    if (params.bundle)
        bundleAdjust(m, pairFrames, seq, params, res, reporter);
    if (!res.bundleAdjusted && res.pairs.size() == 1)
        pairUncertainty(m, seq, params, res, reporter);
    if (params.lensModel != "auto" && res.camera.model != params.lensModel) {
        // No adjustment in the requested model: the pairs' division lens, represented in it.
        OmniCamera c;
        const double err = convertCamera(res.camera, params.lensModel, c);
        reporter.warn("--lens-model " + params.lensModel + ": no bundle adjustment in it; the division lens of the "
                      "pairs is converted into it (largest ray-angle difference " + fmt("%.4f", err) + " deg)");
        res.camera = c;
    }
    res.camera.width = size.width;
    res.camera.height = size.height;
    for (size_t f = 0; f < frames.size(); ++f) {
        CalibratedFrame& cf = res.frames[f];
        if (cf.posed)
            continue;
        const std::string& error = f < m.frameErrors.size() ? m.frameErrors[f] : std::string();
        cf.unposedReason = error.empty() ? "not connected to the others by a valid pair" : "no features: " + error;
        reporter.warn("frame '" + cf.name + "' is not connected to the others by a valid pair; it has no pose in the "
                      "output");
    }
    return res;
}

} // namespace pipeline
} // namespace omni
} // namespace cv
