// cvomni: the minimal solvers of Micusik and Pajdla (CVPR 2003) for a robust loop of one's own: the lens and the
// essential matrix of one minimal sample of correspondences, every real solution.
#ifndef OPENCV_OMNI_MINIMAL_SOLVERS_HPP
#define OPENCV_OMNI_MINIMAL_SOLVERS_HPP

#include <opencv2/core.hpp>

#include "opencv2/omni/camera.hpp"

#include <vector>

namespace cv {
namespace omni {

//! @addtogroup omni
//! @{

/** @brief One solution of a minimal sample: the lens (in a camera) and the essential matrix of the sample's rays. */
struct CV_EXPORTS OmniMinimalSolution {
    OmniCamera camera; //!< camera0 with the solution's a and b (and fov, the view angle at radius)
    Matx33d E;         //!< q' E p = 0 on the rays of the sample under camera, unit Frobenius norm
};

/** @brief All real solutions of a minimal sample: the lens and the essential matrix of 9 or 15 correspondences.

- 9 correspondences: the one-parameter solver with the field-of-view prior (section 2.1 ad ii). The lens is
  \f$\theta = a r / (1 + b r^2)\f$ with \f$a = (1 + b R^2)\,\theta_m / R\f$ (R the view-field radius, \f$\theta_m\f$
  half the view angle, both of camera0), so the linearised rays (eq. 7, expanded at b = camera0.b) make the
  epipolar constraint the quadratic eigenvalue problem \f$(D_1 + b D_2 + b^2 D_3) f = 0\f$ in the nine entries of F;
  D2 and D3 touch 5 of its columns, which leaves the determinant of a 5 x 5 QEP, a polynomial of degree 6 in b.
- 15 correspondences: the two-parameter solver (eq. 8), \f$(D_1 + a D_2 + a^2 D_3) h = 0\f$ in 15 unknowns,
  linearised at (camera0.a, camera0.b), b chosen from the six products of h; a polynomial of degree 7 in a, whose
  nearly real complex pairs (|Im a| <= 0.1 max(1, |a|), the linearisation's bias) count as real.

Every real root whose lens is valid over the view field (theta increasing up to the radius, theta <= pi) is a
solution; its E is the 8-point estimate from the sample's rays under that lens, projected to the essential manifold
(the linearised F is only as good as the linearisation). These are the hypotheses findOmniEssential draws in its
two stages. The solve allocates nothing (its time: docs/benchmarks.md, "Minimal solvers").
@param points1, points2 exactly 9 or 15 correspondences in pixels (N x 2 or N x 1 two-channel, float or double).
@param camera0 the centre, radius, field of view (the prior: theta(radius) = fov / 2) and scale, and the
expansion point (a, b) of the linearisation (OmniCamera::fromViewField gives the paper's a0 = theta_m / R, b0 = 0).
@return the solutions (none when the sample is degenerate). Throws cv::Exception on malformed input (a count other
than 9 or 15, mismatched lengths, NaN). */
CV_EXPORTS std::vector<OmniMinimalSolution> solveOmniMinimal(InputArray points1, InputArray points2,
                                                             const OmniCamera& camera0);

//! @}

} // namespace omni
} // namespace cv

#endif
