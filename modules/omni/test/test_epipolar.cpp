// Tests of epipolar.cpp: essentialFromRays (8-point on unit rays), oliensisError (eqs. 9-10) and
// omniEpipolarError, and of the pixel residual of epipolar_residual.hpp.
#include "expect_error.hpp"
#include "epipolar_residual.hpp"
#include "lens_solvers.hpp"
#include "omni_synthetic.hpp"
#include "opencv2/omni/essential.hpp"
#include "random_draws.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

using namespace cv;
using namespace cv::omni;
using omni_test::errorOf;
namespace od = cv::omni::detail;

namespace {

Matx33d skew(const Vec3d& t) { return Matx33d(0, -t[2], t[1], t[2], 0, -t[0], -t[1], t[0], 0); }

// Ray pairs of a random scene, both hemispheres (rays in every direction), X2 = R X1 + t.
void makeRays(int n, uint64_t seed, Matx33d& R, Vec3d& t, std::vector<Vec3d>& p, std::vector<Vec3d>& q)
{
    RNG rng(seed);
    R = omni_test::rotationFromAxisAngle(omni_test::gaussianVec3(rng, 0.5));
    t = normalize(omni_test::gaussianVec3(rng, 1));
    p.clear();
    q.clear();
    while (static_cast<int>(p.size()) < n) {
        const double depth = rng.uniform(2.0, 8.0);
        const Vec3d X1 = normalize(omni_test::gaussianVec3(rng, 1)) * depth;
        const Vec3d X2 = R * X1 + t;
        p.push_back(normalize(X1));
        q.push_back(normalize(X2));
    }
}

// Least sum of squared sines over the pencil of epipolar plane pairs, by dense search (reference for eq. 9-10).
double bruteForceOliensis(const Vec3d& p, const Vec3d& q, const Matx33d& E)
{
    Matx33d U, Vt;
    Vec3d w;
    SVD::compute(E, w, U, Vt, SVD::FULL_UV);
    const Vec3d e1(Vt(2, 0), Vt(2, 1), Vt(2, 2)); // epipole of view 1: E e1 = 0
    const Vec3d b1 = normalize(e1.cross(Vec3d(0.3, 0.5, 0.8))), b2 = e1.cross(b1);
    double best = 1e9;
    for (int k = 0; k < 400000; ++k) {
        const double ph = CV_PI * k / 400000.0;
        const Vec3d n1 = std::cos(ph) * b1 + std::sin(ph) * b2;
        const Vec3d n2 = normalize(E * n1.cross(e1));
        best = std::min(best, std::pow(n1.dot(p), 2) + std::pow(n2.dot(q), 2));
    }
    return best;
}

} // namespace

TEST(EssentialFromRays, ExactOnNoiseFreeRaysOfBothHemispheres)
{
    for (int n : {8, 9, 15, 100}) {
        Matx33d R, E;
        Vec3d t;
        std::vector<Vec3d> p, q;
        makeRays(n, 7 + n, R, t, p, q);
        ASSERT_TRUE(od::essentialFromRays(p.data(), q.data(), nullptr, n, E)) << n;
        Matx33d Etrue = skew(t) * R;
        if (Etrue.dot(E) < 0)
            E = -E;
        EXPECT_LT(norm(E - Etrue, NORM_INF), 1e-9) << n;
        for (int i = 0; i < n; ++i)
            EXPECT_LT(std::abs(q[i].dot(E * p[i])), 1e-10);
        // Projected to the essential manifold: singular values (1, 1, 0).
        Vec3d w;
        SVD::compute(E, w);
        EXPECT_NEAR(w[0], 1.0, 1e-12);
        EXPECT_NEAR(w[1], 1.0, 1e-12);
        EXPECT_NEAR(w[2], 0.0, 1e-12);
    }
}

