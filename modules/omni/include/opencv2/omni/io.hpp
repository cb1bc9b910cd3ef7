// cvomni: self-calibration of omnidirectional cameras (Micusik and Pajdla, CVPR 2003).
#ifndef OPENCV_OMNI_IO_HPP
#define OPENCV_OMNI_IO_HPP

#include "opencv2/omni/camera.hpp"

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

//! @}

} // namespace omni
} // namespace cv

#endif
