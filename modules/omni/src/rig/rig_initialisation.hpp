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

/** Every camera's division lens: beta the median over its valid pairs over time, or where it has none over its valid
pairs with other cameras (over all valid pairs with shared), and alpha the one that gives the view field's view angle
with it (the paper's one-parameter lens, section 3): the pairs of a rig's cameras at one instant have short baselines,
and their lens trades its scale of theta against the depths of the points (measured on ring4, one frame: the median
alpha gave a start degrees off at the rim, from which the adjustment could reach the mirrored rig). A camera without a
valid pair keeps the equidistant lens of its view field. */
std::vector<OmniCamera> initialLenses(const RigInput& in, const std::vector<RigPairEstimate>& est, bool shared);

/** Every valid pair's motion again on its inlier rays through the lenses: E by the 8-point algorithm on the rays, the
pose by cheirality; the rotation of rays (Procrustes) for a pair without parallax. A pair that fails becomes invalid. */
void reestimateMotions(const RigInput& in, const std::vector<OmniCamera>& lenses, std::vector<RigPairEstimate>& est);

/** The cameras linked to camera 0 by valid pairs of one instant. */
std::vector<uchar> camerasLinkedToFirst(const RigInput& in, const std::vector<RigPairEstimate>& est);

/** The poses of the linked cameras (posed) and of every frame, from the valid pairs: rotations over a spanning tree
(the most inliers first) then averaged; the cameras' centres in the rig from the pairs of one instant (|camera 1| =
baseline, or the first other posed camera), then the rig's centre at every frame from the pairs over time. */
RigPoses initialRigPoses(const RigInput& in, const std::vector<RigPairEstimate>& est, const std::vector<uchar>& posed,
                         double baseline);

} // namespace detail
} // namespace omni
} // namespace cv

#endif
