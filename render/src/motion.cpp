#include "motion.hpp"

#include <cmath>
#include <sstream>

namespace cvomni {
namespace render {

MotionType parseMotion(const std::string& name)
{
    if (name == "turntable") return MotionType::Turntable;
    if (name == "side") return MotionType::Side;
    if (name == "forward") return MotionType::Forward;
    if (name == "u-shape") return MotionType::UShape;
    CV_Error(cv::Error::StsBadArg,
             "unknown motion '" + name + "' (expected turntable, side, forward or u-shape)");
}

std::string motionName(MotionType m)
{
    switch (m) {
    case MotionType::Turntable: return "turntable";
    case MotionType::Side: return "side";
    case MotionType::Forward: return "forward";
    case MotionType::UShape: return "u-shape";
    }
    return "?";
}

double defaultStep(MotionType m) { return m == MotionType::Turntable ? 10.0 : 0.05; }

namespace {

cv::Matx33d rotY(double phi)
{
    const double c = std::cos(phi), s = std::sin(phi);
    return cv::Matx33d(c, 0, s, 0, 1, 0, -s, 0, c);
}

/** Camera-to-world rotation whose optical axis (third column) is z, keeping the image y as close to the
world's down (+y) as possible. */
cv::Matx33d lookAlong(cv::Vec3d z)
{
    z = z / cv::norm(z);
    const cv::Vec3d down(0, 1, 0);
    cv::Vec3d x = down.cross(z);
    if (cv::norm(x) < 1e-6)
        x = cv::Vec3d(1, 0, 0) - z * z[0]; // looking straight up or down: image x along world x
    x = x / cv::norm(x);
    const cv::Vec3d y = z.cross(x);
    return cv::Matx33d(x[0], y[0], z[0], x[1], y[1], z[1], x[2], y[2], z[2]);
}

cv::Vec3d parseAxis(const std::string& axis)
{
    if (axis == "radial") return cv::Vec3d(0, 0, 1);
    if (axis == "tangent") return cv::Vec3d(1, 0, 0);
    if (axis == "up") return cv::Vec3d(0, -1, 0);
    if (axis == "down") return cv::Vec3d(0, 1, 0);
    std::stringstream ss(axis);
    cv::Vec3d v;
    char c1 = 0, c2 = 0;
    if (!(ss >> v[0] >> c1 >> v[1] >> c2 >> v[2]) || c1 != ',' || c2 != ',' || !(ss >> std::ws).eof())
        CV_Error(cv::Error::StsBadArg, "--axis must be radial, tangent, up, down or x,y,z (got '" + axis + "')");
    if (!(std::isfinite(cv::norm(v)) && cv::norm(v) > 1e-9))
        CV_Error(cv::Error::StsBadArg, "--axis must be a non-zero finite vector (got '" + axis + "')");
    return v;
}

Pose poseFrom(const cv::Matx33d& R_wc, const cv::Vec3d& C)
{
    Pose p;
    p.R_cw = R_wc.t();
    p.t_cw = -(p.R_cw * C);
    return p;
}

} // namespace

nlohmann::json MotionSettings::toJson() const
{
    nlohmann::json j;
    j["type"] = motionName(type);
    j["frames"] = frames;
    j["step"] = step;
    j["step_unit"] = type == MotionType::Turntable ? "deg" : "m";
    if (type == MotionType::Turntable) {
        j["turntable_radius"] = turntableRadius;
        j["turntable_center"] = {turntableCenter[0], turntableCenter[1], turntableCenter[2]};
        j["start_angle_deg"] = startAngle;
        j["axis"] = axis;
    } else {
        j["start"] = {start[0], start[1], start[2]};
        j["heading_deg"] = heading;
    }
    return j;
}

std::vector<Pose> makeTrajectory(const MotionSettings& s)
{
    if (s.frames < 1)
        CV_Error(cv::Error::StsOutOfRange, cv::format("--frames must be at least 1 (got %d)", s.frames));
    if (s.frames > 100000)
        CV_Error(cv::Error::StsOutOfRange, cv::format("--frames %d is unreasonably large", s.frames));
    if (!std::isfinite(s.step))
        CV_Error(cv::Error::StsOutOfRange, "--step must be finite");
    if (!std::isfinite(s.heading) || !std::isfinite(s.startAngle))
        CV_Error(cv::Error::StsOutOfRange, "--heading and --start-angle must be finite");
    std::vector<Pose> poses;
    poses.reserve(s.frames);
    const double deg = CV_PI / 180.0;
    if (s.type == MotionType::Turntable) {
        if (!(std::isfinite(s.turntableRadius) && s.turntableRadius >= 0))
            CV_Error(cv::Error::StsOutOfRange,
                     cv::format("--turntable-radius must be >= 0 (got %g)", s.turntableRadius));
        const cv::Matx33d R_axis = lookAlong(parseAxis(s.axis));
        for (int k = 0; k < s.frames; ++k) {
            const cv::Matx33d Ry = rotY((s.startAngle + k * s.step) * deg);
            poses.push_back(poseFrom(Ry * R_axis, s.turntableCenter + Ry * cv::Vec3d(0, 0, s.turntableRadius)));
        }
        return poses;
    }
    const cv::Matx33d R0 = rotY(s.heading * deg);
    const cv::Vec3d x0 = R0 * cv::Vec3d(1, 0, 0), z0 = R0 * cv::Vec3d(0, 0, 1);
    const int n = s.frames - 1;
    cv::Vec3d S = s.start;
    const bool centred = !(std::isfinite(S[0]) && std::isfinite(S[1]) && std::isfinite(S[2]));
    if (s.type == MotionType::Side || s.type == MotionType::Forward) {
        const cv::Vec3d dir = s.type == MotionType::Side ? x0 : z0;
        if (centred)
            S = -0.5 * n * s.step * dir;
        for (int k = 0; k < s.frames; ++k)
            poses.push_back(poseFrom(R0, S + k * s.step * dir));
        return poses;
    }
    // U-shape: leg 1 along z0, right turn, leg 2 along x0, right turn, leg 3 along -z0.
    const int leg = std::max(1, (n + 2) / 3);
    const double L = leg * s.step;
    if (centred)
        S = -0.5 * L * z0 - 0.5 * L * x0;
    const cv::Vec3d corner1 = S + L * z0, corner2 = corner1 + L * x0;
    for (int k = 0; k < s.frames; ++k) {
        if (k < leg)
            poses.push_back(poseFrom(R0, S + k * s.step * z0));
        else if (k < 2 * leg)
            poses.push_back(poseFrom(rotY((s.heading + 90) * deg), corner1 + (k - leg) * s.step * x0));
        else
            poses.push_back(poseFrom(rotY((s.heading + 180) * deg), corner2 - (k - 2 * leg) * s.step * z0));
    }
    return poses;
}

} // namespace render
} // namespace cvomni
