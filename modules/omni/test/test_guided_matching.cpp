// RootSIFT, the rim's perspective views and guided matching on synthetic fisheye images of one random scene at
// infinity, taken by a camera that only rotates (so that every E = [t]x R with the true R holds for every right match):
// a match is right when the rays of its two points (the test's own lens formulas) are related by the true rotation.
#include "expect_error.hpp"
#include "opencv2/omni/features.hpp"
#include "opencv2/omni/guided_matching.hpp"
#include "synthetic_images.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

using namespace cv;
using namespace cv::omni;
using namespace omni_test;

namespace {

const TestLens kLens = TestLens::make(Point2d(400.4, 399.7), 385.0, 190.0);
// A large rotation about an axis off the optical one: points move between the centre and the rim.
const Matx33d kR2 = rotY(40.0) * rotX(-12.0);
const Vec3d kT(0.3, -0.8, 0.52); // any t: the scene is at infinity

struct Pair {
    Mat img1, img2;
};

/** The pair with sensor noise (2 levels) on 8-bit images, so that SIFT's descriptors are not exact copies. */
const Pair& pair()
{
    static const Pair p = [] {
        const Texture tex = equirectTexture(randomPanorama(Size(2400, 1200), 20261224, 3000));
        Pair q;
        q.img1 = toSensor8(renderFisheye(Size(800, 800), kLens, tex, Matx33d::eye(), 2), 2.0, 1);
        q.img2 = toSensor8(renderFisheye(Size(800, 800), kLens, tex, kR2, 2), 2.0, 2);
        return q;
    }();
    return p;
}

Matx33d skew(const Vec3d& t) { return Matx33d(0, -t[2], t[1], t[2], 0, -t[0], -t[1], t[0], 0); }

OmniCamera trueCamera() { return OmniCamera(kLens.a, kLens.b, kLens.c, kLens.radius, 190.0, kLens.scale); }

MatchFeaturesParams knownField()
{
    MatchFeaturesParams p;
    p.center = kLens.c;
    p.radius = kLens.radius;
    return p;
}

/** Angle (degrees) between kR2 * ray1 and ray2, or 180 when a point has no ray. */
double rotationError(const Point2d& p1, const Point2d& p2)
{
    Vec3d d1, d2;
    if (!kLens.ray(p1.x, p1.y, d1) || !kLens.ray(p2.x, p2.y, d2))
        return 180.0;
    return std::acos(std::max(-1.0, std::min(1.0, (kR2 * d1).dot(d2)))) * 180.0 / CV_PI;
}

Point2d row(const Mat& p, int i) { return Point2d(p.at<double>(i, 0), p.at<double>(i, 1)); }

/** Right matches: within 0.4 degrees (a pixel is 0.25 degrees here) of the true rotation. */
int countRight(const Mat& p1, const Mat& p2)
{
    int good = 0;
    for (int i = 0; i < p1.rows; ++i)
        good += rotationError(row(p1, i), row(p2, i)) < 0.4;
    return good;
}

/** The pixel Sampson distance of a pair under E through the test's lens, by central differences of its rays (the
formula of guided_matching.hpp written again). */
double sampson(const Point2d& p, const Point2d& q, const Matx33d& E)
{
    const double h = 0.25;
    Vec3d x, y;
    if (!kLens.ray(p.x, p.y, x) || !kLens.ray(q.x, q.y, y))
        return std::numeric_limits<double>::infinity();
    auto grad = [&](const Point2d& a, const Vec3d& w) { // d (w . ray(a)) / d a
        Vec3d xp, xm, yp, ym;
        if (!kLens.ray(a.x + h, a.y, xp) || !kLens.ray(a.x - h, a.y, xm) || !kLens.ray(a.x, a.y + h, yp) ||
            !kLens.ray(a.x, a.y - h, ym))
            return Vec2d(0, 0);
        return Vec2d(w.dot(xp - xm) / (2 * h), w.dot(yp - ym) / (2 * h));
    };
    const Matx33d En = E * (1.0 / norm(E));
    const double f = y.dot(En * x);
    const Vec2d g1 = grad(p, En.t() * y), g2 = grad(q, En * x);
    return std::abs(f) / std::sqrt(g1.dot(g1) + g2.dot(g2));
}

} // namespace

