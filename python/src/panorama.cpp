// Bindings of the rig's 360-degree panorama (stitchPanorama).
#include "convert.hpp"

#include "opencv2/omni/panorama.hpp"

namespace cvomni_py {

using cv::omni::OmniCamera;

void register_panorama(py::module_& m)
{
    m.def(
        "stitchPanorama",
        [](const py::sequence& images, const std::vector<OmniCamera>& cameras, const py::sequence& R_cr,
           const ArrayLike& size, const py::object& masks, const py::object& R, int interpolation, double blendWidth,
           bool return_coverage) {
            std::vector<cv::Mat> imgs, ms;
            for (size_t k = 0; k < images.size(); ++k) {
                const std::string name = "images[" + std::to_string(k) + "]";
                imgs.push_back(unsignedOrFloatImageFromNumpy(images[k], name.c_str(), "stitchPanorama"));
            }
            std::vector<cv::Matx33d> rotations;
            for (size_t k = 0; k < R_cr.size(); ++k) {
                const std::string name = "R_cr[" + std::to_string(k) + "]";
                rotations.emplace_back(matrixFromNumpy(R_cr[k], name.c_str(), 3, 3).ptr<double>());
            }
            if (!masks.is_none()) {
                const py::sequence seq = masks.cast<py::sequence>();
                for (size_t k = 0; k < seq.size(); ++k) {
                    if (seq[k].is_none()) {
                        ms.emplace_back();
                        continue;
                    }
                    const std::string name = "masks[" + std::to_string(k) + "]";
                    const cv::Mat mk = imageFromNumpy(seq[k], name.c_str());
                    if (mk.channels() != 1)
                        throw py::value_error(name + " must be a single-channel (H, W) array");
                    cv::Mat u8;
                    cv::compare(mk, 0, u8, cv::CMP_NE);
                    ms.push_back(u8);
                }
            }
            cv::omni::PanoramaParams params;
            if (!R.is_none())
                params.R = cv::Matx33d(matrixFromNumpy(R, "R", 3, 3).ptr<double>());
            params.interpolation = interpolation;
            params.blendWidth = blendWidth;
            const cv::Size s = sizeFrom(size, "size");
            cv::Mat pano, coverage;
            {
                py::gil_scoped_release release;
                cv::omni::stitchPanorama(imgs, cameras, rotations, s, pano, ms, coverage, params);
            }
            if (return_coverage)
                return py::object(py::make_tuple(toNumpy(pano), toNumpy(coverage)));
            return py::object(toNumpy(pano));
        },
        py::arg("images"), py::arg("cameras"), py::arg("R_cr"), py::arg("size"), py::arg("masks") = py::none(),
        py::arg("R") = py::none(), py::arg("interpolation") = static_cast<int>(cv::INTER_LINEAR),
        py::arg("blendWidth") = 16.0, py::arg("return_coverage") = false,
        R"doc(
The 360-degree equirectangular panorama of a rig's images taken at one instant, blended across the seams.

images: one image per camera, all of one dtype (uint8, uint16 or float32) and channel count (1, 3 or 4).
cameras: the OmniCamera of each. R_cr: the 3x3 rotation of each camera from the rig frame (X_cam = R_cr X_rig +
t_cr; the translations are left out: the panorama is the view from the rig's centre). size: (2h, h).
masks: None, or one (H, W) array (or None) per camera, non-zero = usable pixels. R: rotation rig -> panorama
(identity: camera 0's axis at the centre, its -y up). blendWidth: pixels of the fisheye images over which cameras
are blended at a seam (0: hard seams). Each direction is taken from the camera that sees it furthest from the edge
of its usable pixels, the others blended within blendWidth of the seams.
Returns the panorama (the images' dtype), or (panorama, coverage) with return_coverage=True: coverage (h, 2h) uint8
counts the cameras blended into each pixel (2 or more at the seams).
Raises ValueError naming the argument on bad input (counts that differ, a size that is not (2h, h), an R_cr that
is not a rotation, a mask of the wrong size, ...), TypeError on an unsupported dtype.
)doc");
}

} // namespace cvomni_py
