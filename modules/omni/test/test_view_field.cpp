// detectViewField on synthetic fisheye images made with the lens formulas written in synthetic_images.hpp.
// Bounds: centre within 0.5 px, radius within 0.5 % (what the end-to-end calibration needs of the field).
#include "expect_error.hpp"
#include "opencv2/omni/view_field.hpp"
#include "synthetic_images.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <functional>
#include <map>
#include <tuple>
#include <vector>
#include <string>

using namespace cv;
using namespace cv::omni;
using namespace omni_test;

namespace {

const double kCentreTol = 0.5;   // px
const double kRadiusTol = 0.005; // relative

void expectField(const ViewField& vf, const TestLens& L, const char* what)
{
    const double dc = norm(vf.center - L.c), dr = std::abs(vf.radius - L.radius) / L.radius;
    std::printf("[%s] centre error %.3f px, radius error %.4f %% (%d of %d boundary points inliers, rms %.3f px)\n",
                what, dc, 100 * dr, vf.inliers, vf.boundaryPoints, vf.rms);
    EXPECT_LT(dc, kCentreTol) << what;
    EXPECT_LT(dr, kRadiusTol) << what;
}

/** 8-bit BGR fisheye of the smooth checkerboard. */
Mat checkerFisheye(Size size, const TestLens& L, int ss = 3, const Texture& tex = checkerTexture(12.0))
{
    Mat f = renderFisheye(size, L, tex, Matx33d::eye(), ss), u8;
    f.convertTo(u8, CV_8UC3, 255.0);
    return u8;
}

/** The checkerboard with the scene black (or nearly) near the rim over part of the azimuths, as an unlit wall. */
Texture darkRimTexture(double fromDeg, double toDeg, double thetaDeg, float level)
{
    const Texture base = checkerTexture(12.0);
    return [=](const Vec3d& d) {
        const double th = std::acos(d[2] / std::sqrt(d.dot(d))) * 180.0 / CV_PI;
        double az = std::atan2(d[1], d[0]) * 180.0 / CV_PI;
        if (az < 0)
            az += 360.0;
        if (th > thetaDeg && az >= fromDeg && az <= toDeg)
            return Vec3f::all(level);
        return base(d);
    };
}

} // namespace

TEST(ViewField, circle183Degrees)
{
    const TestLens L = TestLens::make(Point2d(401.3, 318.6), 290.4, 183.0);
    const ViewField vf = detectViewField(checkerFisheye(Size(800, 640), L));
    expectField(vf, L, "183 deg circle");
    EXPECT_FALSE(vf.elliptic);
    EXPECT_EQ(vf.affine, Matx22d::eye());
    EXPECT_NEAR(vf.ellipse.center.x, L.c.x, kCentreTol);
    EXPECT_NEAR(vf.ellipse.size.width, 2 * L.radius, 2 * kRadiusTol * L.radius);
}

TEST(ViewField, divisionLensWithoutAntialiasing)
{
    // One sample per pixel: a jagged rim, the pixel centre decides.
    const TestLens L = TestLens::make(Point2d(512.0, 384.5), 350.2, 190.0, -0.4);
    expectField(detectViewField(checkerFisheye(Size(1024, 768), L, 1)), L, "division, 1 spp");
}

TEST(ViewField, darkSceneAtTheRim)
{
    // 140 degrees of the rim black (as the background), 60 more nearly black (3 % grey).
    const TestLens L = TestLens::make(Point2d(400.7, 300.2), 270.0, 183.0);
    Mat img = checkerFisheye(Size(800, 600), L, 3, darkRimTexture(10.0, 150.0, 75.0, 0.0f));
    Mat img2 = checkerFisheye(Size(800, 600), L, 3, darkRimTexture(200.0, 260.0, 80.0, 0.03f));
    img = min(img, img2);
    expectField(detectViewField(img), L, "dark rim");
}