TEST(RootSift, descriptorIsTheSquareRootOfTheL1NormalisedSift)
{
    MatchFeaturesParams sift = knownField();
    sift.rootSift = false;
    MatchFeaturesParams root = knownField();
    root.rootSift = true;
    const ImageFeatures fs = detectFeatures(pair().img1, sift);
    const ImageFeatures fr = detectFeatures(pair().img1, root);
    ASSERT_EQ(fs.points.size(), fr.points.size());
    ASSERT_GT(fs.points.size(), 300u);
    EXPECT_EQ(fs.descriptors.type(), CV_8U);
    EXPECT_EQ(fr.descriptors.type(), CV_8U);
    EXPECT_FALSE(fs.rootSift);
    EXPECT_TRUE(fr.rootSift);
    ASSERT_EQ(fr.descriptors.size(), fs.descriptors.size());
    // RootSIFT: d' = sqrt(d / |d|_1), a unit vector, stored as round(512 d').
    double worst = 0, worstNorm = 0;
    for (int i = 0; i < fs.descriptors.rows; ++i) {
        EXPECT_EQ(fs.points[i], fr.points[i]);
        double l1 = 0, l2 = 0;
        for (int k = 0; k < 128; ++k)
            l1 += fs.descriptors.at<uchar>(i, k);
        ASSERT_GT(l1, 0);
        for (int k = 0; k < 128; ++k) {
            const double expected = std::sqrt(fs.descriptors.at<uchar>(i, k) / l1);
            const double got = fr.descriptors.at<uchar>(i, k) / 512.0;
            worst = std::max(worst, std::abs(expected - got));
            l2 += got * got;
        }
        worstNorm = std::max(worstNorm, std::abs(std::sqrt(l2) - 1.0));
    }
    EXPECT_LE(worst, 0.5 / 512 + 1e-12); // the rounding only
    EXPECT_LT(worstNorm, 0.02);
    EXPECT_GT(worst, 0.0);               // not SIFT itself
    // Both descriptors match as well on this pair: most of the matches right.
    Mat p1, p2;
    const int n = matchFeatures(pair().img1, pair().img2, p1, p2, noArray(), root);
    std::printf("[rootsift] %d matches, %d right\n", n, countRight(p1, p2));
    EXPECT_GT(n, 100);
    EXPECT_GT(countRight(p1, p2), 0.9 * n);
}

TEST(RimViews, keypointsBeyondTheRimAngleComeFromTheViewsAndMatchRight)
{
    MatchFeaturesParams plain = knownField();
    MatchFeaturesParams rim = knownField();
    rim.perspectiveRim = true;
    rim.fov = 190.0;
    const ImageFeatures f = detectFeatures(pair().img1, rim);
    ASSERT_EQ(f.descriptors.rows, static_cast<int>(f.points.size()));
    int beyond = 0;
    for (const Point2d& p : f.points) {
        Vec3d d;
        ASSERT_TRUE(kLens.ray(p.x, p.y, d)) << p; // inside the view field
        beyond += std::acos(d[2]) > rim.rimAngle * CV_PI / 180.0;
    }
    EXPECT_GT(beyond, 100);
    Mat a1, a2, b1, b2;
    const int nPlain = matchFeatures(pair().img1, pair().img2, a1, a2, noArray(), plain);
    const int nRim = matchFeatures(pair().img1, pair().img2, b1, b2, noArray(), rim);
    // The right matches with a point beyond 70 degrees (where the two views see the scene stretched differently).
    auto rimRight = [](const Mat& p1, const Mat& p2) {
        int k = 0;
        for (int i = 0; i < p1.rows; ++i) {
            Vec3d d1, d2;
            if (rotationError(row(p1, i), row(p2, i)) < 0.4 && kLens.ray(p1.at<double>(i, 0), p1.at<double>(i, 1), d1) &&
                kLens.ray(p2.at<double>(i, 0), p2.at<double>(i, 1), d2))
                k += std::max(std::acos(d1[2]), std::acos(d2[2])) > 70.0 * CV_PI / 180.0;
        }
        return k;
    };
    std::printf("[rim] plain %d matches (%d right, %d right beyond 70 deg), rim views %d (%d right, %d beyond)\n",
                nPlain, countRight(a1, a2), rimRight(a1, a2), nRim, countRight(b1, b2), rimRight(b1, b2));
    // Positions mapped back from the views are exact: the matches are as right as the plain ones.
    EXPECT_GT(countRight(b1, b2), 0.9 * nRim);
    EXPECT_GT(rimRight(b1, b2), rimRight(a1, a2));

    MatchFeaturesParams bad = rim;
    bad.fov = 0;
    expectThrowsWith([&] { detectFeatures(pair().img1, bad); }, "perspectiveRim needs fov");
    bad = rim;
    bad.radius = 0;
    expectThrowsWith([&] { detectFeatures(pair().img1, bad); }, "perspectiveRim needs the view field");
    bad = rim;
    bad.rimAngle = 95;
    expectThrowsWith([&] { detectFeatures(pair().img1, bad); }, "rimAngle");
}

