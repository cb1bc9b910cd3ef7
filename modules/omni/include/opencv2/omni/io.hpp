// cvomni: reading cameras from calibration files.
#ifndef OPENCV_OMNI_IO_HPP
#define OPENCV_OMNI_IO_HPP

#include <string>

#include "opencv2/omni/camera.hpp"

namespace cv {
namespace omni {

//! @addtogroup omni
//! @{

/** @brief Reads a camera from a calibration file.
@param path the file.
@param format "cvomni" (omni_calibrate's calib.json and omni_render's ground_truth.json: the "camera" object, or
"rig"[index]["camera"] of a rig); empty: detected from the content.
@param index the camera of a file that holds several (a rig), from 0.
@return the camera: its model, parameters, view field and image size.
The "camera" object: {"model", "params", "center": [cx, cy], "radius", "fov_deg", "width", "height", "affine"
(2x2, optional), and for division "a", "b", "scale"}; a file without "model" is a division camera (a, b, scale).
Throws cv::Exception naming the file and the key on a missing or unreadable file, malformed JSON, a missing key, a
value of the wrong type, NaN, an unknown model, or a camera that is not valid. */
CV_EXPORTS OmniCamera readCamera(const std::string& path, const std::string& format = std::string(), int index = 0);

//! @}

} // namespace omni
} // namespace cv

#endif
