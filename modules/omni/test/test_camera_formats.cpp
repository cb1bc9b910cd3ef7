// The camera file formats (src/io): each written file reads back to the same parameters (to the file's
// precision, here exactly), is detected as its format, and holds the numbers in its tool's own order and pixel
// convention, checked by reading the text independently (OpenCV FileStorage, plain parsing); bad files (missing
// keys, wrong model names, NaN, truncation) give a cv::Exception naming the file and the key.
#include "expect_error.hpp"
#include "io/camera_format.hpp"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <sstream>

namespace {

using cv::omni::io::CameraFormat;
using cv::omni::io::LensRecord;
using cv::omni::io::cameraFormat;
using cv::omni::io::cameraFormats;
using cv::omni::io::detectCameraFormat;
using omni_test::expectThrowsWith;

const char* kPath = "/tmp/some_dir/cam.file";

LensRecord record(const std::string& model)
{
    LensRecord r;
    r.model = model;
    r.width = 1280;
    r.height = 960;
    if (model == "kb")
        r.params = {301.25, 300.75, 640.5 + 1.0 / 3, 480.25, -0.0123, 0.00456, -7.89e-4, 1.2e-5};
    else if (model == "ds")
        r.params = {290.5, 291.25, 639.75, 479.125, -0.21, 0.57};
    else if (model == "eucm")
        r.params = {410.5, 409.75, 641.3, 478.9, 0.61, 1.07};
    else if (model == "mei")
        r.params = {1.35, 700.1, 699.8, 0.0, 640.25, 479.75, -0.031, 0.066, 3e-4, -4e-4};
    else if (model == "ocam")
        r.params = {480.3, 640.7, 1.0012, 3.4e-4, -2.1e-4, 5, -300.12, 0.0, 1.4e-3, -1.6e-6, 4.17e-9,
                    445.68, 252.51, -9.27, 36.99, 20.2, -1.86, 8.11};
    else if (model == "radial_poly")
        r.params = {339.749, -31.988, 48.275, -7.201, 3.942, -3.093, 1.0};
    else if (model == "division")
        r.params = {1.7, -0.14};
    else
        r.params = {1.6};
    if (model == "division" || model == "equidistant") {
        r.hasViewField = true;
        r.center = cv::Point2d(640.5, 480.25);
        r.radius = 470.0;
        r.fovDeg = 183.0;
        r.scale = 470.0;
        r.affine = cv::Matx22d(1.01, 0.002, 0.0, 0.99);
    }
    return r;
}

/** Every line but OpenCV's calibration_time (a clock). */
std::string withoutClock(const std::string& text)
{
    std::istringstream in(text);
    std::string line, out;
    while (std::getline(in, line))
        if (line.rfind("calibration_time", 0) != 0)
            out += line + "\n";
    return out;
}

TEST(CameraFormats, everyFormatAndModelRoundTripsExactly)
{
    int checked = 0;
    for (const CameraFormat& f : cameraFormats()) {
        std::vector<std::string> models = f.models;
        if (models.empty())
            models = {"division", "equidistant", "kb", "ds", "eucm", "mei", "ocam", "radial_poly"};
        for (const std::string& m : models) {
            SCOPED_TRACE(f.name + " / " + m);
            const LensRecord r = record(m);
            const std::string text = f.write(r);
            EXPECT_EQ(detectCameraFormat(text, kPath).name, f.name);
            const std::vector<LensRecord> back = f.read(text, kPath);
            ASSERT_EQ(back.size(), 1u);
            EXPECT_EQ(back[0].model, m);
            ASSERT_EQ(back[0].params.size(), r.params.size());
            for (size_t i = 0; i < r.params.size(); ++i)
                EXPECT_NEAR(back[0].params[i], r.params[i], 1e-9 * std::max(1.0, std::abs(r.params[i]))) << i;
            EXPECT_EQ(back[0].width, r.width);
            EXPECT_EQ(back[0].height, r.height);
            // Written again: the same file.
            EXPECT_EQ(withoutClock(f.write(back[0])), withoutClock(text));
            ++checked;
        }
    }
    EXPECT_EQ(checked, 8 + 3 + 4 + 1 + 1 + 1 + 1 + 1);
}

TEST(CameraFormats, cvomniKeepsTheViewField)
{
    const LensRecord r = record("division");
    const LensRecord back = cameraFormat("cvomni").read(cameraFormat("cvomni").write(r), kPath)[0];
    EXPECT_TRUE(back.hasViewField);
    EXPECT_EQ(back.center, r.center);
    EXPECT_EQ(back.radius, r.radius);
    EXPECT_EQ(back.fovDeg, r.fovDeg);
    EXPECT_EQ(back.scale, r.scale);
    EXPECT_EQ(back.affine, r.affine);
}

TEST(CameraFormats, cvomniReadsFilesWithoutModel)
{
    // calib.json as omni_calibrate wrote it before the lens models: a division lens.
    const std::string text = R"({"camera": {"a": 1.6, "b": -0.12, "scale": 1000, "center": [320.5, 240.5],
        "radius": 230, "fov_deg": 185}, "pairs": [], "poses": []})";
    const LensRecord r = cameraFormat("cvomni").read(text, kPath)[0];
    EXPECT_EQ(r.model, "division");
    EXPECT_EQ(r.params, (std::vector<double>{1.6, -0.12}));
    EXPECT_EQ(r.width, 0);
}

