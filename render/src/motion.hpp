// The camera motions of the paper's experiments (Micusik and Pajdla, CVPR 2003, section 5): a turntable
// (Fig. 6-8), side and forward translation (Fig. 9-10) and a U-shaped planar path with right-angle turns
// (Fig. 11). World frame: x right, y down (gravity), z forward; the floor is at y > 0.
#ifndef CVOMNI_RENDER_MOTION_HPP
#define CVOMNI_RENDER_MOTION_HPP

#include <opencv2/core.hpp>

#include <nlohmann/json.hpp>

#include <cmath>
#include <string>
#include <vector>

namespace cvomni {
namespace render {

/** World-to-camera pose of a frame: X_cam = R_cw X_world + t_cw. */
struct Pose {
    cv::Matx33d R_cw = cv::Matx33d::eye();
    cv::Vec3d t_cw = cv::Vec3d(0, 0, 0);
    cv::Vec3d center() const { return -(R_cw.t() * t_cw); } //!< optical centre in the world
};

enum class MotionType { Turntable, Side, Forward, UShape };
MotionType parseMotion(const std::string& name); //!< throws cv::Exception on an unknown name
std::string motionName(MotionType m);

struct MotionSettings {
    MotionType type = MotionType::Turntable;
    int frames = 36;
    double step = 10;                  //!< degrees (turntable) or metres (the others); NaN = the default
    double turntableRadius = 0.2;      //!< metres, radius of the optical centre's circle
    cv::Vec3d turntableCenter = cv::Vec3d(0, 0, 0);
    double startAngle = 0;             //!< degrees, turntable angle of frame 0
    /** Optical axis on the turntable, in the table frame at angle 0 (centre at +z of the table centre):
    "radial" (outwards, (0,0,1)), "tangent" ((1,0,0), along the motion), "up" ((0,-1,0)), "down"
    ((0,1,0)) or "x,y,z". */
    std::string axis = "radial";
    //! side/forward/u-shape: centre of frame 0; NaN = a path centred on the world origin
    cv::Vec3d start = cv::Vec3d(std::nan(""), std::nan(""), std::nan(""));
    double heading = 0;                //!< degrees, yaw of the optical axis of frame 0 (0 = +z, 90 = +x)

    nlohmann::json toJson() const;
};

/** The default step of a motion: 10 degrees for the turntable, 0.05 m for the others. */
double defaultStep(MotionType m);

/** One pose per frame. Turntable: C_k = O + Ry(phi_k) (0, 0, rho), R_wc = Ry(phi_k) R_axis, phi_k =
start + k step (the camera turns with the table). Side: C_k = S + k step x_c (perpendicular to the
optical axis). Forward: C_k = S + k step z_c. U-shape: arc length k step along three legs of
ceil((frames - 1) / 3) steps each, turning right by 90 degrees twice, the optical axis along the path.
Throws cv::Exception on nonsensical settings (frames < 1, step not finite, zero axis, ...). */
std::vector<Pose> makeTrajectory(const MotionSettings& s);

} // namespace render
} // namespace cvomni

#endif