// The least-squares E of noisy and of unrelated ray pairs (the wrong lenses of minimal samples) is the SVD's: the
// right singular vector of the smallest singular value of A (rows q (x) p) as F, projected to U diag(1, 1, 0) V'
// by F's SVD, within the eigenvector's conditioning (1e-13 over the relative gap of the two smallest eigenvalues of
// A'A). The count of the comparisons whose gap leaves a meaningful tolerance is checked too.
TEST(EssentialFromRays, IsTheSvdSolutionOnNoisyAndUnrelatedRays)
{
    RNG rng(29);
    int compared = 0;
    for (int trial = 0; trial < 600; ++trial) {
        const int n = (trial % 4 == 0) ? 8 : (trial % 4 == 1) ? 9 : (trial % 4 == 2) ? 15 : 40;
        const double noise = (trial / 4) % 3 == 0 ? 1e-3 : (trial / 4) % 3 == 1 ? 3e-2 : -1.0; // -1: unrelated
        Matx33d R;
        Vec3d t;
        std::vector<Vec3d> p, q;
        makeRays(n, 1000 + trial, R, t, p, q);
        for (int i = 0; i < n; ++i) {
            if (noise < 0) {
                q[i] = normalize(omni_test::gaussianVec3(rng, 1));
            } else {
                const auto pz = rng.gaussian(noise);
                const auto py = rng.gaussian(noise);
                const auto px = rng.gaussian(noise);
                p[i] = normalize(p[i] + Vec3d(px, py, pz));
                const auto qz = rng.gaussian(noise);
                const auto qy = rng.gaussian(noise);
                const auto qx = rng.gaussian(noise);
                q[i] = normalize(q[i] + Vec3d(qx, qy, qz));
            }
        }
        Mat A(n, 9, CV_64F);
        for (int i = 0; i < n; ++i)
            for (int r = 0; r < 3; ++r)
                for (int c = 0; c < 3; ++c)
                    A.at<double>(i, 3 * r + c) = q[i][r] * p[i][c];
        Mat w, u, vt;
        SVD::compute(A, w, u, vt, SVD::FULL_UV);
        const double s8 = w.at<double>(7), s9 = n > 8 ? w.at<double>(8) : 0.0;
        const double relGap = (s8 * s8 - s9 * s9) / std::pow(norm(A), 2);
        Matx33d F;
        for (int k = 0; k < 9; ++k)
            F.val[k] = vt.at<double>(8, k);
        Matx33d Uf, Vft;
        Vec3d wf;
        SVD::compute(F, wf, Uf, Vft, SVD::FULL_UV);
        const Matx33d Eref = Uf * Matx33d::diag(Vec3d(1, 1, 0)) * Vft;
        Matx33d E;
        ASSERT_TRUE(od::essentialFromRays(p.data(), q.data(), nullptr, n, E)) << trial;
        const double tol = 1e-13 / relGap + 1e-11;
        if (tol > 1e-4)
            continue; // E is not determined to a meaningful tolerance
        ++compared;
        EXPECT_LT(std::min(norm(E - Eref, NORM_INF), norm(E + Eref, NORM_INF)), tol)
            << "trial " << trial << " n " << n << " noise " << noise << " relative gap " << relGap;
    }
    EXPECT_GT(compared, 550);
}

TEST(EssentialFromRays, IndexedSubsetAndDegenerateInput)
{
    Matx33d R, E;
    Vec3d t;
    std::vector<Vec3d> p, q;
    makeRays(40, 3, R, t, p, q);
    const int idx[8] = {39, 2, 17, 5, 30, 11, 23, 8};
    ASSERT_TRUE(od::essentialFromRays(p.data(), q.data(), idx, 8, E));
    for (int i = 0; i < 40; ++i)
        EXPECT_LT(std::abs(q[i].dot(E * p[i])), 1e-9);
    EXPECT_FALSE(od::essentialFromRays(p.data(), q.data(), idx, 7, E)); // too few
    std::vector<Vec3d> same(10, p[0]), same2(10, q[0]);                    // one pair repeated: rank 1
    EXPECT_FALSE(od::essentialFromRays(same.data(), same2.data(), nullptr, 10, E));
}

TEST(OliensisError, IsTheLeastSumOfSquaredSinesToAnEpipolarPlanePair)
{
    RNG rng(11);
    Matx33d R, E;
    Vec3d t;
    std::vector<Vec3d> p, q;
    makeRays(5, 5, R, t, p, q);
    E = skew(t) * R;
    for (int k = 0; k < 5; ++k) {
        // Perturb both rays off their epipolar planes by up to ~25 degrees.
        const Vec3d pp = normalize(p[k] + omni_test::gaussianVec3(rng, 0.3));
        const Vec3d qq = normalize(q[k] + omni_test::gaussianVec3(rng, 0.3));
        const double eps = od::oliensisError(pp, qq, E);
        EXPECT_NEAR(eps, bruteForceOliensis(pp, qq, E), 1e-8);
        EXPECT_NEAR(od::oliensisError(p[k], q[k], E), 0.0, 1e-20);
    }
}

