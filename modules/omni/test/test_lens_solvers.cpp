// Tests of the 9-point (one-parameter) and 15-point (two-parameter) lens solvers and of re-linearisation, on
// synthetic correspondences of a 183-degree camera (OmniCamera) under random rigid motions.
#include "lens_solvers.hpp"
#include "linearization.hpp"
#include "opencv2/omni/camera.hpp"
#include "opencv2/omni/polyeig.hpp"
#include "random_draws.hpp"

#include <opencv2/calib3d.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdlib>
#include <limits>
#include <vector>

namespace d = cv::omni::detail;
using d::LensCandidate;

// Count heap allocations (malloc is what both operator new and Eigen's allocator end in), by interposing glibc's
// malloc. Not under AddressSanitizer, which owns malloc itself.
#if defined(__SANITIZE_ADDRESS__)
#define OMNI_COUNT_MALLOCS 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define OMNI_COUNT_MALLOCS 0
#endif
#endif
#if !defined(OMNI_COUNT_MALLOCS) && defined(__GLIBC__)
#define OMNI_COUNT_MALLOCS 1
#endif
static bool g_countMallocs = false;
static long g_mallocs = 0;
#if OMNI_COUNT_MALLOCS
extern "C" void* __libc_malloc(size_t);
extern "C" void* malloc(size_t size)
{
    if (g_countMallocs)
        ++g_mallocs;
    return __libc_malloc(size);
}
#endif

