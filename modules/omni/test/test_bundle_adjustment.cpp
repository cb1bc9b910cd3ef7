// Bundle adjustment of many views of one omnidirectional camera: tracks, exactness on noise-free data, the
// many-view accuracy target (10 views, 183 degrees, 1 px noise, 30 % outliers: ray-angle error <= 0.1 deg)
// next to the oracle that is given the true lens, rays past 90 degrees, the lens's standard deviations against its
// errors, the analytic derivatives of the reprojection error against the automatic ones, and bad input.
#include "expect_error.hpp"
#include "opencv2/omni/bundle_adjustment.hpp"

#include "adjustment/analytic_reprojection.hpp"
#include "adjustment/lens_block.hpp"

#include "omni_synthetic.hpp"
#include "sequence_synthetic.hpp"
#include "random_draws.hpp"

#include <glog/logging.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <string>

using namespace cv;
using namespace cv::omni;
using namespace omni_test;

namespace {

/** Observations of a sequence with track ids = world point ids (the exact tracks), from the pairs' inliers
(or all matches). */
void exactTracks(const Sequence& s, bool inliersOnly, Mat& frames, Mat& tracks, Mat& pixels)
{
    std::vector<int> f, t;
    std::vector<Point2d> u;
    // Recover the point id of every match by projecting the world points (noise-free pixel nearest).
    std::map<std::pair<int, int>, bool> done;
    for (size_t k = 0; k < s.points1.size(); ++k) {
        for (int n = 0; n < s.points1[k].rows; ++n) {
            if (inliersOnly && !s.inlier[k][n])
                continue;
            for (int side = 0; side < 2; ++side) {
                const int frame = static_cast<int>(k) + side;
                const Mat& P = side ? s.points2[k] : s.points1[k];
                const Point2d px(P.at<double>(n, 0), P.at<double>(n, 1));
                int best = -1;
                double bestD = 1e9;
                for (size_t i = 0; i < s.world.size(); ++i) {
                    Point2d q;
                    if (!s.camera.rayToPixel(s.R_cw[frame] * s.world[i] + s.t_cw[frame], q))
                        continue;
                    const double d = norm(q - px);
                    if (d < bestD) {
                        bestD = d;
                        best = static_cast<int>(i);
                    }
                }
                if (best < 0 || done[{frame, best}])
                    continue;
                done[{frame, best}] = true;
                f.push_back(frame);
                t.push_back(best);
                u.push_back(px);
            }
        }
    }
    Mat(f, true).copyTo(frames);
    Mat(t, true).copyTo(tracks);
    Mat(u, true).reshape(1).copyTo(pixels);
}

/** Ground-truth poses with the lens and the poses of frames >= 2 perturbed (frames 0 and 1 fix the gauge). */
void perturbedStart(const Sequence& s, uint64_t seed, OmniCamera& cam, std::vector<Matx33d>& R,
                    std::vector<Vec3d>& t, double rotDeg = 1.0, double centreM = 0.05)
{
    RNG rng(seed);
    cam = s.camera;
    cam.a *= 1.04;
    cam.b += 0.08;
    R = s.R_cw;
    t = s.t_cw;
    for (size_t f = 2; f < R.size(); ++f) {
        const Vec3d w = normalize(omni_test::gaussianVec3(rng, 1)) * (rotDeg * CV_PI / 180);
        const Vec3d C = -(R[f].t() * t[f]) + omni_test::gaussianVec3(rng, centreM);
        R[f] = rotationFromAxisAngle(w) * R[f];
        t[f] = -(R[f] * C);
    }
}

double maxRelativeRotationErrorDeg(const Sequence& s, const std::vector<Matx33d>& R)
{
    double worst = 0;
    for (size_t f = 1; f < R.size(); ++f)
        worst = std::max(worst, rotationAngleDeg(R[f] * R[f - 1].t(), s.R_cw[f] * s.R_cw[f - 1].t()));
    return worst;
}

double maxCentreError(const Sequence& s, const std::vector<Matx33d>& R, const std::vector<Vec3d>& t)
{
    double worst = 0;
    for (size_t f = 0; f < R.size(); ++f)
        worst = std::max(worst, norm(R[f].t() * t[f] - s.R_cw[f].t() * s.t_cw[f]));
    return worst;
}

} // namespace