TEST(OliensisError, SmallAngleIsTheSquaredSine)
{
    // t = (1, 0, 0), R = I: the epipolar planes are the planes through the x axis. p = (0, 1, 0) and q at angle
    // delta from it in the y-z plane: the best common plane is the bisector, each ray moves delta / 2, so
    // eps = 2 sin^2(delta / 2). A ray on the epipole (the x axis) lies in every plane: it never has to move.
    const Matx33d E = skew(Vec3d(1, 0, 0));
    for (double delta : {1e-6, 1e-3, 0.1, 0.5}) {
        const Vec3d p(0, 1, 0), q(0, std::cos(delta), std::sin(delta));
        EXPECT_NEAR(od::oliensisError(p, q, E), 2 * std::pow(std::sin(delta / 2), 2), 1e-15 + 1e-12 * delta * delta);
        EXPECT_NEAR(od::oliensisError(Vec3d(1, 0, 0), q, E), 0.0, 1e-30);
    }
}

TEST(OmniEpipolarError, MatchesOliensisAndIsScaleInvariant)
{
    Matx33d R;
    Vec3d t;
    std::vector<Vec3d> p, q;
    makeRays(20, 21, R, t, p, q);
    RNG rng(4);
    Mat r1(20, 3, CV_64F), r2(20, 3, CV_32F);
    for (int i = 0; i < 20; ++i)
        for (int c = 0; c < 3; ++c) {
            r1.at<double>(i, c) = 3.0 * (p[i][c] + rng.gaussian(0.01)); // not unit: normalised inside
            r2.at<float>(i, c) = static_cast<float>(q[i][c] + rng.gaussian(0.01));
        }
    const Matx33d E = skew(t) * R;
    Mat err, err5;
    omniEpipolarError(r1, r2, E, err);
    omniEpipolarError(r1, r2, Mat(5.0 * E), err5);
    ASSERT_EQ(err.rows, 20);
    ASSERT_EQ(err.type(), CV_64F);
    for (int i = 0; i < 20; ++i) {
        Vec3d a(r1.ptr<double>(i)), b(r2.at<float>(i, 0), r2.at<float>(i, 1), r2.at<float>(i, 2));
        EXPECT_NEAR(err.at<double>(i), od::oliensisError(normalize(a), normalize(b), E), 1e-7);
        EXPECT_NEAR(err5.at<double>(i), err.at<double>(i), 1e-12);
        EXPECT_GT(err.at<double>(i), 0.0);
        EXPECT_LT(err.at<double>(i), 1e-2);
    }
}

TEST(OmniEpipolarError, RejectsBadInput)
{
    Mat r(10, 3, CV_64F, Scalar(0.3)), E = Mat::eye(3, 3, CV_64F);
    Mat out;
    EXPECT_NE(errorOf([&] { omniEpipolarError(r, r.rowRange(0, 9), E, out); }).find("same number"), std::string::npos);
    EXPECT_NE(errorOf([&] { omniEpipolarError(r, r, Mat::eye(2, 2, CV_64F), out); }).find("3x3"), std::string::npos);
    Mat En = E.clone();
    En.at<double>(1, 1) = NAN;
    EXPECT_NE(errorOf([&] { omniEpipolarError(r, r, En, out); }).find("NaN"), std::string::npos);
    EXPECT_NE(errorOf([&] { omniEpipolarError(r, r, Mat::zeros(3, 3, CV_64F), out); }).find("rank 2"),
              std::string::npos);
    Mat rn = r.clone();
    rn.at<double>(2, 1) = INFINITY;
    EXPECT_NE(errorOf([&] { omniEpipolarError(rn, r, E, out); }).find("NaN or infinite"), std::string::npos);
    Mat rz = r.clone();
    rz.row(4).setTo(0);
    EXPECT_NE(errorOf([&] { omniEpipolarError(rz, r, E, out); }).find("zero length"), std::string::npos);
    EXPECT_NE(errorOf([&] { omniEpipolarError(Mat(10, 2, CV_64F, Scalar(1)), r, E, out); }).find("N x 3"),
              std::string::npos);
    EXPECT_NE(errorOf([&] { omniEpipolarError(Mat(10, 3, CV_8U, Scalar(1)), r, E, out); }).find("float"),
              std::string::npos);
}

