// Undistortion against images and projections computed directly from the scene with the formulas of
// synthetic_images.hpp: PERSPECTIVE (forward, sideways, backwards), straight lines, EQUIRECTANGULAR, CUBEMAP.
// Bounds: a perspective view agrees with the direct pinhole render at PSNR > 40 dB (measured 46-61 dB) while the
// same view shifted by one pixel stays below it (measured 29-34 dB); NCC > 0.995.
#include "expect_error.hpp"
#include "opencv2/omni/undistort.hpp"
#include "synthetic_images.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <climits>
#include <cstdio>
#include <string>

using namespace cv;
using namespace cv::omni;
using namespace omni_test;

namespace {

OmniCamera cameraOf(const TestLens& L, double fov)
{
    OmniCamera cam(L.a, L.b, L.c, L.radius, fov, L.scale);
    cam.affine = L.A;
    return cam;
}

/** R of a virtual camera whose optical axis is turned yawDeg towards +x then pitchDeg towards -y (up). */
Matx33d lookAt(double yawDeg, double pitchDeg = 0.0)
{
    return (rotY(yawDeg) * rotX(pitchDeg)).t();
}

/** Valid output pixels of a map (not sent outside), eroded by `margin` pixels to stay off the rim. */
Mat validMask(const Mat& mapx, int margin)
{
    Mat m = mapx > -50.f;
    if (margin > 0)
        erode(m, m, getStructuringElement(MORPH_RECT, Size(2 * margin + 1, 2 * margin + 1)));
    return m;
}

// A 183-degree division lens (b R^2 = -0.1) with an off-centre view field, and its fisheye image.
const TestLens kLens = TestLens::make(Point2d(512.3, 500.8), 480.0, 183.0, -0.1 / (0.48 * 0.48));
const Texture kScene = checkerTexture(9.0, 6.0);

const Mat& fisheye()
{
    static const Mat img = renderFisheye(Size(1024, 1000), kLens, kScene, Matx33d::eye(), 3);
    return img;
}

/** Compare undistortImage to the pinhole image rendered directly: NCC and PSNR over the valid region. */
void comparePerspective(const TestLens& L, double lensFov, const Mat& fish, const Matx33d& R, double viewFov,
                        Size size, const char* what, double minNcc, double minPsnr, double minValid)
{
    const OmniCamera cam = cameraOf(L, lensFov);
    Mat und, mx, my;
    undistortImage(fish, und, cam, UNDISTORT_PERSPECTIVE, size, R, viewFov);
    initUndistortMap(cam, UNDISTORT_PERSPECTIVE, size, mx, my, R, viewFov);
    const Mat direct = renderPinhole(size, viewFov, R, kScene, Matx33d::eye(), 3);
    const Mat mask = validMask(mx, 2);
    const double valid = countNonZero(mask) / static_cast<double>(mask.total());
    const double c = ncc(und, direct, mask), p = psnr(und, direct, mask);
    std::printf("[%s] NCC %.4f, PSNR %.1f dB over %.0f %% of the view\n", what, c, p, 100 * valid);
    EXPECT_GT(valid, minValid) << what;
    EXPECT_GT(c, minNcc) << what;
    EXPECT_GT(p, minPsnr) << what;
    // What the lens does not see is the border value.
    double unseenMax = 0;
    for (int y = 0; y < und.rows; ++y)
        for (int x = 0; x < und.cols; ++x)
            if (mx.at<float>(y, x) < -50.f)
                unseenMax = std::max(unseenMax, static_cast<double>(norm(und.at<Vec3f>(y, x), NORM_INF)));
    EXPECT_EQ(unseenMax, 0.0) << what;
    // Control: the same comparison one pixel off fails the bound, so the bound can catch a half-pixel slip.
    const Rect a(1, 0, size.width - 1, size.height), b(0, 0, size.width - 1, size.height);
    const double shifted = psnr(und(a), direct(b), mask(a) & mask(b));
    EXPECT_LT(shifted, minPsnr) << what << ": the control shifted by 1 px passes too (" << shifted << " dB)";
}

/** Fits a line to points, returns the largest distance of a point from it. */
double lineResidual(const std::vector<Point2d>& pts)
{
    std::vector<Point2f> p(pts.begin(), pts.end());
    Vec4f l;
    fitLine(p, l, DIST_L2, 0, 1e-7, 1e-7);
    double worst = 0;
    for (const Point2d& q : pts)
        worst = std::max(worst, std::abs((q.x - l[2]) * l[1] - (q.y - l[3]) * l[0]));
    return worst;
}

} // namespace

