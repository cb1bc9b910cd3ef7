// Tests of the Levenberg-Marquardt refinement of (a, b, R, t) (refine.cpp).
#include "omni_synthetic.hpp"
#include "refine.hpp"
#include "sequence_synthetic.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <vector>

using namespace cv;
using namespace cv::omni;
namespace od = cv::omni::detail;

namespace {

struct Data {
    omni_test::TwoViews v;
    std::vector<od::PolarPoint> x1, x2;
};

Data make(double bR2, double outliers, double sigma, uint64_t seed)
{
    Data d;
    d.v = omni_test::makeTwoViews(OmniCamera::fromFieldOfView(Point2d(640, 480), 480, 183, bR2 / (0.48 * 0.48)), 300,
                                  outliers, sigma, seed);
    for (size_t i = 0; i < d.v.x1.size(); ++i) {
        d.x1.push_back(od::polarOf((d.v.x1[i].x - 640) / 1000.0, (d.v.x1[i].y - 480) / 1000.0));
        d.x2.push_back(od::polarOf((d.v.x2[i].x - 640) / 1000.0, (d.v.x2[i].y - 480) / 1000.0));
    }
    return d;
}

od::RefineSettings options(double threshold)
{
    od::RefineSettings o;
    o.threshold = threshold;
    o.viewRadius = 0.48;
    return o;
}

double rayError(const od::LensPose& m, const OmniCamera& truth)
{
    OmniCamera c = truth;
    c.a = m.a;
    c.b = m.b;
    double mx, md;
    omni_test::rayAngleErrorDeg(c, truth, mx, md);
    return mx;
}

od::LensPose perturbed(const omni_test::TwoViews& v, double da, double db, double rotDeg, double tDeg)
{
    od::LensPose m;
    m.a = v.camera.a + da;
    m.b = v.camera.b + db;
    m.R = omni_test::rotationFromAxisAngle(Vec3d(0.3, -0.5, 0.8) * (rotDeg * CV_PI / 180.0 / norm(Vec3d(0.3, -0.5, 0.8)))) * v.R;
    m.t = omni_test::rotationFromAxisAngle(Vec3d(0.9, 0.1, -0.3) * (tDeg * CV_PI / 180.0 / norm(Vec3d(0.9, 0.1, -0.3)))) * v.t;
    return m;
}

} // namespace

TEST(RefineLensPose, ConvergesToTheTruthOnNoiseFreeData)
{
    for (double bR2 : {-0.2, 0.0, 0.15}) {
        Data d = make(bR2, 0.3, 0.0, 50);
        od::LensPose m = perturbed(d.v, 0.05, -0.1, 0.5, 2.0);
        // Start from the true inliers plus some outliers: the re-selection has to remove them.
        std::vector<uchar> in(d.v.inlier.begin(), d.v.inlier.end());
        for (int i = 0; i < 20; ++i)
            in[i] = 1;
        od::refineLensPose(d.x1.data(), d.x2.data(), static_cast<int>(d.x1.size()), m, in, options(2.0));
        EXPECT_LT(rayError(m, d.v.camera), 0.01) << bR2;
        EXPECT_LT(omni_test::rotationAngleDeg(m.R, d.v.R), 0.01) << bR2;
        EXPECT_LT(std::min(omni_test::angleDeg(m.t, d.v.t), omni_test::angleDeg(-m.t, d.v.t)), 0.01) << bR2;
        int wrong = 0;
        for (size_t i = 0; i < in.size(); ++i)
            wrong += in[i] != d.v.inlier[i];
        EXPECT_LE(wrong, 2) << bR2; // an outlier may fall within 2 px of its epipolar curve by chance
    }
}

TEST(RefineLensPose, NeverWorseThanAnExactStart)
{
    Data d = make(-0.15, 0.0, 0.0, 51);
    od::LensPose m;
    m.a = d.v.camera.a;
    m.b = d.v.camera.b;
    m.R = d.v.R;
    m.t = d.v.t;
    std::vector<uchar> in(d.x1.size(), 1);
    const double score = od::refineLensPose(d.x1.data(), d.x2.data(), static_cast<int>(d.x1.size()), m, in, options(1.0));
    EXPECT_LT(score, 1e-16);
    EXPECT_LT(rayError(m, d.v.camera), 1e-6);
    EXPECT_LT(omni_test::rotationAngleDeg(m.R, d.v.R), 1e-6);
}

