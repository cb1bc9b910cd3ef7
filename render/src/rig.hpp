// A rig: several cameras fixed to each other and to the rig's own body (a hub, housings), each with its own lens.
// Built-in rigs (ring4, dual) and rig files (render/README.md, "Rigs"); architecture.md, "Rigs", for the frames.
#ifndef CVOMNI_RENDER_RIG_HPP
#define CVOMNI_RENDER_RIG_HPP

#include "motion.hpp"
#include "render_camera.hpp"
#include "scene.hpp"
#include "sequence.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace cvomni {
namespace render {

/** One camera of a rig: its lens and its extrinsics X_cam = R_cr X_rig + t_cr. */
struct RigCamera {
    std::string name;
    RenderCamera camera;
    cv::Matx33d R_cr = cv::Matx33d::eye();
    cv::Vec3d t_cr = cv::Vec3d(0, 0, 0);

    cv::Vec3d centerInRig() const { return -(R_cr.t() * t_cr); } //!< optical centre in the rig frame
    /** World-to-camera pose of this camera when the rig is at X_rig = rig.R_cw X_world + rig.t_cw. */
    Pose pose(const Pose& rig) const;
};

/** @brief A rig. The rig frame is the frame of cameras[0], the first camera in name order (its R_cr = I,
t_cr = 0). The motions move the rig's centre, the mean of the optical centres, oriented as the rig frame. */
struct Rig {
    std::string source;             //!< "ring4", "dual" or the rig file's path
    std::vector<RigCamera> cameras; //!< sorted by name
    std::vector<BodyBox> body;      //!< the rig's own body in the rig frame (may be empty)

    cv::Vec3d centre() const; //!< mean of the optical centres, rig frame
    /** The rig's pose (X_rig = R_cw X_world + t_cw) when the motion puts its centre frame at `motion`:
    X_rig = X_centre + centre(). */
    Pose poseAt(const Pose& motion) const;
    /** The "body" object of ground_truth.json: its boxes in the rig frame. */
    nlohmann::json bodyJson() const;
};

/** @brief The rig of --rig: "ring4" (four cameras turned by 90 degrees about the vertical, 0.08 m from the hub's
centre, looking outward; a 12 x 16 x 12 cm hub and four housings), "dual" (two lenses back to back, 0.03 m
apart, on a 5 x 15 x 1.6 cm body reaching down as a handle), or a rig file (render/README.md, "Rigs").
The built-in rigs' cameras all have the lens of `lens` (--model, --params, --width, --radius, ...) with a field of
view of 220 (ring4) or 200 (dual) degrees unless lens.fovGiven. A rig file's cameras take their image size from
`lens` where the file gives none. Throws cv::Exception naming the file, the camera and the key on a bad rig. */
Rig makeRig(const std::string& spec, const RenderSettings& lens);

/** The default field of view of a built-in rig's cameras (220 ring4, 200 dual); 0 for a rig file. */
double rigDefaultFov(const std::string& spec);

} // namespace render
} // namespace cvomni

#endif