TEST(Undistort, perspectiveMatchesDirectPinholeRenders)
{
    // Forward, sideways (70 degrees to the right, 20 up), and at the edge of the 183-degree field.
    comparePerspective(kLens, 183.0, fisheye(), Matx33d::eye(), 90.0, Size(400, 300), "forward 90 deg", 0.995, 40.0,
                       0.99);
    comparePerspective(kLens, 183.0, fisheye(), lookAt(70.0, 20.0), 40.0, Size(320, 240), "yaw 70 pitch 20", 0.995,
                       40.0, 0.99);
    comparePerspective(kLens, 183.0, fisheye(), lookAt(-80.0), 60.0, Size(320, 240), "yaw -80 (half outside)",
                       0.995, 40.0, 0.30);
}

TEST(Undistort, backwardsViewPast90Degrees)
{
    // A 280-degree equidistant lens sees behind itself: a view turned 120 degrees, and one straight back.
    const TestLens L = TestLens::make(Point2d(400.2, 399.6), 390.0, 280.0);
    const Mat fish = renderFisheye(Size(800, 800), L, kScene, Matx33d::eye(), 3);
    comparePerspective(L, 280.0, fish, lookAt(120.0), 30.0, Size(240, 200), "yaw 120, 280-deg lens", 0.995, 40.0,
                       0.99);
    comparePerspective(L, 280.0, fish, lookAt(-110.0, 30.0), 40.0, Size(240, 240), "yaw -110 pitch 30 (107 deg off "
                       "axis), 280-deg lens", 0.995, 40.0, 0.99);
}

TEST(Undistort, straightLinesStayStraight)
{
    const OmniCamera cam = cameraOf(kLens, 183.0);
    struct Case {
        Matx33d R;
        double fov;
        Vec3d p0, dir;
    };
    // 3D lines in the fisheye frame, seen by views looking forward, sideways and up.
    const Case cases[] = {{Matx33d::eye(), 100.0, Vec3d(-3, -0.8, 2.0), Vec3d(1, 0.1, 0.05)},
                          {lookAt(60.0), 80.0, Vec3d(2.0, 1.5, 0.5), Vec3d(0.2, -1, 0.3)},
                          {lookAt(0.0, 70.0), 90.0, Vec3d(-2.0, -3.0, 0.8), Vec3d(1, 0, 0.4)}};
    const Size size(640, 480);
    for (const Case& c : cases) {
        std::vector<Point2d> fishPts;
        for (double t = -20; t <= 20; t += 0.05) {
            const Vec3d X = c.p0 + t * c.dir;
            const Vec3d d = c.R * X;
            Point2d p;
            if (d[2] > 0.05 * norm(d) && kLens.pixel(X, p))
                fishPts.push_back(p);
        }
        Mat und, mask;
        undistortPoints(fishPts, und, cam, UNDISTORT_PERSPECTIVE, size, c.R, c.fov, noArray(), mask);
        std::vector<Point2d> inView;
        for (int i = 0; i < und.rows; ++i)
            if (mask.at<uchar>(i))
                inView.emplace_back(und.at<double>(i, 0), und.at<double>(i, 1));
        ASSERT_GT(inView.size(), 50u);
        const double res = lineResidual(inView);
        std::printf("[line] %zu points in view, largest distance from the fitted line %.2e px\n", inView.size(), res);
        EXPECT_LT(res, 0.5);
        // The map sends those view pixels back to the fisheye points (bilinear lookup in the float map).
        Mat mx, my;
        initUndistortMap(cam, UNDISTORT_PERSPECTIVE, size, mx, my, c.R, c.fov);
        double worst = 0;
        for (int i = 0, j = 0; i < und.rows; ++i) {
            if (!mask.at<uchar>(i))
                continue;
            const Point2f q(static_cast<float>(und.at<double>(i, 0) - 0.5), static_cast<float>(und.at<double>(i, 1) - 0.5));
            if (q.x < 1 || q.y < 1 || q.x > size.width - 2 || q.y > size.height - 2)
                continue;
            Mat px, py;
            getRectSubPix(mx, Size(1, 1), q, px, CV_32F);
            getRectSubPix(my, Size(1, 1), q, py, CV_32F);
            worst = std::max(worst, norm(Point2d(px.at<float>(0) + 0.5, py.at<float>(0) + 0.5) - fishPts[i]));
            ++j;
        }
        std::printf("[line] map round trip worst %.4f px\n", worst);
        EXPECT_LT(worst, 0.05);
    }
}