TEST(RefineLensPose, LowersTheCostOnNoisyDataAndFixLensKeepsTheLens)
{
    Data d = make(-0.15, 0.3, 1.0, 52);
    const int n = static_cast<int>(d.x1.size());
    od::LensPose start = perturbed(d.v, 0.03, -0.05, 0.3, 1.0);
    std::vector<double> r0(n), r1(n);
    od::lensPoseResiduals2(d.x1.data(), d.x2.data(), n, start.a, start.b, start.essential(), 1000.0, r0.data());
    double s0 = 0;
    for (double r : r0)
        s0 += std::min(r, 9.0);
    od::LensPose m = start;
    std::vector<uchar> in(d.v.inlier.begin(), d.v.inlier.end());
    const double s1 = od::refineLensPose(d.x1.data(), d.x2.data(), n, m, in, options(3.0));
    EXPECT_LT(s1, s0);
    EXPECT_LT(rayError(m, d.v.camera), rayError(start, d.v.camera));
    EXPECT_LT(omni_test::rotationAngleDeg(m.R, d.v.R), 0.5);

    od::RefineSettings fixed = options(3.0);
    fixed.fixLens = true;
    od::LensPose p = start;
    std::vector<uchar> in2(d.v.inlier.begin(), d.v.inlier.end());
    od::refineLensPose(d.x1.data(), d.x2.data(), n, p, in2, fixed);
    EXPECT_EQ(p.a, start.a);
    EXPECT_EQ(p.b, start.b);
    EXPECT_LT(omni_test::rotationAngleDeg(p.R, d.v.R), omni_test::rotationAngleDeg(start.R, d.v.R));
}

TEST(RefineLensPose, LeaveOneOutDropsTheWrongMatchesTheFitBendsTo)
{
    // 1 px noise, 30 % outliers, 3 px threshold, started from the truth with every point in the set: the rounds
    // keep the outliers that the fit can bend to (their own residual ends below the threshold); the leave-one-out
    // test drops those whose residual under the fit without them is not, and keeps the inliers.
    int kept[2] = {0, 0}, lost[2] = {0, 0}, nearTruth = 0;
    double ray[2] = {0, 0}, rot[2] = {0, 0};
    for (uint64_t seed = 1; seed <= 8; ++seed)
        for (int loo = 0; loo < 2; ++loo) {
            Data d = make(-0.1, 0.3, 1.0, seed);
            od::LensPose m = perturbed(d.v, 0.0, 0.0, 0.0, 0.0);
            std::vector<uchar> in(d.x1.size(), 1);
            od::RefineSettings o = options(3.0);
            o.maxRounds = 4;
            o.leaveOneOut = loo == 1;
            od::refineLensPose(d.x1.data(), d.x2.data(), static_cast<int>(d.x1.size()), m, in, o);
            std::vector<double> r2(in.size());
            const Matx33d tx(0, -d.v.t[2], d.v.t[1], d.v.t[2], 0, -d.v.t[0], -d.v.t[1], d.v.t[0], 0);
            od::lensPoseResiduals2(d.x1.data(), d.x2.data(), static_cast<int>(in.size()), d.v.camera.a, d.v.camera.b,
                                   tx * d.v.R, 1000.0, r2.data());
            for (size_t i = 0; i < in.size(); ++i) {
                nearTruth += loo == 0 && !d.v.inlier[i] && r2[i] < 9.0;
                kept[loo] += in[i] && !d.v.inlier[i];
                lost[loo] += !in[i] && d.v.inlier[i];
            }
            ray[loo] += rayError(m, d.v.camera) / 8;
            rot[loo] += omni_test::rotationAngleDeg(m.R, d.v.R) / 8;
        }
    std::printf("[ 8 seeds ] without / with leave-one-out: outliers kept %d / %d, inliers lost %d / %d, mean ray %.3f / "
                "%.3f deg, rotation %.3f / %.3f deg; outliers within 3 px of the true model %d\n", kept[0], kept[1],
                lost[0], lost[1], ray[0], ray[1], rot[0], rot[1], nearTruth);
    // Measured: 9 / 7 kept (6 within 3 px of the truth: no epipolar test can drop those), 2 / 2 lost, ray 0.345 /
    // 0.306 deg.
    EXPECT_LT(kept[1], kept[0]);
    EXPECT_LE(kept[1], nearTruth + 1);
    EXPECT_LE(lost[1], lost[0] + 2);
    EXPECT_LT(ray[1], ray[0]);
    EXPECT_LE(rot[1], rot[0] + 0.01);
}

