// A sequence of views of one camera: the three approaches of Micusik and Pajdla (CVPR 2003, section 5), the
// essential matrix with a known lens, and the trajectory chained from the relative motions.
#include "opencv2/omni/sequence.hpp"
#include "opencv2/omni/motion_selection.hpp"

#include "division_model.hpp"
#include "essential_input.hpp"
#include "find_omni_essential.hpp"
#include "lens_solvers.hpp"
#include "noise_scale.hpp"
#include "recover_omni_pose.hpp"
#include "sequence_input.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace cv {
namespace omni {

namespace {

//! Fewest correspondences that must support a pair's motion (the 15 of the two-parameter solver).
const int kMinPairInliers = 15;

double median(std::vector<double> v)
{
    CV_Assert(!v.empty());
    const size_t h = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + h, v.end());
    const double hi = v[h];
    if (v.size() % 2)
        return hi;
    return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + h));
}

} // namespace

namespace detail {

std::vector<Mat> toPointList(InputArrayOfArrays arrays, const char* what)
{
    const _InputArray::KindFlag kind = arrays.kind();
    if (kind == _InputArray::NONE)
        return {};
    if (kind != _InputArray::STD_VECTOR_MAT && kind != _InputArray::STD_VECTOR_VECTOR &&
        kind != _InputArray::STD_ARRAY_MAT)
        CV_Error(Error::StsBadArg, format("%s must be a list of point arrays, one per pair of frames", what));
    std::vector<Mat> raw;
    arrays.getMatVector(raw);
    std::vector<Mat> out;
    out.reserve(raw.size());
    for (size_t k = 0; k < raw.size(); ++k)
        out.push_back(toPoints2d(raw[k], format("%s[%d]", what, static_cast<int>(k)).c_str()));
    return out;
}

void toPointListPairs(InputArrayOfArrays points1, InputArrayOfArrays points2, std::vector<Mat>& P1,
                      std::vector<Mat>& P2)
{
    P1 = toPointList(points1, "points1");
    P2 = toPointList(points2, "points2");
    if (P1.empty())
        CV_Error(Error::StsBadArg, "the sequence is empty: points1 and points2 must hold at least one pair");
    if (P1.size() != P2.size())
        CV_Error(Error::StsUnmatchedSizes, format("points1 has %d pairs of frames but points2 has %d",
                                                  static_cast<int>(P1.size()), static_cast<int>(P2.size())));
    for (size_t k = 0; k < P1.size(); ++k)
        if (P1[k].rows != P2[k].rows)
            CV_Error(Error::StsUnmatchedSizes, format("pair %d: points1[%d] has %d points but points2[%d] has %d",
                                                      static_cast<int>(k), static_cast<int>(k), P1[k].rows,
                                                      static_cast<int>(k), P2[k].rows));
}

std::vector<Vec2i> pairFrameIndices(InputArray pairFrames, int numPairs)
{
    std::vector<Vec2i> frames;
    if (pairFrames.empty()) {
        for (int k = 0; k < numPairs; ++k)
            frames.emplace_back(k, k + 1);
        return frames;
    }
    Mat m = pairFrames.getMat();
    if (!m.isContinuous())
        m = m.clone();
    if (m.channels() == 2 && (m.rows == 1 || m.cols == 1))
        m = m.reshape(1, static_cast<int>(m.total()));
    if (m.dims != 2 || m.channels() != 1 || m.cols != 2)
        CV_Error(Error::StsBadSize, format("pairFrames must be an M x 2 array of frame indices (got %d x %d with "
                                           "%d channels)", m.rows, m.cols, m.channels()));
    if (m.rows != numPairs)
        CV_Error(Error::StsUnmatchedSizes,
                 format("pairFrames has %d rows but there are %d pairs of point arrays", m.rows, numPairs));
    Mat d;
    m.convertTo(d, CV_64F);
    for (int k = 0; k < numPairs; ++k) {
        const double i = d.at<double>(k, 0), j = d.at<double>(k, 1);
        if (!(std::isfinite(i) && std::isfinite(j) && i == std::floor(i) && j == std::floor(j) && i >= 0 &&
              j >= 0 && i < 1e6 && j < 1e6))
            CV_Error(Error::StsBadArg, format("pairFrames row %d must hold two non-negative integer frame indices "
                                              "(got %g, %g)", k, i, j));
        if (i == j)
            CV_Error(Error::StsBadArg, format("pairFrames row %d pairs frame %d with itself", k, int(i)));
        frames.emplace_back(static_cast<int>(i), static_cast<int>(j));
    }
    return frames;
}

} // namespace detail

