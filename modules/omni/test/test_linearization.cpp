// Tests of the linearised ray (eq. 7) and of the D1, D2, D3 matrices (eq. 8), both lens models.
#include "linearization.hpp"
#include "opencv2/omni/camera.hpp"

#include <gtest/gtest.h>

#include <cmath>

using cv::omni::detail::LinearizedRay;
namespace d = cv::omni::detail;

namespace {

// f = r / tan(a r / (1 + b r^2)), written here from eq. (3)-(4) directly.
double depth(double r, double a, double b) { return r / std::tan(a * r / (1.0 + b * r * r)); }

cv::Vec2d randomPoint(cv::RNG& rng, double rmax)
{
    const double r = rmax * std::sqrt(rng.uniform(0.0, 1.0)), phi = rng.uniform(0.0, 2 * CV_PI);
    return cv::Vec2d(r * std::cos(phi), r * std::sin(phi));
}

const double kR = 0.48;                      // view-field radius, model units (480 px)
const double kThetaM = 0.5 * 183 * CV_PI / 180; // 183-degree lens

TEST(Linearization, TwoParameterPartialsMatchFiniteDifferences)
{
    cv::RNG rng(101);
    const double h = 1e-6;
    for (double bR2 : {-0.3, -0.1, 0.0, 0.1, 0.2}) {
        const double b0 = bR2 / (kR * kR);
        const double a0 = (1 + bR2) * kThetaM / kR * 0.97; // an expansion point that is not the prior
        for (int k = 0; k < 50; ++k) {
            const cv::Vec2d x = randomPoint(rng, kR);
            const double r = std::hypot(x[0], x[1]);
            LinearizedRay p;
            ASSERT_TRUE(d::linearizeTwoParameter(x, a0, b0, p));
            EXPECT_EQ(p.u, x[0]);
            EXPECT_EQ(p.v, x[1]);
            const double fa = (depth(r, a0 + h, b0) - depth(r, a0 - h, b0)) / (2 * h);
            const double fb = (depth(r, a0, b0 + h) - depth(r, a0, b0 - h)) / (2 * h);
            EXPECT_NEAR(p.s, fa, 1e-6 * std::max(1.0, std::abs(fa))) << "r = " << r << ", b0 = " << b0;
            EXPECT_NEAR(p.t, fb, 1e-6 * std::max(1.0, std::abs(fb))) << "r = " << r << ", b0 = " << b0;
            // Exact at the expansion point.
            EXPECT_NEAR(p.w + a0 * p.s + b0 * p.t, depth(r, a0, b0), 1e-12 * std::max(1.0, std::abs(p.w)));
            // And of second order away from it: halving the step quarters the error.
            const double e1 = std::abs(p.w + (a0 + 0.02) * p.s + (b0 + 0.02) * p.t - depth(r, a0 + 0.02, b0 + 0.02));
            const double e2 = std::abs(p.w + (a0 + 0.01) * p.s + (b0 + 0.01) * p.t - depth(r, a0 + 0.01, b0 + 0.01));
            if (e1 > 1e-9) {
                EXPECT_NEAR(e1 / e2, 4.0, 0.3) << "r = " << r;
            }
        }
    }
}

TEST(Linearization, OneParameterPartialMatchesFiniteDifferences)
{
    cv::RNG rng(102);
    const double h = 1e-6;
    auto depthB = [](double r, double b) { return depth(r, (1 + b * kR * kR) * kThetaM / kR, b); };
    for (double bR2 : {-0.3, -0.1, 0.0, 0.1, 0.2}) {
        const double b0 = bR2 / (kR * kR);
        for (int k = 0; k < 50; ++k) {
            const cv::Vec2d x = randomPoint(rng, kR);
            const double r = std::hypot(x[0], x[1]);
            LinearizedRay p;
            ASSERT_TRUE(d::linearizeOneParameter(x, kR, kThetaM, b0, p));
            EXPECT_EQ(p.s, 0.0);
            const double fb = (depthB(r, b0 + h) - depthB(r, b0 - h)) / (2 * h);
            EXPECT_NEAR(p.t, fb, 1e-6 * std::max(1.0, std::abs(fb))) << "r = " << r << ", b0 = " << b0;
            EXPECT_NEAR(p.w + b0 * p.t, depthB(r, b0), 1e-12 * std::max(1.0, std::abs(p.w)));
        }
    }
    // All lenses of the prior agree at r = R: the derivative vanishes there.
    LinearizedRay edge;
    ASSERT_TRUE(d::linearizeOneParameter(cv::Vec2d(kR, 0), kR, kThetaM, 0.3, edge));
    EXPECT_NEAR(edge.t, 0.0, 1e-12);
}

TEST(Linearization, RayAtExpansionPointIsTheCameraRay)
{
    // (u, v, f) must point along OmniCamera's unit ray, also past 90 degrees where f < 0.
    const double b = -0.2 / (kR * kR);
    const cv::omni::OmniCamera cam = cv::omni::OmniCamera::fromFieldOfView(cv::Point2d(500, 500), 480, 183, b);
    for (double px : {0.0, 1e-7, 50.0, 200.0, 400.0, 470.0, 479.9}) {
        const cv::Point2d pixel(500 + px * 0.6, 500 - px * 0.8);
        cv::Vec3d ray;
        ASSERT_TRUE(cam.pixelToRay(pixel, ray));
        const cv::Vec2d x((pixel.x - 500) / 1000, (pixel.y - 500) / 1000);
        LinearizedRay p1, p2;
        ASSERT_TRUE(d::linearizeTwoParameter(x, cam.a, cam.b, p1));
        ASSERT_TRUE(d::linearizeOneParameter(x, kR, kThetaM, cam.b, p2));
        for (const LinearizedRay& p : {p1, p2}) {
            const double f = p.w + cam.a * p.s + cam.b * p.t;
            const cv::Vec3d v = cv::normalize(cv::Vec3d(p.u, p.v, f));
            EXPECT_NEAR(cv::norm(v - ray), 0.0, 1e-12) << "at " << px << " px";
        }
    }
    // At the centre f = 1/a and f_a = -1/a^2 (limits of r cot(theta) and its derivative).
    LinearizedRay c;
    ASSERT_TRUE(d::linearizeTwoParameter(cv::Vec2d(0, 0), 3.0, 0.5, c));
    EXPECT_NEAR(c.w + 3.0 * c.s, 1.0 / 3.0, 1e-15);
    EXPECT_NEAR(c.s, -1.0 / 9.0, 1e-15);
    EXPECT_NEAR(c.t, 0.0, 1e-15);
}

TEST(Linearization, NoRayWhereTheExpansionLensHasNone)
{
    LinearizedRay p;
    // theta(r) >= pi: a r = 3.5 at r = 1.
    EXPECT_FALSE(d::linearizeTwoParameter(cv::Vec2d(1.0, 0.0), 3.5, 0.0, p));
    // 1 + b r^2 <= 0.
    EXPECT_FALSE(d::linearizeTwoParameter(cv::Vec2d(0.5, 0.0), 1.0, -4.0, p));
    double f;
    EXPECT_FALSE(d::rayDepth(1.0, 3.5, 0.0, f));
    EXPECT_TRUE(d::rayDepth(0.5, 3.0, 0.0, f));
    EXPECT_NEAR(f, depth(0.5, 3.0, 0.0), 1e-15);
    const cv::Vec2d x1[2] = {cv::Vec2d(0.1, 0.1), cv::Vec2d(1.0, 0.0)}, x2[2] = {cv::Vec2d(0.2, 0), cv::Vec2d(0, 0.2)};
    cv::Mat D1, D2, D3;
    EXPECT_FALSE(d::buildQepTwoParameter(x1, x2, nullptr, 2, 3.5, 0.0, D1, D2, D3));
    EXPECT_TRUE(d::buildQepTwoParameter(x1, x2, nullptr, 1, 3.5, 0.0, D1, D2, D3));
}

// q' F p with p = (x, y, w + a s + b t), q likewise, against the row (D1 + a D2 + a^2 D3) h.
TEST(Linearization, TwoParameterRowsReproduceTheEpipolarConstraint)
{
    cv::RNG rng(103);
    const int n = 40;
    std::vector<cv::Vec2d> x1(n), x2(n);
    for (int i = 0; i < n; ++i) {
        x1[i] = randomPoint(rng, kR);
        x2[i] = randomPoint(rng, kR);
    }
    for (int trial = 0; trial < 20; ++trial) {
        const double a0 = rng.uniform(2.5, 4.0), b0 = rng.uniform(-1.2, 0.8);
        const double a = rng.uniform(2.0, 5.0), b = rng.uniform(-1.5, 1.0);
        cv::Matx33d F;
        for (int k = 0; k < 9; ++k)
            F.val[k] = rng.gaussian(1.0);
        cv::Mat D1, D2, D3;
        ASSERT_TRUE(d::buildQepTwoParameter(x1.data(), x2.data(), nullptr, n, a0, b0, D1, D2, D3));
        ASSERT_EQ(D1.cols, 15);
        const cv::Vec<double, 15> h = d::qepUnknownsTwoParameter(F, b);
        const cv::Mat lhs = (D1 + a * D2 + a * a * D3) * cv::Mat(h);
        for (int i = 0; i < n; ++i) {
            LinearizedRay p, q;
            ASSERT_TRUE(d::linearizeTwoParameter(x1[i], a0, b0, p));
            ASSERT_TRUE(d::linearizeTwoParameter(x2[i], a0, b0, q));
            const cv::Vec3d pp(p.u, p.v, p.w + a * p.s + b * p.t), qq(q.u, q.v, q.w + a * q.s + b * q.t);
            const double direct = qq.dot(F * pp);
            EXPECT_NEAR(lhs.at<double>(i), direct, 1e-12 * std::max(1.0, std::abs(direct)));
        }
        // Structure: D2 non-zero only in columns 3, 6, 7, 8, 9, 14 (1-based), D3 only in column 9.
        for (int c = 0; c < 15; ++c) {
            const bool d2col = c == 2 || c == 5 || c == 6 || c == 7 || c == 8 || c == 13;
            if (!d2col) {
                EXPECT_EQ(cv::norm(D2.col(c)), 0.0);
            }
            if (c != 8) {
                EXPECT_EQ(cv::norm(D3.col(c)), 0.0);
            }
        }
    }
}

TEST(Linearization, OneParameterRowsReproduceTheEpipolarConstraint)
{
    cv::RNG rng(104);
    const int n = 40;
    std::vector<cv::Vec2d> x1(n), x2(n);
    std::vector<int> idx(n);
    for (int i = 0; i < n; ++i) {
        x1[i] = randomPoint(rng, kR);
        x2[i] = randomPoint(rng, kR);
        idx[i] = n - 1 - i; // exercise the index indirection
    }
    for (int trial = 0; trial < 20; ++trial) {
        const double b0 = rng.uniform(-1.2, 0.8), b = rng.uniform(-1.5, 1.0);
        cv::Matx33d F;
        for (int k = 0; k < 9; ++k)
            F.val[k] = rng.gaussian(1.0);
        cv::Mat D1, D2, D3;
        ASSERT_TRUE(d::buildQepOneParameter(x1.data(), x2.data(), idx.data(), n, kR, kThetaM, b0, D1, D2, D3));
        ASSERT_EQ(D1.cols, 9);
        const cv::Mat lhs = (D1 + b * D2 + b * b * D3) * cv::Mat(9, 1, CV_64F, F.val);
        for (int k = 0; k < n; ++k) {
            LinearizedRay p, q;
            ASSERT_TRUE(d::linearizeOneParameter(x1[idx[k]], kR, kThetaM, b0, p));
            ASSERT_TRUE(d::linearizeOneParameter(x2[idx[k]], kR, kThetaM, b0, q));
            const cv::Vec3d pp(p.u, p.v, p.w + b * p.t), qq(q.u, q.v, q.w + b * q.t);
            const double direct = qq.dot(F * pp);
            EXPECT_NEAR(lhs.at<double>(k), direct, 1e-12 * std::max(1.0, std::abs(direct)));
        }
    }
}

} // namespace