namespace {

struct PairErrors {
    double ray = 0, rot = 0; // means over the pairs, degrees
    int kept = 0, lost = 0;  // outliers in the final set, inliers out of it (sums over the pairs)
};

// The final refinement's setting (refineLensPose with 4 rounds and the leave-one-out test, 3 px threshold) on the
// 9 pairs of each of 10 hand-held sequences (1 px noise, the noise benchmark's motion), started from the true
// pose and the lens (a * aFactor, b + db) with the points flagged that start flags (all, or those within the
// threshold of the start), with the Cauchy loss at lossScale.
PairErrors refineSequencePairs(double outliers, double aFactor, double db, bool flagAll, double lossScale)
{
    PairErrors e;
    int pairs = 0;
    for (uint64_t seed = 300; seed < 310; ++seed) {
        const omni_test::Sequence s =
            omni_test::makeSequence(omni_test::Motion::General, 10, 1.0, outliers, seed, 1500, 183.0, 10.0, 1.5);
        for (size_t k = 0; k < s.points1.size(); ++k) {
            const int n = s.points1[k].rows;
            std::vector<od::PolarPoint> x1(n), x2(n);
            for (int i = 0; i < n; ++i) {
                x1[i] = od::polarOf((s.points1[k].at<double>(i, 0) - 512) / 1000.0,
                                    (s.points1[k].at<double>(i, 1) - 512) / 1000.0);
                x2[i] = od::polarOf((s.points2[k].at<double>(i, 0) - 512) / 1000.0,
                                    (s.points2[k].at<double>(i, 1) - 512) / 1000.0);
            }
            Matx33d R;
            Vec3d t;
            omni_test::relativeMotion(s, static_cast<int>(k), static_cast<int>(k) + 1, R, t);
            od::LensPose m;
            m.a = s.camera.a * aFactor;
            m.b = s.camera.b + db;
            m.R = R;
            m.t = normalize(t);
            std::vector<double> r2(n);
            od::lensPoseResiduals2(x1.data(), x2.data(), n, m.a, m.b, m.essential(), 1000.0, r2.data());
            std::vector<uchar> in(n);
            for (int i = 0; i < n; ++i)
                in[i] = flagAll || r2[i] < 9.0;
            od::RefineSettings o = options(3.0);
            o.viewRadius = 0.48;
            o.maxRounds = 4;
            o.leaveOneOut = true;
            o.lossScale = lossScale;
            od::refineLensPose(x1.data(), x2.data(), n, m, in, o);
            for (int i = 0; i < n; ++i) {
                e.kept += in[i] && !s.inlier[k][i];
                e.lost += !in[i] && s.inlier[k][i];
            }
            e.ray += rayError(m, s.camera);
            e.rot += omni_test::rotationAngleDeg(m.R, R);
            ++pairs;
        }
    }
    e.ray /= pairs;
    e.rot /= pairs;
    return e;
}

} // namespace

