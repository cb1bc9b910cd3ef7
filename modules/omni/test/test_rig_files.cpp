// The rig files (readRig / writeRig, src/io): every rig format reads back to the same rig (poses to 1e-9, lenses
// exactly); the transforms of Basalt's calib.json and Kalibr's camchain, read here by a reader written again, map a
// point of a camera's frame where the rig's R_cr, t_cr put it; bad files (a missing camera, NaN, a rotation that is not
// one, mismatched camera counts) give a cv::Exception naming the file and the key; a failed write leaves nothing.
#include "expect_error.hpp"

#include "opencv2/omni/io.hpp"
#include "opencv2/omni/lens.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace {

namespace fs = std::filesystem;
using cv::Matx33d;
using cv::Vec3d;
using cv::omni::OmniCamera;
using cv::omni::RigCameraCalibration;
using omni_test::expectThrowsWith;

/** A folder of its own under the system's temporary folder, removed at the end. */
struct TempDir {
    fs::path dir;
    TempDir()
    {
        std::string t = (fs::temp_directory_path() / "cvomni_rig_files_XXXXXX").string();
        dir = mkdtemp(&t[0]);
    }
    ~TempDir()
    {
        std::error_code ec;
        fs::remove_all(dir, ec);
    }
    std::string operator/(const std::string& name) const { return (dir / name).string(); }
};

std::string readText(const std::string& path)
{
    std::ifstream f(path);
    std::ostringstream s;
    s << f.rdbuf();
    return s.str();
}

void writeText(const std::string& path, const std::string& text)
{
    std::ofstream(path) << text;
}

Matx33d rotation(double x, double y, double z)
{
    Matx33d R;
    cv::Rodrigues(Vec3d(x, y, z), R);
    return R;
}

RigCameraCalibration rigCamera(const std::string& name, const OmniCamera& cam, const Matx33d& R, const Vec3d& t)
{
    RigCameraCalibration c;
    c.name = name;
    c.camera = cam;
    c.R_cr = R;
    c.t_cr = t;
    return c;
}

/** Three cameras as calibrateRig gives them (camera 0 the rig frame), each in its own lens model that Basalt and
Kalibr both hold, the third turned by 150 degrees. */
std::vector<RigCameraCalibration> threeCameras()
{
    const OmniCamera kb =
        OmniCamera::fromModel("kb", {301.25, 300.75, 640.5, 480.25, -0.0123, 0.00456, -7.89e-4, 1.2e-5}, 1280, 960);
    const OmniCamera ds = OmniCamera::fromModel("ds", {290.5, 291.25, 639.75, 479.125, -0.21, 0.57}, 1280, 960);
    const OmniCamera eucm = OmniCamera::fromModel("eucm", {410.5, 409.75, 641.3, 478.9, 0.61, 1.07}, 1280, 960);
    return {rigCamera("front", kb, Matx33d::eye(), Vec3d(0, 0, 0)),
            rigCamera("left", ds, rotation(0.05, 1.55, -0.02), Vec3d(0.081, -0.003, 0.079)),
            rigCamera("back", eucm, rotation(-0.1, 2.6, 0.3), Vec3d(0.012, 0.01, 0.16))};
}

double maxAbs(const Matx33d& a, const Matx33d& b) { return cv::norm(a - b, cv::NORM_INF); }
double maxAbs(const Vec3d& a, const Vec3d& b) { return cv::norm(a - b, cv::NORM_INF); }

