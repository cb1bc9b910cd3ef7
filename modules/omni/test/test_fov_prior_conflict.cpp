// Tests of the prior-data conflict of the field-of-view prior (fov_prior_conflict.hpp): its identity on the linear
// Gaussian model, that it is a standard normal's absolute value under a consistent prior, and the jackknife's
// Student-t reading.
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

TEST(FovPriorConflict, StudentTailMatchesClosedFormsAndTables)
{
    // nu = 1 (Cauchy): P(|T| > t) = 1 - 2 atan(t) / pi; nu = 2: 1 - t / sqrt(2 + t^2).
    for (double t : {0.1, 1.0, 3.0, 30.0}) {
        EXPECT_NEAR(od::studentTwoSidedTail(t, 1), 1.0 - 2.0 * std::atan(t) / CV_PI, 1e-14);
        EXPECT_NEAR(od::studentTwoSidedTail(t, 2), 1.0 - t / std::sqrt(2.0 + t * t), 1e-14);
        EXPECT_NEAR(od::studentTwoSidedTail(-t, 2), od::studentTwoSidedTail(t, 2), 1e-15);
    }
    // Tables: t(0.975; 4) = 2.776445, t(0.995; 7) = 3.499483, t(0.975; 30) = 2.042272.
    EXPECT_NEAR(od::studentTwoSidedTail(2.776445, 4), 0.05, 1e-6);
    EXPECT_NEAR(od::studentTwoSidedTail(3.499483, 7), 0.01, 1e-6);
    EXPECT_NEAR(od::studentTwoSidedTail(2.042272, 30), 0.05, 1e-6);
    // Many degrees of freedom: the normal's tail.
    // Many degrees of freedom: the normal's tail, to first order in 1 / nu larger by (t^4 + 2 t^2 - 1) / (4 nu).
    const double t = 3.0, nu = 5000, normal = std::erfc(t / std::sqrt(2.0));
    EXPECT_NEAR(od::studentTwoSidedTail(t, 5000) / normal, 1.0 + (std::pow(t, 4) + 2 * t * t - 1) / (4 * nu), 1e-4);
    EXPECT_TRUE(std::isnan(od::studentTwoSidedTail(1.0, 0)));
    EXPECT_TRUE(std::isnan(od::studentTwoSidedTail(NAN, 3)));
    for (double z : {0.0, 0.5, 3.0, 6.0})
        EXPECT_NEAR(od::normalDeviateOfTwoSidedTail(std::erfc(z / std::sqrt(2.0))), z, 1e-9);
    EXPECT_TRUE(std::isinf(od::normalDeviateOfTwoSidedTail(0.0)));
}

TEST(FovPriorConflict, TheJackknifesConflictIsCalibratedUnderAConsistentPrior)
{
    // A consistent prior: delta ~ N(0, sigmaJ^2 + sigmaP^2), the jackknife's variance an estimate of sigmaJ^2 from
    // groups - 1 degrees of freedom (sigmaJ^2 chi^2 / (groups - 1)). z > 3 must happen about 0.27 % of the time: the
    // t reading is exact for sigmaP = 0 (measured 0.30 % with 5 groups, 0.26 % with 8); with sigmaP near sigmaJ the
    // Welch-Satterthwaite degrees of freedom, from the estimated sd, make it somewhat liberal at this tail (0.59 % and
    // 0.37 %), where the plain ratio |delta| / sqrt(sd^2 + sigmaP^2) read as normal gives 1.2 % and 0.8 % (4.0 % and
    // 2.0 % for sigmaP near 0).
    cv::RNG rng(20261224);
    const int trials = 200000;
    for (int groups : {5, 8})
    for (double sigmaP : {1e-6, 1.0}) {
        const double sigmaJ = 1.5;
        int over = 0, overNaive = 0;
        for (int i = 0; i < trials; ++i) {
            double chi2 = 0;
            for (int k = 0; k < groups - 1; ++k)
                chi2 += std::pow(rng.gaussian(1.0), 2);
            const double sd = sigmaJ * std::sqrt(chi2 / (groups - 1));
            const double delta = rng.gaussian(std::hypot(sigmaJ, sigmaP));
            over += od::fovPriorConflictJackknife(delta, sd, sigmaP, groups) > 3.0;
            overNaive += std::abs(delta) / std::hypot(sd, sigmaP) > 3.0;
        }
        const double rate = static_cast<double>(over) / trials;
        EXPECT_GT(rate, 0.0027 / 2) << groups << " " << sigmaP;
        EXPECT_LT(rate, sigmaP < 1e-3 ? 0.0027 * 1.15 : 0.0027 * 2.5) << groups << " " << sigmaP;
        EXPECT_GT(overNaive, (sigmaP < 1e-3 ? 3 : 1.5) * over) << groups << " " << sigmaP;
    }
    // A large delta is still a conflict; the prior's variance alone (sd 0) is the normal z; bad input says nothing.
    EXPECT_GT(od::fovPriorConflictJackknife(17.0, 1.5, 1.0, 6), 3.0);
    EXPECT_NEAR(od::fovPriorConflictJackknife(4.0, 0.0, 2.0, 5), 2.0, 1e-12);
    EXPECT_EQ(od::fovPriorConflictJackknife(NAN, 1.0, 1.0, 5), 0.0);
    EXPECT_EQ(od::fovPriorConflictJackknife(4.0, INFINITY, 1.0, 5), 0.0);
    EXPECT_EQ(od::fovPriorConflictJackknife(4.0, 1.0, 1.0, 1), 0.0);
}
