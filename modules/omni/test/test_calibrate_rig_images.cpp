// calibrateRigImages (calibrate.hpp): the rig folder's errors, each naming what was wrong and where. The calibration
// itself is tested end to end on rendered rigs (tests/test_e2e_rig.py).
#include "expect_error.hpp"
#include "opencv2/omni/calibrate.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;
using cv::omni::CalibrateRigImagesParams;
using omni_test::expectThrowsWith;

namespace {

fs::path freshFolder(const std::string& name)
{
    const fs::path dir = fs::path(::testing::TempDir()) / ("cvomni_calibrate_rig_images_" + name);
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

CalibrateRigImagesParams params200()
{
    CalibrateRigImagesParams p;
    p.images.fov = 200;
    return p;
}

/** A grey image with a bright disc (a view field) of the given size. */
cv::Mat disc(int width, int height)
{
    cv::Mat img(height, width, CV_8UC3, cv::Scalar::all(10));
    cv::circle(img, cv::Point(width / 2, height / 2), std::min(width, height) / 2 - 4, cv::Scalar::all(180), -1);
    return img;
}

} // namespace

TEST(CalibrateRigImages, BadFolders)
{
    const CalibrateRigImagesParams p = params200();
    expectThrowsWith([&] { cv::omni::calibrateRigImages("/nonexistent/cvomni/rig", p); }, "does not exist");
    const fs::path empty = freshFolder("empty");
    expectThrowsWith([&] { cv::omni::calibrateRigImages(empty.string(), p); }, "has no camera sub-folders");

    const fs::path noImages = freshFolder("no_images");
    fs::create_directories(noImages / "cam0");
    expectThrowsWith([&] { cv::omni::calibrateRigImages(noImages.string(), p); }, "no image files in");

    const fs::path twice = freshFolder("twice");
    fs::create_directories(twice / "cam0");
    cv::imwrite((twice / "cam0" / "000000.png").string(), disc(64, 64));
    cv::imwrite((twice / "cam0" / "000000.jpg").string(), disc(64, 64));
    expectThrowsWith([&] { cv::omni::calibrateRigImages(twice.string(), p); },
                     "camera 'cam0' has two images of frame '000000'");

    const fs::path sizes = freshFolder("sizes");
    fs::create_directories(sizes / "cam0");
    fs::create_directories(sizes / "cam1");
    cv::imwrite((sizes / "cam0" / "000000.png").string(), disc(64, 64));
    cv::imwrite((sizes / "cam1" / "000000.png").string(), disc(64, 64));
    cv::imwrite((sizes / "cam1" / "000001.png").string(), disc(96, 64));
    expectThrowsWith([&] { cv::omni::calibrateRigImages(sizes.string(), p); },
                     "'cam1/000000.png' is 64x64 but 'cam1/000001.png' is 96x64");

    const fs::path maskSize = freshFolder("mask_size");
    fs::create_directories(maskSize / "cam0");
    cv::imwrite((maskSize / "cam0" / "000000.png").string(), disc(64, 64));
    cv::imwrite((maskSize / "cam0" / "mask.png").string(), cv::Mat(32, 32, CV_8U, cv::Scalar(255)));
    expectThrowsWith([&] { cv::omni::calibrateRigImages(maskSize.string(), p); }, "the mask is 32x32");

    const fs::path rendered = freshFolder("rendered");
    fs::create_directories(rendered / "images" / "cam0");
    fs::create_directories(rendered / "depth");
    std::ofstream(rendered / "ground_truth.json") << "{}\n";
    expectThrowsWith([&] { cv::omni::calibrateRigImages(rendered.string(), p); },
                     "give its images folder, --rig " + (rendered / "images").string());
}

TEST(CalibrateRigImages, OptionsOutOfRange)
{
    CalibrateRigImagesParams p = params200();
    p.baseline = 0;
    expectThrowsWith([&] { p.validate(); }, "--baseline must be a positive");
    p = params200();
    p.fovs = {200, 400};
    expectThrowsWith([&] { p.validate(); }, "the view angle of camera 1 must be in (0, 360)");
    p = params200();
    p.lensModels = {"division", "fisheye"};
    expectThrowsWith([&] { p.validate(); }, "the lens model 'fisheye' of camera 1");
    p = params200();
    p.images.maskFile = "m.png";
    expectThrowsWith([&] { p.validate(); }, "a rig's masks are the mask.png of each camera's folder");
    p = params200();
    p.images.fov = 0;
    expectThrowsWith([&] { p.validate(); }, "--fov must be");
}