TEST(RigFiles, everyRigFormatReadsBackTheRig)
{
    TempDir tmp;
    std::vector<RigCameraCalibration> rig = threeCameras();
    rig[1].numInliers = 812;  // a calibration's: cvomni's file keeps the uncertainties
    rig[1].fovStdDev = 0.02;
    rig[1].rayAngleStdDev = 0.013;
    rig[1].rotationStdDev = 0.004;
    rig[1].translationDirectionStdDev = std::numeric_limits<double>::infinity();
    rig[1].finalRms = 0.31;
    EXPECT_EQ(cv::omni::rigFileFormats(), (std::vector<std::string>{"cvomni", "basalt", "kalibr"}));
    for (const std::string& format : cv::omni::rigFileFormats()) {
        SCOPED_TRACE(format);
        const std::string path = tmp / ("rig." + format);
        const std::vector<cv::omni::CameraExport> ex = cv::omni::writeRig(rig, path, format);
        ASSERT_EQ(ex.size(), rig.size());
        const std::vector<RigCameraCalibration> back = cv::omni::readRig(path);  // the format detected
        ASSERT_EQ(back.size(), rig.size());
        for (size_t i = 0; i < rig.size(); ++i) {
            SCOPED_TRACE(rig[i].name);
            EXPECT_EQ(ex[i].format, format);
            EXPECT_EQ(ex[i].model, rig[i].camera.model);
            EXPECT_EQ(ex[i].maxAngularErrorDeg, 0.0);  // the file holds the model: exact
            EXPECT_EQ(back[i].camera.model, rig[i].camera.model);
            ASSERT_EQ(back[i].camera.params.size(), rig[i].camera.params.size());
            for (size_t k = 0; k < rig[i].camera.params.size(); ++k)
                EXPECT_NEAR(back[i].camera.params[k], rig[i].camera.params[k],
                            1e-12 * std::max(1.0, std::abs(rig[i].camera.params[k])));
            EXPECT_EQ(back[i].camera.width, 1280);
            EXPECT_LT(maxAbs(back[i].R_cr, rig[i].R_cr), 1e-9);
            EXPECT_LT(maxAbs(back[i].t_cr, rig[i].t_cr), 1e-9);
            EXPECT_TRUE(back[i].extrinsicKnown);
            EXPECT_EQ(back[i].name, format == "cvomni" ? rig[i].name : "cam" + std::to_string(i));
        }
        if (format == "cvomni") {
            EXPECT_EQ(back[1].numInliers, 812);
            EXPECT_EQ(back[1].fovStdDev, 0.02);
            EXPECT_EQ(back[1].rotationStdDev, 0.004);
            EXPECT_TRUE(std::isinf(back[1].translationDirectionStdDev));
            EXPECT_EQ(back[1].finalRms, 0.31);
        } else {
            EXPECT_TRUE(std::isinf(back[1].fovStdDev));  // Basalt and Kalibr do not say
        }
        EXPECT_TRUE(std::isinf(back[0].rayAngleStdDev));  // numInliers 0: not a calibration's, not written
    }
}

TEST(RigFiles, aCameraWithoutItsPoseIsWrittenOnlyByCvomni)
{
    TempDir tmp;
    std::vector<RigCameraCalibration> rig = threeCameras();
    rig[2].extrinsicKnown = false;
    rig[2].R_cr = Matx33d::eye();
    rig[2].t_cr = Vec3d(0, 0, 0);
    cv::omni::writeRig(rig, tmp / "calib.json", "cvomni");
    EXPECT_FALSE(cv::omni::readRig(tmp / "calib.json")[2].extrinsicKnown);
    for (const char* format : {"basalt", "kalibr"})
        expectThrowsWith([&] { cv::omni::writeRig(rig, tmp / "x", format); },
                         "camera 2 ('back'): its pose in the rig is unknown");
    EXPECT_FALSE(fs::exists(tmp / "x"));
}

TEST(RigFiles, lensesAreConvertedToTheFormatsModel)
{
    TempDir tmp;
    std::vector<RigCameraCalibration> rig = threeCameras();
    rig.pop_back();
    // Basalt holds no division lens: the camera is fitted (as writeCamera fits it), the error measured on the file.
    rig[1].camera = OmniCamera(1.7, -0.14, cv::Point2d(640.5, 480.25), 470.0, 183.0, 470.0);
    rig[1].camera.width = 1280;
    rig[1].camera.height = 960;
    const std::vector<cv::omni::CameraExport> ex = cv::omni::writeRig(rig, tmp / "calib.json", "basalt");
    EXPECT_EQ(ex[0].model, "kb");
    EXPECT_EQ(ex[0].maxAngularErrorDeg, 0.0);
    EXPECT_EQ(ex[1].model, "kb");  // Basalt's default
    EXPECT_GT(ex[1].maxAngularErrorDeg, 0.0);
    EXPECT_LT(ex[1].maxAngularErrorDeg, 0.01);
    EXPECT_NEAR(ex[1].heldAngleDeg, rig[1].camera.theta(470.0) * 180 / CV_PI, 0.01);  // the whole view field
    const std::vector<RigCameraCalibration> back = cv::omni::readRig(tmp / "calib.json", "basalt");
    EXPECT_EQ(back[1].camera.model, "kb");
    EXPECT_LT(cv::omni::maxRayAngleBetween(rig[1].camera, back[1].camera), ex[1].maxAngularErrorDeg + 0.005);
    // One model for every camera; a model the format does not hold.
    rig[1] = threeCameras()[0];
    for (const cv::omni::CameraExport& e : cv::omni::writeRig(rig, tmp / "camchain.yaml", "kalibr", "kb"))
        EXPECT_EQ(e.model, "kb");
    expectThrowsWith([&] { cv::omni::writeRig(rig, tmp / "y", "basalt", "mei"); },
                     "writeRig: camera 0 ('front'): format 'basalt' does not hold the model 'mei'");
}

