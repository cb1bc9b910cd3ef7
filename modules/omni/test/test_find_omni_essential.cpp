// Tests of findOmniEssential on synthetic two-view data (omni_synthetic.hpp, fixed seeds): exactness on
// noise-free data of several lenses, the accuracy targets at 0.5 px and at
// 1 px noise (30 % outliers, medians over trials), the refinement against the paper's estimate, the methods,
// reproducibility, PROSAC, and the checks of bad input.
#include "expect_error.hpp"
#include "find_omni_essential.hpp"
#include "omni_synthetic.hpp"
#include "refine.hpp"
#include "opencv2/omni/essential.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <functional>
#include <numeric>
#include <string>
#include <vector>

using namespace cv;
using namespace cv::omni;
using omni_test::errorOf;
namespace od = cv::omni::detail;

namespace {

const double kR = 0.48; // view-field radius in model units (480 px)

OmniCamera lensCamera(double fov, double bR2) { return OmniCamera::fromFieldOfView(Point2d(640, 480), 480, fov, bR2 / (kR * kR)); }
OmniCamera priorOf(const OmniCamera& c) { return OmniCamera::fromViewField(c.center, c.radius, c.fov); }

struct Result {
    bool ok = false;
    double rayMax = 0, rayMedian = 0, rotation = 0, translation = 0, precision = 0, recall = 0;
    OmniCamera camera;
    Mat E, mask;
};

Result run(const omni_test::TwoViews& v, int method, double threshold, const OmniEssentialParams& params,
           od::OmniEssentialStats* stats = nullptr)
{
    Result r;
    r.E = od::findOmniEssentialImpl(v.x1, v.x2, priorOf(v.camera), r.camera, OmniEstimationMethod(method), 0.999, threshold, 10000,
                                    r.mask, params, stats);
    if (r.E.empty())
        return r;
    r.ok = true;
    omni_test::rayAngleErrorDeg(r.camera, v.camera, r.rayMax, r.rayMedian);
    Mat R, t, m = r.mask.clone();
    recoverOmniPose(r.E, v.x1, v.x2, r.camera, R, t, m);
    r.rotation = omni_test::rotationAngleDeg(Matx33d(R), v.R);
    r.translation = omni_test::angleDeg(Vec3d(t), v.t);
    int tp = 0, fp = 0, fn = 0;
    for (size_t i = 0; i < v.inlier.size(); ++i) {
        const bool in = r.mask.at<uchar>(static_cast<int>(i)) != 0;
        tp += in && v.inlier[i];
        fp += in && !v.inlier[i];
        fn += !in && v.inlier[i];
    }
    r.precision = tp + fp > 0 ? static_cast<double>(tp) / (tp + fp) : 0;
    r.recall = tp + fn > 0 ? static_cast<double>(tp) / (tp + fn) : 0;
    return r;
}

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

} // namespace

TEST(FindOmniEssential, NoiseFreeDataGivesTheExactLensAndPose)
{
    // Lenses of 183 and 220 degrees, b R^2 from -0.2 to 0.2, with and without refinement (without: the paper's
    // algorithm, exact through the re-linearised least squares).
    int seed = 1;
    for (double fov : {183.0, 220.0})
        for (double bR2 : {-0.2, 0.0, 0.2})
            for (bool refine : {true, false}) {
                const omni_test::TwoViews v = omni_test::makeTwoViews(lensCamera(fov, bR2), 200, 0.0, 0.0, seed++);
                OmniEssentialParams params;
                params.seed = 3;
                params.refine = refine;
                const Result r = run(v, OMNI_RANSAC, 1.0, params);
                ASSERT_TRUE(r.ok) << fov << " " << bR2 << " " << refine;
                EXPECT_LT(r.rayMax, 0.01) << fov << " " << bR2 << " " << refine;
                EXPECT_LT(r.rotation, 0.01) << fov << " " << bR2 << " " << refine;
                EXPECT_LT(r.translation, 0.01) << fov << " " << bR2 << " " << refine;
                EXPECT_EQ(r.precision, 1.0);
                EXPECT_EQ(r.recall, 1.0);
                EXPECT_NEAR(r.camera.fov, fov, 0.01);
                EXPECT_NEAR(r.camera.theta(r.camera.radius) * 360.0 / CV_PI, r.camera.fov, 1e-9);
            }
}

