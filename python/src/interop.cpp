// Python bindings of the camera files of other tools (opencv2/omni/io.hpp): readCamera, writeCamera, exportCamera,
// and the rigs' files: readRig, writeRig.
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

py::dict exportDict(const cv::omni::CameraExport& r)
{
    py::dict d;
    d["format"] = r.format;
    d["model"] = r.model;
    d["maxAngularErrorDeg"] = r.maxAngularErrorDeg;
    d["heldAngleDeg"] = r.heldAngleDeg;
    return d;
}

/** The cameras of a rig: a RigCalibration (its cameras) or a sequence of RigCameraCalibration. */
std::vector<cv::omni::RigCameraCalibration> rigCameras(const py::object& rig)
{
    if (py::isinstance<cv::omni::RigCalibration>(rig))
        return rig.cast<const cv::omni::RigCalibration&>().cameras;
    if (!py::isinstance<py::sequence>(rig) || py::isinstance<py::str>(rig))
        throw py::type_error("rig must be a RigCalibration or a list of RigCameraCalibration");
    std::vector<cv::omni::RigCameraCalibration> cams;
    const py::sequence s = rig.cast<py::sequence>();
    for (size_t i = 0; i < s.size(); ++i) {
        if (!py::isinstance<cv::omni::RigCameraCalibration>(s[i]))
            throw py::type_error("rig[" + std::to_string(i) + "] must be a RigCameraCalibration (got " +
                                 py::str(py::type::of(s[i])).cast<std::string>() + ")");
        cams.push_back(s[i].cast<cv::omni::RigCameraCalibration>());
    }
    return cams;
}

// One camera's files: the formats, readCamera, writeCamera and exportCamera.
void registerCameraFiles(py::module_& m)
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
            return exportDict(r);
        },
        py::arg("camera"), py::arg("path"), py::arg("format"), py::arg("model") = py::none(),
        "As writeCamera, returning {'format', 'model', 'maxAngularErrorDeg', 'heldAngleDeg'}: heldAngleDeg is the "
        "largest angle to the optical axis up to which the file's tool maps rays (fov / 2 when it holds the whole "
        "view field; below 90 for Kalibr's pinhole-equi, cv::fisheye and COLMAP).");
}

// The rigs' files: the formats, readRig and writeRig.
void registerRigFiles(py::module_& m)
{
    m.def("rigFileFormats", &cv::omni::rigFileFormats,
          "The file formats that hold a rig (several cameras with their poses): cvomni, basalt, kalibr.");
    m.def(
        "readRig",
        [](const std::filesystem::path& path, const std::optional<std::string>& format) {
            requireFile(path);
            const std::string f = format.value_or(std::string());
            py::gil_scoped_release release;
            return cv::omni::readRig(path.string(), f);
        },
        py::arg("path"), py::arg("format") = py::none(),
        "Reads a rig from a multi-camera file (format: one of rigFileFormats(), or None to detect it) -> list of "
        "RigCameraCalibration: name, camera, R_cr, t_cr (X_cam = R_cr X_rig + t_cr, in the file's rig frame: "
        "Basalt's IMU, Kalibr's cam0, cvomni's rig) and extrinsicKnown; the uncertainties where the file has them "
        "(a rig's calib.json), inf otherwise. Basalt's T_imu_cam maps camera points to the IMU; Kalibr's T_cn_cnm1 "
        "maps camera n-1's points to camera n. FileNotFoundError for a missing file, ValueError naming the file "
        "and the key for a bad one (a missing pose or camera, a rotation that is not one, NaN, a format that holds "
        "one camera).");
    m.def(
        "writeRig",
        [](const py::object& rig, const std::filesystem::path& path, const std::string& format,
           const std::optional<std::string>& model) {
            const std::vector<cv::omni::RigCameraCalibration> cams = rigCameras(rig);
            const std::string mdl = model.value_or(std::string());
            std::vector<cv::omni::CameraExport> r;
            {
                py::gil_scoped_release release;
                r = cv::omni::writeRig(cams, path.string(), format, mdl);
            }
            py::list l;
            for (const cv::omni::CameraExport& e : r)
                l.append(exportDict(e));
            return l;
        },
        py::arg("rig"), py::arg("path"), py::arg("format"), py::arg("model") = py::none(),
        "Writes a rig (a RigCalibration or a list of RigCameraCalibration) into a multi-camera file (format: one of "
        "rigFileFormats()), atomically, every lens converted as writeCamera converts it (model: for every camera, "
        "or None for each camera's own when the format holds it). Basalt gets T_imu_cam with the rig frame as the "
        "IMU, Kalibr T_cn_cnm1 from camera n-1 to camera n. Returns per camera {'format', 'model', "
        "'maxAngularErrorDeg', 'heldAngleDeg'} as exportCamera. ValueError naming the camera for a pose that is "
        "unknown (extrinsicKnown False: cvomni's file only) or not a rigid motion, a model the format does not "
        "hold, a format that holds one camera (use writeCamera).");
}

} // namespace

void register_interop(py::module_& m)
{
    registerCameraFiles(m);
    registerRigFiles(m);
}

} // namespace cvomni_py