TEST(EpipolarPixelResidual, IsTheFirstOrderPixelDistanceOfTheEpipolarConstraint)
{
    // c(u1, u2) = q(u2)' E p(u1) with rays from the public OmniCamera; its pixel gradients by central differences.
    // Moving u2 by d pixels along grad_u2 c changes c by d |grad_u2 c|, so the Sampson distance is
    // d |grad_u2 c| / sqrt(|grad_u1 c|^2 + |grad_u2 c|^2): independent of the residual's own derivative formulas.
    for (double bR2 : {0.0, -0.4, 0.3}) {
        const OmniCamera cam = OmniCamera::fromFieldOfView(Point2d(500, 500), 480, 200, bR2 / (0.48 * 0.48));
        omni_test::TwoViews v = omni_test::makeTwoViews(cam, 40, 0.0, 0.0, 9);
        const Matx33d E = skew(v.t) * v.R;
        auto c = [&](const Point2d& u1, const Point2d& u2) {
            Vec3d p, q;
            EXPECT_TRUE(cam.pixelToRay(u1, p) && cam.pixelToRay(u2, q));
            return q.dot(E * p);
        };
        for (size_t i = 0; i < v.x1.size(); ++i) {
            const Point2d u1 = v.x1[i], u2 = v.x2[i];
            const double h = 1e-4;
            const Vec2d g1((c(u1 + Point2d(h, 0), u2) - c(u1 - Point2d(h, 0), u2)) / (2 * h),
                           (c(u1 + Point2d(0, h), u2) - c(u1 - Point2d(0, h), u2)) / (2 * h));
            const Vec2d g2((c(u1, u2 + Point2d(h, 0)) - c(u1, u2 - Point2d(h, 0))) / (2 * h),
                           (c(u1, u2 + Point2d(0, h)) - c(u1, u2 - Point2d(0, h))) / (2 * h));
            const double d = 0.01;
            const Point2d moved = u2 + Point2d(g2[0], g2[1]) * (d / norm(g2));
            if (norm(moved - cam.center) > cam.radius)
                continue;
            const double expected = d * norm(g2) / std::sqrt(g1.dot(g1) + g2.dot(g2));
            od::RayDerivative p, q, q0;
            const Vec2d m1 = Vec2d(u1.x - 500, u1.y - 500) / 1000.0, m2 = Vec2d(moved.x - 500, moved.y - 500) / 1000.0;
            const Vec2d m20 = Vec2d(u2.x - 500, u2.y - 500) / 1000.0;
            ASSERT_TRUE(od::rayWithDerivative(m1[0], m1[1], cam.a, cam.b, 1000.0, p));
            ASSERT_TRUE(od::rayWithDerivative(m2[0], m2[1], cam.a, cam.b, 1000.0, q));
            ASSERT_TRUE(od::rayWithDerivative(m20[0], m20[1], cam.a, cam.b, 1000.0, q0));
            Vec3d pr;
            ASSERT_TRUE(cam.pixelToRay(u1, pr));
            EXPECT_LT(norm(Vec3d(p.ray) - pr), 1e-12);
            EXPECT_LT(std::abs(od::epipolarPixelResidual(p, q0, E.val)), 1e-9);
            EXPECT_NEAR(std::abs(od::epipolarPixelResidual(p, q, E.val)), expected, 1e-3 * d) << i << " " << bR2;
        }
    }
}

