// Python bindings of the minimal solvers: solveOmniMinimal (the 9- and 15-point QEP solvers on one sample).
#include "convert.hpp"

#include "opencv2/omni/minimal_solvers.hpp"

namespace cvomni_py {

using cv::omni::OmniCamera;

void register_minimal_solvers(py::module_& m)
{
    m.def(
        "solveOmniMinimal",
        [](const ArrayLike& points1, const ArrayLike& points2, const OmniCamera& camera0) {
            const cv::Mat p1 = points2dFromNumpy(points1, "points1");
            const cv::Mat p2 = points2dFromNumpy(points2, "points2");
            std::vector<cv::omni::OmniMinimalSolution> sols;
            {
                py::gil_scoped_release release;
                sols = cv::omni::solveOmniMinimal(p1, p2, camera0);
            }
            py::list out;
            for (const auto& s : sols)
                out.append(py::make_tuple(s.camera, toNumpy(cv::Mat(s.E))));
            return out;
        },
        py::arg("points1"), py::arg("points2"), py::arg("camera0"), R"doc(
All real solutions of a minimal sample: the lens and the essential matrix of 9 or 15 correspondences (Micusik
and Pajdla, CVPR 2003), for a robust loop of one's own; findOmniEssential draws these hypotheses.

9 correspondences: the one-parameter solver with the field-of-view prior (section 2.1 ad ii),
a = (1 + b R^2) theta_m / R, the QEP (D1 + b D2 + b^2 D3) f = 0 linearised at b = camera0.b (the roots of a
polynomial of degree 6 in b). 15 correspondences: the two-parameter solver (eq. 8), (D1 + a D2 + a^2 D3) h = 0
linearised at (camera0.a, camera0.b) (degree 7 in a). Every real solution whose lens is valid over the view field
is returned, with the 8-point E of the sample's rays under its lens.

Parameters
----------
points1, points2 : array_like, shape (N, 2) or (N, 1, 2), float32 or float64
    Exactly 9 or 15 correspondences in pixels.
camera0 : OmniCamera
    Centre, radius, field of view (the prior theta(radius) = fov / 2) and the expansion point (a, b), e.g.
    OmniCamera.fromViewField(center, radius, fov).

Returns
-------
list of (OmniCamera, ndarray (3, 3))
    Per solution, camera0 with its a, b (and fov, the view angle at radius) and E (q' E p = 0, unit norm).
    Empty for a degenerate sample.

Raises
------
ValueError
    A count other than 9 or 15, mismatched lengths, NaN, an invalid camera.
)doc");
}

} // namespace cvomni_py
