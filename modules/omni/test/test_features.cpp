// matchFeatures on synthetic fisheye images of one random scene taken by a camera that only rotates: a match is
// right when the rays of its two points (the test's own lens formulas) are related by the true rotation.
#include "expect_error.hpp"
#include "opencv2/omni/features.hpp"
#include "synthetic_images.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

using namespace cv;
using namespace cv::omni;
using namespace omni_test;

namespace {

const TestLens kLens = TestLens::make(Point2d(400.4, 399.7), 385.0, 183.0);
const Matx33d kR2 = rotY(18.0) * rotX(-6.0); // world -> camera 2; camera 1 is the world frame

struct Pair {
    Mat img1, img2;
};

const Pair& pair()
{
    static const Pair p = [] {
        const Mat pano = randomPanorama(Size(2400, 1200), 20261214);
        const Texture tex = equirectTexture(pano);
        Pair q;
        renderFisheye(Size(800, 800), kLens, tex, Matx33d::eye(), 2).convertTo(q.img1, CV_8UC3, 255.0);
        renderFisheye(Size(800, 800), kLens, tex, kR2, 2).convertTo(q.img2, CV_8UC3, 255.0);
        return q;
    }();
    return p;
}

/** Angle (degrees) between kR2 * ray1 and ray2, or 180 when a point has no ray. */
double rotationError(const Point2d& p1, const Point2d& p2)
{
    Vec3d d1, d2;
    if (!kLens.ray(p1.x, p1.y, d1) || !kLens.ray(p2.x, p2.y, d2))
        return 180.0;
    const Vec3d e = kR2 * d1;
    return std::acos(std::max(-1.0, std::min(1.0, e.dot(d2)))) * 180.0 / CV_PI;
}

/** Fraction of matches within 0.3 degrees (a pixel is 0.24 degrees here) of the true rotation. */
double fractionCorrect(const Mat& p1, const Mat& p2)
{
    int good = 0;
    for (int i = 0; i < p1.rows; ++i)
        good += rotationError(Point2d(p1.at<double>(i, 0), p1.at<double>(i, 1)),
                              Point2d(p2.at<double>(i, 0), p2.at<double>(i, 1))) < 0.3;
    return p1.rows ? static_cast<double>(good) / p1.rows : 0.0;
}

} // namespace

TEST(MatchFeatures, rotatedCameraMatchesFollowTheRotation)
{
    Mat p1, p2, s;
    const int n = matchFeatures(pair().img1, pair().img2, p1, p2, s);
    const double good = fractionCorrect(p1, p2);
    std::printf("[rotation] %d matches, %.1f %% within 0.3 deg of the true rotation\n", n, 100 * good);
    ASSERT_EQ(p1.rows, n);
    EXPECT_EQ(p1.type(), CV_64F);
    EXPECT_EQ(p1.cols, 2);
    EXPECT_GT(n, 150);
    EXPECT_GT(good, 0.9);
    // Sorted by distinctiveness 1 - ratio, best first, all past the ratio bound; points inside the view field, away from the rim.
    for (int i = 0; i < n; ++i) {
        EXPECT_GT(s.at<double>(i), 1.0 - 0.8);
        EXPECT_LT(s.at<double>(i), 1.0);
        if (i) {
            EXPECT_GE(s.at<double>(i - 1), s.at<double>(i));
        }
        EXPECT_LT(norm(Point2d(p1.at<double>(i, 0), p1.at<double>(i, 1)) - kLens.c), kLens.radius * 0.97 - 2.0);
        EXPECT_LT(norm(Point2d(p2.at<double>(i, 0), p2.at<double>(i, 1)) - kLens.c), kLens.radius * 0.97 - 2.0);
    }
    // The best-scored quarter is at least as clean as the whole.
    EXPECT_GE(fractionCorrect(p1.rowRange(0, n / 4), p2.rowRange(0, n / 4)), good - 0.02);
    // No duplicated match.
    for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j)
            EXPECT_FALSE(norm(p1.row(i), p1.row(j)) < 1e-6 && norm(p2.row(i), p2.row(j)) < 1e-6) << i << " " << j;
}

