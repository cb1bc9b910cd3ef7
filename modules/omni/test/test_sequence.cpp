// Sequences of one camera: the paper's three approaches (section 5), the trajectory chaining, the essential
// matrix with a known lens, the bundle adjustment started from the pairwise estimates, and bad input.
#include "expect_error.hpp"
#include "opencv2/omni/bundle_adjustment.hpp"
#include "opencv2/omni/sequence.hpp"

#include "omni_synthetic.hpp"
#include "sequence_synthetic.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <functional>
#include <limits>
#include <string>

using namespace cv;
using namespace cv::omni;
using namespace omni_test;

namespace {

OmniCamera priorOf(const OmniCamera& c) { return OmniCamera::fromViewField(c.center, c.radius, c.fov, c.scale); }

struct PairErrors {
    double maxRotDeg = 0, maxTransDeg = 0, maxLensDeg = 0;
};

PairErrors pairErrors(const Sequence& s, const SequenceCalibration& sc)
{
    PairErrors e;
    for (const SequencePair& p : sc.pairs) {
        EXPECT_TRUE(p.valid) << "pair " << p.i << "-" << p.j;
        if (!p.valid)
            continue;
        Matx33d R;
        Vec3d t;
        relativeMotion(s, p.i, p.j, R, t);
        e.maxRotDeg = std::max(e.maxRotDeg, rotationAngleDeg(p.R, R));
        e.maxTransDeg = std::max(e.maxTransDeg, angleDeg(p.t, t));
        const OmniCamera lens(p.a, p.b, s.camera.center, s.camera.radius, 180.0, s.camera.scale);
        double mx, md;
        rayAngleErrorDeg(lens, s.camera, mx, md);
        e.maxLensDeg = std::max(e.maxLensDeg, mx);
    }
    return e;
}

/** calibrateSequence with approach (3), the pairs' inlier threshold in pixels, from the prior of the true view field. */
SequenceCalibration medianRansac(const Sequence& s, double threshold)
{
    SequenceParams sp;
    sp.robust.threshold = threshold;
    return calibrateSequence(s.points1, s.points2, priorOf(s.camera), SEQUENCE_MEDIAN_RANSAC, noArray(), sp);
}

double lensErrorDeg(const OmniCamera& est, const OmniCamera& truth)
{
    double mx, md;
    rayAngleErrorDeg(est, truth, mx, md);
    return mx;
}

} // namespace

TEST(Sequence, ChainingIsExactOnNoiseFreeMotions)
{
    const Sequence s = makeSequence(Motion::Forward, 5, 0.0, 0.0, 21, 50);
    // Pairs (0,1), (2,1) (given backwards), (2,3), (1,4) (a gap): every relative motion exact, |t| = 1.
    const std::vector<Vec2i> ij = {{0, 1}, {2, 1}, {2, 3}, {1, 4}};
    std::vector<SequencePair> pairs;
    for (const Vec2i& f : ij) {
        SequencePair p;
        p.i = f[0];
        p.j = f[1];
        p.valid = true;
        relativeMotion(s, p.i, p.j, p.R, p.t);
        p.t = normalize(p.t);
        pairs.push_back(p);
    }
    std::vector<Matx33d> R;
    std::vector<Vec3d> t;
    const std::vector<uchar> posed = chainRelativePoses(pairs, 5, R, t);
    for (int f = 0; f < 5; ++f) {
        EXPECT_TRUE(posed[f]);
        // Rotations relative to frame 0, the world of the chain.
        EXPECT_LT(rotationAngleDeg(R[f], s.R_cw[f] * s.R_cw[0].t()), 1e-9) << f;
    }
    // Every step keeps its pair's unit translation: the optical centre moves by 1 in the true direction.
    for (const Vec2i& f : ij) {
        const Vec3d Ci = -(R[f[0]].t() * t[f[0]]), Cj = -(R[f[1]].t() * t[f[1]]);
        // True step, in the frame-0 world: C' = R0 C + t0.
        const Vec3d Ti = s.R_cw[0] * (-(s.R_cw[f[0]].t() * s.t_cw[f[0]])) + s.t_cw[0];
        const Vec3d Tj = s.R_cw[0] * (-(s.R_cw[f[1]].t() * s.t_cw[f[1]])) + s.t_cw[0];
        EXPECT_NEAR(norm(Cj - Ci), 1.0, 1e-12);
        EXPECT_LT(angleDeg(Cj - Ci, Tj - Ti), 1e-9);
    }
    EXPECT_LT(norm(t[0]), 1e-15);
    // An invalid pair is skipped: frame 4 is then unreachable and keeps the identity.
    pairs[3].valid = false;
    const std::vector<uchar> posed2 = chainRelativePoses(pairs, 5, R, t);
    EXPECT_FALSE(posed2[4]);
    EXPECT_TRUE(posed2[3]);
}