TEST(ViewField, blackCornerRegion)
{
    // The whole lower-right quadrant of the image black: the scene there is dark and the rim invisible.
    const TestLens L = TestLens::make(Point2d(410.2, 305.9), 280.0, 185.0);
    Mat img = checkerFisheye(Size(820, 620), L);
    img(Rect(410, 306, 410, 314)).setTo(Scalar::all(0));
    expectField(detectViewField(img), L, "black quadrant");
}

TEST(ViewField, brightLabelOutsideTheField)
{
    // A camera's date stamp in the black corner: rays through it see a rise before the rim.
    const TestLens L = TestLens::make(Point2d(400.5, 300.5), 260.0, 183.0);
    Mat img = checkerFisheye(Size(800, 600), L);
    putText(img, "2026-12-14 17:05", Point(560, 585), FONT_HERSHEY_SIMPLEX, 0.6, Scalar(255, 255, 255), 2);
    rectangle(img, Rect(10, 10, 90, 40), Scalar(200, 220, 255), FILLED);
    expectField(detectViewField(img), L, "bright label outside");
}

TEST(ViewField, fieldCutByTheImageBorder)
{
    // Taller than the image: top and bottom of the circle are outside.
    const TestLens L = TestLens::make(Point2d(420.4, 250.3), 300.0, 180.0);
    expectField(detectViewField(checkerFisheye(Size(840, 500), L)), L, "cut by the border");
}

TEST(ViewField, ellipticField)
{
    // Non-square pixels and a tilted sensor: A symmetric with det 1, axes 1.06 and 1/1.06 at 25 degrees.
    TestLens L = TestLens::make(Point2d(398.6, 301.1), 260.0, 183.0);
    const double phi = 25.0 * CV_PI / 180.0, k1 = 1.06, k2 = 1.0 / 1.06;
    const double c = std::cos(phi), s = std::sin(phi);
    L.A = Matx22d(k1 * c * c + k2 * s * s, (k1 - k2) * c * s, (k1 - k2) * c * s, k1 * s * s + k2 * c * c);
    const ViewField vf = detectViewField(checkerFisheye(Size(800, 620), L));
    expectField(vf, L, "ellipse");
    EXPECT_TRUE(vf.elliptic);
    const double dA = norm(Mat(vf.affine), Mat(L.A), NORM_INF);
    std::printf("[ellipse] |A - A_true|_inf = %.5f\n", dA);
    EXPECT_LT(dA, 0.003);
    // Points of the true boundary map onto the detected circle.
    double worst = 0;
    const Matx22d Ai = L.A.inv();
    for (int k = 0; k < 72; ++k) {
        const double t = 2 * CV_PI * k / 72;
        const Point2d x(L.radius * std::cos(t), L.radius * std::sin(t));
        const Point2d u = L.c + Point2d(Ai(0, 0) * x.x + Ai(0, 1) * x.y, Ai(1, 0) * x.x + Ai(1, 1) * x.y);
        const Point2d d = u - vf.center;
        const Point2d y(vf.affine(0, 0) * d.x + vf.affine(0, 1) * d.y, vf.affine(1, 0) * d.x + vf.affine(1, 1) * d.y);
        worst = std::max(worst, std::abs(norm(y) - vf.radius));
    }
    std::printf("[ellipse] worst boundary error %.3f px\n", worst);
    EXPECT_LT(worst, 0.5);
    // The camera it gives uses the same affine.
    const OmniCamera cam = vf.camera(183.0);
    EXPECT_EQ(cam.affine, vf.affine);
    EXPECT_NEAR(cam.theta(cam.radius), 0.5 * 183.0 * CV_PI / 180.0, 1e-12);

    // Circles only: the best circle, not the ellipse.
    ViewFieldParams p;
    p.allowEllipse = false;
    const ViewField circle = detectViewField(checkerFisheye(Size(800, 620), L), p);
    EXPECT_FALSE(circle.elliptic);
    EXPECT_EQ(circle.affine, Matx22d::eye());
}

