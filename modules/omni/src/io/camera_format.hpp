// The format layer of readCamera / writeCamera: one file per format (format_<name>.cpp), each parsing its tool's
// file into a LensRecord (cvomni's model name and parameters, in cvomni's pixel convention) and emitting one
// from it, exactly as that tool writes it. The conversion between models is not done here (camera_io.cpp).
#ifndef OPENCV_OMNI_IO_CAMERA_FORMAT_HPP
#define OPENCV_OMNI_IO_CAMERA_FORMAT_HPP

#include "opencv2/omni/camera.hpp"

#include <opencv2/core.hpp>

#include <istream>
#include <string>
#include <vector>

namespace cv {
namespace omni {
namespace io {

/** A lens as a file holds it: cvomni's model name and params (pixel centres at +0.5, origin at the top-left
corner of the top-left pixel), the image size (0 = unknown) and, where the format has one (cvomni's own), the
view field. */
struct LensRecord {
    std::string model;
    std::vector<double> params;
    int width = 0, height = 0;
    bool hasViewField = false;  //!< center, radius, fovDeg, scale, affine are the file's
    Point2d center;
    double radius = 0, fovDeg = 0, scale = 1000.0;
    Matx22d affine = Matx22d::eye();
    std::string name;           //!< camera name, where the format has one (written by woodscape, cvomni rigs)
};

/** A camera of a rig as a file holds it: its lens and its pose in the rig, X_cam = R_cr X_rig + t_cr (the rig frame is
the file's own: Basalt's IMU, Kalibr's cam0, cvomni's rig). cvomni's own files also carry the calibration's
uncertainties and fit (hasStatistics). */
struct RigRecord {
    LensRecord lens;
    Matx33d R_cr = Matx33d::eye();
    Vec3d t_cr = Vec3d(0, 0, 0);
    bool extrinsicKnown = true;
    bool hasStatistics = false;  //!< the fields below are the file's (cvomni); otherwise unknown
    double fovStdDev = 0, rayAngleStdDev = 0, rotationStdDev = 0, translationDirectionStdDev = 0;  //!< +inf: unknown
    int numInliers = 0;
    double finalRms = 0;
};

/** One file format. */
struct CameraFormat {
    std::string name;                    //!< "basalt", "kalibr", ...
    std::vector<std::string> models;     //!< cvomni models it holds, the default first (empty: every model)
    bool (*detect)(const std::string& text);  //!< true when text looks like this format
    /** All cameras of a file; throws cv::Exception naming path and the key on a bad file. */
    std::vector<LensRecord> (*read)(const std::string& text, const std::string& path);
    /** The file's text for one camera (record.model is one of models). */
    std::string (*write)(const LensRecord& record);
    /** The largest ray angle to the optical axis (degrees) that the format's tool maps for this lens; 180 when
    nothing but the lens bounds it. */
    double (*heldAngleDeg)(const LensRecord& record);
    /** A rig's cameras with their poses (nullptr: the format holds one camera and no pose); throws cv::Exception
    naming path and the key on a bad file, a missing pose or a transform that is not a rigid motion. */
    std::vector<RigRecord> (*readRig)(const std::string& text, const std::string& path) = nullptr;
    /** The file's text for a rig (every lens.model one of models; every pose known and a rigid motion). */
    std::string (*writeRig)(const std::vector<RigRecord>& rig) = nullptr;
};

/** Every format, in the order detection tries them. */
const std::vector<CameraFormat>& cameraFormats();
/** The format of that name; throws cv::Exception listing the names otherwise. */
const CameraFormat& cameraFormat(const std::string& name);
/** The format whose detect() accepts text; throws cv::Exception naming path when none does. */
const CameraFormat& detectCameraFormat(const std::string& text, const std::string& path);

// The formats (one file each).
CameraFormat cvomniFormat();
CameraFormat basaltFormat();
CameraFormat kalibrFormat();
CameraFormat ocamcalibFormat();
CameraFormat opencvOmnidirFormat();
CameraFormat opencvFisheyeFormat();
CameraFormat colmapFormat();
CameraFormat woodscapeFormat();

// Helpers shared by the formats (format_common.cpp).

/** Throws cv::Exception (StsParseError): "'<path>': key '<key>': <what>" (the key part when key is not empty). */
[[noreturn]] void fileError(const std::string& path, const std::string& key, const std::string& what);
/** Throws unless params has n values, all finite ("<model> params"). */
void checkParams(const LensRecord& record, size_t n, const std::string& path);
/** Shortest text that reads back as the same double ("%.17g"). */
std::string numberText(double x);
/** The ray angle (degrees) where the Kannala-Brandt radius d(theta) = theta (1 + k1 theta^2 + ... + k4 theta^8)
first reaches dMax or stops increasing, searched up to thetaMaxDeg; thetaMaxDeg when it does neither. */
double kbHeldAngleDeg(const double k[4], double dMax, double thetaMaxDeg);
/** Throws unless R is a rotation (orthonormal to 1e-6, determinant +1) of finite numbers ("'<path>': key '<key>':
... is not a rotation"). */
void checkRotation(const Matx33d& R, const std::string& key, const std::string& path);
/** The unit quaternion (x, y, z, w) of a rotation, w >= 0 (Eigen's and Sophus' order of the coefficients). */
Vec4d quaternionOf(const Matx33d& R);
/** The rotation of a unit quaternion (x, y, z, w). */
Matx33d rotationOf(const Vec4d& q);
/** The numbers that remain in `in`, one a token separated by white space; throws (fileError, key) at a token that is
not a number or not finite. */
std::vector<double> readNumbers(std::istream& in, const std::string& key, const std::string& path);
/** True when the first character that is not white space is c. */
bool startsWith(const std::string& text, char c);

/** The offset from cvomni's pixel convention (+0.5) to OpenCV's (pixel centres at integers): -0.5. */
constexpr double kOpenCVPixelOffset = -0.5;

} // namespace io
} // namespace omni
} // namespace cv

#endif
