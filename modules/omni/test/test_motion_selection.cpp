// selectOmniMotion: GRIC tells general motion, a pure rotation and a planar scene apart through a 183-degree lens,
// with the estimate of findOmniEssential as a user has it; and the chaining keeps the centre over a rotation pair.
#include "opencv2/omni/motion_selection.hpp"
#include "opencv2/omni/essential.hpp"
#include "opencv2/omni/sequence.hpp"

#include "expect_error.hpp"
#include "omni_synthetic.hpp"
#include "random_draws.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include <vector>

namespace {

using cv::omni::OmniCamera;
using omni_test::TwoViews;

const OmniCamera kCamera = OmniCamera::fromViewField(cv::Point2d(640, 480), 480, 183.0);

enum class Scene { Depth, Plane };

/** n correspondences of a motion X2 = R X1 + t (t of any length, 0 for a pure rotation) of points at depths 2..8
along the rays of view 1 (Scene::Depth) or on the plane z = 2 in front of view 1 (Scene::Plane, the rays with
z > 0.3), noise sigma px, a fraction outlierRatio of random outliers. */
TwoViews makePair(Scene scene, const cv::Matx33d& R, const cv::Vec3d& t, int n, double sigma, double outlierRatio,
                  uint64_t seed)
{
    cv::RNG rng(seed);
    TwoViews d;
    d.camera = kCamera;
    d.R = R;
    d.t = t;
    auto inDisk = [&]() {
        const double rr = (kCamera.radius - 1.0) * std::sqrt(rng.uniform(0.0, 1.0));
        const double ph = rng.uniform(0.0, 2 * CV_PI);
        return kCamera.center + cv::Point2d(rr * std::cos(ph), rr * std::sin(ph));
    };
    const int nOut = static_cast<int>(std::lround(outlierRatio * n));
    for (int tries = 0; static_cast<int>(d.x1.size()) < n - nOut && tries < 100 * n; ++tries) {
        const cv::Point2d u1 = inDisk();
        cv::Vec3d p;
        if (!kCamera.pixelToRay(u1, p))
            continue;
        double depth = rng.uniform(2.0, 8.0);
        if (scene == Scene::Plane) {
            if (p[2] < 0.3)
                continue;
            depth = 2.0 / p[2];
        }
        cv::Point2d u2;
        if (!kCamera.rayToPixel(R * (depth * p) + t, u2) || cv::norm(u2 - kCamera.center) > kCamera.radius - 1.0)
            continue;
        d.x1.push_back(u1 + omni_test::gaussianPoint(rng, sigma));
        d.x2.push_back(u2 + omni_test::gaussianPoint(rng, sigma));
        d.inlier.push_back(1);
    }
    for (int k = 0; k < nOut; ++k) {
        d.x1.push_back(inDisk());
        d.x2.push_back(inDisk());
        d.inlier.push_back(0);
    }
    return d;
}

const cv::Matx33d kR = omni_test::rotationFromAxisAngle(cv::Vec3d(0.05, 0.1, 0.02));

/** findOmniEssential (threshold 3 px at 1 px noise), then selectOmniMotion on its estimate and mask. */
cv::omni::OmniMotionSelection selectOnEstimate(const TwoViews& d, double threshold = 3.0,
                                               OmniCamera* estimated = nullptr)
{
    const OmniCamera prior = OmniCamera::fromViewField(kCamera.center, kCamera.radius, kCamera.fov);
    OmniCamera local;
    OmniCamera& camera = estimated ? *estimated : local;
    cv::Mat mask;
    cv::omni::OmniEssentialParams params;
    params.seed = 1;
    const cv::Mat E =
        cv::omni::findOmniEssential(d.x1, d.x2, prior, camera, cv::omni::OMNI_RANSAC, 0.999, threshold, 10000, mask, params);
    return cv::omni::selectOmniMotion(E, d.x1, d.x2, camera, threshold, mask);
}

TEST(SelectOmniMotion, GeneralMotionIsGeneral)
{
    for (uint64_t seed = 1; seed <= 4; ++seed) {
        const TwoViews d = makePair(Scene::Depth, kR, cv::Vec3d(0.2, 0.0, 0.1), 300, 1.0, 0.3, seed);
        const cv::omni::OmniMotionSelection s = selectOnEstimate(d);
        EXPECT_EQ(s.motion, cv::omni::OMNI_MOTION_GENERAL) << "seed " << seed;
        EXPECT_LT(s.gricE, s.gricR) << "seed " << seed;
        EXPECT_LT(s.gricE, s.gricH) << "seed " << seed;
        // sigma: the noise of E's inliers (1 px), not the threshold.
        EXPECT_NEAR(s.sigma, 1.0, 0.2) << "seed " << seed;
    }
}

TEST(SelectOmniMotion, PureRotationIsRotationWithItsRotation)
{
    // The rotation's own lens (cameraR) observes the lens better than E's, whose translation is noise: medians over
    // the seeds of the largest ray-angle error over the view field.
    std::vector<double> errR, errE;
    for (uint64_t seed = 1; seed <= 4; ++seed) {
        const TwoViews d = makePair(Scene::Depth, kR, cv::Vec3d(0, 0, 0), 300, 1.0, 0.3, seed);
        OmniCamera estimated;
        const cv::omni::OmniMotionSelection s = selectOnEstimate(d, 3.0, &estimated);
        EXPECT_EQ(s.motion, cv::omni::OMNI_MOTION_ROTATION) << "seed " << seed;
        EXPECT_LT(omni_test::rotationAngleDeg(s.R, kR), 0.2) << "seed " << seed;
        EXPECT_GT(s.inliersR, 0.95 * s.numPoints) << "seed " << seed;
        double rayMax, rayMedian;
        omni_test::rayAngleErrorDeg(s.cameraR, kCamera, rayMax, rayMedian);
        errR.push_back(rayMax);
        omni_test::rayAngleErrorDeg(estimated, kCamera, rayMax, rayMedian);
        errE.push_back(rayMax);
        EXPECT_EQ(s.cameraR.center, kCamera.center);
        EXPECT_EQ(s.cameraH.radius, kCamera.radius);
        std::printf("[ pure rotation, seed %d ] ray-angle error: the rotation's lens %.3f deg, E's %.3f deg\n",
                    int(seed), errR.back(), errE.back());
    }
    std::sort(errR.begin(), errR.end());
    std::sort(errE.begin(), errE.end());
    EXPECT_LT(errR[1] + errR[2], errE[1] + errE[2]); // the medians
    EXPECT_LT(0.5 * (errR[1] + errR[2]), 0.3);
    // Noise-free: sigma is clamped at threshold / 10, and the rotation still wins (fewer dimensions, parameters).
    const TwoViews d = makePair(Scene::Depth, kR, cv::Vec3d(0, 0, 0), 200, 0.0, 0.0, 7);
    const cv::omni::OmniMotionSelection s = selectOnEstimate(d, 1.0);
    EXPECT_EQ(s.motion, cv::omni::OMNI_MOTION_ROTATION);
    EXPECT_DOUBLE_EQ(s.sigma, 0.1);
}

TEST(SelectOmniMotion, BaselineBelowTheNoiseIsRotationAboveIsGeneral)
{
    // Depths 2..8 m, 1 px noise: 5 mm of translation moves no point by more than about 0.5 px (the translation
    // found from E is tens of degrees off), 10 cm moves them by many pixels.
    for (uint64_t seed = 1; seed <= 3; ++seed) {
        EXPECT_EQ(selectOnEstimate(makePair(Scene::Depth, kR, cv::Vec3d(0.005, 0, 0), 300, 1.0, 0.0, seed)).motion,
                  cv::omni::OMNI_MOTION_ROTATION)
            << "seed " << seed;
        EXPECT_EQ(selectOnEstimate(makePair(Scene::Depth, kR, cv::Vec3d(0.1, 0, 0), 300, 1.0, 0.0, seed)).motion,
                  cv::omni::OMNI_MOTION_GENERAL)
            << "seed " << seed;
    }
}

TEST(SelectOmniMotion, PlanarSceneIsPlanar)
{
    // A plane leaves the lens of findOmniEssential ambiguous, and now and then the estimate it hands over is off
    // enough that the homography refit from it ends far from the truth (0.17 for data seed 2; the motion is still
    // called planar): over 240 (data seed, RANSAC seed) pairs of this test, 6 did so, with the T(1,1) pre-test of the
    // robust loop as with the SPRT that replaced it (RANSAC seed 1, data seed 2 is one of them). Hence three of four.
    int nearTruth = 0;
    for (uint64_t seed = 1; seed <= 4; ++seed) {
        const TwoViews d = makePair(Scene::Plane, kR, cv::Vec3d(0.2, 0.0, 0.1), 300, 1.0, 0.3, seed);
        const cv::omni::OmniMotionSelection s = selectOnEstimate(d);
        EXPECT_EQ(s.motion, cv::omni::OMNI_MOTION_PLANAR) << "seed " << seed;
        EXPECT_GT(s.inliersH, 0.95 * s.numPoints) << "seed " << seed;
        // The homography of the rays of the plane z = 2: H ~ R + t n' / 2, n = (0, 0, 1), up to scale and sign.
        cv::Matx33d Ht = kR + cv::Matx33d(0, 0, 0.1, 0, 0, 0, 0, 0, 0.05);
        Ht *= 1.0 / cv::norm(Ht);
        EXPECT_LT(cv::norm(s.H - Ht), 0.2) << "seed " << seed << "\n" << s.H << "\n" << Ht;
        nearTruth += cv::norm(s.H - Ht) < 0.02;
    }
    EXPECT_GE(nearTruth, 3);
}

TEST(SelectOmniMotion, RejectsBadInput)
{
    const TwoViews d = makePair(Scene::Depth, kR, cv::Vec3d(0.2, 0.0, 0.1), 40, 0.5, 0.0, 3);
    const cv::Matx33d E = cv::Matx33d(0, -0.1, 0, 0.1, 0, -0.2, 0, 0.2, 0) * kR;
    auto call = [&](cv::InputArray e, cv::InputArray p1, cv::InputArray p2, double thr, cv::InputArray mask) {
        cv::omni::selectOmniMotion(e, p1, p2, kCamera, thr, mask);
    };
    using omni_test::expectThrowsWith;
    expectThrowsWith([&] { call(cv::Mat::eye(2, 2, CV_64F), d.x1, d.x2, 1.0, cv::noArray()); }, "3x3");
    cv::Matx33d bad = E;
    bad(1, 1) = std::numeric_limits<double>::quiet_NaN();
    expectThrowsWith([&] { call(bad, d.x1, d.x2, 1.0, cv::noArray()); }, "NaN");
    expectThrowsWith([&] { call(cv::Matx33d::zeros(), d.x1, d.x2, 1.0, cv::noArray()); }, "zero");
    expectThrowsWith([&] { call(E, d.x1, d.x2, 0.0, cv::noArray()); }, "threshold");
    expectThrowsWith([&] { call(E, d.x1, d.x2, std::numeric_limits<double>::infinity(), cv::noArray()); },
                     "threshold");
    std::vector<cv::Point2d> shorter(d.x2.begin(), d.x2.end() - 1);
    expectThrowsWith([&] { call(E, d.x1, shorter, 1.0, cv::noArray()); }, "same number");
    expectThrowsWith([&] { call(E, d.x1, d.x2, 1.0, cv::Mat::ones(3, 1, CV_8U)); }, "mask");
    cv::Mat few = cv::Mat::zeros(static_cast<int>(d.x1.size()), 1, CV_8U);
    few.rowRange(0, 7).setTo(1);
    expectThrowsWith([&] { call(E, d.x1, d.x2, 1.0, few); }, "at least 8");
    OmniCamera broken = kCamera;
    broken.radius = -1;
    expectThrowsWith([&] { cv::omni::selectOmniMotion(E, d.x1, d.x2, broken, 1.0); }, "radius");
    // Good input of the same pair works.
    EXPECT_NO_THROW(call(E, d.x1, d.x2, 1.0, cv::noArray()));
}

TEST(CalibrateSequence, RotationPairKeepsTheCentre)
{
    // Frames 0 -> 1 translate, 1 -> 2 only rotate, 2 -> 3 translate.
    const cv::Vec3d ts[3] = {cv::Vec3d(0.3, 0, 0.1), cv::Vec3d(0, 0, 0), cv::Vec3d(0.1, 0.05, 0.3)};
    std::vector<std::vector<cv::Point2d>> P1, P2;
    for (int k = 0; k < 3; ++k) {
        const TwoViews d = makePair(Scene::Depth, kR, ts[k], 300, 0.5, 0.2, 10 + k);
        P1.push_back(d.x1);
        P2.push_back(d.x2);
    }
    cv::omni::SequenceParams params;
    params.robust.threshold = 1.5;
    const cv::omni::SequenceCalibration seq =
        cv::omni::calibrateSequence(P1, P2, OmniCamera::fromViewField(kCamera.center, kCamera.radius, kCamera.fov),
                                    cv::omni::SEQUENCE_MEDIAN_RANSAC, cv::noArray(), params);
    ASSERT_EQ(seq.pairs.size(), 3u);
    for (int k = 0; k < 3; ++k) {
        const cv::omni::SequencePair& p = seq.pairs[k];
        ASSERT_TRUE(p.valid) << "pair " << k;
        EXPECT_LT(omni_test::rotationAngleDeg(p.R, kR), 0.3) << "pair " << k;
        if (k == 1) {
            EXPECT_EQ(p.motion, cv::omni::OMNI_MOTION_ROTATION);
            EXPECT_NEAR(cv::norm(p.t), 1.0, 1e-12); // the contract's unit t, though the data do not determine it
            EXPECT_GT(p.inliers, 200);
        } else {
            EXPECT_EQ(p.motion, cv::omni::OMNI_MOTION_GENERAL) << "pair " << k;
            EXPECT_LT(omni_test::angleDeg(p.t, ts[k]), 5.0) << "pair " << k;
        }
    }
    // The centre of frame 2 is that of frame 1: C = -R_cw' t_cw.
    ASSERT_TRUE(seq.posed[1] && seq.posed[2]);
    const cv::Vec3d C1 = -(seq.R_cw[1].t() * seq.t_cw[1]), C2 = -(seq.R_cw[2].t() * seq.t_cw[2]);
    EXPECT_LT(cv::norm(C1 - C2), 1e-12);
    EXPECT_NEAR(cv::norm(C1), 1.0, 1e-9);
}

} // namespace