TEST(ViewField, depthsChannelsAndNoise)
{
    const TestLens L = TestLens::make(Point2d(300.4, 240.8), 210.3, 183.0);
    const Mat f = renderFisheye(Size(600, 480), L, checkerTexture(15.0));
    Mat u8, u16, gray, f64;
    f.convertTo(u8, CV_8UC3, 255.0);
    f.convertTo(u16, CV_16UC3, 65535.0);
    f.convertTo(f64, CV_64FC3);
    cvtColor(u8, gray, COLOR_BGR2GRAY);
    Mat bgra;
    cvtColor(u8, bgra, COLOR_BGR2BGRA);
    expectField(detectViewField(u8), L, "8U colour");
    expectField(detectViewField(u16), L, "16U colour");
    expectField(detectViewField(f), L, "32F colour");
    expectField(detectViewField(f64), L, "64F colour");
    expectField(detectViewField(gray), L, "8U grey");
    expectField(detectViewField(bgra), L, "8U BGRA");
    // Sensor noise, background not exactly black.
    Mat noisy(u8.size(), CV_32FC3);
    RNG rng(7);
    rng.fill(noisy, RNG::NORMAL, Scalar::all(6.0), Scalar::all(3.0));
    Mat n8;
    Mat(f * 255.0 + noisy).convertTo(n8, CV_8UC3);
    expectField(detectViewField(n8), L, "noise 3/255");

    // OpenCV-style overload.
    Point2d c;
    double r = 0;
    Mat A;
    const RotatedRect box = detectViewField(u8, c, r, A);
    EXPECT_LT(norm(c - L.c), kCentreTol);
    EXPECT_NEAR(r, L.radius, kRadiusTol * L.radius);
    EXPECT_EQ(A.size(), Size(2, 2));
    EXPECT_NEAR(box.size.width, 2 * r, 1e-3);
}

TEST(ViewField, clearErrors)
{
    expectThrowsWith([] { detectViewField(Mat()); }, "image is empty");
    expectThrowsWith([] { detectViewField(Mat(100, 100, CV_8U, Scalar(0))); }, "no contrast");
    expectThrowsWith([] { detectViewField(Mat(100, 100, CV_8UC3, Scalar::all(255))); }, "no contrast");
    expectThrowsWith([] { detectViewField(Mat(100, 100, CV_8UC2, Scalar::all(3))); }, "1, 3 or 4 channels");
    expectThrowsWith([] { detectViewField(Mat(100, 100, CV_8S, Scalar(3))); }, "depth");
    expectThrowsWith([] { detectViewField(Mat(8, 8, CV_8U, Scalar(3))); }, "too small");
    Mat nan(100, 100, CV_32F, Scalar(0.5));
    nan.at<float>(5, 5) = std::numeric_limits<float>::quiet_NaN();
    expectThrowsWith([&] { detectViewField(nan); }, "NaN");
    // A perspective image: bright everywhere, no dark surround.
    const Mat persp = renderPinhole(Size(320, 240), 70.0, Matx33d::eye(), checkerTexture(10.0), Matx33d::eye(), 1);
    expectThrowsWith([&] { detectViewField(persp); }, "no view field found");
    // Noise everywhere.
    Mat noise(240, 320, CV_8U);
    RNG rng(3);
    rng.fill(noise, RNG::UNIFORM, 0, 256);
    EXPECT_THROW(detectViewField(noise), cv::Exception);
    // A bright square, no circle: the boundary points do not fit one.
    Mat square(400, 400, CV_8U, Scalar(0));
    square(Rect(100, 100, 200, 200)).setTo(200);
    EXPECT_THROW(detectViewField(square), cv::Exception);
    // Bad parameters.
    ViewFieldParams bad;
    bad.minContrast = 2.0;
    expectThrowsWith([&] { detectViewField(persp, bad); }, "minContrast");
    ViewFieldParams huge;
    huge.ellipseTolerance = 1e300;
    expectThrowsWith([&] { detectViewField(persp, huge); }, "ellipseTolerance in [0, 1e6)");
}