TEST(GuidedMatching, moreRightMatchesThanUnguidedAndNoneOffTheEpipolarBound)
{
    const MatchFeaturesParams p = knownField();
    const ImageFeatures f1 = detectFeatures(pair().img1, p), f2 = detectFeatures(pair().img2, p);
    Mat u1, u2;
    const int nUnguided = matchFeatures(f1, f2, u1, u2, noArray(), p);
    const int rightUnguided = countRight(u1, u2);

    const Matx33d E = skew(kT) * kR2;
    const double sigma = 0.3;
    GuidedMatchParams gp;
    Mat g1, g2, s;
    const int nGuided = guidedMatchFeatures(f1, f2, trueCamera(), Mat(E), sigma, g1, g2, s, gp);
    const int rightGuided = countRight(g1, g2);
    std::printf("[guided] unguided %d matches (%d right), guided %d (%d right)\n", nUnguided, rightUnguided, nGuided,
                rightGuided);
    ASSERT_EQ(g1.rows, nGuided);
    ASSERT_EQ(s.rows, nGuided);
    EXPECT_GT(rightGuided, rightUnguided * 1.05);
    EXPECT_GT(rightGuided, 0.85 * nGuided);
    const double bound = std::max(gp.sigmas * sigma, gp.minThreshold);
    for (int i = 0; i < nGuided; ++i) {
        EXPECT_LT(sampson(row(g1, i), row(g2, i), E), bound * 1.01) << i;
        if (i) {
            EXPECT_GE(s.at<double>(i - 1), s.at<double>(i));
        }
    }
    // The scale of E does not matter; a tighter bound keeps fewer matches, all within it.
    Mat h1, h2;
    EXPECT_EQ(guidedMatchFeatures(f1, f2, trueCamera(), Mat(E * 7.5), sigma, h1, h2, noArray(), gp), nGuided);
    GuidedMatchParams tight = gp;
    tight.minThreshold = 0.2;
    tight.sigmas = 1.0;
    const int nTight = guidedMatchFeatures(f1, f2, trueCamera(), Mat(E), 0.2, h1, h2, noArray(), tight);
    EXPECT_LT(nTight, nGuided);
    for (int i = 0; i < nTight; ++i)
        EXPECT_LT(sampson(row(h1, i), row(h2, i), E), 0.2 * 1.01) << i;
    // Rivals only among the candidates (rivalFactor 1): the ratio test refuses no more.
    GuidedMatchParams noRivals = gp;
    noRivals.rivalFactor = 1.0;
    EXPECT_GE(guidedMatchFeatures(f1, f2, trueCamera(), Mat(E), sigma, h1, h2, noArray(), noRivals), nGuided);
    // A wrong E (another rotation) gathers few right matches.
    Mat w1, w2;
    guidedMatchFeatures(f1, f2, trueCamera(), Mat(skew(kT) * rotY(25.0)), sigma, w1, w2, noArray(), gp);
    EXPECT_LT(countRight(w1, w2), rightGuided / 4);
    // The image overload detects the same features.
    Mat i1, i2;
    EXPECT_EQ(guidedMatchFeatures(pair().img1, pair().img2, trueCamera(), Mat(E), sigma, i1, i2, noArray(), gp, p),
              nGuided);
}

