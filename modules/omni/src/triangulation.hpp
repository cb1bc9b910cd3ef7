// Triangulation of scene points from unit rays of calibrated omnidirectional views (rays may point backwards,
// theta > 90 degrees), for the many-view bundle adjustment and the scale propagation along a sequence.
#ifndef OMNI_SRC_TRIANGULATION_HPP
#define OMNI_SRC_TRIANGULATION_HPP

#include <opencv2/core.hpp>

namespace cv {
namespace omni {
namespace detail {

/** A homogeneous scene point X = (X1, X2, X3, X4), |X| = 1, from n >= 2 observations: unit rays m_k in the
camera frames of world-to-camera poses (R_k, t_k). Linear (DLT) solution of m_k x (R_k X_{1:3} + t_k X_4) = 0,
which holds for rays of both hemispheres and for points at infinity (X4 = 0); the sign is chosen so that the
point lies in front of the rays (m_k . (R_k X_{1:3} + t_k X_4) > 0 for most k).
Returns false when the observations do not determine a point (fewer than 2, or a rank below 3). */
bool triangulateRays(const Vec3d* rays, const Matx33d* R, const Vec3d* t, int n, Vec4d& X);

/** Angle (radians, in [0, pi]) between the unit ray m and the direction of the homogeneous point X seen from
the pose (R, t): the direction R X_{1:3} + t X_4. pi when that direction is zero. */
double rayAngleError(const Vec3d& m, const Matx33d& R, const Vec3d& t, const Vec4d& X);

/** The largest angle between the world directions of two observations of X (its parallax, radians);
0 when X is at infinity. */
double triangulationAngle(const Matx33d* R, const Vec3d* t, int n, const Vec4d& X);

/** Depths of a point along two unit rays, d2 q = d1 R p + t (mid-point, least squares). False when the rays
are parallel. */
bool twoViewDepths(const Vec3d& p, const Vec3d& q, const Matx33d& R, const Vec3d& t, double& d1, double& d2);

} // namespace detail
} // namespace omni
} // namespace cv

#endif