TEST(Sequence, ThreeApproachesNoiseFree)
{
    const Sequence s = makeSequence(Motion::Turntable, 5, 0.0, 0.0, 22);
    for (SequenceApproach approach : {SEQUENCE_PER_PAIR, SEQUENCE_MEDIAN, SEQUENCE_MEDIAN_RANSAC}) {
        const SequenceCalibration sc = calibrateSequence(s.points1, s.points2, priorOf(s.camera), approach);
        const PairErrors e = pairErrors(s, sc);
        std::printf("[ noise-free approach %d ] lens %.2e deg (pairs %.2e), rotation %.2e deg, translation %.2e deg\n",
                    approach, lensErrorDeg(sc.camera, s.camera), e.maxLensDeg, e.maxRotDeg, e.maxTransDeg);
        EXPECT_LT(lensErrorDeg(sc.camera, s.camera), 0.01) << approach;
        EXPECT_LT(e.maxRotDeg, 0.01) << approach;
        EXPECT_LT(e.maxTransDeg, 0.05) << approach;
        for (size_t f = 0; f < sc.R_cw.size(); ++f)
            EXPECT_LT(rotationAngleDeg(sc.R_cw[f], s.R_cw[f] * s.R_cw[0].t()), 0.02) << approach << " frame " << f;
    }
}

TEST(Sequence, RansacApproachWithNoiseAndOutliers)
{
    // 1 px noise, 30 % outliers: approach 3 (the paper's best) against approach 1 (least squares per pair over the
    // pre-tested correspondences).
    // The paper's turntable, on a 1 m circle (10 degrees per frame: 17 cm steps in a 8 m room).
    const Sequence s = makeSequence(Motion::Turntable, 6, 1.0, 0.3, 23, 800, 183.0, 10.0, 1.0);
    SequenceParams params;
    params.robust.threshold = 2.0;
    const SequenceCalibration sc3 = calibrateSequence(s.points1, s.points2, priorOf(s.camera), SEQUENCE_MEDIAN_RANSAC,
                                                      noArray(), params);
    const PairErrors e3 = pairErrors(s, sc3);
    const SequenceCalibration sc1 = calibrateSequence(s.points1, s.points2, priorOf(s.camera), SEQUENCE_PER_PAIR,
                                                      noArray(), params);
    const PairErrors e1 = pairErrors(s, sc1);
    int tp = 0, fp = 0, inl = 0;
    for (size_t k = 0; k < sc3.pairs.size(); ++k)
        for (int n = 0; n < sc3.pairs[k].mask.rows; ++n) {
            const bool m = sc3.pairs[k].mask.at<uchar>(n) != 0;
            tp += m && s.inlier[k][n];
            fp += m && !s.inlier[k][n];
            inl += s.inlier[k][n];
        }
    std::printf("[ 1px 30%% approach 3 ] lens %.3f deg, rotation %.3f deg, translation %.3f deg, precision %.3f recall %.3f\n",
                lensErrorDeg(sc3.camera, s.camera), e3.maxRotDeg, e3.maxTransDeg, double(tp) / (tp + fp),
                double(tp) / inl);
    std::printf("[ 1px 30%% approach 1 ] lens %.3f deg, rotation %.3f deg, translation %.3f deg\n",
                lensErrorDeg(sc1.camera, s.camera), e1.maxRotDeg, e1.maxTransDeg);
    // The common lens is the median of the pairs' (a, b) (the paper's a-hat, b-hat).
    std::vector<double> as, bs;
    for (const SequencePair& p : sc3.pairs) {
        as.push_back(p.a);
        bs.push_back(p.b);
    }
    std::sort(as.begin(), as.end());
    std::sort(bs.begin(), bs.end());
    EXPECT_DOUBLE_EQ(sc3.camera.a, as[as.size() / 2]); // 5 pairs: the middle one
    EXPECT_DOUBLE_EQ(sc3.camera.b, bs[bs.size() / 2]);
    // The per-pair lens is findOmniEssential's two-view estimate on 17 cm steps at 1 px noise (measured 0.8 to
    // 9 deg over the field while that estimator was being tuned), so the lens bound is relative; the bundle
    // adjustment is what makes it accurate (Sequence.BundleAdjustmentFromPairwiseEstimates). The motions with the
    // common lens and the robust essential on rays must hold even so.
    EXPECT_LT(e3.maxRotDeg, 1.5);
    EXPECT_GT(double(tp) / (tp + fp), 0.97);
    EXPECT_GT(double(tp) / inl, 0.8);
    // Approach 1 is least squares over the pre-tested correspondences of every pair: every pair is estimated, no
    // outlier gets into its masks, and its motions hold too (measured 2.26 deg; least squares over all
    // correspondences, the paper's, gives 23-30 deg of lens error on noise-free data with 10 % outliers).
    int tp1 = 0, fp1 = 0;
    for (size_t k = 0; k < sc1.pairs.size(); ++k) {
        EXPECT_TRUE(sc1.pairs[k].valid) << "pair " << k;
        for (int n = 0; n < sc1.pairs[k].mask.rows; ++n) {
            const bool m = sc1.pairs[k].mask.at<uchar>(n) != 0;
            tp1 += m && s.inlier[k][n];
            fp1 += m && !s.inlier[k][n];
        }
    }
    EXPECT_GT(double(tp1) / (tp1 + fp1), 0.97);
    EXPECT_LT(e1.maxRotDeg, 3.0);
    EXPECT_LT(lensErrorDeg(sc1.camera, s.camera), 2 * lensErrorDeg(sc3.camera, s.camera));
}