TEST(CameraFormats, opencvFilesPutPixelCentresAtIntegers)
{
    const LensRecord kb = record("kb");
    cv::FileStorage fs(cameraFormat("opencv-fisheye").write(kb),
                       cv::FileStorage::READ | cv::FileStorage::MEMORY);
    cv::Mat K, D;
    fs["camera_matrix"] >> K;
    fs["distortion_coefficients"] >> D;
    EXPECT_EQ(K.at<double>(0, 0), kb.params[0]);
    EXPECT_EQ(K.at<double>(1, 1), kb.params[1]);
    EXPECT_EQ(K.at<double>(0, 2), kb.params[2] - 0.5);
    EXPECT_EQ(K.at<double>(1, 2), kb.params[3] - 0.5);
    EXPECT_EQ(D.at<double>(0), kb.params[4]);
    EXPECT_EQ(D.at<double>(3), kb.params[7]);
    EXPECT_EQ(static_cast<int>(fs["image_width"]), 1280);

    const LensRecord mei = record("mei");
    cv::FileStorage fo(cameraFormat("opencv-omnidir").write(mei),
                       cv::FileStorage::READ | cv::FileStorage::MEMORY);
    fo["camera_matrix"] >> K;
    EXPECT_EQ(static_cast<double>(fo["xi"]), mei.params[0]);
    EXPECT_EQ(K.at<double>(0, 1), mei.params[3]);
    EXPECT_EQ(K.at<double>(0, 2), mei.params[4] - 0.5);
    EXPECT_EQ(K.at<double>(1, 2), mei.params[5] - 0.5);
}

std::vector<double> numbersAfter(const std::string& text, const std::string& key)
{
    const size_t at = text.find(key);
    EXPECT_NE(at, std::string::npos) << key;
    std::string list = text.substr(text.find('[', at) + 1);
    list = list.substr(0, list.find(']'));
    std::vector<double> v;
    std::istringstream in(list);
    std::string tok;
    while (std::getline(in, tok, ','))
        v.push_back(std::stod(tok));
    return v;
}