TEST(Undistort, renderedLineIsStraightInTheImage)
{
    // The scene is a thin dark great circle (a straight 3D line at infinity); in the undistorted image its
    // centre line, measured column by column, is straight.
    const Vec3d n = normalize(Vec3d(0.25, 1.0, 0.15));
    const Texture band = [n](const Vec3d& d) {
        const double s = n.dot(d) / norm(d);
        return Vec3f::all(static_cast<float>(1.0 - 0.8 * std::exp(-s * s / (2 * 0.012 * 0.012))));
    };
    const Mat fish = renderFisheye(Size(1024, 1000), kLens, band, Matx33d::eye(), 3);
    const OmniCamera cam = cameraOf(kLens, 183.0);
    const Matx33d R = lookAt(-30.0, 10.0);
    Mat und;
    undistortImage(fish, und, cam, UNDISTORT_PERSPECTIVE, Size(500, 400), R, 100.0);
    Mat g;
    cvtColor(und, g, COLOR_BGR2GRAY);
    std::vector<Point2d> centre;
    for (int x = 5; x < g.cols - 5; ++x) {
        double s = 0, sy = 0;
        for (int y = 0; y < g.rows; ++y) {
            const double w = std::max(0.0, 0.9 - g.at<float>(y, x));
            s += w;
            sy += w * (y + 0.5);
        }
        if (s > 0.5)
            centre.emplace_back(x + 0.5, sy / s);
    }
    ASSERT_GT(centre.size(), 300u);
    const double res = lineResidual(centre);
    std::printf("[rendered line] %zu columns, largest distance from the fitted line %.3f px\n", centre.size(), res);
    EXPECT_LT(res, 0.5);
}