TEST(BuildTracks, UnionFindOnPixelsAndInconsistentTracks)
{
    // Three frames, pairs (0,1), (1,2), (0,2). Point A is seen in all three (pixels equal within 1e-4 px);
    // point B's matches disagree in frame 2 (two different pixels): its track is dropped. Match 2 of pair
    // (1,2) is masked out.
    const std::vector<Mat> p1 = {(Mat_<double>(2, 2) << 10, 10, 50, 50), (Mat_<double>(3, 2) << 20.00005, 20, 60, 60, 7, 7),
                                 (Mat_<double>(2, 2) << 10.00003, 10, 50, 50)};
    const std::vector<Mat> p2 = {(Mat_<double>(2, 2) << 20, 20, 60, 60), (Mat_<double>(3, 2) << 30, 30, 70, 70, 8, 8),
                                 (Mat_<double>(2, 2) << 30, 30.00008, 71, 71)};
    const Mat frames = (Mat_<int>(3, 2) << 0, 1, 1, 2, 0, 2);
    const std::vector<Mat> masks = {Mat::ones(2, 1, CV_8U), (Mat_<uchar>(3, 1) << 1, 1, 0), Mat::ones(2, 1, CV_8U)};
    Mat f, t, u;
    const int n = buildTracks(p1, p2, frames, masks, f, t, u, 1e-3);
    ASSERT_EQ(n, 1);
    ASSERT_EQ(f.rows, 3);
    for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(f.at<int>(k), k);
        EXPECT_EQ(t.at<int>(k), 0);
        EXPECT_NEAR(u.at<double>(k, 0), 10.0 * (k + 1), 1e-3);
    }
    // Without the mask, the match (7,7) -> (8,8) of pair (1,2) is a second track of length 2.
    EXPECT_EQ(buildTracks(p1, p2, frames, noArray(), f, t, u, 1e-3), 2);
    // A tolerance of zero splits A's observations that differ by up to 8e-5 px: three tracks of two.
    EXPECT_EQ(buildTracks(p1, p2, frames, masks, f, t, u, 0.0), 3);
    EXPECT_EQ(f.rows, 6);
}

namespace {

// b - bTarget: a pull on the lens's b, for the validity rule's test.
struct PullB {
    double target;
    template <typename T>
    bool operator()(const T* ab, T* res) const
    {
        res[0] = ab[1] - T(target);
        return true;
    }
};

} // namespace