TEST(RefineLensPose, LeastSquaresOnTheSelectedSetBeatsACauchyLossAtTheThreshold)
{
    // The final refinement's loss scale, 10 thresholds (in effect least squares on the set), against a Cauchy loss
    // at the threshold, from two lenses off the truth along the lens / motion trade-off (a 8 % high with b less
    // negative, a 6 % low with b more negative) with the points within the threshold of the start: with 30 %
    // outliers, lower mean ray-angle and rotation errors and fewer outliers kept; without outliers, within 5 %.
    // Measured: 30 %: ray 0.732 / 0.694 deg, rotation 0.140 / 0.135 deg, outliers kept 528 / 457; 0 %: ray
    // 0.399 / 0.412 deg, rotation 0.087 / 0.090 deg (3 % worse here; on the noise benchmark's 1440 pairs without
    // outliers the final refinement went 0.647 -> 0.635 deg, so the sign at 0 % is within the noise).
    for (double outliers : {0.0, 0.3}) {
        PairErrors e[2];
        for (int ls = 0; ls < 2; ++ls) {
            const PairErrors hi = refineSequencePairs(outliers, 1.08, 0.2, false, ls ? 30.0 : 0.0);
            const PairErrors lo = refineSequencePairs(outliers, 0.94, -0.15, false, ls ? 30.0 : 0.0);
            e[ls].ray = 0.5 * (hi.ray + lo.ray);
            e[ls].rot = 0.5 * (hi.rot + lo.rot);
            e[ls].kept = hi.kept + lo.kept;
            e[ls].lost = hi.lost + lo.lost;
        }
        std::printf("[ %2.0f %% outliers, 180 refinements ] Cauchy at the threshold / least squares: mean ray %.4f / "
                    "%.4f deg, rotation %.4f / %.4f deg, outliers kept %d / %d, inliers lost %d / %d\n",
                    100 * outliers, e[0].ray, e[1].ray, e[0].rot, e[1].rot, e[0].kept, e[1].kept, e[0].lost, e[1].lost);
        if (outliers > 0) {
            EXPECT_LT(e[1].ray, e[0].ray);
            EXPECT_LT(e[1].rot, e[0].rot);
            EXPECT_LT(e[1].kept, e[0].kept);
        } else {
            EXPECT_LE(e[1].ray, e[0].ray * 1.05);
            EXPECT_LE(e[1].rot, e[0].rot * 1.05);
        }
        EXPECT_LE(e[1].lost, e[0].lost * 1.2); // the least-squares fit loses a few more inliers at the threshold
    }
}

TEST(RefineLensPose, ALossScaleAboveTheThresholdKeepsGrossOutliersOutOfTheFit)
{
    // Least squares has no guard against a gross outlier: handed every point (30 % outliers) at the true model,
    // refineLensPose first keeps only the points within the threshold of the start. Without that, the mean
    // ray-angle error over these 90 pairs was 19.5 deg (and 3.5 deg with the Cauchy loss at the threshold).
    const PairErrors e = refineSequencePairs(0.3, 1.0, 0.0, true, 30.0);
    std::printf("[ 30 %% outliers, all flagged, least squares ] mean ray %.4f deg, rotation %.4f deg\n", e.ray, e.rot);
    EXPECT_LT(e.ray, 1.0);
    EXPECT_LT(e.rot, 0.2);
}

namespace {

/** Data of make() with wrong matches appended that lie exactly on their epipolar curves under the true motion but
on the side no point can be seen from (both depths negative, or of opposite signs), and one point at infinity
(q = R p, no parallax) whose depth comes out negative from a 0.3 px nudge. Returns the number of wrong ones. */
int addWrongSideMatches(Data& d, int count)
{
    const OmniCamera& cam = d.v.camera;
    cv::RNG rng(99);
    int added = 0;
    for (int tries = 0; added < count && tries < 10000 * count; ++tries) {
        // One draw per statement, the last component first: a function's arguments are evaluated in an unspecified order
        // (GCC last to first, clang first to last), and the data must not depend on the compiler.
        const auto ry = 480 + rng.uniform(-330.0, 330.0);
        const auto rx = 640 + rng.uniform(-330.0, 330.0);
        const Point2d u1(rx, ry);
        Vec3d p, q;
        if (!cam.pixelToRay(u1, p))
            continue;
        const double depth = rng.uniform(2.0, 8.0);
        q = added % 2 ? -(depth * (d.v.R * p) + d.v.t) : depth * (d.v.R * p) - d.v.t;
        Point2d u2;
        if (!cam.rayToPixel(q, u2) || norm(u2 - Point2d(640, 480)) > 470)
            continue;
        d.x1.push_back(od::polarOf((u1.x - 640) / 1000.0, (u1.y - 480) / 1000.0));
        d.x2.push_back(od::polarOf((u2.x - 640) / 1000.0, (u2.y - 480) / 1000.0));
        ++added;
    }
    return added;
}

std::vector<double> residualsOf(const Data& d, const od::LensPose& m)
{
    std::vector<double> r2(d.x1.size());
    od::lensPoseResiduals2(d.x1.data(), d.x2.data(), static_cast<int>(d.x1.size()), m.a, m.b, m.essential(), 1000.0,
                           r2.data());
    return r2;
}

od::LensPose truthOf(const Data& d)
{
    od::LensPose m;
    m.a = d.v.camera.a;
    m.b = d.v.camera.b;
    m.R = d.v.R;
    m.t = d.v.t;
    return m;
}

} // namespace

