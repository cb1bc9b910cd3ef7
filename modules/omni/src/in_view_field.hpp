// The view-field test of a pixel, shared by the undistortion maps and the panorama.
#ifndef OMNI_IN_VIEW_FIELD_HPP
#define OMNI_IN_VIEW_FIELD_HPP

#include "opencv2/omni/camera.hpp"

namespace cv {
namespace omni {
namespace detail {

/** True where a fisheye pixel lies in the view field |A (p - c)| <= radius. */
inline bool inViewField(const OmniCamera& cam, const Point2d& p)
{
    const Point2d q = p - cam.center;
    const double x = cam.affine(0, 0) * q.x + cam.affine(0, 1) * q.y;
    const double y = cam.affine(1, 0) * q.x + cam.affine(1, 1) * q.y;
    return x * x + y * y <= cam.radius * cam.radius * (1.0 + 1e-12);
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