TEST(FindOmniEssential, NoiseFreeDataWithOutliersGivesTheBestScoreNearTheTruth)
{
    // With 20 % outliers the MSAC optimum is not always the truth: an outlier near the rim, where the residual is
    // most sensitive to the lens, can be brought within the threshold (1 px) by changing the lens a little,
    // which saves more of its truncated cost than the 160 inliers' small residuals add (measured: in about one
    // seed in six, e.g. 220 degrees, b R^2 = 0.2: score 39.71 against the truth's 40.00, fov 220.48). The
    // estimator must find a score no worse than the truth's, and stay near it. The final refinement's
    // leave-one-out test rejects such an outlier (the fit without it predicts a residual above the threshold)
    // and refits; at 220 degrees, b R^2 = 0.2 the refit on exactly the 160 inliers has a cost of ~1e-25 px^2 and
    // is still 0.31 deg from the true lens (this motion leaves the lens nearly unobserved there: exact fits
    // differ by that much), hence 0.35.
    int seed = 1;
    for (double fov : {183.0, 220.0})
        for (double bR2 : {-0.2, 0.0, 0.2}) {
            const omni_test::TwoViews v = omni_test::makeTwoViews(lensCamera(fov, bR2), 200, 0.2, 0.0, 2 * seed++ - 1);
            OmniEssentialParams params;
            params.seed = 3;
            od::OmniEssentialStats st;
            const Result r = run(v, OMNI_RANSAC, 1.0, params, &st);
            ASSERT_TRUE(r.ok) << fov << " " << bR2;
            const OmniCamera& cam = v.camera;
            std::vector<od::PolarPoint> p1, p2;
            for (size_t i = 0; i < v.x1.size(); ++i) {
                p1.push_back(od::polarOf((v.x1[i].x - cam.center.x) / cam.scale, (v.x1[i].y - cam.center.y) / cam.scale));
                p2.push_back(od::polarOf((v.x2[i].x - cam.center.x) / cam.scale, (v.x2[i].y - cam.center.y) / cam.scale));
            }
            const int n = static_cast<int>(p1.size());
            std::vector<double> r2(n);
            const Matx33d tx(0, -v.t[2], v.t[1], v.t[2], 0, -v.t[0], -v.t[1], v.t[0], 0);
            od::lensPoseResiduals2(p1.data(), p2.data(), n, cam.a, cam.b, tx * v.R, cam.scale, r2.data());
            double truthScore = 0;
            for (double e : r2)
                truthScore += std::min(e, 1.0);
            EXPECT_LE(st.scoreAfterRefine, truthScore + 1e-6) << fov << " " << bR2;
            EXPECT_LT(r.rayMax, 0.35) << fov << " " << bR2;
            EXPECT_LT(r.rotation, 0.05) << fov << " " << bR2;
            EXPECT_LT(r.translation, 0.3) << fov << " " << bR2;
            EXPECT_GE(r.precision, 0.98) << fov << " " << bR2;
            EXPECT_GE(r.recall, 0.99) << fov << " " << bR2;
            std::printf("[ noise-free, 20 %% outliers, %.0f deg, bR^2 %+.1f ] score %.3f (truth %.3f), ray %.4f deg\n",
                        fov, bR2, st.scoreAfterRefine, truthScore, r.rayMax);
        }
}