TEST(Sequence, BundleAdjustmentFromPairwiseEstimates)
{
    // The many-view accuracy target: 10 views, 183 degrees, 1 px noise, 30 % outliers -> ray-angle error <= 0.1 deg.
    // General motion: rotations about one axis only (the turntable) leave the scale of theta weakly observed.
    const Sequence s = makeSequence(Motion::General, 10, 1.0, 0.3, 24);
    const SequenceCalibration sc = medianRansac(s, 2.0);
    const PairErrors e0 = pairErrors(s, sc);
    const BundleAdjustmentResult ba = bundleAdjustSequence(s.points1, s.points2, sc);
    SequenceCalibration oracleStart = sc;
    oracleStart.camera = s.camera;
    BundleOptions op;
    op.refineLens = false; // the oracle: the true lens, poses and points adjusted
    const BundleAdjustmentResult oracle = bundleAdjustSequence(s.points1, s.points2, oracleStart, noArray(), op);
    auto maxRot = [&](const std::vector<Matx33d>& R) {
        double w = 0;
        for (size_t f = 1; f < R.size(); ++f)
            w = std::max(w, rotationAngleDeg(R[f] * R[f - 1].t(), s.R_cw[f] * s.R_cw[f - 1].t()));
        return w;
    };
    const double lens0 = lensErrorDeg(sc.camera, s.camera), lensBA = lensErrorDeg(ba.camera, s.camera);
    std::printf("[ 10 views 1px 30%% ] pairwise (approach 3): lens %.3f deg, rotation %.3f deg | bundle adjustment: "
                "lens %.4f deg, rotation %.4f deg, rms %.3f px | oracle (true lens): rotation %.4f deg\n",
                lens0, e0.maxRotDeg, lensBA, maxRot(ba.R_cw), ba.finalRms, maxRot(oracle.R_cw));
    EXPECT_LE(lensBA, 0.1);
    // Better than the pairwise lens when that is off (it was 0.102 deg here, and the adjustment 0.48-0.58 x that over
    // the changes of the two-view estimator and the adjustment's last-pass threshold), or within 0.05 deg: since
    // the two-view estimate runs the 15-point search again and selects with cheirality, the median lens of this
    // sequence is 0.039 deg off and the adjustment's 0.043 (the target's bound is the line above).
    EXPECT_LT(lensBA, std::max(0.75 * lens0, 0.05));
    // The pairwise rotations (the known-lens essential matrices of approach 3, refined on their inliers) are at the
    // oracle's level here (0.107 deg against the true lens's adjustment's 0.114): the adjustment must keep them.
    EXPECT_LT(maxRot(ba.R_cw), e0.maxRotDeg + 0.02);
    EXPECT_LT(maxRot(ba.R_cw), 1.5 * maxRot(oracle.R_cw) + 0.02);
}

