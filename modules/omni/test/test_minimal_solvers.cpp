// Tests of solveOmniMinimal (minimal_solvers.hpp): the true lens and E among the solutions of an exact minimal
// sample, and clear errors for bad input.
#include "opencv2/omni/minimal_solvers.hpp"
#include "omni_synthetic.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

using cv::omni::OmniCamera;

namespace {

cv::Matx33d trueEssential(const omni_test::TwoViews& v)
{
    const cv::Vec3d& t = v.t;
    const cv::Matx33d E = cv::Matx33d(0, -t[2], t[1], t[2], 0, -t[0], -t[1], t[0], 0) * v.R;
    return E * (1.0 / cv::norm(E));
}

// The solution nearest the true lens; the distance of its b (b R^2), a (relative) and E (either sign).
void nearest(const std::vector<cv::omni::OmniMinimalSolution>& sols, const omni_test::TwoViews& v, double& db,
             double& da, double& dE)
{
    const double R = v.camera.radius / v.camera.scale;
    db = da = dE = HUGE_VAL;
    const cv::Matx33d E = trueEssential(v);
    for (const auto& s : sols) {
        const double d = std::abs(s.camera.b - v.camera.b) * R * R;
        if (d < db) {
            db = d;
            da = std::abs(s.camera.a - v.camera.a) / v.camera.a;
            dE = std::min(cv::norm(s.E - E), cv::norm(s.E + E));
        }
    }
}

} // namespace

TEST(SolveOmniMinimal, ExactSamplesGiveTheTrueLensAndEssentialMatrix)
{
    // Noise-free samples, linearised at the true lens (the expansion point is exact there): 9 points (the lens obeys
    // the field-of-view prior by construction) and 15 points, over lenses from b R^2 = -0.2 to 0.2.
    for (double bR2 : {-0.2, 0.0, 0.2}) {
        const OmniCamera cam = OmniCamera::fromFieldOfView(cv::Point2d(640, 480), 480, 190, bR2 / (0.48 * 0.48));
        for (int n : {9, 15}) {
            const omni_test::TwoViews v = omni_test::makeTwoViews(cam, n, 0.0, 0.0, 5 + n);
            const auto sols = cv::omni::solveOmniMinimal(v.x1, v.x2, cam);
            ASSERT_FALSE(sols.empty()) << n << " " << bR2;
            double db, da, dE;
            nearest(sols, v, db, da, dE);
            std::printf("[ %d points, b R^2 %+.1f ] %zu solutions, nearest: b R^2 off %.1e, a %.1e, E %.1e\n", n, bR2,
                        sols.size(), db, da, dE);
            EXPECT_LT(db, 1e-7) << n << " " << bR2;
            EXPECT_LT(da, 1e-7) << n << " " << bR2;
            EXPECT_LT(dE, 1e-6) << n << " " << bR2;
            for (const auto& s : sols) {
                EXPECT_NEAR(cv::norm(s.E), 1.0, 1e-12);
                EXPECT_EQ(s.camera.center, cam.center);
                EXPECT_EQ(s.camera.radius, cam.radius);
                if (n == 9) { // the prior holds for every 9-point solution: theta(radius) = fov / 2
                    EXPECT_NEAR(s.camera.fov, cam.fov, 1e-9);
                }
            }
        }
    }
    // From the paper's start (the equidistant lens of the view field) the 9-point solution is near the truth, not on
    // it (the rays are linearised at b = 0): within 0.01 in b R^2 for this lens (b R^2 = -0.1).
    const OmniCamera cam = OmniCamera::fromFieldOfView(cv::Point2d(640, 480), 480, 183, -0.1 / (0.48 * 0.48));
    const omni_test::TwoViews v = omni_test::makeTwoViews(cam, 9, 0.0, 0.0, 3);
    double db, da, dE;
    nearest(cv::omni::solveOmniMinimal(v.x1, v.x2, OmniCamera::fromViewField(cam.center, cam.radius, cam.fov)), v, db,
            da, dE);
    std::printf("[ 9 points from the equidistant start ] b R^2 off %.4f\n", db);
    EXPECT_LT(db, 0.01);
}

TEST(SolveOmniMinimal, RejectsBadInput)
{
    const OmniCamera cam = OmniCamera::fromViewField(cv::Point2d(640, 480), 480, 183);
    const omni_test::TwoViews v = omni_test::makeTwoViews(cam, 15, 0.0, 0.0, 1);
    std::vector<cv::Point2d> ten(v.x1.begin(), v.x1.begin() + 10), tenB(v.x2.begin(), v.x2.begin() + 10);
    EXPECT_THROW(cv::omni::solveOmniMinimal(ten, tenB, cam), cv::Exception);          // neither 9 nor 15
    std::vector<cv::Point2d> nine(v.x1.begin(), v.x1.begin() + 9);
    EXPECT_THROW(cv::omni::solveOmniMinimal(nine, tenB, cam), cv::Exception);         // mismatched lengths
    std::vector<cv::Point2d> bad = v.x1;
    bad[3].x = NAN;
    EXPECT_THROW(cv::omni::solveOmniMinimal(bad, v.x2, cam), cv::Exception);          // NaN
    OmniCamera broken = cam;
    broken.radius = -1;
    EXPECT_THROW(cv::omni::solveOmniMinimal(v.x1, v.x2, broken), cv::Exception);      // invalid camera
    // A degenerate sample (every correspondence the same point) has no solution and throws nothing.
    std::vector<cv::Point2d> same(9, v.x1[0]), sameB(9, v.x2[0]);
    EXPECT_NO_THROW({
        const auto sols = cv::omni::solveOmniMinimal(same, sameB, cam);
        EXPECT_TRUE(sols.empty());
    });
}
