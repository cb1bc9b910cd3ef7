// Tests of the threshold estimated from the data (THRESHOLD_AUTO, noise_scale.hpp): the truncation-corrected scale
// against the half-normal distribution written again here, the scale of residuals with outliers, findOmniEssential's
// default at low and high noise (with a fixed 1 px threshold as the control that fails there), the reported noise
// scale, an explicit threshold used as given, and the refused values. Fixed seeds.
#include "expect_error.hpp"
#include "noise_scale.hpp"
#include "omni_synthetic.hpp"
#include "opencv2/omni/essential.hpp"

#include <gtest/gtest.h>

#include <cmath>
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

// P(|N(0, s^2)| < x), the half-normal distribution function.
double halfNormalCdf(double x, double s) { return std::erf(x / (s * std::sqrt(2.0))); }

struct Scores {
    double precision = 0, recall = 0;
};

Scores scoresOf(const Mat& mask, const std::vector<uchar>& inlier)
{
    int tp = 0, fp = 0, fn = 0;
    for (size_t i = 0; i < inlier.size(); ++i) {
        const bool in = !mask.empty() && mask.at<uchar>(static_cast<int>(i)) != 0;
        tp += in && inlier[i];
        fp += in && !inlier[i];
        fn += !in && inlier[i];
    }
    Scores s;
    s.precision = tp + fp > 0 ? static_cast<double>(tp) / (tp + fp) : 0;
    s.recall = tp + fn > 0 ? static_cast<double>(tp) / (tp + fn) : 0;
    return s;
}

} // namespace

TEST(NoiseScale, TruncatedMedianGivesTheGaussianScale)
{
    for (double sigma : {0.05, 0.3, 1.0, 4.0})
        for (double cutSigmas : {1.0, 1.5, 3.0, 6.0}) {
            const double c = cutSigmas * sigma;
            // The median of |r| below c: half of P(|r| < c), found by bisection on the half-normal distribution.
            const double half = 0.5 * halfNormalCdf(c, sigma);
            double lo = 0, hi = c;
            for (int it = 0; it < 200; ++it) {
                const double mid = 0.5 * (lo + hi);
                (halfNormalCdf(mid, sigma) < half ? lo : hi) = mid;
            }
            const double m = 0.5 * (lo + hi);
            EXPECT_NEAR(od::truncatedGaussianScale(m, c), sigma, 1e-9 * sigma) << "cut " << cutSigmas << " sigma";
        }
    // Below the cut as spread as outliers (the median at half the cut or above): no Gaussian scale explains them.
    EXPECT_TRUE(std::isinf(od::truncatedGaussianScale(0.5, 1.0)));
    EXPECT_TRUE(std::isinf(od::truncatedGaussianScale(0.7, 1.0)));
    EXPECT_EQ(od::truncatedGaussianScale(0.0, 1.0), 0.0);
}

