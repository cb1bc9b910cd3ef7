// stitchPanorama against the panorama computed directly from the scene: rigs of fisheye images rendered from one
// texture of the sphere (synthetic_images.hpp, the lens written out again), stitched, compared with the texture
// looked up along each panorama direction. A rig off by 1 degree must show at the seams (the control).
#include "expect_error.hpp"
#include "opencv2/omni/panorama.hpp"
#include "synthetic_images.hpp"

#include <gtest/gtest.h>

using namespace cv;
using namespace cv::omni;
using namespace omni_test;

namespace {

const Size kFisheye(360, 360);
const Size kPanorama(720, 360);

struct TestRig {
    std::vector<TestLens> lenses;
    std::vector<Matx33d> R_cr;
    std::vector<OmniCamera> cameras;
    std::vector<Mat> images; // CV_32FC3
};

/** Camera k of the rig looks along yawDeg[k] about the vertical (X_cam = R_cr X_rig, R_cr = rotY(yaw)'). */
TestRig makeRig(const std::vector<double>& yawDeg, const std::vector<double>& fovDeg, const std::vector<double>& b,
                const Texture& tex)
{
    TestRig rig;
    for (size_t k = 0; k < yawDeg.size(); ++k) {
        const TestLens L = TestLens::make(Point2d(180, 180), 176, fovDeg[k], b[k]);
        rig.lenses.push_back(L);
        rig.R_cr.push_back(rotY(yawDeg[k]).t());
        rig.cameras.emplace_back(L.a, L.b, L.c, L.radius, fovDeg[k], L.scale);
        rig.images.push_back(renderFisheye(kFisheye, L, tex, rig.R_cr.back(), 2));
    }
    return rig;
}

/** The panorama written out: direction (cos lat sin lon, sin lat, cos lat cos lon) of pixel (u, v), lon = (u / w -
1/2) 2 pi, lat = (v / h - 1/2) pi, pixel centres at +0.5, the texture looked up along it. */
Mat directPanorama(const Texture& tex)
{
    Mat pano(kPanorama, CV_32FC3);
    for (int y = 0; y < pano.rows; ++y)
        for (int x = 0; x < pano.cols; ++x) {
            const double lon = ((x + 0.5) / pano.cols - 0.5) * 2 * CV_PI, lat = ((y + 0.5) / pano.rows - 0.5) * CV_PI;
            pano.at<Vec3f>(y, x) = tex(Vec3d(std::cos(lat) * std::sin(lon), std::sin(lat), std::cos(lat) * std::cos(lon)));
        }
    return pano;
}

Mat stitch(const TestRig& rig, const std::vector<Matx33d>& R_cr, Mat* coverage = nullptr,
           const std::vector<Mat>& masks = {}, const PanoramaParams& params = PanoramaParams())
{
    Mat pano, cov;
    stitchPanorama(rig.images, rig.cameras, R_cr, kPanorama, pano, masks, cov, params);
    if (coverage)
        *coverage = cov;
    return pano;
}

/** Pixels at least `margin` pixels away from any pixel whose coverage is below minCoverage, within 60 degrees of
the equator (the checkerboard's cells of longitude shrink to nothing at the poles, where no image resolves them). */
Mat seams(const Mat& coverage, int minCoverage, int margin = 2)
{
    Mat m = coverage >= minCoverage;
    erode(m, m, getStructuringElement(MORPH_RECT, Size(2 * margin + 1, 2 * margin + 1)));
    const int polar = coverage.rows / 6;
    m.rowRange(0, polar).setTo(0);
    m.rowRange(coverage.rows - polar, coverage.rows).setTo(0);
    return m;
}

} // namespace