// ---------------------------------------------------------------------------------------------------------------
// The transforms, read by readers written again here from the tools' definitions.

/** Basalt's T_imu_cam[i] (Sophus SE3: p_imu = R(q) p_cam + p), R(q) through the axis and angle of q. */
void basaltPose(const nlohmann::json& T, Matx33d& R, Vec3d& p)
{
    const Vec3d v(T["qx"].get<double>(), T["qy"].get<double>(), T["qz"].get<double>());
    const double w = T["qw"].get<double>();
    const double angle = 2 * std::atan2(cv::norm(v), w);
    cv::Rodrigues(cv::norm(v) > 0 ? Vec3d(v * (angle / cv::norm(v))) : Vec3d(0, 0, 0), R);
    p = Vec3d(T["px"].get<double>(), T["py"].get<double>(), T["pz"].get<double>());
}

TEST(RigFiles, basaltTimuCamMapsCameraPointsIntoTheRig)
{
    TempDir tmp;
    const std::vector<RigCameraCalibration> rig = threeCameras();
    cv::omni::writeRig(rig, tmp / "calib.json", "basalt");
    const nlohmann::json v = nlohmann::json::parse(readText(tmp / "calib.json"))["value0"];
    ASSERT_EQ(v["T_imu_cam"].size(), 3u);
    ASSERT_EQ(v["intrinsics"].size(), 3u);
    ASSERT_EQ(v["resolution"].size(), 3u);
    EXPECT_EQ(v["intrinsics"][1]["camera_type"], "ds");
    EXPECT_EQ(v["intrinsics"][2]["camera_type"], "eucm");
    EXPECT_EQ(v["intrinsics"][1]["intrinsics"]["cx"].get<double>(), 639.75 - 0.5);  // integer pixel centres
    EXPECT_EQ(v["intrinsics"][1]["intrinsics"]["xi"].get<double>(), -0.21);
    for (const char* key : {"calib_accel_bias", "calib_gyro_bias", "imu_update_rate", "accel_noise_std",
                            "gyro_noise_std", "accel_bias_std", "gyro_bias_std", "cam_time_offset_ns", "vignette"})
        EXPECT_TRUE(v.contains(key)) << key;
    const Vec3d X_rig(0.4, -1.3, 2.2);
    for (size_t i = 0; i < rig.size(); ++i) {
        SCOPED_TRACE(i);
        const Vec3d X_cam = rig[i].R_cr * X_rig + rig[i].t_cr;  // architecture: X_cam = R_cr X_rig + t_cr
        Matx33d R;
        Vec3d p;
        basaltPose(v["T_imu_cam"][i], R, p);
        EXPECT_LT(cv::norm(R * X_cam + p - X_rig), 1e-12);  // camera to IMU (the rig frame)
    }
}

/** Kalibr's cam<n>.T_cn_cnm1, read from the text as 4 lines "  - [a, b, c, d]" after "  T_cn_cnm1:" in the block. */
cv::Matx44d kalibrMotion(const std::string& text, int n)
{
    const size_t block = text.find("cam" + std::to_string(n) + ":\n");
    const size_t key = text.find("  T_cn_cnm1:\n", block);
    EXPECT_NE(block, std::string::npos);
    EXPECT_NE(key, std::string::npos);
    std::istringstream in(text.substr(key + 13));
    cv::Matx44d T;
    for (int r = 0; r < 4; ++r) {
        std::string line;
        std::getline(in, line);
        EXPECT_EQ(std::sscanf(line.c_str(), "  - [%lf, %lf, %lf, %lf]", &T(r, 0), &T(r, 1), &T(r, 2), &T(r, 3)), 4)
            << line;
    }
    return T;
}

