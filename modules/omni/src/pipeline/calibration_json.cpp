// calib.json: the camera, the pairwise motions, the poses, the keyframes and the lens's uncertainty; and a rig's
// calib.json: every camera with its pose in the rig, and the rig's pose at every frame.
#include "opencv2/omni/calibrate.hpp"

#include "safe_output.hpp"

#include <nlohmann/json.hpp>

#include <cmath>

namespace cv {
namespace omni {

namespace {

nlohmann::ordered_json matToJson(const Matx33d& R)
{
    nlohmann::ordered_json j = nlohmann::ordered_json::array();
    for (int r = 0; r < 3; ++r)
        j.push_back({R(r, 0), R(r, 1), R(r, 2)});
    return j;
}

nlohmann::ordered_json vecToJson(const Vec3d& t)
{
    return nlohmann::ordered_json::array({t[0], t[1], t[2]});
}

nlohmann::ordered_json cameraJson(const OmniCamera& c)
{
    nlohmann::ordered_json cam;
    cam["model"] = c.model;
    cam["params"] = c.lensParams();
    if (c.model == "division" || c.model == "equidistant") {
        cam["a"] = c.a;
        cam["b"] = c.b;
        cam["scale"] = c.scale;
    }
    cam["center"] = {c.center.x, c.center.y};
    cam["radius"] = c.radius;
    cam["fov_deg"] = c.fov;
    if (c.width > 0 && c.height > 0) {
        cam["width"] = c.width;
        cam["height"] = c.height;
    }
    if (norm(c.affine - Matx22d::eye(), NORM_INF) > 0)  // only for an elliptic view field
        cam["affine"] = {{c.affine(0, 0), c.affine(0, 1)}, {c.affine(1, 0), c.affine(1, 1)}};
    return cam;
}

/** A number, or null where it is not finite (undetermined). */
nlohmann::ordered_json finiteOrNull(double x)
{
    return std::isfinite(x) ? nlohmann::ordered_json(x) : nlohmann::ordered_json();
}

int frameIndex(const CalibrateImagesResult& res, int k)
{
    CV_Assert(k >= 0 && k < static_cast<int>(res.frames.size()));
    return res.frames[static_cast<size_t>(k)].index;
}

} // namespace

std::string calibrationJson(const CalibrateImagesResult& res)
{
    nlohmann::ordered_json pairs = nlohmann::ordered_json::array();
    for (const SequencePair& p : res.pairs) {
        nlohmann::ordered_json j;
        j["i"] = frameIndex(res, p.i);
        j["j"] = frameIndex(res, p.j);
        j["R"] = matToJson(p.R);
        j["t"] = vecToJson(p.t);
        j["inliers"] = p.inliers;
        pairs.push_back(j);
    }
    nlohmann::ordered_json poses = nlohmann::ordered_json::array();
    for (const CalibratedFrame& f : res.frames) {
        if (!f.posed)
            continue;
        nlohmann::ordered_json j;
        j["index"] = f.index;
        j["image"] = f.name;
        j["R_cw"] = matToJson(f.R_cw);
        j["t_cw"] = vecToJson(f.t_cw);
        poses.push_back(j);
    }
    nlohmann::ordered_json root;
    root["camera"] = cameraJson(res.camera);
    root["pairs"] = pairs;
    root["poses"] = poses;
    if (res.keyframes) {
        // How many frames the input had and which were used.
        nlohmann::ordered_json k;
        k["frames"] = res.numInputFrames;
        nlohmann::ordered_json sel = nlohmann::ordered_json::array();
        for (const CalibratedFrame& f : res.frames)
            sel.push_back(f.index);
        k["selected"] = sel;
        root["keyframes"] = k;
    }
    if (res.haveLensStd) {
        // The lens's standard deviations (degrees), null when the images leave the lens undetermined.
        nlohmann::ordered_json u;
        u["fov_deg"] = finiteOrNull(res.fovStdDev);
        u["ray_angle_deg"] = finiteOrNull(res.rayAngleStdDev);
        root["lens_std"] = u;
    }
    return root.dump(2) + "\n";
}

void writeCalibration(const CalibrateImagesResult& result, const std::string& path)
{
    cvomni::tools::writeFileAtomically(path, calibrationJson(result));
}

std::string rigCalibrationJson(const CalibrateRigImagesResult& res)
{
    const RigCalibration& rig = res.rig;
    nlohmann::ordered_json cams = nlohmann::ordered_json::array();
    for (const RigCameraCalibration& c : rig.cameras) {
        nlohmann::ordered_json j;
        j["name"] = c.name;
        j["camera"] = cameraJson(c.camera);
        j["R_cr"] = matToJson(c.R_cr);
        j["t_cr"] = vecToJson(c.t_cr);
        j["extrinsic_known"] = c.extrinsicKnown;
        // Standard deviations in degrees, null when undetermined (lens) or unknown (extrinsic).
        j["lens_std"] = {{"fov_deg", finiteOrNull(c.fovStdDev)}, {"ray_angle_deg", finiteOrNull(c.rayAngleStdDev)}};
        j["extrinsic_std"] = {{"rotation_deg", finiteOrNull(c.rotationStdDev)},
                              {"translation_direction_deg", finiteOrNull(c.translationDirectionStdDev)}};
        j["inliers"] = c.numInliers;
        j["rms_px"] = c.finalRms;
        cams.push_back(j);
    }
    nlohmann::ordered_json frames = nlohmann::ordered_json::array();
    for (size_t f = 0; f < res.frameNames.size(); ++f) {
        const bool posed = f < rig.framePosed.size() && rig.framePosed[f];
        nlohmann::ordered_json j;
        j["name"] = res.frameNames[f];
        j["index"] = static_cast<int>(f);
        j["posed"] = posed;
        j["R_rw"] = matToJson(posed ? rig.R_rw[f] : Matx33d::eye());
        j["t_rw"] = vecToJson(posed ? rig.t_rw[f] : Vec3d(0, 0, 0));
        nlohmann::ordered_json views = nlohmann::ordered_json::array();
        for (size_t c = 0; c < res.images.size(); ++c)
            if (!res.images[c][f].empty())
                views.push_back({{"camera", rig.cameras[c].name}, {"image", res.images[c][f]}});
        j["views"] = views;
        frames.push_back(j);
    }
    nlohmann::ordered_json pairs = nlohmann::ordered_json::array();
    for (const RigImagePair& p : res.pairs) {
        if (!p.used)
            continue;
        nlohmann::ordered_json j;
        j["camera_i"] = rig.cameras[p.camera1].name;
        j["frame_i"] = res.frameNames[p.frame1];
        j["camera_j"] = rig.cameras[p.camera2].name;
        j["frame_j"] = res.frameNames[p.frame2];
        j["matches"] = p.matches;
        j["inliers"] = p.inliers;
        pairs.push_back(j);
    }
    nlohmann::ordered_json root;
    root["rig"] = cams;
    root["frames"] = frames;
    root["pairs"] = pairs;
    root["rms_px"] = rig.finalRms;
    root["inliers"] = rig.numInliers;
    return root.dump(2) + "\n";
}

void writeRigCalibration(const CalibrateRigImagesResult& result, const std::string& path)
{
    cvomni::tools::writeFileAtomically(path, rigCalibrationJson(result));
}

} // namespace omni
} // namespace cv
