// The image frame of a camera for its lens type: the one place an OmniCamera's view field and image size become the
// lens::LensFrame its model is evaluated in.
#ifndef OMNI_SRC_LENS_CAMERA_FRAME_HPP
#define OMNI_SRC_LENS_CAMERA_FRAME_HPP

#include "lens_common.hpp"

#include "opencv2/omni/camera.hpp"

namespace cv {
namespace omni {
namespace lens {

/** The frame of camera c in the scalar T: the paper's models read its view field (centre, affine, scale), every
model its image size. */
template <class T>
inline LensFrame<T> frameOfCamera(const OmniCamera& c)
{
    LensFrame<T> f;
    f.cx = T(c.center.x);
    f.cy = T(c.center.y);
    f.affine = c.affine;
    f.affineInv = c.affine.inv();
    f.scale = c.scale;
    f.width = c.width;
    f.height = c.height;
    return f;
}

} // namespace lens
} // namespace omni
} // namespace cv

#endif