TEST(RigFiles, kalibrTcnCnm1MapsCameraNMinus1PointsIntoCameraN)
{
    TempDir tmp;
    const std::vector<RigCameraCalibration> rig = threeCameras();
    cv::omni::writeRig(rig, tmp / "camchain.yaml", "kalibr");
    const std::string text = readText(tmp / "camchain.yaml");
    EXPECT_EQ(text.find("T_cn_cnm1", 0), text.find("cam1:\n") + 8);  // not in cam0, first in cam1 (sorted keys)
    EXPECT_LT(text.find("cam0:\n"), text.find("cam1:\n"));
    EXPECT_NE(text.find("  rostopic: /cam2/image_raw\n"), std::string::npos);
    EXPECT_NE(text.find("  camera_model: ds\n"), std::string::npos);
    const Vec3d X_rig(0.4, -1.3, 2.2);
    for (int n = 1; n < 3; ++n) {
        SCOPED_TRACE(n);
        const cv::Matx44d T = kalibrMotion(text, n);
        EXPECT_EQ(T(3, 0), 0.0);
        EXPECT_EQ(T(3, 3), 1.0);
        const Vec3d X_prev = rig[n - 1].R_cr * X_rig + rig[n - 1].t_cr;
        const Vec3d X_n = rig[n].R_cr * X_rig + rig[n].t_cr;
        const cv::Vec4d Y = T * cv::Vec4d(X_prev[0], X_prev[1], X_prev[2], 1.0);
        EXPECT_LT(cv::norm(Vec3d(Y[0], Y[1], Y[2]) - X_n), 1e-12);
    }
    // cam_overlaps: the cameras whose view cones meet (front 0 and back 2 look 149 degrees apart, each camera's
    // half view angle is below that together).
    std::vector<double> halfAngles;
    for (const RigCameraCalibration& c : rig)
        halfAngles.push_back(c.camera.fov / 2);
    const double axes02 = std::acos((rig[2].R_cr.t() * Vec3d(0, 0, 1))[2]) * 180 / CV_PI;
    const bool meet02 = axes02 < halfAngles[0] + halfAngles[2];
    const size_t o0 = text.find("cam_overlaps: ", text.find("cam0:\n"));
    EXPECT_EQ(text.substr(o0, text.find('\n', o0) - o0), meet02 ? "cam_overlaps: [1, 2]" : "cam_overlaps: [1]");
}