TEST(EpipolarPixelResidual, AnalyticGradientMatchesCentralDifferences)
{
    // The refinement's Jacobian (epipolarPixelResidualGradient) against central differences of the residual itself,
    // in a, b and the nine entries of E, over the whole view field (past 90 degrees, and the centre r = 0).
    const double scale = 1000.0;
    for (double bR2 : {0.0, -0.4, 0.3}) {
        const OmniCamera cam = OmniCamera::fromFieldOfView(Point2d(500, 500), 480, 200, bR2 / (0.48 * 0.48));
        omni_test::TwoViews v = omni_test::makeTwoViews(cam, 30, 0.0, 0.5, 11);
        v.x1[0] = Point2d(500, 500); // r = 0 in view 1
        const Matx33d E0 = skew(v.t) * v.R;
        const double a = cam.a, b = cam.b;
        auto residual = [&](const Vec2d& m1, const Vec2d& m2, double aa, double bb, const Matx33d& E) {
            od::RayDerivative p, q;
            if (!od::rayWithDerivative(m1[0], m1[1], aa, bb, scale, p) ||
                !od::rayWithDerivative(m2[0], m2[1], aa, bb, scale, q))
                return std::numeric_limits<double>::quiet_NaN(); // fails every EXPECT_NEAR
            return od::epipolarPixelResidual(p, q, E.val);
        };
        for (size_t i = 0; i < v.x1.size(); ++i) {
            const Vec2d m1 = Vec2d(v.x1[i].x - 500, v.x1[i].y - 500) / scale;
            const Vec2d m2 = Vec2d(v.x2[i].x - 500, v.x2[i].y - 500) / scale;
            od::LensRayDerivative p, q;
            ASSERT_TRUE(od::rayWithLensDerivative(od::polarOf(m1[0], m1[1]), a, b, 1.0 / scale, p));
            ASSERT_TRUE(od::rayWithLensDerivative(od::polarOf(m2[0], m2[1]), a, b, 1.0 / scale, q));
            double dLens[2], dE[9];
            const double e = od::epipolarPixelResidualGradient(p, q, E0.val, dLens, dE);
            EXPECT_NEAR(e, residual(m1, m2, a, b, E0), 1e-12);
            const double ha = 1e-6 * a, hb = 1e-6 / (0.48 * 0.48), hE = 1e-6;
            const double ga = (residual(m1, m2, a + ha, b, E0) - residual(m1, m2, a - ha, b, E0)) / (2 * ha);
            const double gb = (residual(m1, m2, a, b + hb, E0) - residual(m1, m2, a, b - hb, E0)) / (2 * hb);
            EXPECT_NEAR(dLens[0], ga, 1e-5 * (1 + std::abs(ga))) << i << " " << bR2;
            EXPECT_NEAR(dLens[1], gb, 1e-5 * (1 + std::abs(gb))) << i << " " << bR2;
            for (int k = 0; k < 9; ++k) {
                Matx33d Ep = E0, Em = E0;
                Ep.val[k] += hE;
                Em.val[k] -= hE;
                const double gE = (residual(m1, m2, a, b, Ep) - residual(m1, m2, a, b, Em)) / (2 * hE);
                EXPECT_NEAR(dE[k], gE, 1e-5 * (1 + std::abs(gE))) << i << " " << k << " " << bR2;
            }
        }
    }
}

TEST(EpipolarPixelResidual, BatchIsBitIdenticalToOnePairAtATime)
{
    // pairResiduals2 (two pairs at a time) and pairResiduals2At (indexed) give pairResidual2's bits, also in the lanes
    // they hand back to it: a point at the centre, points the lens has no ray for (inf), a zero E (den = 0), and an
    // odd count (the tail).
    const OmniCamera cam = OmniCamera::fromFieldOfView(Point2d(500, 500), 480, 200, -0.3 / (0.48 * 0.48));
    omni_test::TwoViews v = omni_test::makeTwoViews(cam, 41, 0.3, 0.5, 12);
    v.x1[3] = Point2d(500, 500);
    v.x2[8] = Point2d(500, 500);
    std::vector<od::PolarPoint> x1, x2;
    for (size_t i = 0; i < v.x1.size(); ++i) {
        x1.push_back(od::polarOf((v.x1[i].x - 500) / 1000.0, (v.x1[i].y - 500) / 1000.0));
        x2.push_back(od::polarOf((v.x2[i].x - 500) / 1000.0, (v.x2[i].y - 500) / 1000.0));
    }
    x2[5] = od::polarOf(2.0, 0.0); // past theta = pi for this lens: no ray
    const int n = static_cast<int>(x1.size());
    const Matx33d E0 = skew(v.t) * v.R;
    for (const Matx33d& E : {E0, Matx33d::zeros()}) {
        for (double b : {cam.b, 0.0, 3.0}) {
            std::vector<double> batch(n), two(n, -1.0);
            od::pairResiduals2(x1.data(), x2.data(), n, cam.a, b, E.val, 1e-3, batch.data()); // AVX2 if the CPU has it
#ifdef OMNI_DOUBLE_LANES
            const int done = od::pairResiduals2Lanes<od::DoubleLanes>(x1.data(), x2.data(), nullptr, n, cam.a, b,
                                                                      E.val, 1e-3, two.data());
            EXPECT_EQ(done, n - n % 2);
#endif
            // Indexed (the early rejection's batches): the points in a scrambled order with repeats, the special
            // ones among them, an odd count.
            std::vector<int> idx;
            for (int k = 0; k < 23; ++k)
                idx.push_back((7 * k + 3) % n);
            idx.push_back(3);
            idx.push_back(5);
            idx.push_back(8);
            std::vector<double> at(idx.size(), -1.0);
            od::pairResiduals2At(x1.data(), x2.data(), idx.data(), static_cast<int>(idx.size()), cam.a, b, E.val, 1e-3,
                                 at.data());
            for (size_t k = 0; k < idx.size(); ++k) {
                const double one = od::pairResidual2(x1[idx[k]], x2[idx[k]], cam.a, b, E.val, 1e-3);
                EXPECT_EQ(std::memcmp(&one, &at[k], sizeof(double)), 0) << "indexed " << k << " " << b;
            }
            for (int i = 0; i < n; ++i) {
                const double one = od::pairResidual2(x1[i], x2[i], cam.a, b, E.val, 1e-3);
                EXPECT_EQ(std::memcmp(&one, &batch[i], sizeof(double)), 0) << i << " " << b << " " << one << " "
                                                                           << batch[i];
#ifdef OMNI_DOUBLE_LANES
                if (i < done) {
                    EXPECT_EQ(std::memcmp(&one, &two[i], sizeof(double)), 0) << i << " " << b;
                }
#endif
            }
        }
    }
}