Mat findEssentialWithLens(InputArray points1, InputArray points2, const OmniCamera& camera, OmniEstimationMethod method,
                          double prob, double threshold, int maxIters, OutputArray mask, uint64_t seed)
{
    detail::LoopSettings ro;
    ro.prob = prob;
    ro.threshold = threshold;
    ro.maxIters = maxIters;
    ro.seed = seed;
    return detail::findEssentialKnownLens(points1, points2, camera, method, ro, true, mask, nullptr);
}

std::vector<uchar> chainRelativePoses(const std::vector<SequencePair>& pairs, int numFrames,
                                      std::vector<Matx33d>& R_cw, std::vector<Vec3d>& t_cw)
{
    CV_Assert(numFrames >= 0);
    R_cw.assign(numFrames, Matx33d::eye());
    t_cw.assign(numFrames, Vec3d(0, 0, 0));
    std::vector<uchar> posed(numFrames, 0);
    std::vector<int> order;
    for (int k = 0; k < static_cast<int>(pairs.size()); ++k) {
        const SequencePair& p = pairs[k];
        if (p.i < 0 || p.j < 0 || p.i >= numFrames || p.j >= numFrames || p.i == p.j)
            CV_Error(Error::StsBadArg, format("pair %d has frame indices (%d, %d) outside [0, %d) or equal", k, p.i,
                                              p.j, numFrames));
        if (p.valid)
            order.push_back(k);
    }
    if (order.empty())
        return posed;
    // Consecutive frames first, then short gaps, then the input order: the spanning tree the chaining walks.
    std::stable_sort(order.begin(), order.end(), [&](int x, int y) {
        return std::abs(pairs[x].j - pairs[x].i) < std::abs(pairs[y].j - pairs[y].i);
    });
    int root = numFrames;
    for (int k : order)
        root = std::min(root, std::min(pairs[k].i, pairs[k].j));
    posed[root] = 1;
    for (bool grew = true; grew;) {
        grew = false;
        for (int k : order) {
            const SequencePair& p = pairs[k];
            // A pair without parallax (a rotation) does not move the centre: its unit t is not measured.
            const Vec3d t = p.motion == OMNI_MOTION_ROTATION ? Vec3d(0, 0, 0) : p.t;
            if (posed[p.i] && !posed[p.j]) {
                // X_j = R X_i + t and X_i = R_i X_w + t_i.
                R_cw[p.j] = p.R * R_cw[p.i];
                t_cw[p.j] = p.R * t_cw[p.i] + t;
                posed[p.j] = 1;
                grew = true;
            } else if (posed[p.j] && !posed[p.i]) {
                // X_i = R' (X_j - t).
                R_cw[p.i] = p.R.t() * R_cw[p.j];
                t_cw[p.i] = p.R.t() * (t_cw[p.j] - t);
                posed[p.i] = 1;
                grew = true;
            }
        }
    }
    return posed;
}

