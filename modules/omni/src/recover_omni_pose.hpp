// Relative pose from an essential matrix with cheirality on rays of both hemispheres (Micusik and Pajdla,
// CVPR 2003, section 4: rays past 90 degrees point backwards). Used by recoverOmniPose and the refinement.
#ifndef OMNI_SRC_RECOVER_OMNI_POSE_HPP
#define OMNI_SRC_RECOVER_OMNI_POSE_HPP

#include <opencv2/core.hpp>

#include <cmath>

namespace cv {
namespace omni {
namespace detail {

/** Depths (d1, d2) of the point X with X = d1 p (camera 1) and X = R' (d2 q - t) (camera 2), i.e.
d2 q = d1 R p + t, in the least-squares (mid-point) sense, for unit rays p, q. Returns false when the rays are
parallel. Inline: the cheirality tests call it for every point under two or four poses. */
inline bool triangulateDepths(const Vec3d& p, const Vec3d& q, const Matx33d& R, const Vec3d& t, double& d1,
                              double& d2)
{
    // d1 (R p) - d2 q = -t for unit rays: normal equations [1 -c; -c 1] (d1, d2) = (-Rp.t, q.t), c = Rp.q.
    const Vec3d a = R * p;
    const double c = a.dot(q);
    const double det = 1.0 - c * c;
    if (!(det > 1e-12))
        return false;
    const double at = a.dot(t), bt = q.dot(t);
    d1 = (-at + c * bt) / det;
    d2 = (-c * at + bt) / det;
    return std::isfinite(d1) && std::isfinite(d2);
}

/** The decompositions of E = [t]x R (Hartley and Zisserman, result 9.19): E = U diag(1, 1, 0) V' with
det U = det V = 1, R = U W V' (Ra) or U W' V' (Rb), t = +- the third column of U (the epipole of the second view).
Each of the four (R, t) gives E up to sign, so any one fits the same residuals. Returns false unless E has two
non-zero singular values (w1 > 1e-6 w0). */
bool essentialDecompositions(const Matx33d& E, Matx33d& Ra, Matx33d& Rb, Vec3d& t);

/** Chooses among the four decompositions (R, t) of E = [t]x R the one that puts most points in front of both
cameras (positive depth along both unit rays, whatever their direction): R by that count, the sign of t by a
vote weighted by each point's parallax (a full vote from 0.5 degrees up), since near-parallel rays (far
points, small baselines) cannot tell t from -t. use: n flags (null = all);
inFront (may be null): n flags out, 1 where the point passes cheirality for the chosen pose. Returns the
number that pass, or -1 when E is not a valid essential matrix. |t| = 1. */
int poseFromEssential(const Matx33d& E, const Vec3d* rays1, const Vec3d* rays2, int n, const uchar* use,
                      Matx33d& R, Vec3d& t, uchar* inFront);

} // namespace detail
} // namespace omni
} // namespace cv

#endif