TEST(GuidedMatching, badInputsNameTheArgument)
{
    const MatchFeaturesParams p = knownField();
    const ImageFeatures f1 = detectFeatures(pair().img1, p), f2 = detectFeatures(pair().img2, p);
    const OmniCamera cam = trueCamera();
    const Mat E(skew(kT) * kR2);
    Mat q1, q2;
    expectThrowsWith([&] { guidedMatchFeatures(ImageFeatures(), f2, cam, E, 0.3, q1, q2); }, "features1 is empty");
    expectThrowsWith([&] { guidedMatchFeatures(f1, ImageFeatures(), cam, E, 0.3, q1, q2); }, "features2 is empty");
    expectThrowsWith([&] { guidedMatchFeatures(f1, f2, cam, Mat(), 0.3, q1, q2); }, "E is empty");
    expectThrowsWith([&] { guidedMatchFeatures(f1, f2, cam, Mat::eye(2, 3, CV_64F), 0.3, q1, q2); },
                     "E must be a 3 x 3");
    Mat nanE = E.clone();
    nanE.at<double>(1, 2) = std::numeric_limits<double>::quiet_NaN();
    expectThrowsWith([&] { guidedMatchFeatures(f1, f2, cam, nanE, 0.3, q1, q2); }, "E contains NaN");
    expectThrowsWith([&] { guidedMatchFeatures(f1, f2, cam, Mat::zeros(3, 3, CV_64F), 0.3, q1, q2); }, "E is zero");
    expectThrowsWith([&] { guidedMatchFeatures(f1, f2, cam, E, std::nan(""), q1, q2); }, "noiseSigma");
    expectThrowsWith([&] { guidedMatchFeatures(f1, f2, cam, E, -1.0, q1, q2); }, "noiseSigma");
    ImageFeatures nanPoint = f1;
    nanPoint.points[3].x = std::numeric_limits<double>::quiet_NaN();
    expectThrowsWith([&] { guidedMatchFeatures(nanPoint, f2, cam, E, 0.3, q1, q2); }, "features1 has a point with NaN");
    ImageFeatures nanDesc = f2;
    f2.descriptors.convertTo(nanDesc.descriptors, CV_32F); // float descriptors are accepted too
    nanDesc.descriptors.at<float>(0, 0) = std::numeric_limits<float>::quiet_NaN();
    expectThrowsWith([&] { guidedMatchFeatures(f1, nanDesc, cam, E, 0.3, q1, q2); }, "features2's descriptors contain NaN");
    ImageFeatures shortDesc = f2;
    shortDesc.descriptors = f2.descriptors.rowRange(0, 5).clone();
    expectThrowsWith([&] { guidedMatchFeatures(f1, shortDesc, cam, E, 0.3, q1, q2); }, "features2 must have one");
    MatchFeaturesParams sift = p;
    sift.rootSift = false;
    const ImageFeatures fs = detectFeatures(pair().img2, sift);
    expectThrowsWith([&] { guidedMatchFeatures(f1, fs, cam, E, 0.3, q1, q2); }, "SIFT and RootSIFT mixed");
    expectThrowsWith([&] { matchFeatures(f1, fs, q1, q2); }, "SIFT and RootSIFT mixed");
    GuidedMatchParams bad;
    bad.ratio = 0;
    expectThrowsWith([&] { guidedMatchFeatures(f1, f2, cam, E, 0.3, q1, q2, noArray(), bad); }, "params.ratio");
    bad = GuidedMatchParams();
    bad.sigmas = -2;
    expectThrowsWith([&] { guidedMatchFeatures(f1, f2, cam, E, 0.3, q1, q2, noArray(), bad); }, "params.sigmas");
    bad = GuidedMatchParams();
    bad.rivalFactor = 0.5;
    expectThrowsWith([&] { guidedMatchFeatures(f1, f2, cam, E, 0.3, q1, q2, noArray(), bad); }, "params.rivalFactor");
    bad = GuidedMatchParams();
    bad.minThreshold = std::numeric_limits<double>::infinity();
    expectThrowsWith([&] { guidedMatchFeatures(f1, f2, cam, E, 0.3, q1, q2, noArray(), bad); }, "params.minThreshold");
    expectThrowsWith([&] { guidedMatchFeatures(Mat(), pair().img2, cam, E, 0.3, q1, q2); }, "image1 is empty");
}