// ---------------------------------------------------------------------------------------------------------------
// View fields as real sensors give them: every frame of a sequence (the scene turns in front of the lens), each
// cause of a wrong field on its own, the centre within 0.5 px and the radius within 0.2 %.

namespace {

const double kSeqRadiusTol = 0.002; // relative

/** One cause applied to a render (CV_32FC3) of frame k, returning the 8-bit sensor image. */
using Cause = std::function<Mat(Mat render, const TestLens& L, int k)>;

/** Frame k of the sequence: the random panorama turned by 23 k degrees about the vertical and tilted a little. */
Mat sequenceFrame(Size size, const TestLens& L, int k)
{
    static const Mat pano = randomPanorama(Size(720, 360), 11, 1500);
    // The renders are cached: the causes and their controls share the lens kCauseLens.
    static std::map<std::tuple<int, int, double, double, double, int>, Mat> cache;
    const auto key = std::make_tuple(size.width, size.height, L.c.x, L.c.y, L.radius, k);
    auto it = cache.find(key);
    if (it == cache.end())
        it = cache.emplace(key, renderFisheye(size, L, equirectTexture(pano), rotY(23.0 * k) * rotX(5.0 * std::sin(k)),
                                              2)).first;
    return it->second.clone();
}

//! The lens of the cause tests: a 190-degree circle in a 640 x 480 image.
const TestLens kCauseLens = TestLens::make(Point2d(320.6, 241.3), 218.0, 190.0);

struct SequenceErrors {
    double centre = 0, radius = 0; // worst over the frames (px, relative)
};

SequenceErrors runSequence(const char* what, Size size, const TestLens& L, const Cause& cause, int frames,
                           const ViewFieldParams& params = ViewFieldParams(), std::vector<Mat>* images = nullptr)
{
    SequenceErrors worst;
    for (int k = 0; k < frames; ++k) {
        const Mat img = cause(sequenceFrame(size, L, k), L, k);
        if (images)
            images->push_back(img);
        ViewField vf;
        try {
            vf = detectViewField(img, params);
        } catch (const cv::Exception& e) {
            std::printf("[%s] frame %d: %s\n", what, k, e.err.c_str());
            worst.centre = worst.radius = 1e9;
            continue;
        }
        const double dc = norm(vf.center - L.c), dr = std::abs(vf.radius - L.radius) / L.radius;
        std::printf("[%s] frame %d: centre error %.3f px, radius error %.4f %% (%d of %d inliers)\n", what, k, dc,
                    100 * dr, vf.inliers, vf.boundaryPoints);
        worst.centre = std::max(worst.centre, dc);
        worst.radius = std::max(worst.radius, dr);
    }
    return worst;
}

void expectSequence(const SequenceErrors& e, const char* what)
{
    EXPECT_LT(e.centre, kCentreTol) << what;
    EXPECT_LT(e.radius, kSeqRadiusTol) << what;
}

const int kFrames = 5;

/** The field of a sequence's frames together against the truth, at the bounds of every frame. */
void expectSequenceField(const ViewField& vf, const TestLens& L, const char* what)
{
    const double dc = norm(vf.center - L.c), dr = std::abs(vf.radius - L.radius) / L.radius;
    std::printf("[%s] centre error %.3f px, radius error %.4f %%\n", what, dc, 100 * dr);
    EXPECT_LT(dc, kCentreTol) << what;
    EXPECT_LT(dr, kSeqRadiusTol) << what;
}

} // namespace

