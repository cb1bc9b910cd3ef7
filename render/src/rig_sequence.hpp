// A rendered rig sequence (omni_render --rig): the loop that writes a rig's output folder (render/README.md, "Rigs"):
// images/<camera>/<frame>.png and mask.png, depth/<camera>/<frame>.exr, correspondences/ within each camera over
// time and between the cameras of an instant, ground_truth.json {"rig", "frames", "pairs", "body", ...}.
#ifndef CVOMNI_RENDER_RIG_SEQUENCE_HPP
#define CVOMNI_RENDER_RIG_SEQUENCE_HPP

#include "rig.hpp"
#include "sequence.hpp"

namespace cvomni {
namespace render {

/** The usable pixels of a rig camera (CV_8UC1, 255 usable, 0 not): inside the camera's view field (the pixel
centre) and with none of the rays of the pixel's centre and four corners meeting the rig's body. bodyOnly: a scene
of the rig body alone, standing in the rig frame (nullptr: no body, the view field alone). */
cv::Mat rigBodyMask(const Rig& rig, size_t camera, const Scene* bodyOnly);

/** Renders settings.rig (makeRig) under settings.motion into settings.out; throws cv::Exception on bad settings,
a bad rig, or an unwritable output folder. */
void renderRigSequence(const RenderSettings& settings);

} // namespace render
} // namespace cvomni

#endif
