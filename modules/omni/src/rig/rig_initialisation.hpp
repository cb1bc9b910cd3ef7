// The initialisation of a rig's calibration (calibrateRig): the paper's estimate on every pair, every camera's lens, and
// the poses chained and averaged over the pairs.
#ifndef OMNI_SRC_RIG_RIG_INITIALISATION_HPP
#define OMNI_SRC_RIG_RIG_INITIALISATION_HPP

#include "rig_views.hpp"

namespace cv {
namespace omni {
namespace detail {

/** findOmniEssential on every pair of at least params.minPairMatches usable matches (a pair of two cameras with the
second camera's points brought into the first's view field: scaled by the ratio of the radii about the centres), and
selectOmniMotion on the pairs over time. */
std::vector<RigPairEstimate> estimateRigPairs(const RigInput& in, const RigCalibrationParams& params);

/** Every camera's division lens, the paper's one-parameter lens (section 3): alpha gives the view field's view angle
with beta (the pairs of a rig's cameras at one instant have short baselines, and their lens trades its scale of theta
against the depths of the points), beta that of one of the camera's valid pairs over time, or where it has none of its
valid pairs with other cameras (of all valid pairs with shared), or their median: the one whose lens explains those
pairs best (their motions again on their inlier rays through it, the epipolar errors in pixels of the candidate
lens, truncated at 3 px). A pair's own
lens can be tens of degrees off where its motion leaves the lens undetermined (a translation along the axis keeps
every radial line). A camera without a valid pair keeps the equidistant lens of its view field. */
std::vector<OmniCamera> initialLenses(const RigInput& in, const std::vector<RigPairEstimate>& est, bool shared);

/** Every valid pair's motion again through the lenses: a pair with parallax its inliers again by findEssentialWithLens
(the second view's points carried into the first view's lens by their rays; robust's confidence and iterations,
its threshold or, when THRESHOLD_AUTO, the median of the pairs', its seed + pair index), then E by the 8-point
algorithm on the inlier rays, the pose by cheirality and the translation again with the rotation held; the rotation of
the inlier rays (Procrustes) for a pair without parallax. A pair that fails becomes invalid. */
void reestimateMotions(const RigInput& in, const std::vector<OmniCamera>& lenses, std::vector<RigPairEstimate>& est,
                       const RobustOptions& robust);

/** The cameras linked to camera 0 by valid pairs of one instant. */
std::vector<uchar> camerasLinkedToFirst(const RigInput& in, const std::vector<RigPairEstimate>& est);

/** The poses of the linked cameras (posed) and of every frame, from the valid pairs: rotations over a spanning tree
(the most inliers first) then averaged; the cameras' centres in the rig from the pairs of one instant (|camera 1| =
baseline, or the first other posed camera), then the rig's centre at every frame from the pairs over time. The sign of
the cameras' centres: of the two, the one whose frame centres move every camera along its pairs' translations over
time (where the rig turns, a camera's lever arm about camera 0 tells them apart), else the one the pairs of one instant
vote for by the side their points triangulate on. */
RigPoses initialRigPoses(const RigInput& in, const std::vector<RigPairEstimate>& est, const std::vector<uchar>& posed,
                         double baseline);

} // namespace detail
} // namespace omni
} // namespace cv

#endif