// The paper's lens in the adjustment stays a lens over the view field (the one rule, |b R^2| < 1 with theta(R) in
// (0, pi]): a pull of b to 3 / R^2 moves it up to the rule's edge and no further; without the rule's block it goes on.
TEST(BundleAdjustment, AnalyticReprojectionDerivativesMatchAutomaticOnes)
{
    // Poses of every angle (none, a tiny one, near a half turn, past it), lenses of both signs of b, points in front
    // and behind (a 190-degree lens sees past 90 degrees), one on the optical axis, with the view field's affine.
    RNG rng(11);
    const Matx22d Ainv(1.002, 0.003, -0.001, 0.998);
    const double scale = 1000.0;
    const Point2d centre(256.3, 255.1);
    int compared = 0;
    for (int trial = 0; trial < 400; ++trial) {
        const double angles[] = {0.0, 1e-9, 0.3, 1.5, CV_PI - 1e-3, 3.5};
        Vec3d rot = normalize(gaussianVec3(rng, 1.0)) * angles[trial % 6];
        const Vec3d C = gaussianVec3(rng, 0.5);
        const double lens[2] = {rng.uniform(4.0, 8.0), trial % 2 ? rng.uniform(-3.0, 0.0) : rng.uniform(0.0, 1.0)};
        Vec3d dir = normalize(gaussianVec3(rng, 1.0));
        if (trial % 50 == 7)
            dir = Vec3d(0, 0, 1); // on the axis of an unrotated camera
        const double depth = rng.uniform(0.5, 5.0), W = rng.uniform(0.2, 1.0);
        Matx33d R;
        Rodrigues(rot, R);
        // X - C W = R' dir depth W (homogeneous)
        const Vec3d Xw = (R.t() * dir) * (depth * W) + C * W;
        const double X[4] = {Xw[0], Xw[1], Xw[2], W};
        const Point2d u(rng.uniform(0.0, 512.0), rng.uniform(0.0, 512.0));
        const cv::omni::detail::AnalyticHeldCentreReprojection analytic(u, Ainv, scale, centre);
        const ceres::AutoDiffCostFunction<cv::omni::detail::HeldCentreReprojectionError, 2, 3, 3, 4, 2> automatic(
            new cv::omni::detail::HeldCentreReprojectionError(u, Ainv, scale, centre));
        const double* params[4] = {rot.val, C.val, X, lens};
        double ja[4][8], jb[4][8], ra[2], rb[2];
        double* pa[4] = {ja[0], ja[1], ja[2], ja[3]};
        double* pb[4] = {jb[0], jb[1], jb[2], jb[3]};
        const bool okA = analytic.Evaluate(params, ra, pa), okB = automatic.Evaluate(params, rb, pb);
        ASSERT_EQ(okA, okB) << "trial " << trial;
        if (!okA)
            continue;
        // The values: doubles against Jets' formula of the radius (radiusOfAngle), equal to rounding.
        EXPECT_NEAR(ra[0], rb[0], 1e-9 * std::max(std::abs(rb[0]), 1.0));
        EXPECT_NEAR(ra[1], rb[1], 1e-9 * std::max(std::abs(rb[1]), 1.0));
        const int sizes[4] = {3, 3, 4, 2};
        for (int b = 0; b < 4; ++b) {
            double big = 0;
            for (int k = 0; k < 2 * sizes[b]; ++k)
                big = std::max(big, std::abs(jb[b][k]));
            for (int k = 0; k < 2 * sizes[b]; ++k)
                EXPECT_NEAR(ja[b][k], jb[b][k], 1e-9 * std::max(big, 1.0)) << "trial " << trial << " block " << b;
        }
        ++compared;
    }
    EXPECT_GT(compared, 300);
}

TEST(BundleAdjustment, PaperLensStaysValidOverTheViewField)
{
    const double R = 0.48;
    for (bool rule : {true, false}) {
        double ab[2] = {3.0, 0.0};
        ceres::Problem problem;
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PullB, 1, 2>(new PullB{3.0 / (R * R)}), nullptr, ab);
        if (rule)
            problem.AddResidualBlock(new cv::omni::detail::PaperLensValidity(R), nullptr, ab);
        ceres::Solver::Options o;
        o.max_num_iterations = 200;
        ceres::Solver::Summary sum;
        ceres::Solve(o, &problem, &sum);
        const double bR2 = ab[1] * R * R;
        if (rule) {
            EXPECT_LT(bR2, 1.0);
            EXPECT_GT(bR2, 0.9);
            EXPECT_TRUE(OmniCamera(ab[0], ab[1], Point2d(500, 500), R * 1000, 190).b == ab[1]); // valid, no throw
        } else {
            EXPECT_NEAR(bR2, 3.0, 1e-6);
        }
    }
}