TEST(CameraFormats, kalibrWritesItsOwnIntrinsicsOrder)
{
    const LensRecord ds = record("ds");
    const std::string t = cameraFormat("kalibr").write(ds);
    EXPECT_EQ(t.rfind("cam0:\n", 0), 0u);
    EXPECT_NE(t.find("  camera_model: ds\n"), std::string::npos);
    EXPECT_NE(t.find("  distortion_model: none\n"), std::string::npos);
    // [xi, alpha, fu, fv, pu, pv], pixel centres at integers
    EXPECT_EQ(numbersAfter(t, "intrinsics:"),
              (std::vector<double>{ds.params[4], ds.params[5], ds.params[0], ds.params[1], ds.params[2] - 0.5,
                                   ds.params[3] - 0.5}));
    const LensRecord mei = record("mei");
    const std::string o = cameraFormat("kalibr").write(mei);
    EXPECT_NE(o.find("  camera_model: omni\n"), std::string::npos);
    EXPECT_NE(o.find("  distortion_model: radtan\n"), std::string::npos);
    EXPECT_EQ(numbersAfter(o, "intrinsics:"), (std::vector<double>{mei.params[0], mei.params[1], mei.params[2],
                                                                   mei.params[4] - 0.5, mei.params[5] - 0.5}));
    const std::string e = cameraFormat("kalibr").write(record("kb"));
    EXPECT_NE(e.find("  camera_model: pinhole\n"), std::string::npos);
    EXPECT_NE(e.find("  distortion_model: equidistant\n"), std::string::npos);
}

TEST(CameraFormats, kalibrReadsEveryCameraOfARig)
{
    const std::string text = "cam0:\n  cam_overlaps: [1]\n  camera_model: ds\n  distortion_coeffs: []\n"
                             "  distortion_model: none\n  intrinsics: [-0.2, 0.57, 290.0, 291.0, 639.0, 479.0]\n"
                             "  resolution: [1280, 960]\n  rostopic: /cam0/image_raw\n"
                             "cam1:\n  T_cn_cnm1:\n  - [1.0, 0.0, 0.0, 0.1]\n  - [0.0, 1.0, 0.0, 0.0]\n"
                             "  - [0.0, 0.0, 1.0, 0.0]\n  - [0.0, 0.0, 0.0, 1.0]\n  cam_overlaps: [0]\n"
                             "  camera_model: eucm\n  distortion_coeffs: []\n  distortion_model: none\n"
                             "  intrinsics: [0.6, 1.1, 400.0, 401.0, 320.0, 240.0]\n  resolution: [640, 480]\n"
                             "  rostopic: /cam1/image_raw\n"
                             // PyYAML wraps long flow lists
                             "cam2:\n  camera_model: omni\n  distortion_coeffs: [-0.0308, 0.0657, 0.0003,\n"
                             "    -0.0004]\n  distortion_model: radtan\n  intrinsics: [1.5, 700.0, 699.0,\n"
                             "    320.0, 240.0]\n  resolution: [640, 480]\n  rostopic: /cam2/image_raw\n";
    const std::vector<LensRecord> cams = cameraFormat("kalibr").read(text, kPath);
    ASSERT_EQ(cams.size(), 3u);
    EXPECT_EQ(cams[2].model, "mei");
    EXPECT_EQ(cams[2].params,
              (std::vector<double>{1.5, 700.0, 699.0, 0.0, 320.5, 240.5, -0.0308, 0.0657, 0.0003, -0.0004}));
    EXPECT_EQ(cams[0].model, "ds");
    EXPECT_EQ(cams[0].params, (std::vector<double>{290.0, 291.0, 639.5, 479.5, -0.2, 0.57}));
    EXPECT_EQ(cams[1].model, "eucm");
    EXPECT_EQ(cams[1].params, (std::vector<double>{400.0, 401.0, 320.5, 240.5, 0.6, 1.1}));
    EXPECT_EQ(cams[1].width, 640);
}

TEST(CameraFormats, basaltWritesTheCalibrationArchive)
{
    const LensRecord r = record("kb");
    const std::string t = cameraFormat("basalt").write(r);
    for (const char* key : {"\"value0\"", "\"T_imu_cam\"", "\"qw\": 1.0", "\"camera_type\": \"kb4\"", "\"resolution\"",
                            "\"calib_accel_bias\"", "\"cam_time_offset_ns\""})
        EXPECT_NE(t.find(key), std::string::npos) << key;
    EXPECT_NE(t.find("\"cx\": " + cv::omni::io::numberText(r.params[2] - 0.5)), std::string::npos) << t;
}