TEST(Undistort, equirectangularWholeSphere)
{
    const OmniCamera cam = cameraOf(kLens, 183.0);
    const Size size(720, 360);
    Mat mx, my, und;
    initUndistortMap(cam, UNDISTORT_EQUIRECTANGULAR, size, mx, my);
    undistortImage(fisheye(), und, cam, UNDISTORT_EQUIRECTANGULAR, size, noArray(), 0, noArray(), INTER_LINEAR,
                   BORDER_CONSTANT, Scalar::all(0.25));
    // Direct render of the scene in the documented convention.
    Mat direct(size, CV_32FC3);
    for (int y = 0; y < size.height; ++y)
        for (int x = 0; x < size.width; ++x) {
            Vec3f acc(0, 0, 0);
            for (int s = 0; s < 9; ++s) {
                const double lon = ((x + (s % 3 + 0.5) / 3) / size.width - 0.5) * 2 * CV_PI;
                const double lat = ((y + (s / 3 + 0.5) / 3) / size.height - 0.5) * CV_PI;
                acc += kScene(Vec3d(std::cos(lat) * std::sin(lon), std::sin(lat), std::cos(lat) * std::cos(lon)));
            }
            direct.at<Vec3f>(y, x) = acc / 9.f;
        }
    const Mat mask = validMask(mx, 2);
    const double c = ncc(und, direct, mask), p = psnr(und, direct, mask);
    // Solid angle seen: (1 - cos 91.5 deg) / 2 of the sphere, equirectangular pixels weighted by cos(latitude).
    double seen = 0, all = 0;
    for (int y = 0; y < size.height; ++y) {
        const double w = std::cos(((y + 0.5) / size.height - 0.5) * CV_PI);
        for (int x = 0; x < size.width; ++x) {
            all += w;
            seen += mx.at<float>(y, x) > -50.f ? w : 0.0;
        }
    }
    const double expected = 0.5 * (1.0 - std::cos(91.5 * CV_PI / 180.0));
    std::printf("[equirect] NCC %.4f, PSNR %.1f dB; sphere seen %.4f (expected %.4f)\n", c, p, seen / all, expected);
    EXPECT_GT(c, 0.98);
    EXPECT_GT(p, 24.0);
    EXPECT_NEAR(seen / all, expected, 0.005);
    // Unseen pixels hold the border value; the optical axis is the image centre, up is the top.
    Mat unseen = mx < -50.f;
    EXPECT_EQ(und.at<Vec3f>(size.height / 2, 5), Vec3f::all(0.25f)); // looking backwards
    EXPECT_GT(countNonZero(unseen), 0);
    EXPECT_NEAR(mx.at<float>(179, 359) + 0.5, kLens.c.x, 2.0);
    EXPECT_NEAR(my.at<float>(179, 359) + 0.5, kLens.c.y, 2.0);
    EXPECT_LT(my.at<float>(100, 360) + 0.5, kLens.c.y - 100); // above the equator -> above the centre
    EXPECT_GT(mx.at<float>(180, 500) + 0.5, kLens.c.x + 100); // longitude > 0 -> right of the centre

    // Round trip at pixel centres: map -> fisheye pixel -> undistortPoints -> the same equirectangular pixel.
    std::vector<Point2d> fishPts, eqPts;
    for (int y = 2; y < size.height; y += 7)
        for (int x = 3; x < size.width; x += 11)
            if (mx.at<float>(y, x) > -50.f) {
                fishPts.emplace_back(mx.at<float>(y, x) + 0.5, my.at<float>(y, x) + 0.5);
                eqPts.emplace_back(x + 0.5, y + 0.5);
            }
    Mat back, bmask;
    undistortPoints(fishPts, back, cam, UNDISTORT_EQUIRECTANGULAR, size, noArray(), 0, noArray(), bmask);
    double worst = 0;
    for (size_t i = 0; i < eqPts.size(); ++i) {
        if (!bmask.at<uchar>(static_cast<int>(i)))
            continue; // a float-rounded point just outside the rim
        double du = std::abs(back.at<double>(static_cast<int>(i), 0) - eqPts[i].x);
        du = std::min(du, size.width - du); // longitude wraps
        worst = std::max(worst, std::hypot(du, back.at<double>(static_cast<int>(i), 1) - eqPts[i].y));
    }
    std::printf("[equirect] round trip over %zu pixels: worst %.2e px\n", eqPts.size(), worst);
    EXPECT_GT(countNonZero(bmask), static_cast<int>(0.98 * eqPts.size()));
    EXPECT_LT(worst, 0.01); // the float32 map near the poles, where longitude changes fast
}

