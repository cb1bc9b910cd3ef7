// Tests of recoverOmniPose: the four decompositions of E and cheirality along rays of both hemispheres.
#include "expect_error.hpp"
#include "omni_synthetic.hpp"
#include "opencv2/omni/essential.hpp"
#include "recover_omni_pose.hpp"
#include "random_draws.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <string>

using namespace cv;
using namespace cv::omni;
using omni_test::errorOf;
namespace od = cv::omni::detail;

namespace {

Matx33d skew(const Vec3d& t) { return Matx33d(0, -t[2], t[1], t[2], 0, -t[0], -t[1], t[0], 0); }

} // namespace

TEST(RecoverOmniPose, TruePoseFromEveryDecompositionOfE)
{
    // A 220-degree lens: many rays point backwards (theta > 90 deg). E and -E, the four (R, t) candidates:
    // cheirality along both rays picks the true one, and every true correspondence passes.
    const OmniCamera cam = OmniCamera::fromFieldOfView(Point2d(640, 480), 480, 220, -0.3 / (0.48 * 0.48));
    for (int seed = 0; seed < 6; ++seed) {
        const omni_test::TwoViews v = omni_test::makeTwoViews(cam, 150, 0.0, 0.0, 20 + seed, 10.0 + 10 * seed);
        int backward = 0;
        for (const Point2d& u : v.x1) {
            Vec3d p;
            ASSERT_TRUE(cam.pixelToRay(u, p));
            backward += p[2] < 0;
        }
        EXPECT_GT(backward, 10); // the test is about rays past 90 degrees (about 12 % of them here)
        for (double sign : {1.0, -1.0}) {
            const Matx33d E = sign * skew(v.t) * v.R;
            Mat R, t, mask;
            const int n = recoverOmniPose(E, v.x1, v.x2, cam, R, t, mask);
            EXPECT_EQ(n, 150);
            EXPECT_EQ(countNonZero(mask), 150);
            EXPECT_LT(omni_test::rotationAngleDeg(Matx33d(R), v.R), 1e-8);
            EXPECT_LT(norm(Vec3d(t) - v.t), 1e-10);
            EXPECT_NEAR(norm(t), 1.0, 1e-12);
        }
    }
}

TEST(RecoverOmniPose, DepthAlongTheRayNotZ)
{
    // Points behind both cameras' image planes (z < 0 in both frames) but in front along the rays: a test on
    // z > 0 would reject all of them; depth along the unit ray accepts them.
    const Matx33d R = omni_test::rotationFromAxisAngle(Vec3d(0, 0.2, 0));
    const Vec3d t(1, 0, 0);
    std::vector<Vec3d> p, q;
    RNG rng(2);
    while (p.size() < 30) {
        const Vec3d X1 = omni_test::uniformVec3(rng, {-3.0, -3.0, -6.0}, {3.0, 3.0, -2.0});
        const Vec3d X2 = R * X1 + t;
        if (X2[2] >= 0)
            continue;
        p.push_back(normalize(X1));
        q.push_back(normalize(X2));
    }
    Matx33d Rest;
    Vec3d test;
    std::vector<uchar> in(30);
    const int n = od::poseFromEssential(skew(t) * R, p.data(), q.data(), 30, nullptr, Rest, test, in.data());
    EXPECT_EQ(n, 30);
    EXPECT_LT(omni_test::rotationAngleDeg(Rest, R), 1e-9);
    EXPECT_LT(norm(test - t), 1e-12);
    double d1, d2;
    ASSERT_TRUE(od::triangulateDepths(p[0], q[0], R, t, d1, d2));
    EXPECT_GT(d1, 0);
    EXPECT_GT(d2, 0);
}

TEST(RecoverOmniPose, MaskSelectsTheInputAndMarksCheirality)
{
    const OmniCamera cam = OmniCamera::fromFieldOfView(Point2d(640, 480), 480, 183, 0.0);
    omni_test::TwoViews v = omni_test::makeTwoViews(cam, 100, 0.0, 0.0, 31);
    // Make 10 correspondences violate cheirality: swap them to the mirrored direction of view 2 (ray -q).
    for (int i = 0; i < 10; ++i) {
        Vec3d q;
        ASSERT_TRUE(cam.pixelToRay(v.x2[i], q));
        Point2d u;
        if (cam.rayToPixel(-q, u))
            v.x2[i] = u;
    }
    const Matx33d E = skew(v.t) * v.R;
    Mat mask(100, 1, CV_8U, Scalar(1));
    mask.rowRange(90, 100).setTo(0); // not used
    Mat R, t;
    const int n = recoverOmniPose(E, v.x1, v.x2, cam, R, t, mask);
    EXPECT_LE(n, 80);
    EXPECT_GE(n, 70);
    EXPECT_EQ(countNonZero(mask), n);
    for (int i = 90; i < 100; ++i)
        EXPECT_EQ(mask.at<uchar>(i), 0);
    EXPECT_LT(omni_test::rotationAngleDeg(Matx33d(R), v.R), 1e-8);
}