TEST(Sequence, BadInput)
{
    const Sequence s = makeSequence(Motion::Turntable, 3, 0.0, 0.0, 25, 300);
    const OmniCamera prior = priorOf(s.camera);
    expectThrowsWith([&] { calibrateSequence(std::vector<Mat>(), std::vector<Mat>(), prior); }, "empty");
    expectThrowsWith([&] { calibrateSequence(s.points1, std::vector<Mat>{s.points2[0]}, prior); }, "points2 has 1");
    std::vector<Mat> shortP = s.points2;
    shortP[1] = shortP[1].rowRange(0, shortP[1].rows - 1);
    expectThrowsWith([&] { calibrateSequence(s.points1, shortP, prior); }, "pair 1");
    std::vector<Mat> nanP = {s.points1[0].clone(), s.points1[1]};
    nanP[0].at<double>(2, 0) = std::nan("");
    expectThrowsWith([&] { calibrateSequence(nanP, s.points2, prior); }, "NaN");
    expectThrowsWith([&] { calibrateSequence(s.points1, s.points2, prior, SequenceApproach(7)); }, "approach");
    expectThrowsWith([&] { calibrateSequence(s.points1, s.points2, prior, SEQUENCE_MEDIAN, Mat(Mat_<int>(2, 2, 0))); },
                    "itself");
    expectThrowsWith([&] { calibrateSequence(s.points1, s.points2, prior, SEQUENCE_MEDIAN, Mat(Mat_<int>(1, 2, 0))); },
                    "pairFrames has 1 rows");
    expectThrowsWith([&] { calibrateSequence(s.points1[0], s.points2[0], prior); }, "list");
    OmniCamera badPrior = prior;
    badPrior.radius = -1;
    expectThrowsWith([&] { calibrateSequence(s.points1, s.points2, badPrior); }, "radius");
    expectThrowsWith([&] { findEssentialWithLens(s.points1[0].rowRange(0, 5), s.points2[0].rowRange(0, 5), s.camera); },
                    "at least 8");
    // bundleAdjustSequence must get the pairs calibrateSequence was given.
    const SequenceCalibration sc = calibrateSequence(s.points1, s.points2, prior, SEQUENCE_MEDIAN_RANSAC);
    expectThrowsWith([&] { bundleAdjustSequence(std::vector<Mat>{s.points1[0]}, std::vector<Mat>{s.points2[0]}, sc); },
                    "initial has 2 pairs");
}

TEST(Sequence, EssentialWithKnownLensPast90Degrees)
{
    // 220-degree lens: E from rays of both hemispheres, 1 px noise, 30 % outliers.
    const OmniCamera cam = sequenceCamera(220.0);
    const TwoViews d = makeTwoViews(cam, 300, 0.3, 1.0, 26);
    Mat mask;
    const Mat E = findEssentialWithLens(d.x1, d.x2, cam, cv::omni::OMNI_RANSAC, 0.999, 2.0, 10000, mask, 3);
    ASSERT_FALSE(E.empty());
    Mat R, t;
    Mat m = mask.clone();
    ASSERT_GT(recoverOmniPose(E, d.x1, d.x2, cam, R, t, m), 150);
    EXPECT_LT(rotationAngleDeg(Matx33d(R.ptr<double>()), d.R), 0.2);
    EXPECT_LT(angleDeg(Vec3d(t.ptr<double>()), d.t), 1.0);
    int tp = 0, fp = 0;
    for (int n = 0; n < mask.rows; ++n) {
        tp += mask.at<uchar>(n) && d.inlier[n];
        fp += mask.at<uchar>(n) && !d.inlier[n];
    }
    EXPECT_GT(double(tp) / (tp + fp), 0.97);
}

TEST(Sequence, EssentialWithKnownLensKeepsSearchingAfterABadFirstSample)
{
    // Regression: the adaptive count used log(1 - w^8), which rounds to 0 for the tiny inlier ratio of a first
    // sample that holds an outlier; the count became -inf and the loop stopped after that sample, returning an
    // E with 1-2 inliers (seed 6 of a rendered side-motion pair). With 40 % outliers almost every seed draws
    // such a first sample (1 - 0.6^8 = 98 %), so every seed must still find nearly all the inliers.
    const OmniCamera cam = sequenceCamera(183.0);
    for (uint64_t seed = 0; seed < 12; ++seed) {
        const TwoViews d = makeTwoViews(cam, 300, 0.4, 0.5, 100 + seed);
        Mat mask;
        const Mat E = findEssentialWithLens(d.x1, d.x2, cam, cv::omni::OMNI_RANSAC, 0.999, 1.0, 10000, mask, seed);
        ASSERT_FALSE(E.empty()) << "seed " << seed;
        int tp = 0, truth = 0;
        for (int n = 0; n < mask.rows; ++n) {
            truth += d.inlier[n] ? 1 : 0;
            tp += mask.at<uchar>(n) && d.inlier[n];
        }
        EXPECT_GT(double(tp) / truth, 0.9) << "seed " << seed << ": " << tp << " of " << truth << " inliers";
    }
}