TEST(ViewFieldCauses, vignettingIntoTheBorder)
{
    // The brightness falls to 5 % at the rim (cos^4-like), sensor noise 1.5 levels.
    const TestLens L = kCauseLens;
    const Cause vignette = [](Mat f, const TestLens& lens, int k) {
        applyVignetting(f, lens, 0.05);
        return toSensor8(f, 1.5, 100 + k);
    };
    expectSequence(runSequence("vignetting", Size(640, 480), L, vignette, kFrames), "vignetting");
    // Control: the threshold walk alone puts the rim inside the true one.
    ViewFieldParams walk;
    walk.refineAtStep = false;
    EXPECT_GT(runSequence("vignetting, walk only", Size(640, 480), L, vignette, 2, walk).radius, kSeqRadiusTol);
}

TEST(ViewFieldCauses, indoorSceneDarkAtTheRim)
{
    // The scene falls to 3 % of its brightness at the rim over 300 degrees (a dim room), noise 1.5 levels.
    const TestLens L = kCauseLens;
    const Cause dark = [](Mat f, const TestLens& lens, int k) {
        darkenRim(f, lens, 0.7, 0.03, 40.0 * k, 300.0);
        return toSensor8(f, 1.5, 200 + k);
    };
    expectSequence(runSequence("dark rim", Size(640, 480), L, dark, kFrames), "dark rim");
    // Control: the threshold walk alone fits a smaller circle inside the dark rim.
    ViewFieldParams walk;
    walk.refineAtStep = false;
    EXPECT_GT(runSequence("dark rim, walk only", Size(640, 480), L, dark, 2, walk).radius, 5 * kSeqRadiusTol);
}

TEST(ViewFieldCauses, bodyOverAThirdOfTheRim)
{
    // A nearly black body (3 % grey, textured) over 140 degrees of the rim, reaching 35 % of the radius in.
    const TestLens L = kCauseLens;
    const Cause body = [](Mat f, const TestLens& lens, int k) {
        addBody(f, lens, 60.0 + 10.0 * k, 140.0, 0.35, Vec3f::all(0.03f));
        return toSensor8(f, 1.5, 300 + k);
    };
    expectSequence(runSequence("body", Size(640, 480), L, body, kFrames), "body");
    // Control: the body is in the data: walked from the outside in, over a quarter of the rays end on its inner
    // edge, off the fitted circle.
    ViewFieldParams walk;
    walk.refineAtStep = false;
    const ViewField vf = detectViewField(body(sequenceFrame(Size(640, 480), L, 0), L, 0), walk);
    EXPECT_LT(vf.inliers, 0.75 * vf.boundaryPoints);
}

TEST(ViewFieldCauses, brightWindowsBleeding)
{
    // Saturated windows at the rim over 120 degrees whose glare (sigma 8 px) crosses the boundary.
    const TestLens L = kCauseLens;
    const Cause bleed = [](Mat f, const TestLens& lens, int k) {
        addBleeding(f, lens, 200.0 + 30.0 * k, 120.0, 0.2, 8.0, 8.0, 0.12);
        return toSensor8(f, 1.5, 400 + k);
    };
    expectSequence(runSequence("bleeding", Size(640, 480), L, bleed, kFrames), "bleeding");
    // Control: the glare is in the data: 3 px outside the field, on the windows' arc, it is far above the black
    // border (at least 40 levels).
    const Mat img = bleed(sequenceFrame(Size(640, 480), L, 0), L, 0);
    auto levelAt = [&](double rho) {
        const double a = (200.0 + 60.0) * CV_PI / 180.0;
        const Point p(static_cast<int>(L.c.x + rho * std::cos(a)), static_cast<int>(L.c.y + rho * std::sin(a)));
        const Vec3b v = img.at<Vec3b>(p);
        return std::max({v[0], v[1], v[2]});
    };
    EXPECT_GT(levelAt(L.radius + 3), 40);
}

