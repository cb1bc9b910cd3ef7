// calibrateImages / calibrateVideo (calibrate.hpp): the whole chain on a small synthetic sequence (a fisheye turning
// in a textured world, rendered with the lens written out in synthetic_images.hpp), and bad input: a missing or
// empty folder, one image, an unreadable file, images of different sizes, a mask of another size, options out of
// range, a missing video.
#include "expect_error.hpp"
#include "synthetic_images.hpp"

#include "opencv2/omni/calibrate.hpp"

#include <gtest/gtest.h>

#include <unistd.h>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>
#include <iostream>

namespace fs = std::filesystem;
using namespace omni_test;
using cv::omni::CalibrateImagesParams;
using cv::omni::CalibrateImagesResult;

namespace {

const Size kSize(480, 480);
// A 190-degree division lens (b != 0), the view field inside the image.
const TestLens kLens = TestLens::make(Point2d(240.5, 239.5), 225.0, 190.0, -0.4);
const int kFrames = 4;
const double kStepDeg = 12.0;

/** A fresh folder under the test's temporary directory, of this process (ctest runs the tests of this file as
parallel processes, which must not remove each other's folders). */
fs::path freshFolder(const std::string& name)
{
    const fs::path dir = fs::path(::testing::TempDir()) /
                         ("cvomni_calibrate_images_" + std::to_string(::getpid()) + "_" + name);
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

/** kFrames views of one random world, the camera turning kStepDeg about y (then x) between frames. */
const fs::path& sequenceFolder()
{
    static const fs::path dir = [] {
        const fs::path d = freshFolder("sequence");
        const Texture tex = equirectTexture(randomPanorama(Size(2400, 1200), 20261224));
        for (int k = 0; k < kFrames; ++k) {
            Mat img;
            renderFisheye(kSize, kLens, tex, rotX(3.0 * k) * rotY(kStepDeg * k), 2).convertTo(img, CV_8UC3, 255.0);
            char name[32];
            std::snprintf(name, sizeof name, "%06d.png", k);
            cv::imwrite((d / name).string(), img);
        }
        return d;
    }();
    return dir;
}

/** Two small noise images: enough for the checks that come before any calibration. */
const fs::path& plainFolder()
{
    static const fs::path dir = [] {
        const fs::path d = freshFolder("plain");
        cv::RNG rng(7);
        for (const char* name : {"000000.png", "000001.png"}) {
            Mat img(64, 64, CV_8UC3);
            rng.fill(img, cv::RNG::UNIFORM, 0, 256);
            cv::imwrite((d / name).string(), img);
        }
        return d;
    }();
    return dir;
}

CalibrateImagesParams params190()
{
    CalibrateImagesParams p;
    p.fov = 190.0;
    return p;
}

/** The largest angle (degrees) between the result's rays and the written-out lens's over the view field. */
double maxRayErrorDeg(const cv::omni::OmniCamera& camera)
{
    std::vector<cv::Point2d> px;
    for (double v = kLens.c.y - kLens.radius; v <= kLens.c.y + kLens.radius; v += 9)
        for (double u = kLens.c.x - kLens.radius; u <= kLens.c.x + kLens.radius; u += 9)
            if (std::hypot(u - kLens.c.x, v - kLens.c.y) <= 0.98 * kLens.radius)
                px.emplace_back(u, v);
    Mat rays;
    camera.pixelsToRays(Mat(px).reshape(1), rays);
    double worst = 0;
    for (size_t k = 0; k < px.size(); ++k) {
        Vec3d truth;
        kLens.ray(px[k].x, px[k].y, truth);
        const Vec3d est(rays.at<double>(static_cast<int>(k), 0), rays.at<double>(static_cast<int>(k), 1),
                        rays.at<double>(static_cast<int>(k), 2));
        worst = std::max(worst, std::atan2(cv::norm(est.cross(truth)), est.dot(truth)) * 180 / CV_PI);
    }
    return worst;
}

double rotationAngleDeg(const Matx33d& R)
{
    return std::acos(std::min(1.0, std::max(-1.0, (cv::trace(R) - 1.0) / 2.0))) * 180 / CV_PI;
}

} // namespace

TEST(CalibrateImages, SyntheticSequenceGivesTheLensAndTheRotations)
{
    std::vector<cv::omni::CalibrateProgress> reports;
    const CalibrateImagesResult r = cv::omni::calibrateImages(
        sequenceFolder().string(), params190(), [&](const cv::omni::CalibrateProgress& p) { reports.push_back(p); });
    ASSERT_EQ(r.frames.size(), static_cast<size_t>(kFrames));
    EXPECT_EQ(r.numInputFrames, kFrames);
    EXPECT_FALSE(r.keyframes);
    EXPECT_EQ(r.imageSize, kSize);
    EXPECT_EQ(r.camera.width, kSize.width);
    for (int k = 0; k < kFrames; ++k) {
        EXPECT_EQ(r.frames[k].index, k);
        EXPECT_TRUE(r.frames[k].posed) << r.frames[k].unposedReason;
    }
    EXPECT_EQ(r.frames[2].name, "000002.png");
    ASSERT_EQ(r.pairs.size(), static_cast<size_t>(kFrames - 1));
    // The view field detected within a pixel of the rendered one.
    EXPECT_LT(cv::norm(r.viewField.center - kLens.c), 1.0);
    EXPECT_NEAR(r.viewField.radius, kLens.radius, 1.5);
    // The lens: every ray within half a degree of the written-out lens's (the view angle 190 at the radius).
    EXPECT_LT(maxRayErrorDeg(r.camera), 0.5);
    std::cout << "lens: view angle " << r.camera.fov << " deg, largest ray error " << maxRayErrorDeg(r.camera)
              << " deg\n";
    // The relative rotations of consecutive frames, R_j R_i' of the rendered poses (about 12.4 degrees), within a
    // degree (0.43 measured at worst).
    for (const cv::omni::SequencePair& p : r.pairs) {
        EXPECT_EQ(p.j, p.i + 1);
        EXPECT_GT(p.inliers, 50);
        const Matx33d Rtrue = (rotX(3.0 * p.j) * rotY(kStepDeg * p.j)) * (rotX(3.0 * p.i) * rotY(kStepDeg * p.i)).t();
        EXPECT_GT(rotationAngleDeg(Rtrue), 12.0);
        EXPECT_LT(rotationAngleDeg(p.R * Rtrue.t()), 1.0) << p.i << "-" << p.j;
        std::cout << "pair " << p.i << "-" << p.j << ": rotation error " << rotationAngleDeg(p.R * Rtrue.t()) << " deg, "
                  << p.inliers << " inliers\n";
    }
    // Progress: the stages in order, items of every stage.
    ASSERT_FALSE(reports.empty());
    EXPECT_EQ(reports.front().kind, cv::omni::CALIBRATE_STAGE);
    EXPECT_NE(reports.front().message.find("reading 4 images"), std::string::npos) << reports.front().message;
    int items = 0;
    for (const auto& p : reports)
        items += p.kind == cv::omni::CALIBRATE_ITEM;
    EXPECT_GE(items, 2 * kFrames);

    // calib.json: the frames' indices, the camera with the image size.
    const std::string json = cv::omni::calibrationJson(r);
    EXPECT_NE(json.find("\"poses\""), std::string::npos);
    EXPECT_NE(json.find("\"image\": \"000003.png\""), std::string::npos);
    EXPECT_NE(json.find("\"width\": 480"), std::string::npos);
    const fs::path out = freshFolder("json") / "calib.json";
    cv::omni::writeCalibration(r, out.string());
    std::ifstream in(out);
    EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), json);

    // The list of files gives the same calibration as the folder (the same seed, the same bits).
    std::vector<std::string> files;
    for (int k = 0; k < kFrames; ++k)
        files.push_back(r.frames[k].path);
    const CalibrateImagesResult again = cv::omni::calibrateImages(files, params190());
    EXPECT_EQ(cv::omni::calibrationJson(again), json);
}