TEST(FindOmniEssential, TargetsAtHalfPixelNoiseAndThirtyPercentOutliers)
{
    // 300 correspondences, 0.5 px noise, 30 % outliers, threshold 1 px, medians over 9 trials: ray-angle error
    // (median over the view field) < 2 deg, R < 0.5 deg, precision > 97 %, recall > 80 %, for the paper's estimate
    // and the refined one. Medians, as the targets are stated: the paper's estimate (no local optimisation) keeps the
    // best minimal model, whose recall at a 1 px threshold spreads from 0.74 to 0.95 over seeds (40 trials: median
    // 0.85, 7 trials at or below 0.80).
    const int trials = 9;
    for (bool refine : {false, true}) {
        std::vector<double> ray, rot, prec, rec;
        for (int trial = 0; trial < trials; ++trial) {
            const omni_test::TwoViews v = omni_test::makeTwoViews(lensCamera(183, -0.15), 300, 0.3, 0.5, 40 + trial);
            OmniEssentialParams params;
            params.seed = trial;
            params.refine = refine;
            const Result r = run(v, OMNI_RANSAC, 1.0, params);
            ASSERT_TRUE(r.ok) << refine << " " << trial;
            ray.push_back(r.rayMedian);
            rot.push_back(r.rotation);
            prec.push_back(r.precision);
            rec.push_back(r.recall);
        }
        std::printf("[ 0.5 px, %s ] medians over %d trials: ray %.3f deg, R %.3f deg, precision %.3f, recall %.3f\n",
                    refine ? "refined" : "paper  ", trials, median(ray), median(rot), median(prec), median(rec));
        EXPECT_LT(median(ray), 2.0) << refine;
        EXPECT_LT(median(rot), 0.5) << refine;
        EXPECT_GT(median(prec), 0.97) << refine;
        EXPECT_GT(median(rec), 0.80) << refine;
    }
}

TEST(FindOmniEssential, TargetsAtOnePixelNoiseAndRefinedBeatsThePaper)
{
    // 183 degrees, 300 correspondences, 1 px noise, 30 % outliers, threshold 3 px (3 sigma), medians over
    // 9 trials. Targets: ray-angle error over the view field (the largest over all radii)
    // <= 0.5 deg, rotation <= 0.2 deg, translation direction <= 1 deg, precision >= 99 %, recall >= 95 %.
    std::vector<double> ray[2], rot[2], tra[2], prec[2], rec[2], oracleRot, oracleTra;
    const int trials = 9;
    for (int trial = 0; trial < trials; ++trial) {
        const omni_test::TwoViews v = omni_test::makeTwoViews(lensCamera(183, -0.15), 300, 0.3, 1.0, 100 + trial);
        {
            // The floor: the true lens given, the pose estimated robustly (8-point MSAC + LO of the pose).
            Mat mask, R, t;
            od::LoopSettings ro;
            ro.threshold = 3.0;
            ro.seed = trial;
            const Mat E = od::findEssentialKnownLens(v.x1, v.x2, v.camera, cv::omni::OMNI_RANSAC, ro, false, mask, nullptr);
            ASSERT_FALSE(E.empty());
            recoverOmniPose(E, v.x1, v.x2, v.camera, R, t, mask);
            oracleRot.push_back(omni_test::rotationAngleDeg(Matx33d(R), v.R));
            oracleTra.push_back(omni_test::angleDeg(Vec3d(t), v.t));
        }
        for (int refine = 0; refine < 2; ++refine) {
            OmniEssentialParams params;
            params.seed = trial;
            params.refine = refine != 0;
            const Result r = run(v, OMNI_RANSAC, 3.0, params);
            ASSERT_TRUE(r.ok);
            ray[refine].push_back(r.rayMax);
            rot[refine].push_back(r.rotation);
            tra[refine].push_back(r.translation);
            prec[refine].push_back(r.precision);
            rec[refine].push_back(r.recall);
        }
    }
    for (int refine = 0; refine < 2; ++refine)
        std::printf("[ 1 px ] %s: median ray-angle error (max over field) %.3f deg, rotation %.3f deg, "
                    "translation %.3f deg, precision %.4f, recall %.4f\n",
                    refine ? "refined" : "paper  ", median(ray[refine]), median(rot[refine]), median(tra[refine]),
                    median(prec[refine]), median(rec[refine]));
    std::printf("[ 1 px ] oracle (true lens): rotation %.3f deg, translation %.3f deg\n", median(oracleRot),
                median(oracleTra));
    EXPECT_LE(median(ray[1]), 0.5);
    EXPECT_LE(median(rot[1]), 0.2);
    EXPECT_LE(median(tra[1]), 1.0);
    EXPECT_GE(median(prec[1]), 0.99);
    EXPECT_GE(median(rec[1]), 0.95);
    // The refinement beats the paper's estimate.
    EXPECT_LT(median(ray[1]), median(ray[0]));
    EXPECT_LT(median(rot[1]), median(rot[0]));
    EXPECT_LT(median(tra[1]), median(tra[0]));
}

