// The loose epipolar threshold of the matches a bundle adjustment may use (of one camera's sequence, of a rig).
#ifndef OMNI_SRC_ADJUSTMENT_LOOSE_MATCHES_HPP
#define OMNI_SRC_ADJUSTMENT_LOOSE_MATCHES_HPP

#include "opencv2/omni/camera.hpp"

#include <algorithm>
#include <cmath>

namespace cv {
namespace omni {
namespace detail {

/** Radians: 4 x threshold pixels (at least 4) through the start lens cam, as an angle through the angle of a pixel,
theta(radius) / radius (the mean of dtheta/dr along a radius), at most 90 degrees. A pair's own inliers were selected
with its pairwise lens, whose error grows to the rim: their tight mask would drop the periphery, which carries the
information on the lens. */
inline double looseEpipolarAngle(const OmniCamera& cam, double threshold)
{
    return std::min(0.5 * CV_PI, 4.0 * std::max(threshold, 1.0) * cam.theta(cam.radius) / cam.radius);
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