TEST(MatchFeatures, optionsAndOutputTypes)
{
    // Known view field instead of detection; the keypoint cap; float vectors; grey and float images.
    MatchFeaturesParams p;
    p.center = kLens.c;
    p.radius = kLens.radius;
    std::vector<Point2f> a, b;
    const int nKnown = matchFeatures(pair().img1, pair().img2, a, b, noArray(), p);
    EXPECT_EQ(static_cast<int>(a.size()), nKnown);
    EXPECT_GT(nKnown, 150);
    Mat pa(a, true), pb(b, true);
    pa = pa.reshape(1, nKnown);
    pb = pb.reshape(1, nKnown);
    pa.convertTo(pa, CV_64F);
    pb.convertTo(pb, CV_64F);
    EXPECT_GT(fractionCorrect(pa, pb), 0.9);

    MatchFeaturesParams capped;
    capped.maxFeatures = 150;
    Mat c1, c2;
    const int nCapped = matchFeatures(pair().img1, pair().img2, c1, c2, noArray(), capped);
    std::printf("[options] known field %d matches, 150 keypoints %d matches\n", nKnown, nCapped);
    EXPECT_LE(nCapped, 150);
    EXPECT_GT(nCapped, 20);

    Mat g1, g2, f1, f2;
    cvtColor(pair().img1, g1, COLOR_BGR2GRAY);
    cvtColor(pair().img2, g2, COLOR_BGR2GRAY);
    g1.convertTo(f1, CV_32F, 1.0 / 255.0);
    g2.convertTo(f2, CV_32F, 1.0 / 255.0);
    Mat q1, q2;
    const int nFloat = matchFeatures(f1, f2, q1, q2);
    EXPECT_GT(nFloat, 150);
    EXPECT_GT(fractionCorrect(q1, q2), 0.9);

    // Without the mutual check and with a looser ratio there are more matches, and no fewer wrong ones.
    MatchFeaturesParams loose;
    loose.crossCheck = false;
    loose.ratio = 0.95;
    Mat l1, l2;
    const int nLoose = matchFeatures(pair().img1, pair().img2, l1, l2, noArray(), loose);
    EXPECT_GT(nLoose, nKnown);
    EXPECT_LT(fractionCorrect(l1, l2), fractionCorrect(pa, pb));

    // Perspective images (no dark surround) with the view field switched off.
    const Texture tex = equirectTexture(randomPanorama(Size(2400, 1200), 5));
    Mat v1, v2;
    renderPinhole(Size(400, 300), 70.0, Matx33d::eye(), tex, Matx33d::eye(), 2).convertTo(v1, CV_8UC3, 255.0);
    renderPinhole(Size(400, 300), 70.0, rotY(-8.0).t(), tex, Matx33d::eye(), 2).convertTo(v2, CV_8UC3, 255.0);
    MatchFeaturesParams whole;
    whole.useViewField = false;
    Mat w1, w2;
    EXPECT_GT(matchFeatures(v1, v2, w1, w2, noArray(), whole), 50);
}

TEST(MatchFeatures, userMask)
{
    // The left half of the image masked out (a camera body in view): no match has a point there, nor within 4 px
    // of the mask's edge. Control: without the mask, many do.
    MatchFeaturesParams p;
    p.center = kLens.c;
    p.radius = kLens.radius;
    Mat m1, m2;
    const int nAll = matchFeatures(pair().img1, pair().img2, m1, m2, noArray(), p);
    int leftAll = 0;
    for (int i = 0; i < nAll; ++i)
        leftAll += m1.at<double>(i, 0) < 400 + 4 || m2.at<double>(i, 0) < 400 + 4;
    p.mask = Mat(pair().img1.size(), CV_8U, Scalar(255));
    p.mask.colRange(0, 400).setTo(0);
    Mat q1, q2;
    const int n = matchFeatures(pair().img1, pair().img2, q1, q2, noArray(), p);
    int left = 0;
    for (int i = 0; i < n; ++i)
        left += q1.at<double>(i, 0) < 400 + 4 || q2.at<double>(i, 0) < 400 + 4;
    std::printf("[mask] %d matches, %d on the masked side (without the mask: %d of %d)\n", n, left, leftAll, nAll);
    EXPECT_GT(n, 30);
    EXPECT_EQ(left, 0);
    EXPECT_GT(leftAll, 30);
    MatchFeaturesParams bad = p;
    bad.mask = Mat(10, 10, CV_8U, Scalar(255));
    Mat b1, b2;
    expectThrowsWith([&] { matchFeatures(pair().img1, pair().img2, b1, b2, noArray(), bad); }, "mask must be CV_8UC1");
    bad.mask = Mat(pair().img1.size(), CV_8U, Scalar(0));
    expectThrowsWith([&] { matchFeatures(pair().img1, pair().img2, b1, b2, noArray(), bad); }, "and the mask");
}

TEST(MatchFeatures, clearErrors)
{
    Mat p1, p2;
    const Mat& img = pair().img1;
    expectThrowsWith([&] { matchFeatures(Mat(), img, p1, p2); }, "image1 is empty");
    expectThrowsWith([&] { matchFeatures(img, Mat(), p1, p2); }, "image2 is empty");
    expectThrowsWith([&] { matchFeatures(img, Mat(100, 100, CV_8UC2), p1, p2); }, "image2 must be a 2-D image");
    expectThrowsWith([&] { matchFeatures(Mat(100, 100, CV_32S, Scalar(1)), img, p1, p2); }, "CV_8U, CV_16U");
    Mat nan(100, 100, CV_32F, Scalar(0.5));
    nan.at<float>(3, 3) = std::numeric_limits<float>::quiet_NaN();
    expectThrowsWith([&] { matchFeatures(img, nan, p1, p2); }, "NaN");
    // A black image has no view field; a uniform grey one without the view field has no keypoints.
    expectThrowsWith([&] { matchFeatures(Mat(300, 300, CV_8U, Scalar(0)), img, p1, p2); }, "image1: detectViewField");
    MatchFeaturesParams whole;
    whole.useViewField = false;
    expectThrowsWith([&] { matchFeatures(img, Mat(300, 300, CV_8U, Scalar(90)), p1, p2, noArray(), whole); },
                     "SIFT keypoints in image2");
    MatchFeaturesParams bad;
    bad.ratio = 1.5;
    expectThrowsWith([&] { matchFeatures(img, img, p1, p2, noArray(), bad); }, "ratio");
    bad = MatchFeaturesParams();
    bad.maxFeatures = -3;
    expectThrowsWith([&] { matchFeatures(img, img, p1, p2, noArray(), bad); }, "maxFeatures");
    bad = MatchFeaturesParams();
    bad.center = Point2d(5000, 5000);
    bad.radius = 10;
    expectThrowsWith([&] { matchFeatures(img, img, p1, p2, noArray(), bad); }, "leaves no pixel");
}