TEST(CalibrateImages, GivenViewFieldAndKeyframes)
{
    CalibrateImagesParams p = params190();
    p.center = kLens.c;
    p.radius = kLens.radius;
    p.keyframeStep = 0;  // every frame a keyframe
    p.bundle = false;
    const CalibrateImagesResult r = cv::omni::calibrateImages(sequenceFolder().string(), p);
    EXPECT_TRUE(r.keyframes);
    EXPECT_EQ(r.numInputFrames, kFrames);
    EXPECT_EQ(r.frames.size(), static_cast<size_t>(kFrames));
    EXPECT_EQ(r.viewField.center, kLens.c);
    EXPECT_EQ(r.viewField.radius, kLens.radius);
    EXPECT_FALSE(r.bundleAdjusted);
    // keyframes up to 3 apart are matched by default: more pairs than the consecutive ones
    EXPECT_GT(r.pairs.size(), static_cast<size_t>(kFrames - 1));
    EXPECT_LT(maxRayErrorDeg(r.camera), 1.0);
    EXPECT_NE(cv::omni::calibrationJson(r).find("\"keyframes\""), std::string::npos);
}

TEST(CalibrateImages, BadFoldersAndFiles)
{
    const CalibrateImagesParams p = params190();
    expectThrowsWith([&] { cv::omni::calibrateImages("/nonexistent/cvomni/folder", p); }, "does not exist");
    const fs::path empty = freshFolder("empty");
    expectThrowsWith([&] { cv::omni::calibrateImages(empty.string(), p); }, "(the folder is empty)");
    std::ofstream(empty / "notes.txt") << "not an image\n";
    expectThrowsWith([&] { cv::omni::calibrateImages(empty.string(), p); }, "1 other file(s) skipped");

    const fs::path one = freshFolder("one");
    fs::copy_file(plainFolder() / "000000.png", one / "000000.png");
    expectThrowsWith([&] { cv::omni::calibrateImages(one.string(), p); }, "only one image");

    const fs::path broken = freshFolder("broken");
    fs::copy_file(plainFolder() / "000000.png", broken / "000000.png");
    std::ofstream(broken / "000001.png") << "this is not a PNG";
    expectThrowsWith([&] { cv::omni::calibrateImages(broken.string(), p); },
                     "cannot read '" + (broken / "000001.png").string() + "'");

    const fs::path sizes = freshFolder("sizes");
    fs::copy_file(plainFolder() / "000000.png", sizes / "000000.png");
    cv::imwrite((sizes / "000001.png").string(), Mat(200, 300, CV_8UC3, cv::Scalar::all(90)));
    expectThrowsWith([&] { cv::omni::calibrateImages(sizes.string(), p); }, "the images differ in size");
    expectThrowsWith([&] { cv::omni::calibrateImages(sizes.string(), p); }, "64x64 but '000001.png' is 300x200");

    expectThrowsWith([&] { cv::omni::calibrateImages(std::vector<std::string>{(one / "000000.png").string()}, p); },
                     "at least two images (got 1)");
    expectThrowsWith(
        [&] {
            cv::omni::calibrateImages(std::vector<std::string>{(one / "000000.png").string(), "/nonexistent.png"}, p);
        },
        "cannot read '/nonexistent.png': no such file");
    expectThrowsWith([&] { cv::omni::calibrateVideo("/nonexistent/video.mp4", p); }, "does not exist");
}