TEST(BundleAdjustment, NoiseFreeRecoversLensAndPosesExactly)
{
    const Sequence s = makeSequence(Motion::Turntable, 10, 0.0, 0.0, 11);
    Mat f, t, u;
    exactTracks(s, true, f, t, u);
    OmniCamera cam0;
    std::vector<Matx33d> R;
    std::vector<Vec3d> tr;
    perturbedStart(s, 5, cam0, R, tr);
    double maxErr0, med0;
    rayAngleErrorDeg(cam0, s.camera, maxErr0, med0);
    ASSERT_GT(maxErr0, 1.0); // the start is far enough to matter
    const BundleAdjustmentResult r = bundleAdjustOmni(f, t, u, cam0, R, tr);
    double maxErr, med;
    rayAngleErrorDeg(r.camera, s.camera, maxErr, med);
    EXPECT_LT(maxErr, 1e-4);
    EXPECT_LT(maxRelativeRotationErrorDeg(s, r.R_cw), 1e-4);
    EXPECT_LT(maxCentreError(s, r.R_cw, r.t_cw), 1e-5);
    EXPECT_LT(r.finalRms, 1e-4);
    EXPECT_GT(r.numInliers, 0.95 * f.rows); // tracks under minTriangulationAngle are left out
    EXPECT_GT(r.initialRms, 1.0);
    // threshold <= 0: after the pass with the lens held, one pass with the robust loss on every observation, the
    // lens free (it used to stop after the held pass and return the start's lens).
    BundleOptions noThreshold;
    noThreshold.threshold = 0;
    const BundleAdjustmentResult r0 = bundleAdjustOmni(f, t, u, cam0, R, tr, noThreshold);
    rayAngleErrorDeg(r0.camera, s.camera, maxErr, med);
    EXPECT_LT(maxErr, 1e-4);
    EXPECT_LT(r0.finalRms, 1e-4);
}

TEST(BundleAdjustment, CeresWarningsStayOffStderrWhereGlogIsNotSetUp)
{
    // This test program never initialises glog: Ceres' warnings on its own iterations ("Linear solver failure.
    // Failed to compute a finite step.", LOG(WARNING) inside Ceres) would reach stderr; errors still do.
    ASSERT_FALSE(google::IsGoogleLoggingInitialized());
    const Sequence s = makeSequence(Motion::Turntable, 4, 0.5, 0.0, 12);
    Mat f, t, u;
    exactTracks(s, true, f, t, u);
    const BundleAdjustmentResult r = bundleAdjustOmni(f, t, u, s.camera, s.R_cw, s.t_cw);
    ASSERT_GT(r.numInliers, 0);
    testing::internal::CaptureStderr();
    LOG(WARNING) << "a warning of the minimiser";
    LOG(ERROR) << "an error of the minimiser";
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_EQ(err.find("a warning of the minimiser"), std::string::npos) << err;
    EXPECT_NE(err.find("an error of the minimiser"), std::string::npos) << err;
}

TEST(BundleAdjustment, RaysPast90DegreesWith220DegreeLens)
{
    const Sequence s = makeSequence(Motion::Forward, 6, 0.0, 0.0, 12, 800, 220.0);
    Mat f, t, u;
    exactTracks(s, true, f, t, u);
    // Some observations must be past 90 degrees for the test to mean anything.
    int behind = 0;
    for (int k = 0; k < u.rows; ++k)
        behind += s.camera.theta(norm(Point2d(u.at<double>(k, 0), u.at<double>(k, 1)) - s.camera.center)) > CV_PI / 2;
    ASSERT_GT(behind, 100);
    OmniCamera cam0;
    std::vector<Matx33d> R;
    std::vector<Vec3d> tr;
    perturbedStart(s, 6, cam0, R, tr);
    const BundleAdjustmentResult r = bundleAdjustOmni(f, t, u, cam0, R, tr);
    double maxErr, med;
    rayAngleErrorDeg(r.camera, s.camera, maxErr, med);
    EXPECT_LT(maxErr, 1e-4);
    EXPECT_LT(maxRelativeRotationErrorDeg(s, r.R_cw), 1e-4);
    EXPECT_GT(r.numInliers, 0.95 * f.rows);
}

