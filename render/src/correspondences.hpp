// Ground-truth correspondences between two frames: scene points visible and unoccluded in both.
#ifndef CVOMNI_RENDER_CORRESPONDENCES_HPP
#define CVOMNI_RENDER_CORRESPONDENCES_HPP

#include "motion.hpp"
#include "render_camera.hpp"
#include "scene.hpp"

#include <functional>
#include <string>
#include <vector>

namespace cvomni {
namespace render {

struct Correspondence {
    cv::Point2d p1, p2; //!< pixels in frame i and j (exact projections of X)
    cv::Vec3d X;        //!< world point
};

/** Scene points seen by both frames: a jittered grid of pixels of frame i is traced, each hit X is
projected into frame j (RenderCamera::rayToPixel) and kept when it falls inside j's view field, the surface
faces both cameras, and an occlusion ray from j's centre to X is free. Both pixels are the projections of
X (so they reproject exactly). At most `count` points, spread over the image (a random subset of the
survivors, deterministic for the seed), in row order of frame i. */
std::vector<Correspondence> findCorrespondences(const Scene& scene, const RenderCamera& cam, const Pose& pi,
                                                const Pose& pj, int count, uint64_t seed);

/** findCorrespondences between two views that may be two cameras (of a rig) and in which the scene may change
between the views (the rig body moves with the rig): view i is traced in the scene as it stands when the
function is called, then beforeJ() (if given) is run, e.g. to move the rig body to view j's pose, and the
visibility in view j is checked in the scene as it stands then. Points on the rig body (Scene::isRigBody) are
left out: they move with the cameras. With camI = camJ and no beforeJ this is findCorrespondences. */
std::vector<Correspondence> findCorrespondences(Scene& scene, const RenderCamera& camI, const Pose& pi,
                                                const RenderCamera& camJ, const Pose& pj, int count, uint64_t seed,
                                                const std::function<void()>& beforeJ);

/** The exact file: one line "u1 v1 u2 v2 X Y Z" per point. */
std::string formatCorrespondences(const std::vector<Correspondence>& c);

/** The experiment file: the same points with Gaussian pixel noise (sigma px, both images, kept inside
the view field) and a fraction of outliers (the second point replaced by a random pixel of the view
field); one line "u1 v1 u2 v2 X Y Z inlier" (inlier 1 or 0). */
std::string formatNoisyCorrespondences(const std::vector<Correspondence>& c, const RenderCamera& cam, double sigma,
                                       double outliers, uint64_t seed);
/** formatNoisyCorrespondences for two cameras: the first points are kept inside camI's view field, the second
ones (and the outliers) inside camJ's. */
std::string formatNoisyCorrespondences(const std::vector<Correspondence>& c, const RenderCamera& camI,
                                       const RenderCamera& camJ, double sigma, double outliers, uint64_t seed);

} // namespace render
} // namespace cvomni

#endif
