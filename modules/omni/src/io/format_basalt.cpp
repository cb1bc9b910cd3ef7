// Basalt's calibration JSON (the cereal archive of basalt::Calibration: {"value0": {"T_imu_cam", "intrinsics",
// "resolution", the IMU's biases and noises, ..., "vignette"}}).
// Cameras: "intrinsics"[i] = {"camera_type": "ds" | "eucm" | "kb4", "intrinsics": {"fx", "fy", "cx", "cy", ...}}
// with "resolution"[i] = [width, height]. Basalt's pixel centres are at integer coordinates (its corners come
// from the AprilGrid detector in OpenCV's convention): cx, cy are cvomni's minus 0.5. T_imu_cam[i] = {px, py, pz,
// qx, qy, qz, qw} is Sophus' SE3 T_i_c of camera i, which maps camera points to the IMU: p_imu = R(q) p_cam + p.
// A rig is written with its rig frame as the IMU (X_cam = R_cr X_rig + t_cr: R(q) = R_cr^T, p = -R_cr^T t_cr),
// a single camera with the identity. The keys are in the order Basalt's cereal serializer writes them (the vignette
// last; no vignetting is calibrated here, and the IMU's entries are Basalt's EuRoC defaults).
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

std::vector<RigRecord> readRig(const std::string& text, const std::string& path)
{
    const std::vector<LensRecord> lenses = read(text, path);
    const Json root = parseJson(text, path);
    const Json& v = root.at("value0");
    const Json& T = member(v, "T_imu_cam", "value0", path);
    if (!T.is_array() || T.size() != lenses.size())
        fileError(path, "value0.T_imu_cam", "needs one pose per camera of value0.intrinsics (" +
                                                std::to_string(lenses.size()) + "), got " +
                                                (T.is_array() ? std::to_string(T.size()) : std::string("no array")));
    std::vector<RigRecord> rig;
    for (size_t i = 0; i < lenses.size(); ++i) {
        const std::string where = "value0.T_imu_cam[" + std::to_string(i) + "]";
        const Vec3d p(numberAt(T[i], "px", where, path), numberAt(T[i], "py", where, path),
                      numberAt(T[i], "pz", where, path));
        const Vec4d q(numberAt(T[i], "qx", where, path), numberAt(T[i], "qy", where, path),
                      numberAt(T[i], "qz", where, path), numberAt(T[i], "qw", where, path));
        if (std::abs(norm(q) - 1) > 1e-6)
            fileError(path, where, "the quaternion (qx, qy, qz, qw) has norm " + numberText(norm(q)) +
                                       ", not 1: not a rotation");
        const Matx33d R_ic = rotationOf(q / norm(q));
        RigRecord r;
        r.lens = lenses[i];
        r.R_cr = R_ic.t();
        r.t_cr = -(R_ic.t() * p);
        rig.push_back(r);
    }
    return rig;
}

Json pose(const Matx33d& R, const Vec3d& t)
{
    const Vec4d q = quaternionOf(R);
    Json p;  // + 0.0: no negative zeros in the file
    p["px"] = t[0] + 0.0;
    p["py"] = t[1] + 0.0;
    p["pz"] = t[2] + 0.0;
    p["qx"] = q[0] + 0.0;
    p["qy"] = q[1] + 0.0;
    p["qz"] = q[2] + 0.0;
    p["qw"] = q[3] + 0.0;
    return p;
}

Json intrinsics(const LensRecord& r)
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
    return cam;
}

std::string writeRig(const std::vector<RigRecord>& rig)
{
    CV_Assert(!rig.empty());
    Json T = Json::array(), intr = Json::array(), res = Json::array();
    for (const RigRecord& c : rig) {
        CV_Assert(c.extrinsicKnown);
        T.push_back(pose(c.R_cr.t(), -(c.R_cr.t() * c.t_cr)));  // T_i_c: camera to IMU (the rig frame)
        intr.push_back(intrinsics(c.lens));
        res.push_back(Json::array({c.lens.width, c.lens.height}));
    }
    Json v;
    v["T_imu_cam"] = T;
    v["intrinsics"] = intr;
    v["resolution"] = res;
    v["calib_accel_bias"] = std::vector<double>(9, 0.0);
    v["calib_gyro_bias"] = std::vector<double>(12, 0.0);
    // No IMU: Basalt's defaults of its EuRoC calibration, so that a camera-only file still loads.
    v["imu_update_rate"] = 200.0;
    v["accel_noise_std"] = 0.016;
    v["gyro_noise_std"] = 0.000282;
    v["accel_bias_std"] = 0.001;
    v["gyro_bias_std"] = 0.0001;
    v["T_mocap_world"] = pose(Matx33d::eye(), Vec3d(0, 0, 0));
    v["T_imu_marker"] = pose(Matx33d::eye(), Vec3d(0, 0, 0));
    v["mocap_time_offset_ns"] = 0;
    v["mocap_to_imu_offset_ns"] = 0;
    v["cam_time_offset_ns"] = 0;
    v["vignette"] = Json::array();  // no vignetting calibrated
    Json root;
    root["value0"] = v;
    return root.dump(4) + "\n";
}

std::string write(const LensRecord& r)
{
    RigRecord c;
    c.lens = r;
    return writeRig({c});
}

double held(const LensRecord&)
{
    return 180.0;
}

} // namespace

CameraFormat basaltFormat()
{
    return {"basalt", {"kb", "eucm", "ds"}, detect, read, write, held, readRig, writeRig};
}

} // namespace io
} // namespace omni
} // namespace cv