namespace {

struct TargetRun {
    double lensDeg, lensMedianDeg, rotDeg, oracleRotDeg, rms;
    int inliers, observations;
};

/** The many-view target's sequence: 10 views, 183 degrees, 1 px noise, 30 % outliers, general motion, from a perturbed truth.
trueMasks: tracks from the true-inlier matches only (what a perfect pairwise RANSAC keeps); otherwise from all
matches, the outliers inside the tracks. */
TargetRun runTarget(bool trueMasks)
{
    const Sequence s = makeSequence(Motion::General, 10, 1.0, 0.3, 13);
    std::vector<Mat> masks;
    for (const auto& in : s.inlier)
        masks.push_back(Mat(in, true));
    Mat f, t, u;
    if (trueMasks)
        buildTracks(s.points1, s.points2, noArray(), masks, f, t, u);
    else
        buildTracks(s.points1, s.points2, noArray(), noArray(), f, t, u);
    OmniCamera cam0;
    std::vector<Matx33d> R;
    std::vector<Vec3d> tr;
    perturbedStart(s, 7, cam0, R, tr, 0.5, 0.02);
    const BundleAdjustmentResult r = bundleAdjustOmni(f, t, u, cam0, R, tr);
    BundleOptions oracleParams;
    oracleParams.refineLens = false;
    const BundleAdjustmentResult o = bundleAdjustOmni(f, t, u, s.camera, R, tr, oracleParams);
    TargetRun run;
    rayAngleErrorDeg(r.camera, s.camera, run.lensDeg, run.lensMedianDeg);
    run.rotDeg = maxRelativeRotationErrorDeg(s, r.R_cw);
    run.oracleRotDeg = maxRelativeRotationErrorDeg(s, o.R_cw);
    run.rms = r.finalRms;
    run.inliers = r.numInliers;
    run.observations = f.rows;
    std::printf("[ BA 10 views 1px 30%% %s ] ray-angle max %.4f deg (median %.4f); relative rotation max %.4f deg, "
                "oracle (true lens) %.4f deg; rms %.3f px, %d/%d inliers\n", trueMasks ? "inlier tracks" : "all matches",
                run.lensDeg, run.lensMedianDeg, run.rotDeg, run.oracleRotDeg, run.rms, run.inliers, run.observations);
    return run;
}

} // namespace

TEST(BundleAdjustment, TargetWithInlierTracks)
{
    const TargetRun run = runTarget(true);
    EXPECT_LE(run.lensDeg, 0.1);
    EXPECT_LT(run.rotDeg, 0.15);
    EXPECT_LT(run.rotDeg, 1.5 * run.oracleRotDeg + 0.02);
    EXPECT_GT(run.rms, 0.8); // 1 px noise: the residual cannot be much below it
    EXPECT_LT(run.rms, 1.6);
}

TEST(BundleAdjustment, TargetWithOutliersInTracks)
{
    // The outlier matches inside the tracks (buildTracks on all matches, no pair masks): the thresholds and the
    // third view of minTrackLength = 3 must remove them.
    const TargetRun run = runTarget(false);
    EXPECT_LE(run.lensDeg, 0.1);
    EXPECT_LT(run.rotDeg, 0.15);
    EXPECT_LT(run.rotDeg, 1.5 * run.oracleRotDeg + 0.02);
}

