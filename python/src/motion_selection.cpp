// Python bindings of the motion model selection: selectOmniMotion (GRIC between E, a homography of the rays and a
// rotation) and its result.
#include "convert.hpp"

#include "opencv2/omni/motion_selection.hpp"

namespace cvomni_py {

using cv::omni::OmniCamera;
using cv::omni::OmniMotionSelection;

void register_motion_selection(py::module_& m)
{
    m.attr("OMNI_MOTION_GENERAL") = static_cast<int>(cv::omni::OMNI_MOTION_GENERAL);
    m.attr("OMNI_MOTION_ROTATION") = static_cast<int>(cv::omni::OMNI_MOTION_ROTATION);
    m.attr("OMNI_MOTION_PLANAR") = static_cast<int>(cv::omni::OMNI_MOTION_PLANAR);

    auto matx = [](const cv::Matx33d& v) { return toNumpy(cv::Mat(v)); };
    py::class_<OmniMotionSelection>(m, "OmniMotionSelection", R"doc(
The result of selectOmniMotion: motion (OMNI_MOTION_GENERAL, OMNI_MOTION_ROTATION or OMNI_MOTION_PLANAR, the
model of least GRIC), the three scores, the noise level they use, the counts within the threshold, the
fitted homography of the rays H (q ~ H p) and rotation R (q = R p), and the cameras with the lens each of the two
was refined with (cameraH, cameraR).)doc")
        .def_property_readonly("motion", [](const OmniMotionSelection& s) { return int(s.motion); })
        .def_readonly("gricE", &OmniMotionSelection::gricE)
        .def_readonly("gricH", &OmniMotionSelection::gricH)
        .def_readonly("gricR", &OmniMotionSelection::gricR)
        .def_readonly("sigma", &OmniMotionSelection::sigma)
        .def_readonly("numPoints", &OmniMotionSelection::numPoints)
        .def_readonly("inliersE", &OmniMotionSelection::inliersE)
        .def_readonly("inliersH", &OmniMotionSelection::inliersH)
        .def_readonly("inliersR", &OmniMotionSelection::inliersR)
        .def_property_readonly("H", [matx](const OmniMotionSelection& s) { return matx(s.H); })
        .def_property_readonly("R", [matx](const OmniMotionSelection& s) { return matx(s.R); })
        .def_readonly("cameraH", &OmniMotionSelection::cameraH,
                      "camera with the lens the homography was refined with (a plane leaves E's lens ambiguous)")
        .def_readonly("cameraR", &OmniMotionSelection::cameraR,
                      "camera with the lens the rotation was refined with (without parallax it observes the lens "
                      "better than E)")
        .def("__repr__", [](const OmniMotionSelection& s) {
            static const char* names[] = {"general", "rotation", "planar"};
            return py::str("OmniMotionSelection(motion={} ({}), gricE={:.1f}, gricH={:.1f}, gricR={:.1f}, "
                           "sigma={:.3f}, numPoints={})")
                .format(int(s.motion), names[s.motion], s.gricE, s.gricH, s.gricR, s.sigma, s.numPoints);
        });

    m.def(
        "selectOmniMotion",
        [](const ArrayLike& E, const ArrayLike& points1, const ArrayLike& points2, const OmniCamera& camera,
           double threshold, const py::typing::Optional<ArrayLike>& mask) {
            const cv::Mat e = matrixFromNumpy(E, "E", 3, 3);
            const cv::Mat p1 = points2dFromNumpy(points1, "points1");
            const cv::Mat p2 = points2dFromNumpy(points2, "points2");
            cv::Mat maskIn = pointMaskFromNumpy(mask, p1.rows, "mask");
            py::gil_scoped_release release;
            return cv::omni::selectOmniMotion(e, p1, p2, camera, threshold, maskIn);
        },
        py::arg("E"), py::arg("points1"), py::arg("points2"), py::arg("camera"), py::arg("threshold") = 1.0,
        py::arg("mask") = py::none(), R"doc(
Chooses between general motion, a planar scene and a pure rotation for a calibrated pair by Torr's GRIC
(Phil. Trans. R. Soc. A 356, 1998): sum min(e^2 / sigma^2, 2 (4 - d)) + n d ln 4 + k ln(4 n), with d = 3, k = 5
for the essential matrix, d = 2, k = 8 for a homography of the rays, d = 2, k = 3 for a rotation; e is each
model's first-order distance in pixels through the lens. OMNI_MOTION_ROTATION means no parallax above the noise:
the translation of E (and the choice between its decompositions) is not determined. OMNI_MOTION_PLANAR means the
points lie on one plane: E, and the lens estimated with it, may be wrong.

Parameters
----------
E : array_like, shape (3, 3)
    Essential matrix of the pair (e.g. from findOmniEssential).
points1, points2 : array_like, shape (N, 2) or (N, 1, 2), float32 or float64
    Pixel coordinates as in findOmniEssential, N >= 8.
camera : OmniCamera
    The calibrated camera (e.g. the one findOmniEssential returns).
threshold : float
    Inlier threshold in pixels (> 0), as given to findOmniEssential.
mask : array_like, shape (N,) or (N, 1), optional
    The correspondences to score (non-zero), e.g. findOmniEssential's mask; all when None.

Returns
-------
OmniMotionSelection
)doc");
}

} // namespace cvomni_py