#ifdef OMNI_DOUBLE_LANES
// The residual and gradient of the refinement in the lanes of V for the points idx (as refine.cpp's linearize):
// e, dLens, dE per lane, ok where the lane is in the common case.
template <class V>
void gradientLanes(const od::PolarPoint* x1, const od::PolarPoint* x2, const int* idx, double a, double b,
                   const Matx33d& E, double* e, double (*dLens)[2], double (*dE)[9], bool* ok)
{
    od::PolarLanes<V> p1, p2;
    od::polarLanes(x1, idx, p1);
    od::polarLanes(x2, idx, p2);
    od::LensRayDerivativeOf<V> p, q;
    od::LaneMaskOf<V> good = V() == V();
    od::rayWithLensDerivativeLanes(p1, a, b, 1e-3, p, good);
    od::rayWithLensDerivativeLanes(p2, a, b, 1e-3, q, good);
    V ev, den, dl[2], de[9];
    od::epipolarResidualGradientOf(p, q, E.val, ev, den, dl, de);
    for (int l = 0; l < od::laneCount<V>(); ++l) {
        ok[l] = good[l] != 0;
        e[l] = ev[l];
        for (int k = 0; k < 2; ++k)
            dLens[l][k] = dl[k][l];
        for (int k = 0; k < 9; ++k)
            dE[l][k] = de[k][l];
    }
}

#ifdef OMNI_AVX2_LANES
__attribute__((target("avx2"), flatten)) void gradientLanesAvx2(const od::PolarPoint* x1, const od::PolarPoint* x2,
                                                                  const int* idx, double a, double b,
                                                                  const Matx33d& E, double* e, double (*dLens)[2],
                                                                  double (*dE)[9], bool* ok)
{
    gradientLanes<od::DoubleLanes4>(x1, x2, idx, a, b, E, e, dLens, dE, ok);
}
#endif

