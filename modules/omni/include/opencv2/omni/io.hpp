// cvomni: self-calibration of omnidirectional cameras (Micusik and Pajdla, CVPR 2003).
#ifndef OPENCV_OMNI_IO_HPP
#define OPENCV_OMNI_IO_HPP

#include "opencv2/omni/camera.hpp"
#include "opencv2/omni/rig.hpp"

#include <string>
#include <vector>

namespace cv {
namespace omni {

//! @addtogroup omni
//! @{

/** @brief The camera file formats of readCamera / writeCamera, and the lens models each holds.

| format           | file                                   | models (the default first)       |
|------------------|----------------------------------------|----------------------------------|
| "cvomni"         | calib.json / ground_truth.json          | every model                      |
| "basalt"         | Basalt calibration JSON                 | kb (kb4), eucm, ds               |
| "kalibr"         | Kalibr camchain YAML                    | mei (omni-radtan), eucm, ds, kb (pinhole-equi) |
| "ocamcalib"      | OCamCalib calib_results.txt             | ocam                             |
| "opencv-omnidir" | FileStorage YAML of cv::omnidir         | mei                              |
| "opencv-fisheye" | FileStorage YAML of cv::fisheye         | kb                               |
| "colmap"         | COLMAP cameras.txt                      | kb (OPENCV_FISHEYE)              |
| "woodscape"      | WoodScape calibration JSON              | radial_poly                      |

Each file is written as its tool writes it (its keys, their order, its comments and units) and in its tool's
pixel convention: OpenCV, Kalibr, Basalt and OCamCalib (its "starting from 0 (C convention)" files) put pixel
centres at integer coordinates, cvomni, COLMAP and WoodScape's principal point (width / 2 + offset) at +0.5.
OCamCalib's centre is (row, column) and its cam2world polynomial points backwards (pol_0 < 0), as in its MATLAB
toolbox and C code; its older 1-based MATLAB files (without "starting from 0" in the centre's comment) are read too.
*/
CV_EXPORTS std::vector<std::string> cameraFileFormats();

/** @brief The lens models a format holds, its default first ("cvomni": every model). Throws cv::Exception on an
unknown format. */
CV_EXPORTS std::vector<std::string> cameraFileFormatModels(const std::string& format);

/** @brief Reads a camera from a calibration file of another tool or of cvomni.
@param path the file.
@param format one of cameraFileFormats(), or empty to detect it from the content (JSON: "camera"/"rig" cvomni,
"value0" Basalt, "intrinsic" WoodScape; YAML: "cam0:" Kalibr, "xi" OpenCV omnidir, "camera_matrix" without "xi"
OpenCV fisheye; text: OCamCalib's polynomial comment, COLMAP's camera lines).
@param index the camera of a multi-camera file (Kalibr cam<index>, Basalt intrinsics[index], COLMAP's index-th
camera line, a cvomni rig's index-th camera).
@return the camera in cvomni's pixel convention (pixel centres at +0.5). A file without a view field gets the one
of OmniCamera::fromModel: the largest circle around the principal point inside the image.
Throws cv::Exception whose message names the file and the key on a missing or unreadable file, a missing key, a
model the format or cvomni does not have, a non-finite number, a truncated file, an unknown format or an index
past the cameras of the file. */
CV_EXPORTS OmniCamera readCamera(const std::string& path, const std::string& format = std::string(), int index = 0);

/** @brief What writeCamera wrote. */
struct CV_EXPORTS CameraExport {
    std::string format;             //!< the file format
    std::string model;              //!< the lens model written
    double maxAngularErrorDeg = 0;  //!< largest angle between the rays of the camera and of the file, 0 when exact
    /** The largest angle to the optical axis (degrees) up to which the file's tool maps rays: fov / 2 when it
    holds the whole view field, less for pinhole-based targets (Kalibr's pinhole-equi, cv::fisheye, COLMAP's
    fisheye models stop before 90 degrees: they unproject to the plane z = 1). */
    double heldAngleDeg = 0;
};

/** @brief Writes a camera into a calibration file of another tool (or cvomni's own), atomically (a temporary file
in the same folder, then renamed: the file is written completely or not at all).
@param camera the camera.
@param path the file.
@param format one of cameraFileFormats().
@param model the format's model to write (empty: the camera's own model when the format holds it, otherwise the
format's default, see cameraFileFormats()).
@param report optional: the model written, the error and the angle held.
@return the largest angular error of the conversion in degrees (convertCamera fits the target model over the view
field when the camera's model is not the one written; 0 when it is). A target that cannot hold the whole view
field is written with the fit over the whole field and report->heldAngleDeg says up to where its tool maps rays.
Throws cv::Exception on an unknown format, a model the format does not hold, or a file that cannot be written. */
CV_EXPORTS double writeCamera(const OmniCamera& camera, const std::string& path, const std::string& format,
                              const std::string& model = std::string(), CameraExport* report = nullptr);

/** @brief The formats that hold a rig, several cameras with their poses in it: "cvomni", "basalt", "kalibr".

| format   | file                 | the poses                                                                          |
|----------|----------------------|------------------------------------------------------------------------------------|
| "cvomni" | calib.json / ground_truth.json {"rig": [...]} | R_cr, t_cr as they are: X_cam = R_cr X_rig + t_cr             |
| "basalt" | calibration JSON     | T_imu_cam[i] = (R_cr^T, -R_cr^T t_cr): camera to IMU, the rig frame as the IMU      |
| "kalibr" | camchain YAML        | cam<n>.T_cn_cnm1 = [R_n R_n-1^T, t_n - R_n R_n-1^T t_n-1]: camera n-1 to camera n   |

Kalibr's chain starts at cam0: a rig whose camera 0 is not its rig frame is read back in camera 0's frame (as
calibrateRig gives it, camera 0 is the rig frame). The other formats hold one camera each: write the cameras of a rig
one by one with writeCamera. */
CV_EXPORTS std::vector<std::string> rigFileFormats();

/** @brief Reads a rig from a multi-camera file of another tool or of cvomni.
@param path the file.
@param format one of rigFileFormats(), or empty to detect it from the content (as readCamera).
@return every camera of the file, in its order: name (cvomni's names; "cam<i>" otherwise), camera (as readCamera
reads it), R_cr and t_cr (X_cam = R_cr X_rig + t_cr, in the file's rig frame: Basalt's IMU, Kalibr's cam0, cvomni's
rig) and extrinsicKnown. The uncertainties, numInliers and finalRms are the file's where it has them (a rig's
calib.json); otherwise the standard deviations are +inf (unknown) and numInliers, finalRms 0. A file of one camera
(a calib.json of --images, a camchain with cam0 only) is a rig of one camera at the identity.
Throws cv::Exception whose message names the file and the key on every error of readCamera, a missing pose (Basalt's
T_imu_cam with another count than its intrinsics, Kalibr's T_cn_cnm1 missing from cam1 on, cvomni's R_cr or t_cr), a
gap in Kalibr's camera numbers, a transform that is not a rigid motion (a rotation not orthonormal to 1e-6 or with
determinant -1, Basalt's quaternion not of unit norm, Kalibr's last row not [0, 0, 0, 1]), a non-finite number, or a
format that holds no rig. */
CV_EXPORTS std::vector<RigCameraCalibration> readRig(const std::string& path,
                                                     const std::string& format = std::string());

/** @brief Writes a rig into a multi-camera file of another tool (or cvomni's own), atomically, every camera's lens
converted as writeCamera converts it.
@param rig the cameras, in their order (e.g. RigCalibration::cameras): each camera, name, R_cr and t_cr (a rotation
and a finite vector), extrinsicKnown (false is written only into cvomni's file; the others need every pose). cvomni's
file also gets the uncertainties, numInliers and finalRms of the cameras with numInliers > 0 (a calibration's), as a
rig's calib.json has them.
@param path the file.
@param format one of rigFileFormats().
@param model the format's model to write for every camera (empty: each camera's own model when the format holds it,
otherwise the format's default).
@return per camera what writeCamera reports: the model written, the largest angular error of the conversion
(degrees, measured on the file read back) and the angle up to which the format's tool maps rays.
Throws cv::Exception on a format that holds no rig (the message says to use writeCamera), an empty rig, a camera whose
pose is unknown or not a rigid motion, a model the format does not hold, or a file that cannot be written; the
message names the camera. */
CV_EXPORTS std::vector<CameraExport> writeRig(const std::vector<RigCameraCalibration>& rig, const std::string& path,
                                              const std::string& format, const std::string& model = std::string());

//! @}

} // namespace omni
} // namespace cv

#endif