TEST(RecoverOmniPose, BadInputThrowsWithAClearMessage)
{
    const OmniCamera cam = OmniCamera::fromFieldOfView(Point2d(640, 480), 480, 183, 0.0);
    const omni_test::TwoViews v = omni_test::makeTwoViews(cam, 20, 0.0, 0.0, 32);
    const Matx33d E = skew(v.t) * v.R;
    Mat R, t;
    auto has = [](const std::string& msg, const char* text) {
        return msg.find(text) != std::string::npos ? ::testing::AssertionSuccess()
                                                   : ::testing::AssertionFailure() << "message: " << msg;
    };
    EXPECT_TRUE(has(errorOf([&] { recoverOmniPose(Mat::eye(2, 3, CV_64F), v.x1, v.x2, cam, R, t); }), "3x3"));
    Matx33d En = E;
    En(0, 0) = NAN;
    EXPECT_TRUE(has(errorOf([&] { recoverOmniPose(En, v.x1, v.x2, cam, R, t); }), "NaN"));
    EXPECT_TRUE(has(errorOf([&] { recoverOmniPose(Matx33d::zeros(), v.x1, v.x2, cam, R, t); }), "not an essential"));
    std::vector<Point2d> shorter(v.x2.begin(), v.x2.end() - 1);
    EXPECT_TRUE(has(errorOf([&] { recoverOmniPose(E, v.x1, shorter, cam, R, t); }), "same number"));
    EXPECT_TRUE(has(errorOf([&] { recoverOmniPose(E, std::vector<Point2d>(), std::vector<Point2d>(), cam, R, t); }),
                    "at least one"));
    Mat badMask(5, 1, CV_8U, Scalar(1));
    EXPECT_TRUE(has(errorOf([&] { recoverOmniPose(E, v.x1, v.x2, cam, R, t, badMask); }), "mask must be"));
    OmniCamera badCam = cam;
    badCam.radius = -1;
    EXPECT_TRUE(has(errorOf([&] { recoverOmniPose(E, v.x1, v.x2, badCam, R, t); }), "radius"));
    std::vector<Point2d> nan = v.x1;
    nan[0].y = NAN;
    EXPECT_TRUE(has(errorOf([&] { recoverOmniPose(E, nan, v.x2, cam, R, t); }), "NaN or infinite"));
}

TEST(RecoverOmniPose, SmallTurntableBaselineDecidedByPointsWithParallax)
{
    // A turntable step: the camera 0.1 m off the table's axis, 10 degrees about y, so a baseline of 1.7 cm.
    // 30 points 2-4 m away (0.2-0.5 degrees of parallax) and 70 points 300 m away whose rays carry a systematic
    // error of 0.02 degrees (a lens error far below a pixel) that mimics the opposite motion: each is seen as if
    // the camera had moved by -t. Every ray satisfies the epipolar constraint of the true E, so only cheirality
    // decides; one vote per point chose -t (70 against 30: 180 degrees of error), the parallax-weighted vote
    // must choose t.
    const Matx33d Rw1 = Matx33d::eye();
    const Matx33d Rw2 = omni_test::rotationFromAxisAngle(Vec3d(0, 10.0 * CV_PI / 180, 0));
    const Vec3d C1(0.1, 0, 0), C2 = Rw2.t() * C1; // the camera turns with the table, centre on a circle
    const Matx33d R = Rw2 * Rw1.t();
    const Vec3d tw2 = -(Rw2 * C2), tw1 = -(Rw1 * C1);
    Vec3d t = tw2 - R * tw1;
    const double baseline = norm(t);
    t *= 1.0 / baseline;
    RNG rng(5);
    std::vector<Vec3d> p, q;
    auto jitter = [&](const Vec3d& v) {
        const double s = 1e-4; // 0.006 degrees of noise
        return normalize(v + omni_test::gaussianVec3(rng, s));
    };
    for (int i = 0; i < 100; ++i) {
        const bool near = i < 30;
        const double depth = near ? rng.uniform(2.0, 4.0) : 300.0;
        // Directions all around, both hemispheres of the 183-degree camera.
        const Vec3d dir = normalize(omni_test::uniformVec3(rng, {-1.0, -0.5, -0.2}, {1.0, 0.5, 1.0}));
        const Vec3d X1 = depth * dir; // camera-1 frame
        Vec3d X2 = R * X1 + baseline * t;
        if (!near)
            X2 = R * X1 - (0.02 * CV_PI / 180 * depth) * t; // systematic: seen as if moved by -t
        p.push_back(jitter(normalize(X1)));
        q.push_back(jitter(normalize(X2)));
    }
    Matx33d Rest;
    Vec3d test;
    std::vector<uchar> in(100);
    const int n = od::poseFromEssential(skew(t) * R, p.data(), q.data(), 100, nullptr, Rest, test, in.data());
    EXPECT_LT(omni_test::rotationAngleDeg(Rest, R), 1e-6);
    EXPECT_LT(omni_test::angleDeg(test, t), 1e-6) << "t flipped: " << test << " vs " << t;
    int nearIn = 0;
    for (int i = 0; i < 30; ++i)
        nearIn += in[i];
    EXPECT_EQ(nearIn, 30);
    EXPECT_GE(n, 30);
}