namespace {

/** The lens estimate of one pair: E with the pair's lens (empty: none), the pair's camera, the mask of the
correspondences E was estimated from (full length), for the least-squares approaches those correspondences
themselves (Q1, Q2), and the robust estimate's noise scale. */
struct PairLens {
    Mat E, mask, Q1, Q2;
    OmniCamera camera;
    double noiseSigma = 0;
};

/** The prior of the pairs' lens estimates: camera0's view field and field of view, with the equidistant lens. */
OmniCamera pairLensPrior(const OmniCamera& camera0)
{
    OmniCamera prior = OmniCamera::fromViewField(camera0.center, camera0.radius, camera0.fov, camera0.scale);
    prior.affine = camera0.affine;
    prior.width = camera0.width; // the image size goes on to the adjustment (radial_poly's principal point needs it)
    prior.height = camera0.height;
    prior.validate();
    return prior;
}

/** The lens of pair k from its correspondences p1, p2 (findOmniEssential from the prior); for approaches (1) and (2)
then the least-squares QEP over the pair's correspondences. A pair that cannot be estimated (degenerate, too few
points) does not stop the sequence: its E is left empty. */
PairLens estimatePairLens(const Mat& p1, const Mat& p2, const OmniCamera& prior, SequenceApproach approach,
                          const SequenceParams& params, int k)
{
    PairLens pl;
    pl.camera = prior;
    RobustOptions robust = params.robust;
    robust.seed += static_cast<uint64_t>(k);
    OmniEssentialInfo info;
    try {
        pl.E = findOmniEssential(p1, p2, prior, pl.camera, robust, params.essential, pl.mask, &info);
        if (approach != SEQUENCE_MEDIAN_RANSAC && !pl.E.empty()) {
            // Approaches (1) and (2): the least-squares QEP over the pair's correspondences. The paper uses all
            // of them; ours pass the outlier pre-test (the inliers of the robust estimate) first: over gross
            // outliers the least-squares lens is meaningless
            // (docs/benchmarks.md, "Choices in the code").
            std::vector<int> idx;
            for (int n = 0; n < pl.mask.rows; ++n)
                if (pl.mask.at<uchar>(n))
                    idx.push_back(n);
            pl.E.release();
            if (static_cast<int>(idx.size()) >= kMinPairInliers) {
                pl.Q1.create(static_cast<int>(idx.size()), 2, CV_64F);
                pl.Q2.create(static_cast<int>(idx.size()), 2, CV_64F);
                for (size_t r = 0; r < idx.size(); ++r) {
                    p1.row(idx[r]).copyTo(pl.Q1.row(static_cast<int>(r)));
                    p2.row(idx[r]).copyTo(pl.Q2.row(static_cast<int>(r)));
                }
                Mat lsMask;
                // The pair's own threshold (the robust estimate's, when estimated) for the refinement.
                RobustOptions leastSquares = robust;
                leastSquares.method = OMNI_LEAST_SQUARES;
                leastSquares.threshold = info.threshold;
                pl.E = findOmniEssential(pl.Q1, pl.Q2, prior, pl.camera, leastSquares, params.essential, lsMask);
            }
        }
    } catch (const cv::Exception&) {
        // Reported with valid = false.
        pl.E.release();
    }
    pl.noiseSigma = info.noiseSigma;
    return pl;
}

/** The threshold of the motions with the common lens: the given one, or 3 times the pairs' median noise scale
(noiseSigma; 0: unknown, the start threshold). */
double motionThreshold(const SequenceParams& params, double noiseSigma)
{
    return params.robust.threshold != THRESHOLD_AUTO ? params.robust.threshold
           : noiseSigma > 0
               ? std::min(std::max(detail::kNoiseThresholdSigmas * noiseSigma, detail::kNoiseThresholdFloor),
                          detail::kNoiseThresholdCeiling)
               : detail::kNoiseStartThreshold;
}

/** E of pair k with the lens of its motion: the pair's own (approach (1)); for approach (2) by least squares over
the pair's pre-tested correspondences, for approach (3) by RANSAC over all of them (mask: its inliers). */
Mat essentialWithLens(const PairLens& pl, const Mat& p1, const Mat& p2, const OmniCamera& lens,
                      SequenceApproach approach, const SequenceParams& params, double thr, int k, Mat& mask)
{
    RobustOptions robust = params.robust;
    robust.threshold = thr;
    robust.seed += static_cast<uint64_t>(k);
    Mat E = pl.E;
    if (approach == SEQUENCE_MEDIAN_RANSAC) {
        E = findEssentialWithLens(p1, p2, lens, robust, mask);
    } else if (approach == SEQUENCE_MEDIAN) {
        // E of the common lens by least squares over the pair's pre-tested correspondences.
        robust.method = OMNI_LEAST_SQUARES;
        E = findEssentialWithLens(pl.Q1, pl.Q2, lens, robust);
    }
    return E;
}

/** The motion of a pair from E of its lens and the mask of E's correspondences: a rotation when the translation is not
observable (GRIC between E, a homography of the rays and a rotation), else the pose by cheirality. pair.valid
becomes false when too few correspondences support it. */
void pairMotion(SequencePair& pair, const Mat& E, Mat& mask, const Mat& p1, const Mat& p2, const OmniCamera& lens,
                double thr)
{
    OmniMotionSelection motion;
    try {
        motion = selectOmniMotion(E, p1, p2, lens, thr, mask);
    } catch (const cv::Exception&) {
        motion.motion = OMNI_MOTION_GENERAL; // too few inliers to tell: the cheirality test below decides
    }
    pair.motion = motion.motion;
    if (pair.motion == OMNI_MOTION_ROTATION) {
        // No parallax above the noise: every t fits E and cheirality says nothing. The rotation is the rotation
        // model's, the inliers are those of E, and chainRelativePoses does not move the centre over this pair.
        mask.convertTo(pair.mask, CV_8U);
        pair.inliers = countNonZero(pair.mask);
        if (pair.inliers < kMinPairInliers) {
            pair.valid = false;
            return;
        }
        pair.E = Matx33d(E.ptr<double>());
        pair.R = motion.R;
        // E's epipole: a unit t, as the contract has it, not a measured one (findOmniEssential's E has rank 2,
        // so it has one)
        Matx33d Ra, Rb;
        pair.valid = detail::essentialDecompositions(pair.E, Ra, Rb, pair.t);
        return;
    }
    Mat Rm, tm;
    int good = 0;
    try {
        good = recoverOmniPose(E, p1, p2, lens, Rm, tm, mask);
    } catch (const cv::Exception&) {
        good = 0;
    }
    // Too few points in front of both cameras: E is degenerate (e.g. the rays of a near-pure rotation fit
    // any translation) or wrong; the pair is not used.
    if (good < kMinPairInliers) {
        pair.valid = false;
        return;
    }
    pair.E = Matx33d(E.ptr<double>());
    Rm.convertTo(Rm, CV_64F);
    tm.convertTo(tm, CV_64F);
    pair.R = Matx33d(Rm.ptr<double>());
    pair.t = Vec3d(tm.ptr<double>());
    pair.t *= 1.0 / norm(pair.t);
    mask.convertTo(pair.mask, CV_8U);
    pair.inliers = countNonZero(pair.mask);
}

} // namespace