TEST(NoiseScale, ResidualsWithOutliersGiveTheInliersScale)
{
    for (double sigma : {0.25, 1.0, 3.0}) {
        RNG rng(7);
        std::vector<double> r;
        for (int i = 0; i < 700; ++i)
            r.push_back(std::abs(rng.gaussian(sigma)));
        for (int i = 0; i < 300; ++i) // outliers: far from their epipolar curves, anywhere up to 200 px
            r.push_back(rng.uniform(0.0, 200.0));
        r.push_back(std::numeric_limits<double>::infinity()); // a point the model cannot map
        double thr = 0;
        const double s = od::estimateNoiseScale(r, od::kNoiseStartThreshold, 0, thr);
        EXPECT_NEAR(s, sigma, 0.06 * sigma);
        EXPECT_NEAR(thr, od::kNoiseThresholdSigmas * s, 2e-3 * thr);
        // Control: the plain median of all residuals (over the half-normal's 0.6745) is pulled up by the outliers.
        std::vector<double> all(r.begin(), r.end() - 1);
        std::nth_element(all.begin(), all.begin() + all.size() / 2, all.end());
        EXPECT_GT(all[all.size() / 2] / 0.6745, 1.3 * sigma);
    }
    // A start cut below the noise: the cut widens until the scale shows (the cut follows the data up too).
    RNG rng(8);
    std::vector<double> r;
    for (int i = 0; i < 500; ++i)
        r.push_back(std::abs(rng.gaussian(6.0)));
    double thr = 0;
    EXPECT_NEAR(od::estimateNoiseScale(r, 1.0, 0, thr), 6.0, 0.4);
    // The fitted parameters: residuals of n points are sqrt((n - p) / n) of the noise.
    double thr7 = 0;
    const double s0 = od::estimateNoiseScale(r, 20.0, 0, thr), s7 = od::estimateNoiseScale(r, 20.0, 7, thr7);
    EXPECT_NEAR(s7 / s0, std::sqrt(500.0 / 493.0), 0.01);
    // Too few residuals below any cut: no scale.
    EXPECT_EQ(od::estimateNoiseScale(std::vector<double>(5, 0.1), 1.0, 0, thr), 0.0);
}

TEST(AdaptiveThreshold, DefaultKeepsTheInliersAtLowAndHighNoiseAndReportsTheNoise)
{
    const OmniCamera truth = lensCamera(183, -0.1);
    for (double sigma : {0.25, 3.0})
        for (uint64_t seed : {11, 12}) {
            const omni_test::TwoViews v = omni_test::makeTwoViews(truth, 300, 0.3, sigma, seed);
            OmniCamera cam;
            Mat mask;
            // The default arguments: what a user writes.
            const Mat E = findOmniEssential(v.x1, v.x2, priorOf(truth), cam, OMNI_RANSAC, 0.999, THRESHOLD_AUTO, 10000,
                                            mask);
            ASSERT_FALSE(E.empty());
            const Scores s = scoresOf(mask, v.inlier);
            EXPECT_GE(s.recall, 0.95) << sigma << " px, seed " << seed;
            EXPECT_GE(s.precision, 0.99) << sigma << " px, seed " << seed;
            OmniEssentialInfo info;
            Mat mask2;
            const Mat E2 = findOmniEssential(v.x1, v.x2, priorOf(truth), cam, info, OMNI_RANSAC, 0.999, THRESHOLD_AUTO,
                                             10000, mask2);
            EXPECT_EQ(norm(E, E2, NORM_INF), 0.0); // the overload changes nothing
            EXPECT_EQ(norm(mask, mask2, NORM_INF), 0.0);
            EXPECT_TRUE(info.thresholdEstimated);
            EXPECT_NEAR(info.noiseSigma, sigma, 0.12 * sigma) << sigma << " px, seed " << seed;
            EXPECT_NEAR(info.threshold, 3.0 * info.noiseSigma, 0.06 * info.threshold);
            EXPECT_EQ(info.numInliers, countNonZero(mask));
            // Control: the old fixed threshold of 1 px cuts most of the inliers at 3 px of noise.
            if (sigma > 1) {
                Mat fixedMask;
                findOmniEssential(v.x1, v.x2, priorOf(truth), cam, OMNI_RANSAC, 0.999, 1.0, 10000, fixedMask);
                EXPECT_LT(scoresOf(fixedMask, v.inlier).recall, 0.6);
            }
        }
}

TEST(AdaptiveThreshold, NoiseFreeDataStopAtTheFloor)
{
    const OmniCamera truth = lensCamera(183, -0.1);
    const omni_test::TwoViews v = omni_test::makeTwoViews(truth, 200, 0.3, 0.0, 21);
    OmniCamera cam;
    OmniEssentialInfo info;
    Mat mask;
    ASSERT_FALSE(findOmniEssential(v.x1, v.x2, priorOf(truth), cam, info, OMNI_RANSAC, 0.999, THRESHOLD_AUTO, 10000, mask)
                     .empty());
    EXPECT_EQ(info.threshold, od::kNoiseThresholdFloor);
    EXPECT_LT(info.noiseSigma, 1e-3);
    const Scores s = scoresOf(mask, v.inlier);
    EXPECT_EQ(s.recall, 1.0);
    EXPECT_EQ(s.precision, 1.0);
}

