// The extension module cvomni._cvomni. Bindings are split by domain, one python/src/<domain>.cpp each defining
// register_<domain>(m) (PoseLib style); this file only calls them, in dependency order (a type must be
// registered before the functions whose signatures use it, so OmniCamera comes first).
//
// To add a domain: write python/src/<domain>.cpp with `void register_<domain>(py::module_& m)` in namespace
// cvomni_py (convert.hpp has the numpy <-> cv::Mat conversions and the argument checks), then add its
// declaration and its call below. python/CMakeLists.txt compiles every python/src/*.cpp.
#include "convert.hpp"

namespace cvomni_py {
void register_camera(py::module_& m);
void register_options(py::module_& m);
void register_polyeig(py::module_& m);
void register_essential(py::module_& m);
void register_motion_selection(py::module_& m);
void register_minimal_solvers(py::module_& m);
void register_images(py::module_& m);
void register_sequence(py::module_& m);
void register_interop(py::module_& m);
void register_keyframes(py::module_& m);
void register_panorama(py::module_& m);
void register_calibrate(py::module_& m);
void register_rig(py::module_& m);
} // namespace cvomni_py

PYBIND11_MODULE(_cvomni, m)
{
    m.doc() = "cvomni: self-calibration of omnidirectional cameras from point correspondences "
              "(Micusik and Pajdla, CVPR 2003). The C++ core of the package; import cvomni instead.";
    cvomni_py::registerExceptionTranslation();
    cvomni_py::register_camera(m);
    cvomni_py::register_polyeig(m);
    cvomni_py::register_options(m);
    cvomni_py::register_essential(m);
    cvomni_py::register_motion_selection(m);
    cvomni_py::register_minimal_solvers(m);
    cvomni_py::register_images(m);
    cvomni_py::register_sequence(m);
    cvomni_py::register_keyframes(m);
    cvomni_py::register_panorama(m);
    cvomni_py::register_rig(m);
    cvomni_py::register_interop(m); // after rig: readRig / writeRig take and give RigCameraCalibration
    cvomni_py::register_calibrate(m); // after rig: CalibrateRigImagesResult holds a RigCalibration
}