TEST(FindOmniEssential, FieldOfViewPriorPinsTheRim)
{
    // The data of the 1 px targets test. Two views leave the scale of theta weakly observed, and the largest ray-angle
    // error is at the rim: the prior of camera0.fov (here the true view angle) pins it.
    std::vector<double> ray[3]; // no prior, 1 degree, exact
    const double sigmas[3] = {0.0, 1.0, -1.0};
    for (int trial = 0; trial < 9; ++trial) {
        const omni_test::TwoViews v = omni_test::makeTwoViews(lensCamera(183, -0.15), 300, 0.3, 1.0, 100 + trial);
        for (int k = 0; k < 3; ++k) {
            OmniEssentialParams params;
            params.seed = trial;
            params.fovPriorSigma = sigmas[k];
            const Result r = run(v, OMNI_RANSAC, 3.0, params);
            ASSERT_TRUE(r.ok);
            ray[k].push_back(r.rayMax);
            if (sigmas[k] < 0) { // exact: theta(radius) = fov / 2, only b refined
                EXPECT_NEAR(r.camera.fov, 183.0, 1e-9) << trial;
            }
        }
    }
    std::printf("[ fov prior ] median ray-angle error (max over field): no prior %.3f, 1 deg %.3f, exact %.3f deg\n",
                median(ray[0]), median(ray[1]), median(ray[2]));
    EXPECT_LT(median(ray[1]), median(ray[0]));
    EXPECT_LT(median(ray[2]), median(ray[1]));

    // A prior 3 degrees off the truth: a tight one moves the estimate to it when it is not tested against the
    // images (fovPriorCheck = 0); tested, it contradicts them by far more than 3 standard deviations and is
    // dropped (the images say 183); the exact one is never tested.
    const omni_test::TwoViews v = omni_test::makeTwoViews(lensCamera(183, -0.15), 300, 0.3, 1.0, 100);
    OmniCamera prior = priorOf(v.camera);
    prior.fov = 186.0;
    double fov[4];
    const double offSigmas[4] = {0.0, 0.05, 0.05, -1.0};
    const double checks[4] = {3.0, 0.0, 3.0, 3.0};
    for (int k = 0; k < 4; ++k) {
        OmniEssentialParams params;
        params.fovPriorSigma = offSigmas[k];
        params.fovPriorCheck = checks[k];
        OmniCamera cam;
        Mat mask;
        ASSERT_FALSE(findOmniEssential(v.x1, v.x2, prior, cam, OMNI_RANSAC, 0.999, 3.0, 10000, mask, params).empty());
        fov[k] = cam.fov;
    }
    EXPECT_GT(std::abs(fov[0] - 186.0), 1.0); // the images say 183
    EXPECT_LT(std::abs(fov[1] - 186.0), 0.2);
    std::printf("[ fov prior 3 deg off ] view angle: no prior %.3f, tight prior unchecked %.3f, checked %.3f deg\n",
                fov[0], fov[1], fov[2]);
    // Dropped: the refinement without the prior, from the prior's result (measured 182.67 against 182.35 from the
    // robust loop's start).
    EXPECT_LT(std::abs(fov[2] - 183.0), 1.0);
    EXPECT_GT(std::abs(fov[2] - 186.0), 2.0);
    EXPECT_NEAR(fov[3], 186.0, 1e-9);
    // The prior belongs to the refinement: the paper's estimate ignores it.
    OmniEssentialParams paper, paperPrior;
    paper.refine = paperPrior.refine = false;
    paperPrior.fovPriorSigma = 0.05;
    OmniCamera c1, c2;
    Mat m1, m2;
    const Mat E1 = findOmniEssential(v.x1, v.x2, prior, c1, OMNI_RANSAC, 0.999, 3.0, 10000, m1, paper);
    const Mat E2 = findOmniEssential(v.x1, v.x2, prior, c2, OMNI_RANSAC, 0.999, 3.0, 10000, m2, paperPrior);
    EXPECT_EQ(c1.a, c2.a);
    EXPECT_EQ(c1.b, c2.b);
    EXPECT_EQ(norm(E1, E2, NORM_INF), 0.0);
}