TEST(AdaptiveThreshold, ExplicitThresholdIsUsedAsGiven)
{
    const OmniCamera truth = lensCamera(183, -0.1);
    const omni_test::TwoViews v = omni_test::makeTwoViews(truth, 300, 0.3, 1.0, 31);
    OmniCamera cam1, cam2;
    OmniEssentialInfo info;
    Mat m1, m2;
    const Mat E1 = findOmniEssential(v.x1, v.x2, priorOf(truth), cam1, OMNI_RANSAC, 0.999, 3.0, 10000, m1);
    const Mat E2 = findOmniEssential(v.x1, v.x2, priorOf(truth), cam2, info, OMNI_RANSAC, 0.999, 3.0, 10000, m2);
    ASSERT_FALSE(E1.empty());
    EXPECT_EQ(norm(E1, E2, NORM_INF), 0.0);
    EXPECT_EQ(norm(m1, m2, NORM_INF), 0.0);
    EXPECT_EQ(cam1.a, cam2.a);
    EXPECT_EQ(cam1.b, cam2.b);
    EXPECT_FALSE(info.thresholdEstimated);
    EXPECT_EQ(info.threshold, 3.0);
    EXPECT_NEAR(info.noiseSigma, 1.0, 0.12); // measured, though not used
    // The explicit threshold differs from the estimated one, and so does the result.
    OmniCamera cam3;
    OmniEssentialInfo autoInfo;
    findOmniEssential(v.x1, v.x2, priorOf(truth), cam3, autoInfo);
    EXPECT_TRUE(autoInfo.thresholdEstimated);
    EXPECT_GT(std::abs(autoInfo.threshold - 3.0), 0.01);
    // LMEDS selects by its own robust standard deviation; the reported scale is that of its inliers all the same.
    OmniEssentialInfo lmeds;
    ASSERT_FALSE(findOmniEssential(v.x1, v.x2, priorOf(truth), cam3, lmeds, OMNI_LMEDS).empty());
    EXPECT_NEAR(lmeds.noiseSigma, 1.0, 0.12);
    // LEAST_SQUARES on the inliers alone, with the estimated threshold for its refinement.
    std::vector<Point2d> in1, in2;
    for (size_t i = 0; i < v.inlier.size(); ++i)
        if (v.inlier[i]) {
            in1.push_back(v.x1[i]);
            in2.push_back(v.x2[i]);
        }
    OmniEssentialInfo ls;
    Mat lsMask;
    ASSERT_FALSE(findOmniEssential(in1, in2, priorOf(truth), cam3, ls, OMNI_LEAST_SQUARES, 0.999, THRESHOLD_AUTO, 10000,
                                   lsMask)
                     .empty());
    EXPECT_NEAR(ls.noiseSigma, 1.0, 0.12);
    EXPECT_GE(countNonZero(lsMask), 0.95 * in1.size());
}

TEST(AdaptiveThreshold, BadThresholdsAreRefused)
{
    const omni_test::TwoViews v = omni_test::makeTwoViews(lensCamera(183, 0.0), 30, 0.0, 0.0, 13);
    OmniCamera cam;
    OmniEssentialInfo info;
    for (double thr : {-1.0, -1e-9, double(NAN), double(INFINITY), -double(INFINITY)}) {
        const std::string msg = errorOf([&] { findOmniEssential(v.x1, v.x2, priorOf(v.camera), cam, info, OMNI_RANSAC, 0.99, thr); });
        EXPECT_NE(msg.find("threshold must be a positive, finite number of pixels, or THRESHOLD_AUTO"), std::string::npos)
            << msg;
    }
}