TEST(Sequence, EssentialWithKnownLensIgnoresTheOrderAndFitsAllByLeastSquares)
{
    // The robust loop draws indices: the correspondences are taken in a canonical order, so a permutation gives the
    // same E and the permuted mask. LEAST_SQUARES fits every correspondence: exact on noise-free inliers.
    const OmniCamera cam = sequenceCamera(183.0);
    const TwoViews d = makeTwoViews(cam, 200, 0.3, 0.5, 41);
    Mat mask, maskRev;
    const Mat E = findEssentialWithLens(d.x1, d.x2, cam, cv::omni::OMNI_RANSAC, 0.999, 1.5, 10000, mask, 7);
    const std::vector<cv::Point2d> x1r(d.x1.rbegin(), d.x1.rend()), x2r(d.x2.rbegin(), d.x2.rend());
    const Mat Er = findEssentialWithLens(x1r, x2r, cam, cv::omni::OMNI_RANSAC, 0.999, 1.5, 10000, maskRev, 7);
    ASSERT_FALSE(E.empty());
    EXPECT_EQ(cv::norm(E, Er, cv::NORM_INF), 0.0);
    for (int n = 0; n < mask.rows; ++n)
        EXPECT_EQ(mask.at<uchar>(n), maskRev.at<uchar>(mask.rows - 1 - n));
    const TwoViews clean = makeTwoViews(cam, 60, 0.0, 0.0, 42);
    Mat all;
    const Mat Els = findEssentialWithLens(clean.x1, clean.x2, cam, cv::omni::OMNI_LEAST_SQUARES, 0.999, 1.0, 10000, all);
    ASSERT_FALSE(Els.empty());
    const Vec3d& t = clean.t;
    const Matx33d Et = Matx33d(0, -t[2], t[1], t[2], 0, -t[0], -t[1], t[0], 0) * clean.R; // [t]x R
    const double sgn = Els.dot(Mat(Et)) < 0 ? -1.0 : 1.0;
    EXPECT_LT(cv::norm(sgn * Els / cv::norm(Els) - Mat(Et) / cv::norm(Et)), 1e-9);
    EXPECT_EQ(cv::countNonZero(all), 60);
}

TEST(Sequence, FieldOfViewPriorPinsTheTurntableLens)
{
    // A 6-frame turntable (rotations about one axis: the scale of theta trades against the rotation angle), 0.5 px
    // noise, 10 % outliers. The user's field of view (183 degrees) as a prior of 1 degree, and as exact.
    const Sequence s = makeSequence(Motion::Turntable, 6, 0.5, 0.1, 31);
    const SequenceCalibration sc = medianRansac(s, 1.5);
    BundleOptions none;
    const BundleAdjustmentResult r0 = bundleAdjustSequence(s.points1, s.points2, sc, noArray(), none);
    BundleOptions unused = none; // a centre without a sigma is not read: the same result
    unused.fovPrior = 150.0;
    const BundleAdjustmentResult ru = bundleAdjustSequence(s.points1, s.points2, sc, noArray(), unused);
    EXPECT_EQ(ru.camera.a, r0.camera.a);
    EXPECT_EQ(ru.camera.b, r0.camera.b);
    BundleOptions soft = none;
    soft.fovPrior = s.camera.fov;
    soft.fovPriorSigma = 1.0;
    const BundleAdjustmentResult r1 = bundleAdjustSequence(s.points1, s.points2, sc, noArray(), soft);
    BundleOptions hard = soft;
    hard.fovPriorSigma = -1.0;
    const BundleAdjustmentResult r2 = bundleAdjustSequence(s.points1, s.points2, sc, noArray(), hard);
    const double e0 = lensErrorDeg(sc.camera, s.camera), eNone = lensErrorDeg(r0.camera, s.camera);
    const double eSoft = lensErrorDeg(r1.camera, s.camera), eHard = lensErrorDeg(r2.camera, s.camera);
    std::printf("[ turntable 6 views 0.5px 10%% ] ray-angle max: pairwise %.3f deg, BA %.3f deg (fov %.2f), "
                "BA + fov prior 1 deg %.3f deg (fov %.2f), BA + exact fov %.3f deg (fov %.2f)\n",
                e0, eNone, r0.camera.fov, eSoft, r1.camera.fov, eHard, r2.camera.fov);
    EXPECT_NEAR(r2.camera.fov, s.camera.fov, 1e-6); // exact: the one-parameter model keeps theta(R)
    EXPECT_NEAR(r1.camera.fov, s.camera.fov, 2.0);
    EXPECT_LT(eSoft, 0.5 * eNone); // measured 0.21 against 0.69 degrees
    EXPECT_LT(eHard, 0.1);         // measured 0.025 degrees
    // The images of a turntable hardly constrain the view angle, so they do not contradict the prior: it stays.
    EXPECT_FALSE(r1.fovPriorDropped);
    EXPECT_LT(r1.fovPriorConflict, 3.0);
    BundleOptions bad = soft;
    bad.fovPrior = 0;
    expectThrowsWith([&] { bundleAdjustSequence(s.points1, s.points2, sc, noArray(), bad); }, "fovPrior must be");
    bad = soft;
    bad.fovPriorSigma = std::numeric_limits<double>::quiet_NaN();
    expectThrowsWith([&] { bundleAdjustSequence(s.points1, s.points2, sc, noArray(), bad); }, "fovPriorSigma");
    for (double check : {-1.0, std::numeric_limits<double>::infinity()}) {
        bad = soft;
        bad.fovPriorCheck = check;
        expectThrowsWith([&] { bundleAdjustSequence(s.points1, s.points2, sc, noArray(), bad); }, "fovPriorCheck");
    }
}