TEST(Undistort, cubemapFacesArePerspective90DegreeViews)
{
    const OmniCamera cam = cameraOf(kLens, 183.0);
    const int s = 128;
    const Size size(4 * s, 3 * s);
    const Matx33d R = lookAt(15.0, -10.0);
    Mat cx, cy;
    initUndistortMap(cam, UNDISTORT_CUBEMAP, size, cx, cy, R);
    Mat cube;
    undistortImage(fisheye(), cube, cam, UNDISTORT_CUBEMAP, size, R, 0, noArray(), INTER_LINEAR, BORDER_CONSTANT,
                   Scalar::all(0.5));
    for (int k = 0; k < 6; ++k) {
        Mat px, py, view;
        const Matx33d Rk = cubemapFaceRotation(CubemapFace(k)) * R;
        initUndistortMap(cam, UNDISTORT_PERSPECTIVE, Size(s, s), px, py, Rk, 90.0);
        const Rect r = cubemapFaceRect(CubemapFace(k), size);
        EXPECT_LT(norm(cx(r), px, NORM_INF), 1e-3) << "face " << k;
        EXPECT_LT(norm(cy(r), py, NORM_INF), 1e-3) << "face " << k;
        undistortImage(fisheye(), view, cam, UNDISTORT_PERSPECTIVE, Size(s, s), Rk, 90.0, noArray(), INTER_LINEAR,
                       BORDER_CONSTANT, Scalar::all(0.5));
        EXPECT_LT(norm(cube(r), view, NORM_INF), 1e-5) << "face " << k;
    }
    // The empty cells of the cross hold the border value.
    EXPECT_EQ(cube.at<Vec3f>(s / 2, s / 2), Vec3f::all(0.5f));
    EXPECT_EQ(cube.at<Vec3f>(5 * s / 2, 7 * s / 2), Vec3f::all(0.5f));
    // Neighbouring faces share their edges: the direction at the middle of a shared edge is the same from both.
    auto edgeDir = [](CubemapFace face, Vec3d faceDir) { return normalize(cubemapFaceRotation(face).t() * faceDir); };
    const Vec3d L(-1, 0, 1), Rr(1, 0, 1), T(0, -1, 1), B(0, 1, 1);
    EXPECT_LT(norm(edgeDir(CUBEMAP_FRONT, Rr) - edgeDir(CUBEMAP_RIGHT, L)), 1e-12);
    EXPECT_LT(norm(edgeDir(CUBEMAP_RIGHT, Rr) - edgeDir(CUBEMAP_BACK, L)), 1e-12);
    EXPECT_LT(norm(edgeDir(CUBEMAP_BACK, Rr) - edgeDir(CUBEMAP_LEFT, L)), 1e-12);
    EXPECT_LT(norm(edgeDir(CUBEMAP_LEFT, Rr) - edgeDir(CUBEMAP_FRONT, L)), 1e-12);
    EXPECT_LT(norm(edgeDir(CUBEMAP_FRONT, T) - edgeDir(CUBEMAP_UP, B)), 1e-12);
    EXPECT_LT(norm(edgeDir(CUBEMAP_FRONT, B) - edgeDir(CUBEMAP_DOWN, T)), 1e-12);
    EXPECT_LT(norm(edgeDir(CUBEMAP_FRONT, Vec3d(0, 0, 1)) - Vec3d(0, 0, 1)), 1e-12);
    EXPECT_LT(norm(edgeDir(CUBEMAP_UP, Vec3d(0, 0, 1)) - Vec3d(0, -1, 0)), 1e-12);
    // undistortPoints puts a fisheye point on the face it looks at, where that face's map sends it back.
    std::vector<Point2d> pts{Point2d(900, 500), Point2d(512, 100), Point2d(300, 700), Point2d(512.3, 500.8)};
    Mat q, qm;
    undistortPoints(pts, q, cam, UNDISTORT_CUBEMAP, size, R, 0, noArray(), qm);
    for (int i = 0; i < q.rows; ++i) {
        ASSERT_TRUE(qm.at<uchar>(i));
        Mat sx, sy;
        const Point2f at(static_cast<float>(q.at<double>(i, 0) - 0.5), static_cast<float>(q.at<double>(i, 1) - 0.5));
        getRectSubPix(cx, Size(1, 1), at, sx, CV_32F);
        getRectSubPix(cy, Size(1, 1), at, sy, CV_32F);
        EXPECT_LT(norm(Point2d(sx.at<float>(0) + 0.5, sy.at<float>(0) + 0.5) - pts[i]), 0.05) << i;
    }
}