TEST(RigFiles, aBasaltFileOfBasaltKeepsItsImuFrame)
{
    // As Basalt writes a stereo calibration: camera 0 is not at the IMU. The rig is read in the IMU's frame.
    TempDir tmp;
    const Matx33d R0 = rotation(0.01, -0.02, 1.57), R1 = rotation(-0.005, 0.02, 1.56);
    const Vec3d p0(-0.0167, -0.0689, 0.0051), p1(-0.0151, 0.0413, 0.0032);
    auto pose = [](const Matx33d& R, const Vec3d& p) {
        cv::Vec3d r;
        cv::Rodrigues(R, r);
        const double angle = cv::norm(r);
        const Vec3d v = r * (std::sin(angle / 2) / angle);
        return nlohmann::ordered_json{{"px", p[0]}, {"py", p[1]}, {"pz", p[2]}, {"qx", v[0]},
                                      {"qy", v[1]}, {"qz", v[2]}, {"qw", std::cos(angle / 2)}};
    };
    nlohmann::ordered_json cam = {{"camera_type", "ds"},
                                  {"intrinsics",
                                   {{"fx", 349.75}, {"fy", 348.72}, {"cx", 365.89}, {"cy", 249.33}, {"xi", -0.24},
                                    {"alpha", 0.567}}}};
    nlohmann::ordered_json v = {{"T_imu_cam", {pose(R0, p0), pose(R1, p1)}},
                                {"intrinsics", {cam, cam}},
                                {"resolution", {{752, 480}, {752, 480}}},
                                {"calib_accel_bias", std::vector<double>(9, 0.0)}};
    writeText(tmp / "euroc.json", nlohmann::ordered_json{{"value0", v}}.dump(4));
    const std::vector<RigCameraCalibration> rig = cv::omni::readRig(tmp / "euroc.json");
    ASSERT_EQ(rig.size(), 2u);
    EXPECT_LT(maxAbs(rig[0].R_cr, R0.t()), 1e-12);
    EXPECT_LT(maxAbs(rig[1].t_cr, Vec3d(-(R1.t() * p1))), 1e-12);
    EXPECT_NEAR(rig[0].camera.params[2], 365.89 + 0.5, 1e-12);
    cv::omni::writeRig(rig, tmp / "again.json", "basalt");
    const std::vector<RigCameraCalibration> back = cv::omni::readRig(tmp / "again.json");
    for (size_t i = 0; i < 2; ++i) {
        EXPECT_LT(maxAbs(back[i].R_cr, rig[i].R_cr), 1e-9);
        EXPECT_LT(maxAbs(back[i].t_cr, rig[i].t_cr), 1e-9);
        EXPECT_EQ(back[i].camera.params, rig[i].camera.params);
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Bad files and bad rigs.

/** text with the first occurrence of from replaced by to. */
std::string replaced(std::string text, const std::string& from, const std::string& to)
{
    const size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos)
        text.replace(at, from.size(), to);
    return text;
}

TEST(RigFiles, badFilesNameTheFileAndTheKey)
{
    TempDir tmp;
    const std::vector<RigCameraCalibration> rig = threeCameras();
    cv::omni::writeRig(rig, tmp / "camchain.yaml", "kalibr");
    cv::omni::writeRig(rig, tmp / "basalt.json", "basalt");
    cv::omni::writeRig(rig, tmp / "rig.json", "cvomni");
    const std::string kalibr = readText(tmp / "camchain.yaml"), basalt = readText(tmp / "basalt.json"),
                      cvomni = readText(tmp / "rig.json");
    struct Bad {
        std::string name, text, key, what;
    };
    const size_t cam2 = kalibr.find("cam2:\n");
    const size_t cam1 = kalibr.find("cam1:\n");
    const std::string row0 = kalibr.substr(kalibr.find("  - [", cam1), kalibr.find('\n', kalibr.find("  - [", cam1)) -
                                                                            kalibr.find("  - [", cam1));
    const std::vector<Bad> bad = {
        {"cam1 missing", kalibr.substr(0, cam1) + kalibr.substr(cam2), "key 'cam1'", "the file has cam2"},
        {"NaN in T_cn_cnm1", replaced(kalibr, row0, "  - [.nan, 0.0, 0.0, 0.1]"), "key 'cam1.T_cn_cnm1[0][0]'",
         "not finite"},
        {"not orthonormal", replaced(kalibr, row0, "  - [1.5, 0.0, 0.0, 0.1]"), "key 'cam1.T_cn_cnm1'",
         "not a rotation"},
        {"last row", replaced(kalibr, "  - [0.0, 0.0, 0.0, 1.0]", "  - [0.0, 0.0, 0.0, 2.0]"),
         "key 'cam1.T_cn_cnm1[3]'", "not [0, 0, 0, 1]"},
        {"T_cn_cnm1 missing", replaced(kalibr, "  T_cn_cnm1:\n", "  T_other:\n"), "key 'cam1.T_cn_cnm1'", "missing"},
        {"three rows", replaced(kalibr, "  - [0.0, 0.0, 0.0, 1.0]\n", ""), "key 'cam1.T_cn_cnm1'", "4 x 4"},
        {"basalt: two poses for three cameras",
         replaced(basalt, basalt.substr(basalt.find("            {\n                \"px\""),
                                        basalt.find("        ],\n        \"intrinsics\"") -
                                            basalt.find("            {\n                \"px\"")),
                  "            {\"px\": 0.0, \"py\": 0.0, \"pz\": 0.0, \"qx\": 0.0, \"qy\": 0.0, \"qz\": 0.0, \"qw\": "
                  "1.0},\n            {\"px\": 0.0, \"py\": 0.0, \"pz\": 0.0, \"qx\": 0.0, \"qy\": 0.0, \"qz\": 0.0, "
                  "\"qw\": 1.0}\n"),
         "key 'value0.T_imu_cam'", "one pose per camera of value0.intrinsics (3), got 2"},
        {"basalt: not a unit quaternion", replaced(basalt, "\"qw\": 1.0", "\"qw\": 1.5"), "key 'value0.T_imu_cam[0]'",
         "norm 1.5"},
        {"basalt: null", replaced(basalt, "\"px\": 0.0", "\"px\": null"), "key 'value0.T_imu_cam[0].px'",
         "not a number"},
        {"basalt: T_imu_cam missing", replaced(basalt, "\"T_imu_cam\"", "\"T_cam_imu\""), "key 'value0.T_imu_cam'",
         "missing"},
        {"cvomni: not a rotation", replaced(cvomni, "\"R_cr\": [\n        [\n          1.0", "\"R_cr\": [\n        [\n  2.0"),
         "key 'rig[0].R_cr'", "not a rotation"},
        {"cvomni: t_cr missing", replaced(cvomni, "\"t_cr\"", "\"t_rc\""), "key 'rig[0].t_cr'", "missing"},
    };
    for (const Bad& b : bad) {
        SCOPED_TRACE(b.name);
        const std::string path = tmp / "bad.file";
        writeText(path, b.text);
        expectThrowsWith([&] { cv::omni::readRig(path); }, "'" + path + "': " + b.key);
        expectThrowsWith([&] { cv::omni::readRig(path); }, b.what);
    }
    // A Kalibr camchain without its transforms still gives its cameras to readCamera (one camera at a time).
    writeText(tmp / "no_T.yaml", replaced(kalibr, "  T_cn_cnm1:\n", "  T_other:\n"));
    EXPECT_EQ(cv::omni::readCamera(tmp / "no_T.yaml", "kalibr", 1).model, "ds");
    // A format of one camera.
    cv::omni::writeCamera(rig[0].camera, tmp / "cameras.txt", "colmap");
    expectThrowsWith([&] { cv::omni::readRig(tmp / "cameras.txt"); },
                     "format 'colmap' holds one camera and no pose in a rig");
}

TEST(RigFiles, badRigsAreRefusedAndNothingIsWritten)
{
    TempDir tmp;
    const std::string path = tmp / "camchain.yaml";
    writeText(path, "the previous file\n");
    std::vector<RigCameraCalibration> rig = threeCameras();
    expectThrowsWith([&] { cv::omni::writeRig({}, path, "kalibr"); }, "the rig has no camera");
    expectThrowsWith([&] { cv::omni::writeRig(rig, path, "ocamcalib"); },
                     "format 'ocamcalib' holds one camera and no pose in a rig");
    expectThrowsWith([&] { cv::omni::writeRig(rig, path, "nonsense"); }, "unknown camera file format 'nonsense'");
    rig[1].R_cr(0, 0) += 0.01;
    expectThrowsWith([&] { cv::omni::writeRig(rig, path, "kalibr"); }, "camera 1 ('left'): R_cr is not a rotation");
    rig = threeCameras();
    rig[1].R_cr = Matx33d(-1, 0, 0, 0, 1, 0, 0, 0, 1);
    expectThrowsWith([&] { cv::omni::writeRig(rig, path, "basalt"); }, "camera 1 ('left'): R_cr is not a rotation");
    rig = threeCameras();
    rig[2].t_cr[1] = std::numeric_limits<double>::quiet_NaN();
    expectThrowsWith([&] { cv::omni::writeRig(rig, path, "cvomni"); }, "camera 2 ('back'): t_cr is not finite");
    rig = threeCameras();
    rig[2].camera.width = 0;
    expectThrowsWith([&] { cv::omni::writeRig(rig, path, "kalibr"); }, "camera 2 ('back'): format 'kalibr' needs the image size");
    EXPECT_EQ(readText(path), "the previous file\n");
    int entries = 0;
    for (const auto& e : fs::directory_iterator(tmp.dir)) {
        (void)e;
        ++entries;
    }
    EXPECT_EQ(entries, 1);  // no temporary left behind
}

} // namespace