TEST(EpipolarPixelResidual, GradientLanesAreBitIdenticalToTheScalarGradient)
{
    // The refinement's residual and gradient two (SSE2) or four (AVX2, when the CPU has it) pairs at a time against
    // epipolarPixelResidualGradient, in the lanes they report as the common case; a point at the centre must be
    // reported off it.
    const OmniCamera cam = OmniCamera::fromFieldOfView(Point2d(500, 500), 480, 200, -0.3 / (0.48 * 0.48));
    omni_test::TwoViews v = omni_test::makeTwoViews(cam, 40, 0.3, 0.5, 13);
    v.x1[6] = Point2d(500, 500);
    const Matx33d E = skew(v.t) * v.R;
    std::vector<od::PolarPoint> x1, x2;
    for (size_t i = 0; i < v.x1.size(); ++i) {
        x1.push_back(od::polarOf((v.x1[i].x - 500) / 1000.0, (v.x1[i].y - 500) / 1000.0));
        x2.push_back(od::polarOf((v.x2[i].x - 500) / 1000.0, (v.x2[i].y - 500) / 1000.0));
    }
    std::vector<int> idx(x1.size());
    for (size_t i = 0; i < idx.size(); ++i)
        idx[i] = static_cast<int>((7 * i) % idx.size()); // not in order, as LM's subsets
    std::vector<int> widths = {2};
#ifdef OMNI_AVX2_LANES
    if (od::cpuHasAvx2())
        widths.push_back(4);
#endif
    for (int L : widths) {
        int compared = 0;
        for (size_t k = 0; k + L <= idx.size(); k += L) {
            double e[4], dLens[4][2], dE[4][9];
            bool ok[4];
#ifdef OMNI_AVX2_LANES
            if (L == 4)
                gradientLanesAvx2(x1.data(), x2.data(), &idx[k], cam.a, cam.b, E, e, dLens, dE, ok);
            else
#endif
                gradientLanes<od::DoubleLanes>(x1.data(), x2.data(), &idx[k], cam.a, cam.b, E, e, dLens, dE, ok);
            for (int l = 0; l < L; ++l) {
                const int i = idx[k + l];
                EXPECT_EQ(ok[l], i != 6) << i;
                if (!ok[l])
                    continue;
                od::LensRayDerivative ps, qs;
                ASSERT_TRUE(od::rayWithLensDerivative(x1[i], cam.a, cam.b, 1e-3, ps));
                ASSERT_TRUE(od::rayWithLensDerivative(x2[i], cam.a, cam.b, 1e-3, qs));
                double dLensS[2], dES[9];
                const double es = od::epipolarPixelResidualGradient(ps, qs, E.val, dLensS, dES);
                EXPECT_EQ(std::memcmp(&es, &e[l], sizeof(double)), 0) << i << " " << L;
                for (int j = 0; j < 2; ++j)
                    EXPECT_EQ(dLensS[j], dLens[l][j]) << i << " " << L;
                for (int j = 0; j < 9; ++j)
                    EXPECT_EQ(dES[j], dE[l][j]) << i << " " << L;
                ++compared;
            }
        }
        EXPECT_GE(compared, 30) << L;
    }
}
#endif

TEST(EpipolarPixelResidual, RayAngleSinCosMatchesTheLibrary)
{
    // sinCosRayAngle replaces std::sin / std::cos for ray angles in [0, pi]: within a few ulps of 1 everywhere.
    double worst = 0;
    for (int k = 0; k <= 2000000; ++k) {
        const double th = CV_PI * k / 2000000.0;
        double s, c;
        od::sinCosRayAngle(th, s, c);
        worst = std::max(worst, std::max(std::abs(s - std::sin(th)), std::abs(c - std::cos(th))));
    }
    EXPECT_LT(worst, 4e-16);
}

TEST(EssentialFromFundamental, IsTheNearestEssentialMatrixOfTheSvd)
{
    // U diag(1, 1, 0) V' of F = U S V', for generic matrices and for nearly essential ones (the solvers'), any scale.
    cv::RNG rng(4101);
    double worst = 0;
    for (int trial = 0; trial < 2000; ++trial) {
        Matx33d F;
        for (double& f : F.val)
            f = rng.uniform(-1.0, 1.0);
        Mat w, u, vt;
        SVD::compute(Mat(F), w, u, vt);
        if (trial % 2) { // singular values 1, 1 - e, d
            const auto rz = rng.uniform(0.0, 0.3);
            const auto ry = 1.0 - rng.uniform(0.0, 0.5);
            const Matx33d S = Matx33d::diag(Vec3d(1.0, ry, rz));
            F = Matx33d(Mat(u * Mat(S) * vt)) * rng.uniform(1e-3, 1e3);
            SVD::compute(Mat(F), w, u, vt);
        }
        const Matx33d want(Mat(u * Mat(Matx33d::diag(Vec3d(1, 1, 0))) * vt));
        Matx33d E;
        ASSERT_TRUE(od::essentialFromFundamental(F, E)) << "trial " << trial;
        for (int i = 0; i < 9; ++i)
            worst = std::max(worst, std::abs(E.val[i] - want.val[i]));
    }
    EXPECT_LT(worst, 1e-10);
    // Rank one (no rotation) and non-finite matrices have no projection.
    Matx33d E;
    EXPECT_FALSE(od::essentialFromFundamental(Matx33d(1, 2, 3, 2, 4, 6, 3, 6, 9), E));
    EXPECT_FALSE(od::essentialFromFundamental(Matx33d::zeros(), E));
    EXPECT_FALSE(od::essentialFromFundamental(Matx33d(1, 0, 0, 0, 1, 0, 0, 0, std::nan("")), E));
}