TEST(Undistort, mapTypesAndInterpolation)
{
    const OmniCamera cam = cameraOf(kLens, 183.0);
    const Size size(300, 200);
    Mat a1, a2, b1, b2, c1, c2;
    initUndistortMap(cam, UNDISTORT_PERSPECTIVE, size, a1, a2, lookAt(10, 5), 80.0);
    initUndistortMap(cam, UNDISTORT_PERSPECTIVE, size, b1, b2, lookAt(10, 5), 80.0, noArray(), CV_32FC2);
    initUndistortMap(cam, UNDISTORT_PERSPECTIVE, size, c1, c2, lookAt(10, 5), 80.0, noArray(), CV_16SC2);
    EXPECT_EQ(b1.type(), CV_32FC2);
    EXPECT_TRUE(b2.empty());
    EXPECT_EQ(c1.type(), CV_16SC2);
    Mat u8, ra, rb, rc;
    fisheye().convertTo(u8, CV_8UC3, 255.0);
    remap(u8, ra, a1, a2, INTER_LINEAR);
    remap(u8, rb, b1, b2, INTER_LINEAR);
    remap(u8, rc, c1, c2, INTER_LINEAR);
    EXPECT_EQ(norm(ra, rb, NORM_INF), 0.0);
    EXPECT_LE(norm(ra, rc, NORM_INF), 2.0); // fixed-point maps: 1/32 pixel
    Mat nearest;
    undistortImage(u8, nearest, cam, UNDISTORT_PERSPECTIVE, size, lookAt(10, 5), 80.0, noArray(), INTER_NEAREST);
    EXPECT_EQ(nearest.type(), CV_8UC3);
    EXPECT_EQ(nearest.size(), size);
    // A K given explicitly equals the fov it stands for.
    Mat k1, k2;
    initUndistortMap(cam, UNDISTORT_PERSPECTIVE, size, k1, k2, lookAt(10, 5), 0,
                     Mat(perspectiveCameraMatrix(size, 80.0)));
    EXPECT_LT(norm(k1, a1, NORM_INF), 1e-3);
    // (The time and memory of 4096 x 4096 maps and views: scripts/bench_scale.py, python/tests/test_scale.py.)
}

TEST(Undistort, keepsTheDepthRemapCannotInterpolate)
{
    // CV_8S, CV_32S and CV_16F are interpolated in CV_16S, CV_64F and CV_32F and converted back: the type of the
    // input, and the values of the same image interpolated in CV_64F, rounded and saturated.
    const OmniCamera cam = cameraOf(kLens, 183.0);
    const Size size(160, 120);
    Mat f64;
    fisheye().convertTo(f64, CV_64FC3);
    const struct {
        int type;
        double scale, offset;
    } cases[] = {{CV_8SC3, 255.0, -128.0}, {CV_32SC3, 4294967295.0, -2147483648.0}, {CV_16FC3, 1.0, 0.0}};
    for (const auto& c : cases)
        for (int interpolation : {INTER_NEAREST, INTER_LINEAR, INTER_CUBIC}) {
            Mat img, ref, expected, out;
            f64.convertTo(img, c.type, c.scale, c.offset);  // the whole range of the integer types
            img.convertTo(ref, CV_64F);
            undistortImage(img, out, cam, UNDISTORT_PERSPECTIVE, size, lookAt(20, 5), 90.0, noArray(), interpolation);
            ASSERT_EQ(out.type(), c.type) << interpolation;
            undistortImage(ref, expected, cam, UNDISTORT_PERSPECTIVE, size, lookAt(20, 5), 90.0, noArray(), interpolation);
            if (c.type == CV_32SC3) {  // saturated (INTER_CUBIC overshoots the extremes)
                max(expected, static_cast<double>(INT_MIN), expected);
                min(expected, static_cast<double>(INT_MAX), expected);
            }
            expected.convertTo(expected, c.type);
            Mat a, b;
            out.convertTo(a, CV_64F);
            expected.convertTo(b, CV_64F);
            const double tol = c.type == CV_16FC3 ? 1e-3 : c.type == CV_8SC3 && interpolation != INTER_NEAREST ? 1 : 0;
            EXPECT_LE(norm(a, b, NORM_INF), tol) << c.type << " " << interpolation;
            EXPECT_GT(norm(a, NORM_INF), 0.0);
        }
}