TEST(CheiralityCut, CutsTheWrongSideAndNotTheTruePointsFromAnyOfTheFourPoses)
{
    Data d = make(-0.1, 0.0, 0.5, 21);
    const int nTrue = static_cast<int>(d.x1.size());
    ASSERT_EQ(addWrongSideMatches(d, 20), 20);
    // A point at infinity: q = R p, nudged 0.3 px along the epipolar curve, so that it triangulates behind.
    {
        Vec3d p;
        ASSERT_TRUE(d.v.camera.pixelToRay(Point2d(700, 400), p));
        Point2d u2;
        ASSERT_TRUE(d.v.camera.rayToPixel(d.v.R * p + 1e-4 * d.v.t, u2));
        Point2d u2b;
        ASSERT_TRUE(d.v.camera.rayToPixel(d.v.R * p, u2b));
        const Point2d u2c = u2b - 0.3 * (u2 - u2b) / norm(u2 - u2b); // the other way from the epipole's side
        d.x1.push_back(od::polarOf((700 - 640) / 1000.0, (400 - 480) / 1000.0));
        d.x2.push_back(od::polarOf((u2c.x - 640) / 1000.0, (u2c.y - 480) / 1000.0));
    }
    const int n = static_cast<int>(d.x1.size());
    const od::LensPose truth = truthOf(d);
    const std::vector<double> r2 = residualsOf(d, truth);
    for (int i = nTrue; i < n; ++i)
        ASSERT_LT(r2[i], 0.01) << i; // on their curves: the residual cannot tell them
    // The four decompositions of the same E: t or -t, R or R turned half about t.
    const Matx33d half = 2.0 * (truth.t * truth.t.t()) - Matx33d::eye();
    for (int v = 0; v < 4; ++v) {
        od::LensPose m = truth;
        if (v / 2)
            m.R = half * m.R;
        if (v % 2)
            m.t = -m.t;
        std::vector<double> cut = r2;
        od::cheiralityCut(d.x1.data(), d.x2.data(), n, m, 3.0, 1000.0, cut.data());
        EXPECT_LT(norm(m.R - truth.R), 1e-12) << "pose " << v;
        EXPECT_LT(norm(m.t - truth.t), 1e-12) << "pose " << v;
        int trueCut = 0, wrongCut = 0;
        for (int i = 0; i < nTrue; ++i)
            trueCut += std::isinf(cut[i]);
        for (int i = nTrue; i < n - 1; ++i)
            wrongCut += std::isinf(cut[i]);
        EXPECT_EQ(trueCut, 0) << "pose " << v;
        EXPECT_EQ(wrongCut, 20) << "pose " << v;
        EXPECT_FALSE(std::isinf(cut[n - 1])) << "pose " << v << ": no parallax, so its side is undecided";
    }
}

TEST(CheiralityCut, RefinementWithCheiralityLeavesTheWrongSideOut)
{
    Data d = make(-0.1, 0.0, 0.5, 22);
    const int nTrue = static_cast<int>(d.x1.size());
    ASSERT_EQ(addWrongSideMatches(d, 20), 20);
    const int n = static_cast<int>(d.x1.size());
    for (bool cheirality : {false, true}) {
        od::LensPose m = perturbed(d.v, 0.0, 0.0, 0.3, 2.0);
        std::vector<uchar> in(n, 1);
        od::RefineSettings o = options(1.5);
        o.cheirality = cheirality;
        const double score = od::refineLensPose(d.x1.data(), d.x2.data(), n, m, in, o);
        int wrongIn = 0, trueIn = 0;
        for (int i = 0; i < n; ++i)
            (i < nTrue ? trueIn : wrongIn) += in[i];
        EXPECT_GT(trueIn, 0.97 * nTrue) << cheirality;
        if (cheirality)
            EXPECT_EQ(wrongIn, 0);
        else
            EXPECT_GT(wrongIn, 15); // what the residual alone keeps
        // The returned score is the MSAC score of the returned model with the selection (cheirality included).
        std::vector<double> r2(n);
        od::lensPoseResiduals2(d.x1.data(), d.x2.data(), n, m.a, m.b, m.essential(), o.scale, r2.data());
        if (cheirality)
            od::cheiralityCut(d.x1.data(), d.x2.data(), n, m, o.threshold, o.scale, r2.data());
        double expected = 0;
        for (double e : r2)
            expected += std::min(e, o.threshold * o.threshold);
        EXPECT_NEAR(score, expected, 1e-9 * score);
        // And what it gives as the start score when it starts there.
        double start = 0;
        std::vector<uchar> again = in;
        od::refineLensPose(d.x1.data(), d.x2.data(), n, m, again, o, &start);
        EXPECT_NEAR(start, expected, 1e-9 * score);
    }
}

