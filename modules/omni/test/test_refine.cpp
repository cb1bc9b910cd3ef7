// Tests of the Levenberg-Marquardt refinement of (a, b, R, t) (refine.cpp).
#include "omni_synthetic.hpp"
#include "refine.hpp"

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

od::RefineOptions options(double threshold)
{
    od::RefineOptions o;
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

    od::RefineOptions fixed = options(3.0);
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
            od::RefineOptions o = options(3.0);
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