TEST(BundleAdjustment, BadInput)
{
    const Sequence s = makeSequence(Motion::Turntable, 3, 0.0, 0.0, 14, 200);
    Mat f, t, u;
    exactTracks(s, true, f, t, u);
    const OmniCamera& cam = s.camera;
    expectThrowsWith([&] { bundleAdjustOmni(Mat(), Mat(), Mat(), cam, s.R_cw, s.t_cw); }, "observations");
    expectThrowsWith([&] { bundleAdjustOmni(f, t.rowRange(0, t.rows - 1), u, cam, s.R_cw, s.t_cw); }, "same length");
    Mat nanPix = u.clone();
    nanPix.at<double>(3, 1) = std::nan("");
    expectThrowsWith([&] { bundleAdjustOmni(f, t, nanPix, cam, s.R_cw, s.t_cw); }, "NaN");
    Mat badFrame = f.clone();
    badFrame.at<int>(0) = 7;
    expectThrowsWith([&] { bundleAdjustOmni(badFrame, t, u, cam, s.R_cw, s.t_cw); }, "poses");
    Mat negTrack = t.clone();
    negTrack.at<int>(0) = -1;
    expectThrowsWith([&] { bundleAdjustOmni(f, negTrack, u, cam, s.R_cw, s.t_cw); }, "non-negative");
    std::vector<Matx33d> badR = s.R_cw;
    badR[1] = badR[1] * 2.0;
    expectThrowsWith([&] { bundleAdjustOmni(f, t, u, cam, badR, s.t_cw); }, "pose 1");
    std::vector<Vec3d> shortT(s.t_cw.begin(), s.t_cw.end() - 1);
    expectThrowsWith([&] { bundleAdjustOmni(f, t, u, cam, s.R_cw, shortT); }, "t_cw");
    BundleOptions p;
    p.lossScale = 0;
    expectThrowsWith([&] { bundleAdjustOmni(f, t, u, cam, s.R_cw, s.t_cw, p); }, "lossScale");
    p = BundleOptions();
    p.minTrackLength = 1;
    expectThrowsWith([&] { bundleAdjustOmni(f, t, u, cam, s.R_cw, s.t_cw, p); }, "minTrackLength");
    const Mat oneFrame = Mat::zeros(f.rows, 1, CV_32S);
    expectThrowsWith([&] { bundleAdjustOmni(oneFrame, t, u, cam, s.R_cw, s.t_cw); }, "two frames");
    // Tracks of two views only (every pair its own points): nothing to adjust with minTrackLength 3, an error
    // rather than the initial estimate returned as adjusted.
    Mat twoViewTracks = t.clone();
    for (int k = 0; k < t.rows; ++k)
        twoViewTracks.at<int>(k) = 2 * t.at<int>(k) + (f.at<int>(k) == 2 ? 1 : 0);
    expectThrowsWith([&] { bundleAdjustOmni(f, twoViewTracks, u, cam, s.R_cw, s.t_cw); }, "no track has 3");
    expectThrowsWith([&] { buildTracks(std::vector<Mat>(), std::vector<Mat>(), noArray(), noArray(), f, t, u); },
                    "empty");
    expectThrowsWith([&] { buildTracks(s.points1, std::vector<Mat>{s.points2[0]}, noArray(), noArray(), f, t, u); },
                    "pairs");
    expectThrowsWith([&] { buildTracks(s.points1, s.points2, Mat(1, 2, CV_32S, Scalar(0)), noArray(), f, t, u); },
                    "pairFrames");
}


namespace {

/** Bundle adjustment of a noisy sequence (1 px, inlier tracks) from a perturbed truth, with params. */
BundleAdjustmentResult adjustNoisy(Motion motion, int frames, uint64_t seed, const BundleOptions& params,
                                   Sequence& s)
{
    s = makeSequence(motion, frames, 1.0, 0.0, seed, 500);
    std::vector<Mat> masks;
    for (const auto& in : s.inlier)
        masks.push_back(Mat(in, true));
    Mat f, t, u;
    buildTracks(s.points1, s.points2, noArray(), masks, f, t, u);
    OmniCamera cam0;
    std::vector<Matx33d> R;
    std::vector<Vec3d> tr;
    perturbedStart(s, seed + 1, cam0, R, tr, 0.5, 0.02);
    return bundleAdjustOmni(f, t, u, cam0, R, tr, params);
}

} // namespace