TEST(FindOmniEssential, LeastSquaresAndLmeds)
{
    // LEAST_SQUARES (no robust loop) is exact on clean noise-free data; LMEDS copes with 30 % outliers.
    {
        const omni_test::TwoViews v = omni_test::makeTwoViews(lensCamera(183, -0.1), 150, 0.0, 0.0, 7);
        OmniEssentialParams params;
        params.refine = false;
        const Result r = run(v, OMNI_LEAST_SQUARES, 1.0, params);
        ASSERT_TRUE(r.ok);
        EXPECT_LT(r.rayMax, 0.01);
        EXPECT_LT(r.rotation, 0.01);
        EXPECT_EQ(r.recall, 1.0);
    }
    {
        const omni_test::TwoViews v = omni_test::makeTwoViews(lensCamera(183, -0.1), 300, 0.3, 0.5, 8);
        OmniEssentialParams params;
        const Result r = run(v, OMNI_LMEDS, 1.0, params);
        ASSERT_TRUE(r.ok);
        EXPECT_LT(r.rayMax, 1.0);
        EXPECT_LT(r.rotation, 0.5);
        EXPECT_GT(r.precision, 0.97);
        EXPECT_GT(r.recall, 0.9);
    }
}

TEST(FindOmniEssential, WithoutThePretestAndWithOnlyThePretest)
{
    // pretest9 = false: the 15-point RANSAC on all points from the prior lens (a0, 0).
    {
        const omni_test::TwoViews v = omni_test::makeTwoViews(lensCamera(183, -0.1), 200, 0.1, 0.5, 14);
        OmniEssentialParams params;
        params.pretest9 = false;
        od::OmniEssentialStats stats;
        const Result r = run(v, OMNI_RANSAC, 1.5, params, &stats);
        ASSERT_TRUE(r.ok);
        EXPECT_EQ(stats.stage9.iterations, 0);
        EXPECT_GT(stats.stage15.iterations, 0);
        EXPECT_LT(r.rayMax, 1.0);
        EXPECT_LT(r.rotation, 0.5);
        EXPECT_GT(r.precision, 0.97);
    }
    // 12 correspondences: too few for the 15-point stage, the 9-point pre-test alone gives the lens.
    {
        const omni_test::TwoViews v = omni_test::makeTwoViews(lensCamera(183, -0.1), 12, 0.0, 0.0, 15);
        OmniEssentialParams params;
        od::OmniEssentialStats stats;
        const Result r = run(v, OMNI_RANSAC, 1.0, params, &stats);
        ASSERT_TRUE(r.ok);
        EXPECT_EQ(stats.stage15.iterations, 0);
        EXPECT_LT(r.rayMax, 0.05);
        EXPECT_EQ(r.recall, 1.0);
    }
}

TEST(FindOmniEssential, SameSeedSameResult)
{
    const omni_test::TwoViews v = omni_test::makeTwoViews(lensCamera(183, -0.15), 200, 0.3, 0.5, 9);
    OmniEssentialParams params;
    params.seed = 42;
    const Result a = run(v, OMNI_RANSAC, 1.0, params), b = run(v, OMNI_RANSAC, 1.0, params);
    ASSERT_TRUE(a.ok && b.ok);
    EXPECT_EQ(norm(a.E, b.E, NORM_INF), 0.0);
    EXPECT_EQ(norm(a.mask, b.mask, NORM_INF), 0.0);
    EXPECT_EQ(a.camera.a, b.camera.a);
    EXPECT_EQ(a.camera.b, b.camera.b);
}

