// Tests of the prior-data conflict of the field-of-view prior (fov_prior_conflict.hpp): its identity on the linear
// Gaussian model, and that it is a standard normal's absolute value under a consistent prior.
#include "fov_prior_conflict.hpp"

#include <opencv2/core.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace od = cv::omni::detail;

TEST(FovPriorConflict, IsTheZScoreOfTheLinearGaussianModel)
{
    // The cost in one parameter x (the view angle): D(x) = D0 + (x - xD)^2 / s2, the prior (x - f)^2 / sigmaP^2. Its
    // minimum with the prior exceeds D0 by delta^2 / (s2 + sigmaP^2), delta = xD - f.
    const double s2 = 0.04, sigmaP = 1.0, delta = 2.5;
    const double drop = delta * delta / (s2 + sigmaP * sigmaP);
    for (double noise2 : {0.25, 0.81, 1.0, 4.0}) {
        const double z = od::fovPriorConflict(drop, delta, sigmaP, noise2);
        EXPECT_NEAR(z, std::abs(delta) / std::sqrt(noise2 * s2 + sigmaP * sigmaP), 1e-12) << noise2;
    }
    // With one pixel of noise (the prior's own weighting), z^2 is the cost the prior adds.
    EXPECT_NEAR(std::pow(od::fovPriorConflict(drop, -delta, sigmaP, 1.0), 2), drop, 1e-12);
    // A prior that adds nothing, or input that is no cost, is no conflict.
    EXPECT_EQ(od::fovPriorConflict(0.0, delta, sigmaP, 1.0), 0.0);
    EXPECT_EQ(od::fovPriorConflict(-1.0, delta, sigmaP, 1.0), 0.0);
    EXPECT_EQ(od::fovPriorConflict(NAN, delta, sigmaP, 1.0), 0.0);
    EXPECT_EQ(od::fovPriorConflict(drop, NAN, sigmaP, 1.0), 0.0);
    EXPECT_EQ(od::fovPriorConflict(drop, delta, 0.0, 1.0), 0.0);
    // A drop above the prior's own bound (a non-linear fit): s^2 is taken as 0, z = |delta| / sigmaP.
    EXPECT_NEAR(od::fovPriorConflict(10.0 * drop, delta, sigmaP, 1.0), std::abs(delta) / sigmaP, 1e-12);
}

TEST(FovPriorConflict, ExceedsThreeByChanceAsOftenAsANormal)
{
    // A consistent prior: the data's estimate xD ~ N(x, noise2 s2) and the prior's centre f ~ N(x, sigmaP^2); the
    // two fits' drop is delta^2 / (s2 + sigmaP^2). P(z > 3) = 0.27 % and P(z > 1) = 31.7 % for a standard normal.
    cv::RNG rng(7);
    const int n = 200000;
    for (double s2 : {0.01, 1.0, 100.0}) {
        const double sigmaP = 1.0, noise2 = 0.64;
        int over1 = 0, over3 = 0;
        for (int k = 0; k < n; ++k) {
            const double delta = rng.gaussian(std::sqrt(noise2 * s2)) - rng.gaussian(sigmaP);
            const double z = od::fovPriorConflict(delta * delta / (s2 + sigmaP * sigmaP), delta, sigmaP, noise2);
            over1 += z > 1 ? 1 : 0;
            over3 += z > 3 ? 1 : 0;
        }
        // Binomial standard errors: 0.10 % and 0.012 % of n.
        EXPECT_NEAR(double(over1) / n, 0.3173, 0.005) << s2;
        EXPECT_NEAR(double(over3) / n, 0.0027, 0.0006) << s2;
    }
}

TEST(FovPriorConflict, TheProfileAgreesOnAQuadraticValleyAndMeasuresACurvedOne)
{
    // Quadratic valley D(x) = D0 + (x - xD)^2 / s2: the profile's rise at the prior's angle f is delta^2 / s2, and the
    // profile's z is the two fits' z.
    const double s2 = 0.3, sigmaP = 1.0, delta = -4.0, noise2 = 0.5;
    double sd = 0;
    const double zProfile = od::fovPriorConflictProfile(delta * delta / s2, delta, sigmaP, noise2, &sd);
    EXPECT_NEAR(zProfile, od::fovPriorConflict(delta * delta / (s2 + sigmaP * sigmaP), delta, sigmaP, noise2), 1e-12);
    EXPECT_NEAR(zProfile, std::abs(delta) / std::sqrt(noise2 * s2 + sigmaP * sigmaP), 1e-12);
    EXPECT_NEAR(sd, std::sqrt(noise2 * s2), 1e-12);
    // A valley that flattens away from the data's optimum, D(x) = D0 + s^-2 (x - xD)^2 / (1 + ((x - xD) / w)^2): the
    // fit with a tight prior sees the slope near f, the profile the cost at f itself; the profile's z is the secant's.
    const double w = 1.0, rise = (delta * delta / s2) / (1.0 + std::pow(delta / w, 2));
    const double z = od::fovPriorConflictProfile(rise, delta, sigmaP, noise2, &sd);
    EXPECT_NEAR(sd, std::sqrt(noise2 * delta * delta / rise), 1e-12);
    EXPECT_NEAR(z, std::abs(delta) / std::sqrt(sd * sd + sigmaP * sigmaP), 1e-12);
    EXPECT_LT(z, zProfile); // flatter than its curvature: less conflict
    // No rise: the data cannot tell f from their own optimum; bad input is no conflict either.
    EXPECT_EQ(od::fovPriorConflictProfile(0.0, delta, sigmaP, noise2, &sd), 0.0);
    EXPECT_TRUE(std::isinf(sd));
    EXPECT_EQ(od::fovPriorConflictProfile(NAN, delta, sigmaP, noise2), 0.0);
    EXPECT_EQ(od::fovPriorConflictProfile(1.0, NAN, sigmaP, noise2), 0.0);
    EXPECT_EQ(od::fovPriorConflictProfile(1.0, delta, 0.0, noise2), 0.0);
}