TEST(ViewFieldCauses, fullFrameCircleClippedBySensor)
{
    // A "full-frame" fisheye: the circle (radius 1.2 x half the height) cut at the top and bottom.
    const TestLens L = TestLens::make(Point2d(320.3, 200.6), 240.0, 190.0);
    const Cause clipped = [](Mat f, const TestLens&, int k) { return toSensor8(f, 1.5, 500 + k); };
    expectSequence(runSequence("clipped", Size(640, 400), L, clipped, kFrames), "clipped");
    // Control: the visible arcs are all there is: masked out, no field is found (a clear error, not a guess).
    const Mat img = clipped(sequenceFrame(Size(640, 400), L, 0), L, 0);
    ViewFieldParams p;
    p.mask = Mat(img.size(), CV_8U, Scalar(255));
    p.mask.colRange(0, 200).setTo(0);
    p.mask.colRange(440, 640).setTo(0);
    EXPECT_THROW(detectViewField(img, p), cv::Exception);
}


// ---------------------------------------------------------------------------------------------------------------
// The frames together: ViewFieldSequence.

TEST(ViewFieldSequence, framesTogetherWhereNoFrameShowsTheField)
{
    // Every frame sees the rim over 60 degrees only (the scene black beyond 70 % of the radius elsewhere, as the
    // border); the window turns by 60 degrees from frame to frame.
    const TestLens L = kCauseLens;
    const Size size(640, 480);
    const Cause window = [](Mat f, const TestLens& lens, int k) {
        darkenRim(f, lens, 0.7, 0.0, 60.0 * k + 60.0, 300.0);
        return toSensor8(f, 1.5, 600 + k);
    };
    ViewFieldSequence seq;
    int failed = 0;
    for (int k = 0; k < 6; ++k) {
        const Mat img = window(sequenceFrame(size, L, k), L, k);
        seq.add(img);
        // Control: no frame alone gives the field (an error, or a field off the tolerance).
        try {
            const ViewField one = detectViewField(img);
            std::printf("[one frame of six] frame %d: centre error %.2f px, radius error %.3f %%\n", k,
                        norm(one.center - L.c), 100 * std::abs(one.radius - L.radius) / L.radius);
            failed += norm(one.center - L.c) > kCentreTol || std::abs(one.radius - L.radius) > kSeqRadiusTol * L.radius;
        } catch (const cv::Exception& e) {
            std::printf("[one frame of six] frame %d: %s\n", k, e.err.c_str());
            ++failed;
        }
    }
    EXPECT_EQ(failed, 6);
    EXPECT_EQ(seq.frames(), 6);
    expectSequenceField(seq.detect(), L, "frames together");
}

TEST(ViewFieldSequence, staticBodyFoundAndLeftOut)
{
    // A grey, textured body (the rig) over 120 degrees of the rim, 30 % of the radius deep, in every frame.
    const TestLens L = kCauseLens;
    const Size size(640, 480);
    const auto withBody = [&](int k, double az0) {
        Mat f = sequenceFrame(size, L, k);
        addBody(f, L, az0, 120.0, 0.3, Vec3f::all(0.35f), 0.5);
        return toSensor8(f, 1.5, 700 + k);
    };
    // The body's true pixels (centres inside its shape, 2 px inside its edge).
    Mat truth(size, CV_8U, Scalar(0)), field(size, CV_8U, Scalar(0));
    for (int y = 0; y < size.height; ++y)
        for (int x = 0; x < size.width; ++x) {
            const double r = normalisedRadius(L, x + 0.5, y + 0.5), a = azimuthDeg(L, x + 0.5, y + 0.5);
            field.at<uchar>(y, x) = r < 1.0 - 2.0 / L.radius ? 255 : 0;
            if (!inArc(a, 200.0, 120.0) || r > 1.0 - 2.0 / L.radius)
                continue;
            const double t = std::fmod(a - 200.0 + 720.0, 360.0) / 120.0;
            if (r > 1.0 - 0.3 * std::sqrt(std::sin(CV_PI * t)) + 2.0 / L.radius)
                truth.at<uchar>(y, x) = 255;
        }
    ViewFieldSequence seq, moving;
    for (int k = 0; k < 6; ++k) {
        seq.add(withBody(k, 200.0));
        moving.add(withBody(k, 200.0 + 50.0 * k)); // control: a body that moves is not static
    }
    const Mat still = seq.staticPixels();
    const double found = countNonZero(still & truth) / static_cast<double>(countNonZero(truth));
    const double wrong = countNonZero(still & field & ~truth) / static_cast<double>(countNonZero(field & ~truth));
    std::printf("[static body] %.1f %% of the body found, %.2f %% of the rest of the field flagged\n", 100 * found,
                100 * wrong);
    EXPECT_GT(found, 0.9);
    EXPECT_LT(wrong, 0.03);
    const Mat stillMoving = moving.staticPixels();
    EXPECT_LT(countNonZero(stillMoving & truth), 0.1 * countNonZero(truth));
    // Fewer than 3 frames: nothing is told static.
    ViewFieldSequence two;
    two.add(withBody(0, 200.0));
    two.add(withBody(1, 200.0));
    EXPECT_EQ(countNonZero(two.staticPixels()), 0);

    expectSequenceField(seq.detect(), L, "static body, frames together");
}

