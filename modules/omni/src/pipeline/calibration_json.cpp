// calib.json: the camera, the pairwise motions, the poses, the keyframes and the lens's uncertainty.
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
        auto value = [](double x) { return std::isfinite(x) ? nlohmann::ordered_json(x) : nlohmann::ordered_json(); };
        u["fov_deg"] = value(res.fovStdDev);
        u["ray_angle_deg"] = value(res.rayAngleStdDev);
        root["lens_std"] = u;
    }
    return root.dump(2) + "\n";
}

void writeCalibration(const CalibrateImagesResult& result, const std::string& path)
{
    cvomni::tools::writeFileAtomically(path, calibrationJson(result));
}

} // namespace omni
} // namespace cv