TEST(CalibrateImages, BadMasks)
{
    CalibrateImagesParams p = params190();
    p.mask = Mat(100, 100, CV_8U, cv::Scalar(255));
    expectThrowsWith([&] { cv::omni::calibrateImages(plainFolder().string(), p); },
                     "the mask is 100x100 but the images are 64x64");
    p.mask = Mat(64, 64, CV_8U, cv::Scalar(0));
    expectThrowsWith([&] { cv::omni::calibrateImages(plainFolder().string(), p); }, "marks no pixel as usable");
    p.mask = Mat();
    p.maskFile = "/nonexistent/mask.png";
    expectThrowsWith([&] { cv::omni::calibrateImages(plainFolder().string(), p); }, "is not a file");
}

TEST(CalibrateImages, OptionsOutOfRange)
{
    const std::string folder = "/nonexistent/the/options/are/checked/first";
    const auto expectBad = [&](const std::function<void(CalibrateImagesParams&)>& set, const std::string& text) {
        CalibrateImagesParams p = params190();
        set(p);
        expectThrowsWith([&] { p.validate(); }, text);
        expectThrowsWith([&] { cv::omni::calibrateImages(folder, p); }, text);
    };
    expectBad([](CalibrateImagesParams& p) { p.fov = 0; }, "--fov must be the lens's full view angle");
    expectBad([](CalibrateImagesParams& p) { p.fov = 360; }, "in (0, 360) (got 360)");
    expectBad([](CalibrateImagesParams& p) { p.fovSigma = std::nan(""); }, "--fov-sigma must be a finite number");
    expectBad([](CalibrateImagesParams& p) { p.fovSigma = 1e-9; }, "too small to weigh");
    expectBad([](CalibrateImagesParams& p) { p.lensModel = "fisheye"; }, "--lens-model 'fisheye'");
    expectBad([](CalibrateImagesParams& p) { p.fovSigma = -1, p.lensModel = "kb"; }, "a negative --fov-sigma");
    expectBad([](CalibrateImagesParams& p) { p.robust.threshold = -1; }, "--threshold must be");
    expectBad([](CalibrateImagesParams& p) { p.approach = static_cast<cv::omni::SequenceApproach>(4); }, "--approach must be 1, 2 or 3 (got 4)");
    expectBad([](CalibrateImagesParams& p) { p.maxFeatures = -1; }, "--max-features must be >= 0");
    expectBad([](CalibrateImagesParams& p) { p.maxGap = -2; }, "--max-gap");
    expectBad([](CalibrateImagesParams& p) { p.radius = -5; }, "--radius must be a positive number");
    expectBad([](CalibrateImagesParams& p) { p.radius = 10, p.center = Point2d(NAN, 1); }, "--center must be finite");
    expectBad([](CalibrateImagesParams& p) { p.keyframeStep = 95; }, "--keyframe-step must be in [0, 90)");
    expectBad([](CalibrateImagesParams& p) { p.keyframeTracks = 1; }, "--keyframe-tracks must be a fraction");
    expectBad([](CalibrateImagesParams& p) { p.mask = Mat(4, 4, CV_8UC3); }, "the mask must have one channel");
    // A given view field outside the images is found once their size is known.
    CalibrateImagesParams p = params190();
    p.center = Point2d(900, 100);
    p.radius = 20;
    expectThrowsWith([&] { cv::omni::calibrateImages(plainFolder().string(), p); },
                     "--center 900 100 must lie inside the images (64x64)");
}