TEST(CameraFormats, ocamcalibCentreIsRowColumnAndItsOriginIsRead)
{
    const LensRecord r = record("ocam");
    const std::string t = cameraFormat("ocamcalib").write(r);
    const std::string centre = "starting from 0 (C convention)\n\n";
    const size_t at = t.find(centre);
    ASSERT_NE(at, std::string::npos);
    std::istringstream in(t.substr(at + centre.size()));
    double row, col;
    in >> row >> col;
    EXPECT_EQ(row, r.params[0] - 0.5);
    EXPECT_EQ(col, r.params[1] - 0.5);
    EXPECT_NE(t.find("\n5 -300.12 0.0 0.0014 "), std::string::npos) << t;
    // An older MATLAB file (1-based centre, another comment): the same numbers are one pixel further.
    std::string old = t;
    old.replace(old.find("\"row\" and \"column\", starting from 0 (C convention)"),
                std::string("\"row\" and \"column\", starting from 0 (C convention)").size(),
                "\"row\" and \"column\" coordinates (x,y) of the center of the image, in pixels.");
    const LensRecord o = cameraFormat("ocamcalib").read(old, kPath)[0];
    EXPECT_DOUBLE_EQ(o.params[0], r.params[0] - 1.0);
    EXPECT_DOUBLE_EQ(o.params[1], r.params[1] - 1.0);
}

TEST(CameraFormats, colmapReadsItsFisheyeModelsAsKb)
{
    const std::string t = "# Camera list with one line of data per camera:\n"
                          "1 SIMPLE_RADIAL_FISHEYE 640 480 300 320 240 0.01\n"
                          "2 RADIAL_FISHEYE 640 480 300 320 240 0.01 -0.002\n"
                          "3 OPENCV_FISHEYE 640 480 300 301 320 240 0.01 -0.002 3e-4 -4e-5\n";
    const std::vector<LensRecord> cams = cameraFormat("colmap").read(t, kPath);
    ASSERT_EQ(cams.size(), 3u);
    EXPECT_EQ(cams[0].params, (std::vector<double>{300, 300, 320, 240, 0.01, 0, 0, 0}));
    EXPECT_EQ(cams[1].params, (std::vector<double>{300, 300, 320, 240, 0.01, -0.002, 0, 0}));
    EXPECT_EQ(cams[2].params, (std::vector<double>{300, 301, 320, 240, 0.01, -0.002, 3e-4, -4e-5}));
    expectThrowsWith([&] { cameraFormat("colmap").read("1 FOV 640 480 300 300 320 240 0.9\n", kPath); },
                     "model 'FOV' has no cvomni model");
}

TEST(CameraFormats, heldAnglesOfPinholeBasedTargets)
{
    LensRecord kb = record("kb");
    EXPECT_EQ(cameraFormat("colmap").heldAngleDeg(kb), 90.0);
    EXPECT_EQ(cameraFormat("kalibr").heldAngleDeg(kb), 90.0);
    EXPECT_EQ(cameraFormat("kalibr").heldAngleDeg(record("mei")), 180.0);
    // Equidistant kb (k = 0): d(theta) = theta reaches pi / 2 at 90 degrees.
    kb.params = {300, 300, 320, 240, 0, 0, 0, 0};
    EXPECT_NEAR(cameraFormat("opencv-fisheye").heldAngleDeg(kb), 90.0, 1e-6);
    // d(theta) = theta (1 + 0.1 theta^2) reaches pi / 2 before 90 degrees: at theta = 1.3518 rad (solved here).
    kb.params[4] = 0.1;
    double t = 1.0;
    for (int i = 0; i < 50; ++i)
        t -= (t + 0.1 * t * t * t - CV_PI / 2) / (1 + 0.3 * t * t);
    EXPECT_NEAR(cameraFormat("opencv-fisheye").heldAngleDeg(kb), t * 180 / CV_PI, 0.01);
    EXPECT_LT(cameraFormat("opencv-fisheye").heldAngleDeg(kb), 80.0);
}