TEST(ViewFieldSequence, clearErrors)
{
    ViewFieldSequence seq;
    expectThrowsWith([&] { seq.detect(); }, "no frame");
    EXPECT_TRUE(seq.staticPixels().empty());
    seq.add(Mat(100, 120, CV_8U, Scalar(3)));
    expectThrowsWith([&] { seq.add(Mat(100, 100, CV_8U, Scalar(3))); }, "one size");
    expectThrowsWith([&] { seq.add(Mat()); }, "ViewFieldSequence::add: image is empty");
    expectThrowsWith([&] { seq.staticPixels(0.0); }, "tolerance");
}

TEST(ViewField, userMask)
{
    // A bright label burnt in over the rim (a date stamp touching the field), masked out: the rest of the rim gives
    // the field. Control: a mask that leaves only the label's corner fails.
    const TestLens L = kCauseLens;
    Mat img = toSensor8(sequenceFrame(Size(640, 480), L, 0), 1.5, 800);
    rectangle(img, Rect(380, 400, 260, 80), Scalar::all(230), FILLED);
    ViewFieldParams p;
    p.mask = Mat(img.size(), CV_8U, Scalar(255));
    p.mask(Rect(370, 390, 270, 90)).setTo(0);
    expectField(detectViewField(img, p), L, "user mask");
    ViewFieldParams wrong;
    wrong.mask = Mat(img.size(), CV_8U, Scalar(0));
    wrong.mask(Rect(320, 300, 320, 180)).setTo(255);
    bool off = true;
    try {
        const ViewField vf = detectViewField(img, wrong);
        off = norm(vf.center - L.c) > kCentreTol || std::abs(vf.radius - L.radius) > kRadiusTol * L.radius;
    } catch (const cv::Exception&) {
    }
    EXPECT_TRUE(off);
    ViewFieldParams bad;
    bad.mask = Mat(10, 10, CV_8U, Scalar(255));
    expectThrowsWith([&] { detectViewField(img, bad); }, "mask must be CV_8UC1");
    bad.mask = Mat(img.size(), CV_8U, Scalar(0));
    expectThrowsWith([&] { detectViewField(img, bad); }, "no pixel");
}

TEST(ViewField, raysBounded)
{
    const TestLens L = kCauseLens;
    const Mat img = toSensor8(sequenceFrame(Size(640, 480), L, 0), 1.5, 801);
    ViewFieldParams p;
    p.rays = 10000000;
    expectThrowsWith([&] { detectViewField(img, p); }, "rays must be in [0, 65536]");
    p.rays = -1;
    expectThrowsWith([&] { detectViewField(img, p); }, "rays must be in [0, 65536]");
    p.rays = 720;
    expectField(detectViewField(img, p), L, "720 rays");
}