TEST(Undistort, clearErrors)
{
    const OmniCamera cam = cameraOf(kLens, 183.0);
    Mat m1, m2, out;
    expectThrowsWith([&] { initUndistortMap(cam, UndistortMode(7), Size(10, 10), m1, m2); }, "unknown mode 7");
    expectThrowsWith([&] { initUndistortMap(cam, UNDISTORT_PERSPECTIVE, Size(10, 10), m1, m2, noArray(), 180.0); },
                     "fov in (0, 180)");
    expectThrowsWith([&] { initUndistortMap(cam, UNDISTORT_EQUIRECTANGULAR, Size(100, 50), m1, m2, noArray(), 400.0); },
                     "fov in (0, 360]");
    expectThrowsWith([&] { initUndistortMap(cam, UNDISTORT_EQUIRECTANGULAR, Size(100, 100), m1, m2); }, "exceeds 180");
    expectThrowsWith([&] { initUndistortMap(cam, UNDISTORT_CUBEMAP, Size(100, 100), m1, m2); }, "(4 s, 3 s)");
    expectThrowsWith([&] { initUndistortMap(cam, UNDISTORT_PERSPECTIVE, Size(0, 10), m1, m2); }, "size must be positive");
    expectThrowsWith([&] { initUndistortMap(cam, UNDISTORT_PERSPECTIVE, Size(10, 10), m1, m2, Mat(Matx33d::eye() * 2.0)); },
                     "must be a rotation");
    expectThrowsWith([&] { initUndistortMap(cam, UNDISTORT_PERSPECTIVE, Size(10, 10), m1, m2, Mat::eye(2, 2, CV_64F)); },
                     "3x3");
    expectThrowsWith([&] { initUndistortMap(cam, UNDISTORT_PERSPECTIVE, Size(10, 10), m1, m2, noArray(), 0,
                                            Mat::zeros(3, 3, CV_64F)); }, "invertible");
    expectThrowsWith([&] { initUndistortMap(cam, UNDISTORT_PERSPECTIVE, Size(10, 10), m1, m2, noArray(), 0, noArray(),
                                            CV_8U); }, "m1type");
    expectThrowsWith([&] { undistortImage(Mat(), out, cam, UNDISTORT_PERSPECTIVE, Size(10, 10)); }, "image is empty");
    expectThrowsWith([&] { undistortImage(fisheye(), out, cam, UNDISTORT_PERSPECTIVE, Size(10, 10), noArray(), 0, noArray(),
                                          99); }, "interpolation");
    OmniCamera bad = cam;
    bad.radius = -1;
    expectThrowsWith([&] { initUndistortMap(bad, UNDISTORT_PERSPECTIVE, Size(10, 10), m1, m2); }, "radius");
    expectThrowsWith([&] { cubemapFaceRotation(CubemapFace(6)); }, "face");
    Mat nanPts = (Mat_<double>(1, 2) << std::nan(""), 1.0), q;
    expectThrowsWith([&] { undistortPoints(nanPts, q, cam, UNDISTORT_PERSPECTIVE, Size(10, 10)); }, "NaN");
}