TEST(RefineLensPose, FieldOfViewPriorIsMinimisedWithTheResiduals)
{
    // Noisy data, a prior 2 degrees off the true view angle: at the refined lens the derivatives in a and b of the
    // residuals' cost and of the prior's term cancel (central differences, the pose held): the prior is minimised
    // with the residuals, and theta(R) lies between the images' and the prior's. The exact prior puts theta(R) on
    // the prior.
    Data d = make(-0.1, 0.0, 0.5, 23);
    const int n = static_cast<int>(d.x1.size());
    const double thetaTrue = d.v.camera.theta(d.v.camera.radius);
    od::RefineSettings o = options(1.5);
    o.maxIters = 100;
    o.maxRounds = 1; // one fit on the start set (all points: no outliers here), no re-selection after it
    o.thetaM = thetaTrue + 1.0 * CV_PI / 180.0; // full view angle 2 degrees off
    o.fovPriorSigma = 0.5;
    od::LensPose m = perturbed(d.v, 0.0, 0.0, 0.1, 0.5);
    std::vector<uchar> in(n, 1);
    od::refineLensPose(d.x1.data(), d.x2.data(), n, m, in, o);
    const double c2 = o.threshold * o.threshold;
    auto residualCost = [&](double a, double b) {
        std::vector<double> r2(n);
        od::LensPose q = m;
        od::lensPoseResiduals2(d.x1.data(), d.x2.data(), n, a, b, q.essential(), o.scale, r2.data());
        double s = 0;
        for (int i = 0; i < n; ++i)
            s += c2 * std::log1p(r2[i] / c2);
        return s;
    };
    const double ha = 1e-7 * m.a, hb = 1e-7 / (0.48 * 0.48);
    const double gaData = (residualCost(m.a + ha, m.b) - residualCost(m.a - ha, m.b)) / (2 * ha);
    const double gaPrior = (od::fovPriorCost(m.a + ha, m.b, o) - od::fovPriorCost(m.a - ha, m.b, o)) / (2 * ha);
    const double gbData = (residualCost(m.a, m.b + hb) - residualCost(m.a, m.b - hb)) / (2 * hb);
    const double gbPrior = (od::fovPriorCost(m.a, m.b + hb, o) - od::fovPriorCost(m.a, m.b - hb, o)) / (2 * hb);
    EXPECT_GT(std::abs(gaPrior), 0.0);
    EXPECT_LT(std::abs(gaData + gaPrior), 0.01 * std::abs(gaPrior)) << gaData << " " << gaPrior;
    EXPECT_LT(std::abs(gbData + gbPrior), 0.01 * std::abs(gbPrior)) << gbData << " " << gbPrior;
    const double thetaR = m.a * 0.48 / (1 + m.b * 0.48 * 0.48);
    EXPECT_GT(thetaR, thetaTrue);
    EXPECT_LT(thetaR, o.thetaM);

    o.fovPriorSigma = -1; // exact
    od::LensPose e = perturbed(d.v, 0.0, 0.0, 0.1, 0.5);
    std::vector<uchar> in2(n, 1);
    od::refineLensPose(d.x1.data(), d.x2.data(), n, e, in2, o);
    EXPECT_NEAR(e.a * 0.48 / (1 + e.b * 0.48 * 0.48), o.thetaM, 1e-12);
    EXPECT_EQ(od::fovPriorCost(e.a, e.b, o), 0.0);
}