TEST(FindOmniEssential, PermutingTheCorrespondencesPermutesTheMaskAndChangesNoBit)
{
    // The estimate is computed in a canonical order of the correspondences (by match score when given, then by
    // the coordinates), so the order they are given in does not matter: RANSAC, LMEDS, LEAST_SQUARES, PROSAC.
    const omni_test::TwoViews v = omni_test::makeTwoViews(lensCamera(190, -0.1), 150, 0.25, 0.3, 17);
    const int n = static_cast<int>(v.x1.size());
    std::vector<int> perm(n);
    std::iota(perm.begin(), perm.end(), 0);
    RNG rng(5);
    for (int i = n - 1; i > 0; --i)
        std::swap(perm[i], perm[rng.uniform(0, i + 1)]);
    std::vector<double> scores(n), permutedScores(n);
    for (int i = 0; i < n; ++i)
        scores[i] = (v.inlier[i] ? 1.0 : 0.0) + 0.1 * (i % 7); // ties on purpose
    for (int k = 0; k < n; ++k)
        permutedScores[k] = scores[perm[k]];
    for (int method : {int(OMNI_RANSAC), int(OMNI_LMEDS), int(OMNI_LEAST_SQUARES), -1}) {
        OmniEssentialParams params, paramsPermuted;
        params.seed = paramsPermuted.seed = 7;
        if (method == -1) {
            params.matchScores = scores;
            paramsPermuted.matchScores = permutedScores;
        }
        const int m = method == -1 ? int(OMNI_RANSAC) : method;
        // LEAST_SQUARES has no robust loop: outlier-free data.
        const omni_test::TwoViews data = m == OMNI_LEAST_SQUARES ? omni_test::makeTwoViews(lensCamera(190, -0.1), n, 0, 0.3, 17) : v;
        omni_test::TwoViews dataPermuted = data;
        for (int k = 0; k < n; ++k) {
            dataPermuted.x1[k] = data.x1[perm[k]];
            dataPermuted.x2[k] = data.x2[perm[k]];
        }
        const Result a = run(data, m, 1.0, params), b = run(dataPermuted, m, 1.0, paramsPermuted);
        ASSERT_TRUE(a.ok && b.ok) << method;
        EXPECT_EQ(norm(a.E, b.E, NORM_INF), 0.0) << method;
        EXPECT_EQ(a.camera.a, b.camera.a) << method;
        EXPECT_EQ(a.camera.b, b.camera.b) << method;
        for (int k = 0; k < n; ++k)
            ASSERT_EQ(a.mask.at<uchar>(perm[k]), b.mask.at<uchar>(k)) << method << " " << k;
    }
}

TEST(FindOmniEssential, ProsacOrderingNeedsFewerSamples)
{
    // Match scores that rank the true correspondences first: PROSAC finds the model in fewer samples.
    const omni_test::TwoViews v = omni_test::makeTwoViews(lensCamera(183, -0.15), 300, 0.5, 0.5, 10);
    OmniEssentialParams uniform, prosac;
    uniform.seed = prosac.seed = 5;
    RNG rng(3);
    for (uchar in : v.inlier)
        prosac.matchScores.push_back((in ? 1.0 : 0.0) + rng.uniform(0.0, 0.8));
    od::OmniEssentialStats su, sp;
    const Result ru = run(v, OMNI_RANSAC, 1.0, uniform, &su), rp = run(v, OMNI_RANSAC, 1.0, prosac, &sp);
    ASSERT_TRUE(ru.ok && rp.ok);
    EXPECT_LT(rp.rotation, 0.5);
    EXPECT_GT(rp.precision, 0.97);
    EXPECT_GT(rp.recall, 0.9);
    EXPECT_LT(sp.stage9.iterations, su.stage9.iterations);
}

TEST(FindOmniEssential, PointsTheModelCannotMapAreOutliers)
{
    // Points far outside the view field (beyond where the division lens is defined) are outliers, not errors.
    omni_test::TwoViews v = omni_test::makeTwoViews(lensCamera(183, 0.2), 200, 0.0, 0.0, 11);
    for (int i = 0; i < 10; ++i)
        v.x1[i] = v.camera.center + Point2d(5000.0 + i, -3000.0);
    OmniEssentialParams params;
    const Result r = run(v, OMNI_RANSAC, 1.0, params);
    ASSERT_TRUE(r.ok);
    for (int i = 0; i < 10; ++i)
        EXPECT_EQ(r.mask.at<uchar>(i), 0);
    EXPECT_LT(r.rayMax, 0.01);
}

