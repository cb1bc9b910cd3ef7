// Python bindings of the camera files of other tools (opencv2/omni/io.hpp): readCamera, writeCamera, exportCamera.
#include "convert.hpp"

#include "opencv2/omni/io.hpp"

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>
#include <optional>

namespace cvomni_py {

namespace {

void requireFile(const std::filesystem::path& path)
{
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
        PyErr_SetString(PyExc_FileNotFoundError, ("'" + path.string() + "': no such file").c_str());
        throw py::error_already_set();
    }
}

} // namespace

void register_interop(py::module_& m)
{
    m.def("cameraFileFormats", &cv::omni::cameraFileFormats,
          "The camera file formats of readCamera / writeCamera: cvomni, basalt, kalibr, ocamcalib, opencv-omnidir, "
          "opencv-fisheye, colmap, woodscape.");
    m.def("cameraFileFormatModels", &cv::omni::cameraFileFormatModels, py::arg("format"),
          "The lens models a format holds, its default first. ValueError on an unknown format.");
    m.def(
        "readCamera",
        [](const std::filesystem::path& path, const std::optional<std::string>& format, int index) {
            requireFile(path);
            const std::string f = format.value_or(std::string());
            py::gil_scoped_release release;
            return cv::omni::readCamera(path.string(), f, index);
        },
        py::arg("path"), py::arg("format") = py::none(), py::arg("index") = 0,
        "Reads a camera from a calibration file (format: one of cameraFileFormats(), or None to detect it from the "
        "content; index: the camera of a multi-camera file). The camera is in cvomni's pixel convention (pixel "
        "centres at +0.5); each format's own convention is converted. FileNotFoundError for a missing file, "
        "ValueError naming the file and the key for a bad one (missing key, unknown model, NaN, truncated, unknown "
        "format, index past the cameras).");
    m.def(
        "writeCamera",
        [](const cv::omni::OmniCamera& camera, const std::filesystem::path& path, const std::string& format,
           const std::optional<std::string>& model) {
            const std::string mdl = model.value_or(std::string());
            py::gil_scoped_release release;
            return cv::omni::writeCamera(camera, path.string(), format, mdl);
        },
        py::arg("camera"), py::arg("path"), py::arg("format"), py::arg("model") = py::none(),
        "Writes the camera as format's file (atomically: complete or not at all), converting its lens to the "
        "format's model (model, or the camera's own when the format holds it, else the format's default) by a "
        "least-squares fit of rays over the view field. Returns the largest angle in degrees between the camera's "
        "rays and the file's over the view field up to the angle the format's tool maps (0 when exact); "
        "exportCamera also says that angle.");
    m.def(
        "exportCamera",
        [](const cv::omni::OmniCamera& camera, const std::filesystem::path& path, const std::string& format,
           const std::optional<std::string>& model) {
            const std::string mdl = model.value_or(std::string());
            cv::omni::CameraExport r;
            {
                py::gil_scoped_release release;
                cv::omni::writeCamera(camera, path.string(), format, mdl, &r);
            }
            py::dict d;
            d["format"] = r.format;
            d["model"] = r.model;
            d["maxAngularErrorDeg"] = r.maxAngularErrorDeg;
            d["heldAngleDeg"] = r.heldAngleDeg;
            return d;
        },
        py::arg("camera"), py::arg("path"), py::arg("format"), py::arg("model") = py::none(),
        "As writeCamera, returning {'format', 'model', 'maxAngularErrorDeg', 'heldAngleDeg'}: heldAngleDeg is the "
        "largest angle to the optical axis up to which the file's tool maps rays (fov / 2 when it holds the whole "
        "view field; below 90 for Kalibr's pinhole-equi, cv::fisheye and COLMAP).");
}

} // namespace cvomni_py