namespace {

const double kRadiusPx = 480, kScale = 1000, kR = kRadiusPx / kScale, kFov = 183;
const double kThetaM = 0.5 * kFov * CV_PI / 180;
const cv::Point2d kCenter(512, 512);

struct Scene {
    cv::omni::OmniCamera cam;
    std::vector<cv::Vec2d> x1, x2; // model units
};

cv::Matx33d randomRotation(cv::RNG& rng, double maxAngle)
{
    cv::Vec3d axis = omni_test::gaussianVec3(rng, 1);
    axis = cv::normalize(axis) * rng.uniform(0.0, maxAngle);
    cv::Matx33d R;
    cv::Rodrigues(axis, R);
    return R;
}

// n correspondences seen by both views, image points uniform over the view-field disc of view 1.
Scene makeScene(cv::RNG& rng, double a, double b, int n, double noisePx = 0.0)
{
    Scene s{cv::omni::OmniCamera(a, b, kCenter, kRadiusPx, kFov, kScale), {}, {}};
    const cv::Matx33d R = randomRotation(rng, 0.35);
    const cv::Vec3d t = cv::normalize(omni_test::gaussianVec3(rng, 1)) * 0.5;
    while (static_cast<int>(s.x1.size()) < n) {
        const double rho = kRadiusPx * std::sqrt(rng.uniform(0.0, 1.0)) * 0.999, phi = rng.uniform(0.0, 2 * CV_PI);
        const cv::Point2d u1 = kCenter + cv::Point2d(rho * std::cos(phi), rho * std::sin(phi));
        cv::Vec3d p;
        if (!s.cam.pixelToRay(u1, p))
            continue;
        const cv::Vec3d X2 = R * (p * rng.uniform(2.0, 10.0)) + t;
        cv::Point2d u2;
        if (!s.cam.rayToPixel(X2, u2) || cv::norm(u2 - kCenter) > kRadiusPx)
            continue;
        const auto e1y = rng.gaussian(noisePx);
        const auto e1x = rng.gaussian(noisePx);
        const auto e2y = rng.gaussian(noisePx);
        const auto e2x = rng.gaussian(noisePx);
        const cv::Point2d e1(e1x, e1y), e2(e2x, e2y);
        s.x1.emplace_back((u1.x + e1.x - kCenter.x) / kScale, (u1.y + e1.y - kCenter.y) / kScale);
        s.x2.emplace_back((u2.x + e2.x - kCenter.x) / kScale, (u2.y + e2.y - kCenter.y) / kScale);
    }
    return s;
}

double aOnPrior(double b) { return (1 + b * kR * kR) * kThetaM / kR; }

bool close(const LensCandidate& c, double a, double b, double tol)
{
    return std::abs(c.a - a) <= tol * a && std::abs(c.b - b) * kR * kR <= tol;
}

bool contains(const std::vector<LensCandidate>& cs, double a, double b, double tol)
{
    for (const LensCandidate& c : cs)
        if (close(c, a, b, tol))
            return true;
    return false;
}

const double kBR2[] = {-0.3, -0.15, 0.0, 0.1, 0.2}; // b R^2 of the test lenses

TEST(LensSolvers, TruthIsAnExactCandidateWhenExpandedAtTheTruth)
{
    // The linearised ray is exact at its expansion point, so the true lens solves the QEP exactly there.
    cv::RNG rng(1001);
    for (double bR2 : kBR2) {
        const double b = bR2 / (kR * kR), a = aOnPrior(b) * 1.02; // off the prior for the two-parameter model
        for (int trial = 0; trial < 10; ++trial) {
            const Scene s = makeScene(rng, a, b, 15);
            std::vector<LensCandidate> out;
            const int n = d::solveLensTwoParameter(s.x1.data(), s.x2.data(), nullptr, 15, kR, a, b, out);
            EXPECT_EQ(n, static_cast<int>(out.size()));
            EXPECT_LE(n, 7);
            EXPECT_TRUE(contains(out, a, b, 1e-8)) << "bR2 = " << bR2 << ", trial " << trial;

            const double a1 = aOnPrior(b);
            const Scene s1 = makeScene(rng, a1, b, 9);
            std::vector<LensCandidate> out1;
            const int n1 = d::solveLensOneParameter(s1.x1.data(), s1.x2.data(), nullptr, 9, kR, kThetaM, b, out1);
            EXPECT_LE(n1, 6);
            EXPECT_TRUE(contains(out1, a1, b, 1e-8)) << "bR2 = " << bR2 << ", trial " << trial;
        }
    }
}

// From the paper's start (theta_m / R, 0), every candidate is re-linearised on the same minimal sample; the truth
// must be one of the converged lenses.
TEST(LensSolvers, MinimalSamplesRecoverTheTruthAfterRelinearization)
{
    cv::RNG rng(1002);
    int trials = 0, found15 = 0, found9 = 0;
    for (double bR2 : kBR2) {
        const double b = bR2 / (kR * kR), a = aOnPrior(b);
        for (int trial = 0; trial < 20; ++trial) {
            ++trials;
            const Scene s = makeScene(rng, a, b, 15);
            std::vector<LensCandidate> out;
            d::solveLensTwoParameter(s.x1.data(), s.x2.data(), nullptr, 15, kR, kThetaM / kR, 0.0, out);
            bool ok = false;
            for (LensCandidate c : out)
                if (d::relinearizeLensTwoParameter(s.x1.data(), s.x2.data(), nullptr, 15, kR, c) > 0 &&
                    close(c, a, b, 1e-6))
                    ok = true;
            found15 += ok;

            std::vector<LensCandidate> out1;
            d::solveLensOneParameter(s.x1.data(), s.x2.data(), nullptr, 9, kR, kThetaM, 0.0, out1);
            bool ok1 = false;
            for (LensCandidate c : out1)
                if (d::relinearizeLensOneParameter(s.x1.data(), s.x2.data(), nullptr, 9, kR, kThetaM, c) > 0 &&
                    close(c, a, b, 1e-6))
                    ok1 = true;
            found9 += ok1;
        }
    }
    std::printf("truth recovered from minimal samples after re-linearisation: 15-point %d/%d, 9-point %d/%d\n",
                found15, trials, found9, trials);
    // One linearisation at (theta_m / R, 0) is biased: for b R^2 = -0.3 the root near the truth is often complex or
    // absent (about 70 % success for 15 points, 85 % for 9 points over 100 trials; 92-100 % for the other lenses).
    EXPECT_GE(found15, trials * 85 / 100);
    EXPECT_GE(found9, trials * 85 / 100);
}

TEST(LensSolvers, RelinearizationStopsAtTheRoundingFloorOfANearlyDoubleRoot)
{
    // 300 scenes of 300 noise-free points (seeds 1 to 60, each lens of kBR2). In some the QEP has a second root
    // close to the truth (seed 6, b R^2 = 0: 7e-4 apart in b R^2), which holds the solve's own precision near 1e-10:
    // the iteration must still stop there, on the truth, from the one-linearisation start (it gave up on 4 of these
    // scenes when it demanded a change below 1e-10). One scene is left (seed 53, b R^2 = -0.3): the nearest
    // candidate of each round wanders from near the truth to another root (b R^2 = 0.84); the iteration follows the
    // nearest root by design, and the robust loop, which scores its candidates, is not misled there.
    int converged = 0, total = 0;
    for (int seed = 1; seed <= 60; ++seed) {
        cv::RNG rng(seed);
        for (double bR2 : kBR2) {
            const double b = bR2 / (kR * kR), a = aOnPrior(b);
            const Scene s = makeScene(rng, a, b, 300);
            LensCandidate lens{kThetaM / kR, 0.0};
            const int rounds = d::relinearizeLensTwoParameter(s.x1.data(), s.x2.data(), nullptr, 300, kR, lens);
            ++total;
            const bool ok = rounds > 0 && std::abs(lens.a - a) <= 1e-6 * a && std::abs(lens.b * kR * kR - bR2) <= 1e-6;
            converged += ok;
            if (!ok)
                std::printf("not converged to the truth: seed %d, b R^2 %g (%d rounds)\n", seed, bR2, rounds);
        }
    }
    EXPECT_GE(converged, total - 1);
}

TEST(LensSolvers, LeastSquaresOn300PointsIsExactAfterRelinearization)
{
    cv::RNG rng(1003);
    for (double bR2 : kBR2) {
        SCOPED_TRACE(cv::format("b R^2 = %g", bR2));
        const double b = bR2 / (kR * kR), a = aOnPrior(b);
        const Scene s = makeScene(rng, a, b, 300);

        // One linearisation at (theta_m / R, 0) is biased when b != 0, but close.
        std::vector<LensCandidate> out;
        ASSERT_GT(d::solveLensTwoParameter(s.x1.data(), s.x2.data(), nullptr, 300, kR, kThetaM / kR, 0.0, out), 0);
        LensCandidate lens{kThetaM / kR, 0.0};
        const int rounds = d::relinearizeLensTwoParameter(s.x1.data(), s.x2.data(), nullptr, 300, kR, lens);
        EXPECT_GT(rounds, 0);
        EXPECT_LE(rounds, 20);
        EXPECT_NEAR(lens.a, a, 1e-6 * a);
        EXPECT_NEAR(lens.b * kR * kR, bR2, 1e-6);

        LensCandidate lens1{0.0, 0.0};
        EXPECT_GT(d::relinearizeLensOneParameter(s.x1.data(), s.x2.data(), nullptr, 300, kR, kThetaM, lens1), 0);
        EXPECT_NEAR(lens1.a, a, 1e-6 * a);
        EXPECT_NEAR(lens1.b * kR * kR, bR2, 1e-6);
    }
}

TEST(LensSolvers, IndexIndirectionSelectsTheSample)
{
    cv::RNG rng(1004);
    const double b = -0.15 / (kR * kR), a = aOnPrior(b);
    const Scene s = makeScene(rng, a, b, 60);
    std::vector<int> idx;
    for (int i = 59; i >= 0; i -= 4)
        idx.push_back(i);
    ASSERT_EQ(idx.size(), 15u);
    std::vector<cv::Vec2d> y1, y2;
    for (int i : idx) {
        y1.push_back(s.x1[i]);
        y2.push_back(s.x2[i]);
    }
    std::vector<LensCandidate> viaIdx, copied;
    d::solveLensTwoParameter(s.x1.data(), s.x2.data(), idx.data(), 15, kR, 3.0, 0.0, viaIdx);
    d::solveLensTwoParameter(y1.data(), y2.data(), nullptr, 15, kR, 3.0, 0.0, copied);
    ASSERT_EQ(viaIdx.size(), copied.size());
    for (size_t k = 0; k < copied.size(); ++k) {
        EXPECT_EQ(viaIdx[k].a, copied[k].a);
        EXPECT_EQ(viaIdx[k].b, copied[k].b);
    }
}

// Real eigenvalues of polyeig(A0, A1, A2) within (lo, hi).
std::vector<double> realEigenvalues(const cv::Mat& A0, const cv::Mat& A1, const cv::Mat& A2, double lo, double hi,
                                    bool inverted, double imagTol)
{
    cv::Mat ev;
    cv::omni::polyeig(A0, A1, A2, ev);
    std::vector<double> out;
    for (int k = 0; k < ev.rows; ++k) {
        const cv::Vec2d l = ev.at<cv::Vec2d>(k);
        if (std::isinf(l[0]))
            continue;
        const std::complex<double> z = inverted ? 1.0 / std::complex<double>(l[0], l[1]) : std::complex<double>(l[0], l[1]);
        if (std::abs(z.imag()) > imagTol * std::max(1.0, std::abs(z.real())))
            continue;
        const double v = z.real();
        if (v > lo && v < hi)
            out.push_back(v);
    }
    return out;
}

bool hasValue(const std::vector<double>& vs, double x, double tol)
{
    for (double v : vs)
        if (std::abs(v - x) <= tol * std::max(1.0, std::abs(x)))
            return true;
    return false;
}

// The eliminated small eigenproblems against the general companion solver on the full matrices.
TEST(LensSolvers, EliminationAgreesWithTheFullCompanionSolve)
{
    cv::RNG rng(1005);
    int compared = 0;
    for (double bR2 : kBR2) {
        const double b = bR2 / (kR * kR), a = aOnPrior(b);
        for (int trial = 0; trial < 4; ++trial) {
            for (int n : {15, 100}) {
                const Scene s = makeScene(rng, a, b, n, 1.0);
                cv::Mat D1, D2, D3;
                ASSERT_TRUE(d::buildQepTwoParameter(s.x1.data(), s.x2.data(), nullptr, n, kThetaM / kR, 0.0, D1, D2, D3));
                // Square: polyeig(D1, D2, D3) in a; least squares: the paper's polyeig(D1'D3, D1'D2, D1'D1) in 1/a.
                const std::vector<double> ref = n == 15
                    ? realEigenvalues(D1, D2, D3, 0.0, 10.0, false, 0.1)
                    : realEigenvalues(D1.t() * D3, D1.t() * D2, D1.t() * D1, 0.0, 10.0, true, 0.1);
                std::vector<LensCandidate> out;
                d::solveLensTwoParameter(s.x1.data(), s.x2.data(), nullptr, n, kR, kThetaM / kR, 0.0, out);
                EXPECT_LE(out.size(), ref.size());
                for (const LensCandidate& c : out) {
                    EXPECT_TRUE(hasValue(ref, c.a, 1e-7)) << "a = " << c.a << " not an eigenvalue of the full QEP";
                    ++compared;
                }

                ASSERT_TRUE(d::buildQepOneParameter(s.x1.data(), s.x2.data(), nullptr, n, kR, kThetaM, 0.0, D1, D2, D3));
                const double bMax = 1 / (kR * kR), c = -bMax;
                // Least squares premultiplied by D(c)' = (D1 + c D2 + c^2 D3)', c = -1/R^2 (a = 0): see solver_9pt.cpp.
                const cv::Mat pre = (D1 + c * D2 + c * c * D3).t();
                const std::vector<double> ref1 = n == 15
                    ? std::vector<double>()
                    : realEigenvalues(pre * D1, pre * D2, pre * D3, -bMax, bMax, false, 1e-6);
                if (n == 100) {
                    std::vector<LensCandidate> out1;
                    d::solveLensOneParameter(s.x1.data(), s.x2.data(), nullptr, n, kR, kThetaM, 0.0, out1);
                    EXPECT_EQ(out1.size(), ref1.size());
                    for (const LensCandidate& c : out1) {
                        EXPECT_TRUE(hasValue(ref1, c.b, 1e-7)) << "b = " << c.b;
                        EXPECT_NEAR(c.a, aOnPrior(c.b), 1e-12);
                        ++compared;
                    }
                }
                // The 9-point square case: the first nine correspondences.
                ASSERT_TRUE(d::buildQepOneParameter(s.x1.data(), s.x2.data(), nullptr, 9, kR, kThetaM, 0.0, D1, D2, D3));
                const std::vector<double> ref9 = realEigenvalues(D1, D2, D3, -bMax, bMax, false, 1e-6);
                std::vector<LensCandidate> out9;
                d::solveLensOneParameter(s.x1.data(), s.x2.data(), nullptr, 9, kR, kThetaM, 0.0, out9);
                EXPECT_EQ(out9.size(), ref9.size());
                for (const LensCandidate& c : out9) {
                    EXPECT_TRUE(hasValue(ref9, c.b, 1e-7)) << "b = " << c.b;
                    ++compared;
                }
            }
        }
    }
    EXPECT_GT(compared, 60);
}

TEST(LensSolvers, CandidatesAreValidLenses)
{
    cv::RNG rng(1006);
    for (int trial = 0; trial < 200; ++trial) {
        // Noisy samples and random expansion points produce spurious roots: none may be an invalid lens.
        const double b = rng.uniform(-0.3, 0.2) / (kR * kR);
        const Scene s = makeScene(rng, aOnPrior(b), b, 15, 3.0);
        std::vector<LensCandidate> out;
        const double b0 = rng.uniform(-1.0, 1.0), a0 = rng.uniform(2.0, 4.5);
        d::solveLensTwoParameter(s.x1.data(), s.x2.data(), nullptr, 15, kR, a0, b0, out);
        d::solveLensOneParameter(s.x1.data(), s.x2.data(), nullptr, 9, kR, kThetaM, rng.uniform(-1.0, 1.0), out);
        for (const LensCandidate& c : out) {
            ASSERT_TRUE(std::isfinite(c.a) && std::isfinite(c.b));
            EXPECT_GT(c.a, 0.0);
            EXPECT_LT(c.a, 10.0);
            EXPECT_LT(std::abs(c.b) * kR * kR, 1.0);
            const double thetaR = c.a * kR / (1 + c.b * kR * kR);
            EXPECT_GT(thetaR, 0.0);
            EXPECT_LE(thetaR, CV_PI);
        }
    }
}

TEST(LensSolvers, MinimalSolvesDoNotAllocate)
{
#if !OMNI_COUNT_MALLOCS
    GTEST_SKIP() << "malloc cannot be counted in this build (sanitizer or non-glibc)";
#endif
    cv::RNG rng(1007);
    const double b = -0.1 / (kR * kR);
    const Scene s = makeScene(rng, aOnPrior(b), b, 15);
    std::vector<LensCandidate> out;
    out.reserve(16);
    // Warm up, then count.
    d::solveLensTwoParameter(s.x1.data(), s.x2.data(), nullptr, 15, kR, kThetaM / kR, 0.0, out);
    out.clear();
    g_mallocs = 0;
    g_countMallocs = true;
    int n = 0;
    for (int k = 0; k < 10; ++k) {
        n += d::solveLensTwoParameter(s.x1.data(), s.x2.data(), nullptr, 15, kR, kThetaM / kR, 0.0, out);
        n += d::solveLensOneParameter(s.x1.data(), s.x2.data(), nullptr, 9, kR, kThetaM, 0.0, out);
        out.clear();
    }
    g_countMallocs = false;
    EXPECT_GT(n, 0);
    EXPECT_EQ(g_mallocs, 0);
    // The counter works: a vector that grows allocates.
    g_mallocs = 0;
    g_countMallocs = true;
    std::vector<double>* v = new std::vector<double>(100);
    g_countMallocs = false;
    delete v;
    EXPECT_GE(g_mallocs, 1);
}

TEST(LensSolvers, DegenerateSampleGivesNoCandidateAndNoNaN)
{
    std::vector<cv::Vec2d> x1(15, cv::Vec2d(0.1, 0.2)), x2(15, cv::Vec2d(-0.1, 0.05));
    std::vector<LensCandidate> out;
    EXPECT_EQ(d::solveLensTwoParameter(x1.data(), x2.data(), nullptr, 15, kR, 3.3, 0.0, out), 0);
    EXPECT_EQ(d::solveLensOneParameter(x1.data(), x2.data(), nullptr, 9, kR, kThetaM, 0.0, out), 0);
    EXPECT_TRUE(out.empty());
    // A point the expansion lens cannot map (theta >= pi) makes the sample unusable, not fatal.
    x1[3] = cv::Vec2d(2.0, 0.0);
    EXPECT_EQ(d::solveLensTwoParameter(x1.data(), x2.data(), nullptr, 15, kR, 3.3, 0.0, out), 0);
}

TEST(LensSolvers, BadInputThrows)
{
    cv::RNG rng(1008);
    Scene s = makeScene(rng, aOnPrior(0), 0, 20);
    std::vector<LensCandidate> out;
    const cv::Vec2d* p1 = s.x1.data();
    const cv::Vec2d* p2 = s.x2.data();
    EXPECT_THROW(d::solveLensTwoParameter(p1, p2, nullptr, 14, kR, 3.3, 0, out), cv::Exception);
    EXPECT_THROW(d::solveLensTwoParameter(nullptr, p2, nullptr, 15, kR, 3.3, 0, out), cv::Exception);
    EXPECT_THROW(d::solveLensTwoParameter(p1, nullptr, nullptr, 15, kR, 3.3, 0, out), cv::Exception);
    EXPECT_THROW(d::solveLensTwoParameter(p1, p2, nullptr, 15, 0.0, 3.3, 0, out), cv::Exception);
    EXPECT_THROW(d::solveLensTwoParameter(p1, p2, nullptr, 15, kR, -1.0, 0, out), cv::Exception);
    EXPECT_THROW(d::solveLensTwoParameter(p1, p2, nullptr, 15, kR, 3.3, NAN, out), cv::Exception);
    EXPECT_THROW(d::solveLensOneParameter(p1, p2, nullptr, 8, kR, kThetaM, 0, out), cv::Exception);
    EXPECT_THROW(d::solveLensOneParameter(nullptr, p2, nullptr, 9, kR, kThetaM, 0, out), cv::Exception);
    EXPECT_THROW(d::solveLensOneParameter(p1, p2, nullptr, 9, -kR, kThetaM, 0, out), cv::Exception);
    EXPECT_THROW(d::solveLensOneParameter(p1, p2, nullptr, 9, kR, 0.0, 0, out), cv::Exception);
    EXPECT_THROW(d::solveLensOneParameter(p1, p2, nullptr, 9, kR, kThetaM, 1.5 / (kR * kR), out), cv::Exception);
    LensCandidate lens{3.3, 0.0};
    EXPECT_THROW(d::relinearizeLensTwoParameter(p1, p2, nullptr, 10, kR, lens), cv::Exception);
    EXPECT_THROW(d::relinearizeLensOneParameter(p1, nullptr, nullptr, 10, kR, kThetaM, lens), cv::Exception);
    EXPECT_THROW(d::relinearizeLensTwoParameter(p1, p2, nullptr, 20, kR, lens, 0), cv::Exception);
    s.x1[4][1] = std::numeric_limits<double>::quiet_NaN();
    EXPECT_THROW(d::solveLensTwoParameter(s.x1.data(), p2, nullptr, 15, kR, 3.3, 0, out), cv::Exception);
    EXPECT_THROW(d::solveLensOneParameter(s.x1.data(), p2, nullptr, 9, kR, kThetaM, 0, out), cv::Exception);
    try {
        d::solveLensTwoParameter(p1, p2, nullptr, 14, kR, 3.3, 0, out);
    } catch (const cv::Exception& e) {
        EXPECT_NE(e.err.find("at least 15"), std::string::npos) << e.err;
    }
    EXPECT_TRUE(out.empty());
}

} // namespace