TEST(FindOmniEssential, FailureGivesAnEmptyMatrix)
{
    // Pure noise: nothing consistent; an empty E, an all-zero mask and camera = camera0, never a throw.
    const omni_test::TwoViews v = omni_test::makeTwoViews(lensCamera(183, 0.0), 40, 1.0, 0.0, 12);
    OmniCamera cam;
    Mat mask;
    OmniEssentialParams params;
    const OmniCamera prior = priorOf(v.camera);
    const Mat E = findOmniEssential(v.x1, v.x2, prior, cam, OMNI_RANSAC, 0.99, 0.01, 200, mask, params);
    EXPECT_TRUE(E.empty());
    ASSERT_EQ(mask.rows, 40);
    EXPECT_EQ(countNonZero(mask), 0);
    EXPECT_EQ(cam.a, prior.a);
    EXPECT_EQ(cam.b, prior.b);
}

TEST(FindOmniEssential, BadInputThrowsWithAClearMessage)
{
    const omni_test::TwoViews v = omni_test::makeTwoViews(lensCamera(183, 0.0), 30, 0.0, 0.0, 13);
    const OmniCamera prior = priorOf(v.camera);
    OmniCamera cam;
    auto call = [&](InputArray p1, InputArray p2, const OmniCamera& c0, int method, double prob, double thr,
                    int iters, const OmniEssentialParams& params) {
        return errorOf([&] { findOmniEssential(p1, p2, c0, cam, OmniEstimationMethod(method), prob, thr, iters, noArray(),
                                           params); });
    };
    const OmniEssentialParams P;
    auto has = [](const std::string& msg, const char* text) {
        return msg.find(text) != std::string::npos ? ::testing::AssertionSuccess()
                                                   : ::testing::AssertionFailure() << "message: " << msg;
    };
    std::vector<Point2d> few(v.x1.begin(), v.x1.begin() + 8), few2(v.x2.begin(), v.x2.begin() + 8);
    EXPECT_TRUE(has(call(few, few2, prior, OMNI_RANSAC, 0.99, 1, 100, P), "at least 9 correspondences"));
    std::vector<Point2d> twelve(v.x1.begin(), v.x1.begin() + 12), twelve2(v.x2.begin(), v.x2.begin() + 12);
    EXPECT_TRUE(has(call(twelve, twelve2, prior, OMNI_LEAST_SQUARES, 0.99, 1, 100, P), "at least 15 correspondences"));
    OmniEssentialParams noPretest;
    noPretest.pretest9 = false;
    EXPECT_TRUE(has(call(twelve, twelve2, prior, OMNI_RANSAC, 0.99, 1, 100, noPretest), "at least 15 correspondences"));
    EXPECT_TRUE(has(call(std::vector<Point2d>(), std::vector<Point2d>(), prior, OMNI_RANSAC, 0.99, 1, 100, P),
                    "at least 9 correspondences"));
    std::vector<Point2d> shorter(v.x2.begin(), v.x2.end() - 1);
    EXPECT_TRUE(has(call(v.x1, shorter, prior, OMNI_RANSAC, 0.99, 1, 100, P), "same number of points"));
    std::vector<Point2d> nan = v.x1;
    nan[3].x = NAN;
    EXPECT_TRUE(has(call(nan, v.x2, prior, OMNI_RANSAC, 0.99, 1, 100, P), "NaN or infinite"));
    std::vector<Point2d> inf = v.x2;
    inf[5].y = INFINITY;
    EXPECT_TRUE(has(call(v.x1, inf, prior, OMNI_RANSAC, 0.99, 1, 100, P), "NaN or infinite"));
    EXPECT_TRUE(has(call(Mat(30, 3, CV_64F, Scalar(1)), v.x2, prior, OMNI_RANSAC, 0.99, 1, 100, P), "N x 2"));
    EXPECT_TRUE(has(call(Mat(30, 2, CV_32S, Scalar(1)), v.x2, prior, OMNI_RANSAC, 0.99, 1, 100, P), "float32 or float64"));
    // Accepted layouts: N x 2 float32 and N x 1 x 2 float64.
    Mat f32, c2;
    Mat(v.x1).reshape(1).convertTo(f32, CV_32F);
    Mat(v.x2).copyTo(c2);
    EXPECT_EQ(call(f32, c2, prior, OMNI_RANSAC, 0.99, 1, 100, P), "no exception");
    OmniCamera badRadius = prior;
    badRadius.radius = 0;
    EXPECT_TRUE(has(call(v.x1, v.x2, badRadius, OMNI_RANSAC, 0.99, 1, 100, P), "radius must be positive"));
    badRadius.radius = -5;
    EXPECT_TRUE(has(call(v.x1, v.x2, badRadius, OMNI_RANSAC, 0.99, 1, 100, P), "radius must be positive"));
    for (double fov : {0.0, -10.0, 360.0, 400.0}) {
        OmniCamera badFov = prior;
        badFov.fov = fov;
        EXPECT_TRUE(has(call(v.x1, v.x2, badFov, OMNI_RANSAC, 0.99, 1, 100, P), "fov must be in (0, 360)"));
    }
    OmniCamera badCentre = prior;
    badCentre.center.x = NAN;
    EXPECT_TRUE(has(call(v.x1, v.x2, badCentre, OMNI_RANSAC, 0.99, 1, 100, P), "center must be finite"));
    OmniCamera badAffine = prior;
    badAffine.affine = Matx22d(1, 2, 2, 4);
    EXPECT_TRUE(has(call(v.x1, v.x2, badAffine, OMNI_RANSAC, 0.99, 1, 100, P), "affine"));
    for (double prob : {0.0, 1.0, -0.5, 1.5, double(NAN)})
        EXPECT_TRUE(has(call(v.x1, v.x2, prior, OMNI_RANSAC, prob, 1, 100, P), "RobustOptions.confidence (prob) must be in (0, 1)"));
    // 0 is THRESHOLD_AUTO (test_adaptive_threshold.cpp); every other value must be a positive number of pixels.
    for (double thr : {-1.0, -1e-300, double(NAN), double(INFINITY), -double(INFINITY)})
        EXPECT_TRUE(has(call(v.x1, v.x2, prior, OMNI_RANSAC, 0.99, thr, 100, P), "threshold must be a positive"));
    EXPECT_TRUE(has(call(v.x1, v.x2, prior, OMNI_RANSAC, 0.99, 1, 0, P), "RobustOptions.maxIterations (maxIters) must be >= 1"));
    EXPECT_TRUE(has(call(v.x1, v.x2, prior, 3, 0.99, 1, 100, P), "method must be OMNI_RANSAC"));
    for (double sigma : {double(NAN), double(INFINITY), -double(INFINITY)}) {
        OmniEssentialParams badPrior;
        badPrior.fovPriorSigma = sigma;
        EXPECT_TRUE(has(call(v.x1, v.x2, prior, OMNI_RANSAC, 0.99, 1, 100, badPrior), "fovPriorSigma must be finite"));
    }
    for (double check : {-1.0, double(NAN), double(INFINITY)}) {
        OmniEssentialParams badCheck;
        badCheck.fovPriorCheck = check;
        EXPECT_TRUE(has(call(v.x1, v.x2, prior, OMNI_RANSAC, 0.99, 1, 100, badCheck), "fovPriorCheck must be >= 0"));
    }
    for (double sigma : {1e-7, 1e-300}) {
        OmniEssentialParams tiny;
        tiny.fovPriorSigma = sigma;
        EXPECT_TRUE(has(call(v.x1, v.x2, prior, OMNI_RANSAC, 0.99, 1, 100, tiny), "too small to weigh"));
    }
    OmniEssentialParams badTol;
    badTol.fovTolerance = 0;
    EXPECT_TRUE(has(call(v.x1, v.x2, prior, OMNI_RANSAC, 0.99, 1, 100, badTol), "fovTolerance"));
    OmniEssentialParams badRelin;
    badRelin.relinearizeIters = -1;
    EXPECT_TRUE(has(call(v.x1, v.x2, prior, OMNI_RANSAC, 0.99, 1, 100, badRelin), "relinearizeIters"));
    OmniEssentialParams badScores;
    badScores.matchScores.assign(5, 1.0);
    EXPECT_TRUE(has(call(v.x1, v.x2, prior, OMNI_RANSAC, 0.99, 1, 100, badScores), "matchScores"));
    badScores.matchScores.assign(v.x1.size(), 1.0);
    badScores.matchScores[2] = NAN;
    EXPECT_TRUE(has(call(v.x1, v.x2, prior, OMNI_RANSAC, 0.99, 1, 100, badScores), "matchScores contains NaN"));
}