TEST(Sequence, FieldOfViewPriorThatTheImagesContradictIsDropped)
{
    // A lens specification 6 degrees off (a 1-degree prior): 10 views of a general motion pin the view angle to a
    // few hundredths of a degree, so the prior-data conflict is about 6 standard deviations and the images' own lens
    // wins. Without the test the prior pulls the lens past the many-view bound (measured 0.170 deg, fov 0.34 deg off;
    // tested 0.008 deg). The right specification is kept.
    const Sequence s = makeSequence(Motion::General, 10, 1.0, 0.3, 24);
    const SequenceCalibration sc = medianRansac(s, 2.0);
    BundleOptions right;
    right.fovPrior = s.camera.fov;
    right.fovPriorSigma = 1.0;
    BundleOptions wrong = right, unchecked = right;
    wrong.fovPrior = unchecked.fovPrior = s.camera.fov + 6.0;
    unchecked.fovPriorCheck = 0;
    const BundleAdjustmentResult rRight = bundleAdjustSequence(s.points1, s.points2, sc, noArray(), right);
    const BundleAdjustmentResult rWrong = bundleAdjustSequence(s.points1, s.points2, sc, noArray(), wrong);
    const BundleAdjustmentResult rUnchecked = bundleAdjustSequence(s.points1, s.points2, sc, noArray(), unchecked);
    std::printf("[ fov prior 6 deg off, 10 views ] conflict %.2f (right prior %.2f); ray-angle max: checked %.3f deg "
                "(fov %.2f), unchecked %.3f deg (fov %.2f), right prior %.3f deg\n",
                rWrong.fovPriorConflict, rRight.fovPriorConflict, lensErrorDeg(rWrong.camera, s.camera),
                rWrong.camera.fov, lensErrorDeg(rUnchecked.camera, s.camera), rUnchecked.camera.fov,
                lensErrorDeg(rRight.camera, s.camera));
    EXPECT_FALSE(rRight.fovPriorDropped);
    EXPECT_LT(rRight.fovPriorConflict, 3.0);
    EXPECT_TRUE(rWrong.fovPriorDropped);
    EXPECT_GT(rWrong.fovPriorConflict, 4.0);
    EXPECT_LE(lensErrorDeg(rWrong.camera, s.camera), 0.1); // the many-view bound, as without a prior
    EXPECT_NEAR(rWrong.camera.fov, s.camera.fov, 0.3);
    EXPECT_FALSE(rUnchecked.fovPriorDropped);
    EXPECT_EQ(rUnchecked.fovPriorConflict, 0.0); // not tested
    EXPECT_GT(std::abs(rUnchecked.camera.fov - s.camera.fov), 0.2);
    EXPECT_GT(lensErrorDeg(rUnchecked.camera, s.camera), 0.1);
}