TEST(BundleAdjustment, LensStandardDeviationsMatchItsErrors)
{
    // Over 16 noisy sequences, the error of the view angle in units of the reported fovStdDev is a standard normal
    // when the covariance is right: its RMS near 1 (0.5-1.6 holds it with a wide margin for 16 draws), and the
    // largest ray-angle error over the view field within a few rayAngleStdDev.
    std::vector<double> z;
    int within = 0;
    for (int k = 0; k < 16; ++k) {
        Sequence s;
        const BundleAdjustmentResult r = adjustNoisy(Motion::General, 8, 300 + k, BundleOptions(), s);
        ASSERT_TRUE(std::isfinite(r.fovStdDev) && r.fovStdDev > 0) << r.fovStdDev;
        ASSERT_TRUE(std::isfinite(r.rayAngleStdDev) && r.rayAngleStdDev > 0) << r.rayAngleStdDev;
        EXPECT_GE(r.rayAngleStdDev, 0.5 * r.fovStdDev - 1e-12); // theta(R) is half the view angle
        EXPECT_GT(r.lensCovariance(0, 0), 0);
        EXPECT_NEAR(r.lensCovariance(0, 1), r.lensCovariance(1, 0), 1e-12 * std::abs(r.lensCovariance(0, 1)) + 1e-300);
        z.push_back((r.camera.fov - s.camera.fov) / r.fovStdDev);
        double maxErr, med;
        rayAngleErrorDeg(r.camera, s.camera, maxErr, med);
        within += maxErr <= 3 * r.rayAngleStdDev;
        std::printf("[ lens sd ] seed %d: view angle %+.4f deg, sd %.4f (z %+.2f); ray-angle error %.4f, sd %.4f\n",
                    300 + k, r.camera.fov - s.camera.fov, r.fovStdDev, z.back(), maxErr, r.rayAngleStdDev);
    }
    double ss = 0;
    for (double v : z)
        ss += v * v;
    const double rmsZ = std::sqrt(ss / z.size());
    std::printf("[ lens sd ] RMS z %.2f, ray-angle error within 3 sd in %d of 16\n", rmsZ, within);
    EXPECT_GT(rmsZ, 0.5);
    EXPECT_LT(rmsZ, 1.6);
    EXPECT_GE(within, 14);
}

TEST(BundleAdjustment, LensStandardDeviationsOfPriorsAndHeldLens)
{
    Sequence s;
    BundleOptions none;
    const BundleAdjustmentResult r0 = adjustNoisy(Motion::General, 6, 400, none, s);
    // A soft prior narrows the view angle towards its own sigma (never below what both give together).
    BundleOptions soft;
    soft.fovPrior = s.camera.fov;
    soft.fovPriorSigma = 0.05;
    const BundleAdjustmentResult r1 = adjustNoisy(Motion::General, 6, 400, soft, s);
    EXPECT_LT(r1.fovStdDev, r0.fovStdDev);
    EXPECT_LT(r1.fovStdDev, 0.05);
    EXPECT_GT(r1.fovStdDev, 1.0 / std::sqrt(1.0 / (0.05 * 0.05) + 1.0 / (r0.fovStdDev * r0.fovStdDev)) * 0.8);
    // An exact prior fixes the view angle: no uncertainty there, some inside.
    BundleOptions exact;
    exact.fovPrior = s.camera.fov;
    exact.fovPriorSigma = -1;
    const BundleAdjustmentResult r2 = adjustNoisy(Motion::General, 6, 400, exact, s);
    EXPECT_LT(r2.fovStdDev, 1e-6);
    EXPECT_GT(r2.rayAngleStdDev, 1e-4);
    // The lens held: nothing to report.
    BundleOptions held;
    held.refineLens = false;
    const BundleAdjustmentResult r3 = adjustNoisy(Motion::General, 6, 400, held, s);
    EXPECT_EQ(r3.fovStdDev, 0);
    EXPECT_EQ(r3.rayAngleStdDev, 0);
    EXPECT_EQ(cv::norm(r3.lensCovariance), 0);
    // A turntable observes the lens far worse than a general motion (the scale of theta trades against the rotation
    // angle), and the deviations say so.
    const BundleAdjustmentResult r4 = adjustNoisy(Motion::Turntable, 6, 400, none, s);
    std::printf("[ lens sd ] general %.4f deg, soft prior %.4f, exact %.2g (ray %.4f), turntable %.4f\n",
                r0.fovStdDev, r1.fovStdDev, r2.fovStdDev, r2.rayAngleStdDev, r4.fovStdDev);
    EXPECT_GT(r4.fovStdDev, 3 * r0.fovStdDev);
}