TEST(CameraFormats, badFilesNameTheFileAndTheKey)
{
    struct Case {
        std::string format, from, to, key;
    };
    const std::vector<Case> cases = {
        {"basalt", "\"camera_type\": \"kb4\"", "\"camera_type\": \"kb8\"", "camera_type"},
        {"basalt", "\"fy\"", "\"fyy\"", "value0.intrinsics[0].intrinsics.fy"},
        {"basalt", "\"resolution\"", "\"resolutions\"", "value0.resolution"},
        {"kalibr", "camera_model: omni", "camera_model: fisheye", "cam0.camera_model"},
        {"kalibr", "intrinsics:", "intrinsic:", "cam0.intrinsics"},
        {"kalibr", "  resolution: [1280, 960]", "  resolution: [1280]", "cam0.resolution"},
        {"woodscape", "\"radial_poly\"", "\"radial_polynomial\"", "intrinsic.model"},
        {"woodscape", "\"k3\"", "\"k_3\"", "intrinsic.k3"},
        {"opencv-fisheye", "distortion_coefficients", "distortion", "distortion_coefficients"},
        {"opencv-omnidir", "camera_matrix", "camera", "camera_matrix"},
        {"colmap", "OPENCV_FISHEYE", "OPENCV_FISHEYE_X", "line 4"},
        {"cvomni", "\"center\"", "\"centre\"", "camera.center"},
    };
    for (const Case& c : cases) {
        SCOPED_TRACE(c.format + ": " + c.to);
        const CameraFormat& f = cameraFormat(c.format);
        const std::string model = f.models.empty() ? "kb" : f.models.front();
        std::string text = f.write(record(model));
        const size_t at = text.find(c.from);
        ASSERT_NE(at, std::string::npos) << text;
        text.replace(at, c.from.size(), c.to);
        expectThrowsWith([&] { f.read(text, kPath); }, std::string("'") + kPath + "'");
        expectThrowsWith([&] { f.read(text, kPath); }, c.key);
    }
}

TEST(CameraFormats, nanAndTruncatedFilesAreErrorsNotCrashes)
{
    for (const CameraFormat& f : cameraFormats()) {
        SCOPED_TRACE(f.name);
        const std::string model = f.models.empty() ? "kb" : f.models.front();
        const std::string text = f.write(record(model));
        // NaN in place of a parameter.
        std::string bad = text;
        if (f.name.rfind("opencv", 0) == 0) {
            const size_t at = bad.find("data: [ ") + 8;
            bad.replace(at, bad.find(',', at) - at, ".nan");
        } else {
            const std::string first = cv::omni::io::numberText(record(model).params[model == "ocam" || model == "mei" ? 6 : 4]);
            ASSERT_NE(bad.find(first), std::string::npos) << bad;
            bad.replace(bad.find(first), first.size(), f.name == "kalibr" ? ".nan" : "nan");
        }
        expectThrowsWith([&] { f.read(bad, kPath); }, kPath);
        // Truncations: an error or (where the cut leaves a complete file, or one whose last number lost digits) a
        // camera of the same model, never a crash.
        for (size_t n = 0; n < text.size(); n += std::max<size_t>(1, text.size() / 97)) {
            const std::string cut = text.substr(0, n);
            try {
                const std::vector<LensRecord> r = f.read(cut, kPath);
                EXPECT_EQ(r.at(0).params.size(), f.read(text, kPath).at(0).params.size()) << n;
            } catch (const cv::Exception& e) {
                EXPECT_NE(std::string(e.what()).find(kPath), std::string::npos) << e.what();
            }
        }
    }
}

TEST(CameraFormats, unknownFormatsAndContent)
{
    expectThrowsWith([] { cameraFormat("matlab"); }, "unknown camera file format 'matlab'");
    expectThrowsWith([] { detectCameraFormat("hello: world\n", kPath); }, "not a camera file of a known format");
    expectThrowsWith([] { detectCameraFormat("", kPath); }, kPath);
}

} // namespace