SequenceCalibration calibrateSequence(InputArrayOfArrays points1, InputArrayOfArrays points2,
                                      const OmniCamera& camera0, SequenceApproach approach, InputArray pairFrames,
                                      const SequenceParams& params)
{
    std::vector<Mat> P1, P2;
    detail::toPointListPairs(points1, points2, P1, P2);
    const int numPairs = static_cast<int>(P1.size());
    if (approach != SEQUENCE_PER_PAIR && approach != SEQUENCE_MEDIAN && approach != SEQUENCE_MEDIAN_RANSAC)
        CV_Error(Error::StsBadArg, format("approach must be SEQUENCE_PER_PAIR (1), SEQUENCE_MEDIAN (2) or "
                                          "SEQUENCE_MEDIAN_RANSAC (3) (got %d)", approach));
    const std::vector<Vec2i> frames = detail::pairFrameIndices(pairFrames, numPairs);
    const OmniCamera prior = pairLensPrior(camera0);
    params.robust.validate();
    if (params.robust.method != OMNI_RANSAC)
        CV_Error(Error::StsBadFlag, format("SequenceParams.robust.method must be OMNI_RANSAC (%d): the approach decides "
                                           "where least squares runs (got %d)",
                                           OMNI_RANSAC, int(params.robust.method)));
    if (params.essential.lensModel != "division")
        CV_Error(Error::StsBadArg,
                 format("SequenceParams.essential.lensModel must be \"division\" (got \"%s\"): the pairs' lenses are "
                        "combined in the division model; the sequence's lens model is the bundle adjustment's "
                        "(BundleOptions::lensModel)",
                        params.essential.lensModel.c_str()));

    SequenceCalibration out;
    out.approach = approach;
    out.pairs.resize(numPairs);
    std::vector<PairLens> lenses(numPairs);
    std::vector<double> as, bs, sigmas;
    for (int k = 0; k < numPairs; ++k) {
        SequencePair& pair = out.pairs[k];
        pair.i = frames[k][0];
        pair.j = frames[k][1];
        lenses[k] = estimatePairLens(P1[k], P2[k], prior, approach, params, k);
        if (lenses[k].E.empty())
            continue;
        pair.a = lenses[k].camera.a;
        pair.b = lenses[k].camera.b;
        pair.valid = true;
        as.push_back(pair.a);
        bs.push_back(pair.b);
        if (lenses[k].noiseSigma > 0)
            sigmas.push_back(lenses[k].noiseSigma);
    }
    if (as.empty())
        CV_Error(Error::StsError, "the lens could not be estimated from any pair of the sequence");
    out.noiseSigma = sigmas.empty() ? 0.0 : median(sigmas);
    const double thr = motionThreshold(params, out.noiseSigma);
    out.threshold = thr;

    // The common lens: the medians of a and b over the pairs (section 5).
    out.camera = detail::cameraWithLens(prior, median(as), median(bs));
    out.camera.validate();

    for (int k = 0; k < numPairs; ++k) {
        SequencePair& pair = out.pairs[k];
        if (!pair.valid)
            continue;
        Mat mask = lenses[k].mask;
        const OmniCamera& lens = approach == SEQUENCE_PER_PAIR ? lenses[k].camera : out.camera;
        const Mat E = essentialWithLens(lenses[k], P1[k], P2[k], lens, approach, params, thr, k, mask);
        if (E.empty()) {
            pair.valid = false;
            continue;
        }
        pairMotion(pair, E, mask, P1[k], P2[k], lens, thr);
    }

    int numFrames = 0;
    for (const Vec2i& f : frames)
        numFrames = std::max(numFrames, std::max(f[0], f[1]) + 1);
    out.posed = chainRelativePoses(out.pairs, numFrames, out.R_cw, out.t_cw);
    return out;
}

} // namespace omni
} // namespace cv
