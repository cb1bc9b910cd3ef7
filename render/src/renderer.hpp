// Rendering one frame: stratified supersampling of every pixel through the camera model, Embree primary rays,
// texture lookups with ray-differential footprints, Lambertian shading; multi-threaded over tiles (TBB).
#ifndef CVOMNI_RENDER_RENDERER_HPP
#define CVOMNI_RENDER_RENDERER_HPP

#include "motion.hpp"
#include "render_camera.hpp"
#include "scene.hpp"

#include <functional>

namespace cvomni {
namespace render {

struct RenderedFrame {
    cv::Mat color; //!< CV_8UC3, RGB
    cv::Mat depth; //!< CV_32FC1, distance along the ray of the pixel centre; 0 outside the view field / no hit
    cv::Mat radiance; //!< CV_32FC3, RGB, the mean of the samples before quantisation (1 = white; may exceed 1)
};

/** World ray of an image point: origin the camera centre, unit direction R_cw^T d_cam. */
bool worldRay(const RenderCamera& cam, const Pose& pose, const cv::Point2d& pixel, cv::Vec3d& origin,
              cv::Vec3d& dir);

/** Closest hit along a world ray: distance (or -1 when the ray hits nothing) and the triangle. */
double traceRay(const Scene& scene, const cv::Vec3d& origin, const cv::Vec3d& dir, unsigned* prim = nullptr,
                float* b1 = nullptr, float* b2 = nullptr);

/** True when nothing lies between origin and origin + dist dir (exclusive of both ends). */
bool unoccluded(const Scene& scene, const cv::Vec3d& origin, const cv::Vec3d& dir, double dist);

/** The sample offsets inside a pixel (in [0, 1)^2) for spp samples: the centre for spp = 1, a jittered
k x k grid when spp = k^2, otherwise jittered N-rooks strata. Deterministic in (seed, frame, x, y). */
void pixelSamples(int spp, uint64_t seed, int frame, int x, int y, std::vector<cv::Point2d>& out);

/** How the renderer hands its rays to Embree: one at a time (rtcIntersect1), or the rays of a row of a tile
together as a coherent stream (rtcIntersect1M). Both give the same hits. */
enum class RayTracing { Single, Stream };

/** Renders a frame. progress(done, total) is called (from any thread, serialised) after each tile. */
RenderedFrame renderFrame(const Scene& scene, const RenderCamera& cam, const Pose& pose, int spp, uint64_t seed,
                          int frame, const std::function<void(int, int)>& progress = {});

/** @brief Motion blur: the exposure of a frame spans the times tau in [-fraction / 2, fraction / 2] frame steps
around the frame's pose. At time tau the camera is on the way to the next pose (tau > 0) or from the previous one
(tau < 0): the rotation along the geodesic, R(tau) = exp(|tau| log(R_n R^T)) R, the centre on the segment,
C(tau) = C + |tau| (C_n - C). A missing neighbour (the first or the last frame) is the other one mirrored. */
struct MotionBlur {
    double fraction = 0;           //!< of a frame step, in [0, 1]; 0 = none
    const Pose* previous = nullptr; //!< pose of the frame before, if any
    const Pose* next = nullptr;     //!< pose of the frame after, if any
    /** The pose at time tau (frame steps) around pose. */
    Pose at(const Pose& pose, double tau) const;
};

/** renderFrame with motion blur: sample i of a pixel is taken at its own time, stratified over the samples
(a hash of seed, frame and pixel permutes the strata). The depth stays that of the frame's pose (tau = 0). */
RenderedFrame renderFrame(const Scene& scene, const RenderCamera& cam, const Pose& pose, int spp, uint64_t seed,
                          int frame, const MotionBlur& blur, const std::function<void(int, int)>& progress = {},
                          RayTracing tracing = RayTracing::Stream);

/** The bare trace of renderFrame's sample rays: the same rays generated and traced the same way, without the
depth rays, the shading, the textures and the output; for the benchmark. Returns the number of hits. */
size_t tracePrimaryRays(const Scene& scene, const RenderCamera& cam, const Pose& pose, int spp, uint64_t seed,
                        int frame, RayTracing tracing = RayTracing::Stream);

} // namespace render
} // namespace cvomni

#endif