TEST(Panorama, Ring4MatchesTheSceneAndAOneDegreeErrorShowsAtTheSeams)
{
    const Texture tex = checkerTexture(4.0);
    const TestRig rig = makeRig({0, 90, 180, 270}, {220, 220, 220, 220}, {0, 0, 0, 0}, tex);
    Mat coverage;
    const Mat pano = stitch(rig, rig.R_cr, &coverage);
    ASSERT_EQ(pano.type(), CV_32FC3);
    ASSERT_EQ(pano.size(), kPanorama);
    // four 220-degree lenses 90 degrees apart see the whole sphere; longitude 0 on the equator is camera 0's alone
    // (the most central), longitude 45 the seam of cameras 0 and 1, the poles (90 degrees from every axis) all four's
    EXPECT_EQ(countNonZero(coverage == 0), 0);
    EXPECT_EQ(coverage.at<uchar>(kPanorama.height / 2, kPanorama.width / 2), 1);
    EXPECT_EQ(coverage.at<uchar>(kPanorama.height / 2, kPanorama.width * 5 / 8), 2);
    EXPECT_EQ(coverage.at<uchar>(0, 0), 4);
    const Mat overlap = seams(coverage, 2);
    const Mat truth = directPanorama(tex);
    EXPECT_GT(ncc(pano, truth, overlap), 0.97);
    EXPECT_GT(psnr(pano, truth, overlap), 25.0);

    // the control: camera 1's rotation off by 1 degree (about the vertical) shows at its seams with cameras 0 and 2
    // (longitudes 0 to 180 degrees), not at the others
    std::vector<Matx33d> wrong = rig.R_cr;
    wrong[1] = rotY(1.0) * wrong[1];
    const Mat off = stitch(rig, wrong);
    Mat ofCamera1 = Mat::zeros(kPanorama, CV_8U), others = Mat::zeros(kPanorama, CV_8U);
    overlap.colRange(kPanorama.width / 2, kPanorama.width).copyTo(ofCamera1.colRange(kPanorama.width / 2, kPanorama.width));
    overlap.colRange(0, kPanorama.width / 2).copyTo(others.colRange(0, kPanorama.width / 2));
    EXPECT_LT(ncc(off, pano, ofCamera1), 0.95);
    EXPECT_GT(ncc(off, pano, others), 0.99);
}

TEST(Panorama, DualBackToBackBlendsTheRimBand)
{
    // two 200-degree lenses back to back, of different lenses: their only overlap is a band of 20 degrees about
    // the plane between them
    const Texture tex = checkerTexture(4.0);
    const TestRig rig = makeRig({0, 180}, {200, 200}, {0, -0.6}, tex);
    Mat coverage;
    const Mat pano = stitch(rig, rig.R_cr, &coverage);
    EXPECT_EQ(countNonZero(coverage == 0), 0);
    // on the equator, longitude 90 degrees (the side) is the seam; 0 (camera 0's axis) camera 0's alone
    EXPECT_EQ(coverage.at<uchar>(kPanorama.height / 2, kPanorama.width * 3 / 4), 2);
    EXPECT_EQ(coverage.at<uchar>(kPanorama.height / 2, kPanorama.width / 2), 1);
    const Mat band = seams(coverage, 2);
    // the blend lies within the overlap, 20 of 180 degrees of longitude on each side of the equator
    const double fraction = countNonZero(band.row(kPanorama.height / 2)) / static_cast<double>(kPanorama.width);
    EXPECT_GT(fraction, 0.02);
    EXPECT_LT(fraction, 1.0 / 9.0);
    const Mat truth = directPanorama(tex);
    EXPECT_GT(ncc(pano, truth, band), 0.97);
    std::vector<Matx33d> wrong = rig.R_cr;
    wrong[1] = rotX(1.0) * wrong[1];
    EXPECT_LT(ncc(stitch(rig, wrong), pano, band), 0.95);
}

TEST(Panorama, MaskedPixelsDoNotContribute)
{
    const Texture tex = checkerTexture(4.0);
    TestRig rig = makeRig({0, 90, 180, 270}, {220, 220, 220, 220}, {0, 0, 0, 0}, tex);
    // the left half of camera 0 shows something else (the rig's body, say), and its mask says so
    rig.images[0](Rect(0, 0, kFisheye.width / 2, kFisheye.height)).setTo(Scalar::all(1.0));
    Mat mask(kFisheye, CV_8U, Scalar(255));
    mask(Rect(0, 0, kFisheye.width / 2, kFisheye.height)).setTo(0);
    const std::vector<Mat> masks{mask, Mat(), Mat(), Mat()};
    Mat coverage;
    const Mat pano = stitch(rig, rig.R_cr, &coverage, masks);
    const Mat truth = directPanorama(tex);
    const Mat covered = seams(coverage, 1);
    EXPECT_GT(ncc(pano, truth, covered), 0.97);
    // without the mask the body shows through
    EXPECT_LT(ncc(stitch(rig, rig.R_cr), truth, covered), 0.9);
}

