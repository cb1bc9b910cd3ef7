// Basalt's calibration JSON (the cereal archive of basalt::Calibration: {"value0": {"T_imu_cam", "intrinsics",
// "resolution", "vignette", the IMU's biases and noises, ...}}), as its data/*_calib.json files are laid out.
// Cameras: "intrinsics"[i] = {"camera_type": "ds" | "eucm" | "kb4", "intrinsics": {"fx", "fy", "cx", "cy", ...}}
// with "resolution"[i] = [width, height]. Basalt's pixel centres are at integer coordinates (its corners come
// from the AprilGrid detector in OpenCV's convention): cx, cy are cvomni's minus 0.5. T_imu_cam[i] is the pose
// of camera i in the IMU frame (p, q); a single camera is written with the identity.
#include "camera_format.hpp"
#include "json_fields.hpp"

namespace cv {
namespace omni {
namespace io {
namespace {

// cvomni model <-> Basalt camera_type and the names of its intrinsics, in cvomni's param order.
struct BasaltModel {
    const char* model;
    const char* type;
    std::vector<const char*> keys;
};

const std::vector<BasaltModel>& basaltModels()
{
    static const std::vector<BasaltModel> m = {
        {"ds", "ds", {"fx", "fy", "cx", "cy", "xi", "alpha"}},
        {"eucm", "eucm", {"fx", "fy", "cx", "cy", "alpha", "beta"}},
        {"kb", "kb4", {"fx", "fy", "cx", "cy", "k1", "k2", "k3", "k4"}},
    };
    return m;
}

bool detect(const std::string& text)
{
    return jsonHasMember(text, "value0");
}

std::vector<LensRecord> read(const std::string& text, const std::string& path)
{
    const Json root = parseJson(text, path);
    const Json& v = member(root, "value0", "", path);
    const Json& intr = member(v, "intrinsics", "value0", path);
    const Json& res = member(v, "resolution", "value0", path);
    if (!intr.is_array() || intr.empty())
        fileError(path, "value0.intrinsics", "is not a non-empty array of cameras");
    if (!res.is_array() || res.size() != intr.size())
        fileError(path, "value0.resolution", "needs one [width, height] per camera (" + std::to_string(intr.size()) +
                                                 ")");
    std::vector<LensRecord> cams;
    for (size_t i = 0; i < intr.size(); ++i) {
        const std::string where = "value0.intrinsics[" + std::to_string(i) + "]";
        const std::string type = io::text(member(intr[i], "camera_type", where, path), where + ".camera_type", path);
        const BasaltModel* bm = nullptr;
        for (const BasaltModel& m : basaltModels())
            if (type == m.type)
                bm = &m;
        if (!bm)
            fileError(path, where + ".camera_type",
                      "'" + type + "' has no cvomni model (cvomni reads ds, eucm and kb4)");
        const Json& k = member(intr[i], "intrinsics", where, path);
        LensRecord r;
        r.model = bm->model;
        for (const char* key : bm->keys)
            r.params.push_back(numberAt(k, key, where + ".intrinsics", path));
        r.params[2] -= kOpenCVPixelOffset;
        r.params[3] -= kOpenCVPixelOffset;
        const std::string rw = "value0.resolution[" + std::to_string(i) + "]";
        if (!res[i].is_array() || res[i].size() != 2)
            fileError(path, rw, "is not [width, height]");
        r.width = imageSize(res[i][0], rw + "[0]", path);
        r.height = imageSize(res[i][1], rw + "[1]", path);
        r.name = "cam" + std::to_string(i);
        cams.push_back(r);
    }
    return cams;
}

Json identityPose()
{
    Json p;
    for (const char* k : {"px", "py", "pz", "qx", "qy", "qz"})
        p[k] = 0.0;
    p["qw"] = 1.0;
    return p;
}

std::string write(const LensRecord& r)
{
    const BasaltModel* bm = nullptr;
    for (const BasaltModel& m : basaltModels())
        if (r.model == m.model)
            bm = &m;
    CV_Assert(bm && r.params.size() == bm->keys.size());
    Json k;
    for (size_t i = 0; i < bm->keys.size(); ++i)
        k[bm->keys[i]] = r.params[i] + (i == 2 || i == 3 ? kOpenCVPixelOffset : 0.0);
    Json cam;
    cam["camera_type"] = bm->type;
    cam["intrinsics"] = k;
    Json v;
    v["T_imu_cam"] = Json::array({identityPose()});
    v["intrinsics"] = Json::array({cam});
    v["resolution"] = Json::array({Json::array({r.width, r.height})});
    v["vignette"] = Json::array();
    v["calib_accel_bias"] = std::vector<double>(9, 0.0);
    v["calib_gyro_bias"] = std::vector<double>(12, 0.0);
    // No IMU: Basalt's defaults of its EuRoC calibration, so that a camera-only file still loads.
    v["imu_update_rate"] = 200.0;
    v["accel_noise_std"] = 0.016;
    v["gyro_noise_std"] = 0.000282;
    v["accel_bias_std"] = 0.001;
    v["gyro_bias_std"] = 0.0001;
    v["T_mocap_world"] = identityPose();
    v["T_imu_marker"] = identityPose();
    v["mocap_time_offset_ns"] = 0;
    v["mocap_to_imu_offset_ns"] = 0;
    v["cam_time_offset_ns"] = 0;
    Json root;
    root["value0"] = v;
    return root.dump(4) + "\n";
}

double held(const LensRecord&)
{
    return 180.0;
}

} // namespace

CameraFormat basaltFormat()
{
    return {"basalt", {"kb", "eucm", "ds"}, detect, read, write, held};
}

} // namespace io
} // namespace omni
} // namespace cv
