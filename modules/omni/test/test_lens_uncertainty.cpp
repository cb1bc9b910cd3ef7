// omniLensUncertainty: the first-order covariance of a two-view lens against the errors of findOmniEssential's
// estimates on noisy synthetic pairs (fixed seeds), its priors, and bad input.
#include "expect_error.hpp"
#include "opencv2/omni/essential.hpp"

#include "omni_synthetic.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

using namespace cv;
using namespace cv::omni;
using namespace omni_test;

namespace {

const OmniCamera kTruth = OmniCamera::fromFieldOfView(Point2d(640, 480), 480, 183, -0.15 / (0.48 * 0.48));

struct Estimate {
    OmniCamera camera;
    Mat R, t, mask;
    TwoViews data;
};

bool estimate(uint64_t seed, double outliers, double fovPriorSigma, Estimate& e)
{
    e.data = makeTwoViews(kTruth, 300, outliers, 1.0, seed);
    OmniEssentialParams params;
    params.seed = seed;
    params.fovPriorSigma = fovPriorSigma;
    const Mat E = findOmniEssential(e.data.x1, e.data.x2, OmniCamera::fromViewField(kTruth.center, kTruth.radius,
                                                                                    kTruth.fov),
                                    e.camera, OMNI_RANSAC, 0.999, 3.0, 10000, e.mask, params);
    if (E.empty())
        return false;
    recoverOmniPose(E, e.data.x1, e.data.x2, e.camera, e.R, e.t, e.mask);
    return true;
}

} // namespace

TEST(LensUncertainty, StandardDeviationsMatchTheErrorsOfTwoViews)
{
    // Noise only (1 px, 300 correspondences, 20 degrees of rotation, 60 pairs): the view-angle error over the reported
    // deviation has an RMS near 1 (measured 1.1-1.2 on such pairs; 30 % outliers make it 1.3-1.5, the robust loop's
    // own errors); the bounds hold a covariance off by a factor of 1.6 either way out.
    double ss = 0;
    int n = 0, rayWithin = 0;
    for (uint64_t seed = 0; seed < 60; ++seed) {
        Estimate e;
        ASSERT_TRUE(estimate(500 + seed, 0.0, 0.0, e));
        const OmniLensUncertainty u = omniLensUncertainty(e.data.x1, e.data.x2, e.camera, e.R, e.t, e.mask);
        ASSERT_TRUE(std::isfinite(u.fovStdDev) && u.fovStdDev > 0);
        ASSERT_GE(u.rayAngleStdDev, 0.5 * u.fovStdDev - 1e-12);
        const double z = (e.camera.fov - kTruth.fov) / u.fovStdDev;
        ss += z * z;
        ++n;
        double maxErr, med;
        rayAngleErrorDeg(e.camera, kTruth, maxErr, med);
        rayWithin += maxErr <= 2.5 * u.rayAngleStdDev;
    }
    const double rmsZ = std::sqrt(ss / n);
    std::printf("[ two-view lens sd ] RMS z %.2f over %d pairs; ray-angle error within 2.5 sd in %d\n", rmsZ, n,
                rayWithin);
    EXPECT_GT(rmsZ, 1 / 1.6);
    EXPECT_LT(rmsZ, 1.6);
    EXPECT_GE(rayWithin, 50);
}

TEST(LensUncertainty, PriorsAndDeterminism)
{
    Estimate e;
    ASSERT_TRUE(estimate(7, 0.3, 0.0, e));
    const OmniLensUncertainty none = omniLensUncertainty(e.data.x1, e.data.x2, e.camera, e.R, e.t, e.mask);
    const OmniLensUncertainty again = omniLensUncertainty(e.data.x1, e.data.x2, e.camera, e.R, e.t, e.mask);
    EXPECT_EQ(none.fovStdDev, again.fovStdDev);
    // A soft prior of sigma: the view angle's deviation combines both, 1 / sqrt(1 / sigma^2 + 1 / sd^2).
    const double sigma = 0.5;
    const OmniLensUncertainty soft = omniLensUncertainty(e.data.x1, e.data.x2, e.camera, e.R, e.t, e.mask, sigma);
    EXPECT_NEAR(soft.fovStdDev, 1 / std::sqrt(1 / (sigma * sigma) + 1 / (none.fovStdDev * none.fovStdDev)),
                1e-6 * none.fovStdDev);
    // Exact: none at the radius (up to rounding: the square root of a variance that cancels, about sqrt(eps) of
    // the deviation without the prior), some inside.
    const OmniLensUncertainty exact = omniLensUncertainty(e.data.x1, e.data.x2, e.camera, e.R, e.t, e.mask, -1.0);
    EXPECT_LT(exact.fovStdDev, 1e-7 * none.fovStdDev);
    EXPECT_GT(exact.rayAngleStdDev, 1e-3);
    // The outliers (mask empty: all points) inflate the noise estimate and so the deviations.
    const OmniLensUncertainty all = omniLensUncertainty(e.data.x1, e.data.x2, e.camera, e.R, e.t);
    EXPECT_GT(all.fovStdDev, 3 * none.fovStdDev);
    std::printf("[ two-view lens sd ] none %.3f, prior 0.5: %.3f, exact %.2g (ray %.3f), all points %.3f deg\n",
                none.fovStdDev, soft.fovStdDev, exact.fovStdDev, exact.rayAngleStdDev, all.fovStdDev);
}

TEST(LensUncertainty, BadInput)
{
    Estimate e;
    ASSERT_TRUE(estimate(8, 0.0, 0.0, e));
    const auto& x1 = e.data.x1;
    const auto& x2 = e.data.x2;
    expectThrowsWith([&] { omniLensUncertainty(x1, std::vector<Point2d>(x2.begin(), x2.end() - 1), e.camera, e.R, e.t); },
                     "same number");
    expectThrowsWith([&] { omniLensUncertainty(x1, x2, e.camera, Mat(2 * e.R), e.t); }, "rotation");
    expectThrowsWith([&] { omniLensUncertainty(x1, x2, e.camera, e.R, Mat::zeros(3, 1, CV_64F)); }, "non-zero");
    expectThrowsWith([&] { omniLensUncertainty(x1, x2, e.camera, e.R, Mat::zeros(2, 1, CV_64F)); }, "3-vector");
    expectThrowsWith([&] { omniLensUncertainty(x1, x2, e.camera, e.R, e.t, Mat::zeros(3, 1, CV_8U)); }, "mask");
    expectThrowsWith([&] { omniLensUncertainty(x1, x2, e.camera, e.R, e.t, Mat::zeros(static_cast<int>(x1.size()), 1, CV_8U)); },
                     "at least 8");
    expectThrowsWith([&] { omniLensUncertainty(x1, x2, e.camera, e.R, e.t, e.mask, std::nan("")); }, "fovPriorSigma");
    std::vector<Point2d> bad = x1;
    bad[0].x = std::nan("");
    expectThrowsWith([&] { omniLensUncertainty(bad, x2, e.camera, e.R, e.t, e.mask); }, "NaN");
}