TEST(Panorama, KeepsTheImageTypeAndTheFrame)
{
    const Texture tex = checkerTexture(4.0);
    TestRig rig = makeRig({0, 180}, {200, 200}, {0, 0}, tex);
    for (Mat& im : rig.images)
        im = toSensor8(im, 0.0, 1);
    PanoramaParams p;
    p.blendWidth = 8;
    Mat pano, coverage;
    stitchPanorama(rig.images, rig.cameras, rig.R_cr, kPanorama, pano, noArray(), coverage, p);
    ASSERT_EQ(pano.type(), CV_8UC3);
    Mat truth8;
    directPanorama(tex).convertTo(truth8, CV_8UC3, 255.0);
    EXPECT_GT(ncc(pano, truth8, seams(coverage, 1)), 0.97);
    // a rotated panorama frame: camera 1's axis now at the centre
    p.R = rotY(180.0);
    Mat turned;
    stitchPanorama(rig.images, rig.cameras, rig.R_cr, kPanorama, turned, noArray(), noArray(), p);
    Mat shifted;
    hconcat(pano.colRange(kPanorama.width / 2, kPanorama.width), pano.colRange(0, kPanorama.width / 2), shifted);
    EXPECT_GT(ncc(turned, shifted, seams(coverage, 1)), 0.99);
}

TEST(Panorama, BadInputIsAClearError)
{
    const Texture tex = checkerTexture(4.0);
    const TestRig rig = makeRig({0, 180}, {200, 200}, {0, 0}, tex);
    Mat out;
    expectThrowsWith([&] { stitchPanorama(std::vector<Mat>{}, {}, {}, kPanorama, out); }, "no images");
    expectThrowsWith([&] { stitchPanorama(rig.images, {rig.cameras[0]}, rig.R_cr, kPanorama, out); },
                     "2 images, 1 cameras and 2 rotations");
    expectThrowsWith([&] { stitchPanorama(rig.images, rig.cameras, rig.R_cr, Size(700, 360), out); }, "(2h, h)");
    expectThrowsWith([&] { stitchPanorama(rig.images, rig.cameras, {rig.R_cr[0], 2 * rig.R_cr[1]}, kPanorama, out); },
                     "R_cr[1] must be a rotation");
    std::vector<Mat> mixed{rig.images[0], Mat(kFisheye, CV_8UC3, Scalar::all(0))};
    expectThrowsWith([&] { stitchPanorama(mixed, rig.cameras, rig.R_cr, kPanorama, out); }, "one type");
    std::vector<Mat> small{rig.images[0], Mat(Size(100, 100), CV_32FC3, Scalar::all(0))};
    OmniCamera sized = rig.cameras[1];
    sized.width = kFisheye.width;
    sized.height = kFisheye.height;
    expectThrowsWith([&] { stitchPanorama(small, {rig.cameras[0], sized}, rig.R_cr, kPanorama, out); },
                     "image 1 is 100 x 100, its camera's 360 x 360");
    expectThrowsWith(
        [&] {
            stitchPanorama(rig.images, rig.cameras, rig.R_cr, kPanorama, out,
                           std::vector<Mat>{Mat(Size(10, 10), CV_8U, Scalar(1)), Mat()});
        },
        "mask 0 must be CV_8UC1 of its image's size");
    PanoramaParams p;
    p.blendWidth = -1;
    expectThrowsWith([&] { stitchPanorama(rig.images, rig.cameras, rig.R_cr, kPanorama, out, noArray(), noArray(), p); },
                     "blendWidth");
}
