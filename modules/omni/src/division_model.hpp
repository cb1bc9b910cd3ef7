// The division lens (Micusik and Pajdla, CVPR 2003, eqs. 3-4) as the estimators use it: short names for the
// definition in lens/division.hpp, and the camera of an estimated lens.
#ifndef OMNI_SRC_DIVISION_MODEL_HPP
#define OMNI_SRC_DIVISION_MODEL_HPP

#include <opencv2/core.hpp>

#include "opencv2/omni/camera.hpp"
#include "lens/division.hpp"

#include <algorithm>
#include <cmath>

namespace cv {
namespace omni {
namespace detail {

/** theta = a r / (1 + b r^2), r in model units: lens::DivisionLens::theta. */
inline double divisionTheta(double r, double a, double b) { return lens::DivisionLens::theta(r, a, b); }

/** The smallest view angle (radians) a lens may have at the radius of its view field: lens::DivisionLens. */
constexpr double kMinViewTheta = lens::DivisionLens::kMinViewTheta;

/** (a, b) is a lens over the whole view field of radius R (model units): lens::DivisionLens::validOverField. */
inline bool validLens(double a, double b, double R) { return lens::DivisionLens::validOverField(a, b, R); }

/** camera with the lens (a, b): its fov becomes the lens's view angle at the radius, 2 theta(radius / scale) (at most
359.999 degrees: OmniCamera takes fov in (0, 360), and a lens reaching theta = pi at the rim is valid). The result of
every estimator that fits a lens. */
inline OmniCamera cameraWithLens(const OmniCamera& camera, double a, double b)
{
    OmniCamera out = camera;
    out.model = "division";
    out.params.clear();
    out.a = a;
    out.b = b;
    out.fov = std::min(359.999, 2.0 * divisionTheta(camera.radius / camera.scale, a, b) * 180.0 / CV_PI);
    return out;
}

/** Throws cv::Exception when camera's lens is not the paper's (division or equidistant): for the estimators that are
written in the division model's parameters a, b. */
inline void requirePaperLens(const OmniCamera& camera, const char* what)
{
    if (camera.model != "division" && camera.model != "equidistant")
        CV_Error(Error::StsBadArg,
                 format("%s works on the division lens (a, b) of Micusik and Pajdla; the camera's model is '%s': convert "
                        "it first (convertCamera(camera, \"division\"))", what, camera.model.c_str()));
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
