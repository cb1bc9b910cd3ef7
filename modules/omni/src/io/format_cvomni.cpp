// cvomni's own files: calib.json and ground_truth.json ({"camera": {...}} or {"rig": [{"name", "camera", "R_cr",
// "t_cr", ...}]}, X_cam = R_cr X_rig + t_cr; a rig's calib.json also has "extrinsic_known" and the uncertainties),
// whose "camera" object is {"model", "params", "center", "radius", "fov_deg", "width", "height", "affine" (when
// not identity), and for division also "a", "b", "scale"}. Files written before the lens models have no "model"
// and no "params": they are division lenses {"a", "b", "scale", ...}.
#include "camera_format.hpp"
#include "json_fields.hpp"

#include <limits>

namespace cv {
namespace omni {
namespace io {
namespace {

bool detect(const std::string& text)
{
    return jsonHasMember(text, "camera") || jsonHasMember(text, "rig");
}

LensRecord readCameraObject(const Json& cam, const std::string& where, const std::string& path)
{
    LensRecord r;
    r.hasViewField = true;
    const bool hasModel = cam.is_object() && cam.contains("model") && !cam.at("model").is_null();
    r.model = hasModel ? text(cam.at("model"), where + ".model", path) : "division";
    if (r.model == "division" || r.model == "equidistant") {
        const double a = numberAt(cam, "a", where, path);
        const double b = r.model == "division" && cam.contains("b") ? numberAt(cam, "b", where, path) : 0.0;
        r.params = r.model == "division" ? std::vector<double>{a, b} : std::vector<double>{a};
        r.scale = cam.contains("scale") ? numberAt(cam, "scale", where, path) : 1000.0;
        if (!(r.scale > 0))
            fileError(path, where + ".scale", "must be > 0");
    } else {
        if (r.model == "pinhole" || r.model == "equirect")
            fileError(path, where + ".model", "'" + r.model + "' is a view of the renderer, not a lens");
        r.params = numbers(member(cam, "params", where, path), where + ".params", path);
    }
    const std::vector<double> c = numbers(member(cam, "center", where, path), where + ".center", path, 2);
    r.center = Point2d(c[0], c[1]);
    r.radius = numberAt(cam, "radius", where, path);
    r.fovDeg = numberAt(cam, "fov_deg", where, path);
    if (cam.contains("width") && !cam.at("width").is_null())
        r.width = imageSize(cam.at("width"), where + ".width", path);
    if (cam.contains("height") && !cam.at("height").is_null())
        r.height = imageSize(cam.at("height"), where + ".height", path);
    if (cam.contains("affine")) {
        const Json& A = cam.at("affine");
        if (!A.is_array() || A.size() != 2)
            fileError(path, where + ".affine", "is not a 2 x 2 matrix");
        for (int i = 0; i < 2; ++i) {
            const std::vector<double> row = numbers(A[i], where + ".affine[" + std::to_string(i) + "]", path, 2);
            r.affine(i, 0) = row[0];
            r.affine(i, 1) = row[1];
        }
    }
    return r;
}

/** The lenses of a rig's entries {"rig": [{"name", "camera"}, ...]}. */
std::vector<LensRecord> rigLenses(const Json& root, const std::string& path)
{
    const Json& rig = member(root, "rig", "", path);
    if (!rig.is_array() || rig.empty())
        fileError(path, "rig", "is not a non-empty array of cameras");
    std::vector<LensRecord> cams;
    for (size_t i = 0; i < rig.size(); ++i) {
        const std::string where = "rig[" + std::to_string(i) + "]";
        LensRecord r = readCameraObject(member(rig[i], "camera", where, path), where + ".camera", path);
        if (rig[i].contains("name"))
            r.name = io::text(rig[i].at("name"), where + ".name", path);
        cams.push_back(r);
    }
    return cams;
}

Json parseObject(const std::string& text, const std::string& path)
{
    Json root = parseJson(text, path);
    if (!root.is_object())
        fileError(path, "", "is not a JSON object");
    return root;
}

std::vector<LensRecord> read(const std::string& text, const std::string& path)
{
    const Json root = parseObject(text, path);
    if (root.contains("camera"))
        return {readCameraObject(root.at("camera"), "camera", path)};
    return rigLenses(root, path);
}

Json cameraObject(const LensRecord& r)
{
    Json cam;
    cam["model"] = r.model;
    cam["params"] = r.params;
    cam["center"] = {r.center.x, r.center.y};
    cam["radius"] = r.radius;
    cam["fov_deg"] = r.fovDeg;
    cam["width"] = r.width;
    cam["height"] = r.height;
    if (r.affine != Matx22d::eye())
        cam["affine"] = {{r.affine(0, 0), r.affine(0, 1)}, {r.affine(1, 0), r.affine(1, 1)}};
    if (r.model == "division" || r.model == "equidistant") {
        cam["a"] = r.params.at(0);
        cam["b"] = r.model == "division" ? r.params.at(1) : 0.0;
        cam["scale"] = r.scale;
    }
    return cam;
}

std::string write(const LensRecord& r)
{
    Json root;
    root["camera"] = cameraObject(r);
    return root.dump(2) + "\n";
}

Matx33d rotationAt(const Json& obj, const std::string& key, const std::string& where, const std::string& path)
{
    const std::string keyPath = where + "." + key;
    const Json& R = member(obj, key, where, path);
    if (!R.is_array() || R.size() != 3)
        fileError(path, keyPath, "is not a 3 x 3 matrix");
    Matx33d M;
    for (int i = 0; i < 3; ++i) {
        const std::vector<double> row = numbers(R[i], keyPath + "[" + std::to_string(i) + "]", path, 3);
        for (int j = 0; j < 3; ++j)
            M(i, j) = row[j];
    }
    checkRotation(M, keyPath, path);
    return M;
}

/** A standard deviation: a number, or null for +inf (undetermined or unknown). */
double stdDevAt(const Json& obj, const char* key, const std::string& where, const std::string& path)
{
    const Json& v = member(obj, key, where, path);
    return v.is_null() ? std::numeric_limits<double>::infinity() : number(v, where + "." + key, path);
}

std::vector<RigRecord> readRig(const std::string& text, const std::string& path)
{
    const Json root = parseObject(text, path);
    if (!root.contains("rig")) {  // one camera: a rig of one
        RigRecord r;
        r.lens = read(text, path).at(0);
        return {r};
    }
    const std::vector<LensRecord> lenses = rigLenses(root, path);
    const Json& cams = root.at("rig");
    std::vector<RigRecord> rig;
    for (size_t i = 0; i < lenses.size(); ++i) {
        const std::string where = "rig[" + std::to_string(i) + "]";
        const Json& c = cams[i];
        RigRecord r;
        r.lens = lenses[i];
        if (r.lens.name.empty())
            r.lens.name = "cam" + std::to_string(i);
        r.R_cr = rotationAt(c, "R_cr", where, path);
        const std::vector<double> t = numbers(member(c, "t_cr", where, path), where + ".t_cr", path, 3);
        r.t_cr = Vec3d(t[0], t[1], t[2]);
        if (c.contains("extrinsic_known")) {
            if (!c.at("extrinsic_known").is_boolean())
                fileError(path, where + ".extrinsic_known", "is not true or false");
            r.extrinsicKnown = c.at("extrinsic_known").get<bool>();
        }
        if (c.contains("lens_std")) {
            r.hasStatistics = true;
            const Json& l = c.at("lens_std");
            r.fovStdDev = stdDevAt(l, "fov_deg", where + ".lens_std", path);
            r.rayAngleStdDev = stdDevAt(l, "ray_angle_deg", where + ".lens_std", path);
            const Json& e = member(c, "extrinsic_std", where, path);
            r.rotationStdDev = stdDevAt(e, "rotation_deg", where + ".extrinsic_std", path);
            r.translationDirectionStdDev = stdDevAt(e, "translation_direction_deg", where + ".extrinsic_std", path);
            const double inliers = numberAt(c, "inliers", where, path);
            if (inliers < 0 || inliers > 2e9 || inliers != std::floor(inliers))
                fileError(path, where + ".inliers", "is not a count");
            r.numInliers = static_cast<int>(inliers);
            r.finalRms = numberAt(c, "rms_px", where, path);
        }
        rig.push_back(r);
    }
    return rig;
}

/** A standard deviation, null where it is not finite. */
Json stdDevJson(double x)
{
    return std::isfinite(x) ? Json(x) : Json();
}

std::string writeRig(const std::vector<RigRecord>& rig)
{
    Json cams = Json::array();
    for (size_t i = 0; i < rig.size(); ++i) {
        const RigRecord& r = rig[i];
        Json c;
        c["name"] = r.lens.name.empty() ? "cam" + std::to_string(i) : r.lens.name;
        c["camera"] = cameraObject(r.lens);
        c["R_cr"] = Json::array();
        for (int k = 0; k < 3; ++k)
            c["R_cr"].push_back({r.R_cr(k, 0), r.R_cr(k, 1), r.R_cr(k, 2)});
        c["t_cr"] = {r.t_cr[0], r.t_cr[1], r.t_cr[2]};
        c["extrinsic_known"] = r.extrinsicKnown;
        if (r.hasStatistics) {
            c["lens_std"] = {{"fov_deg", stdDevJson(r.fovStdDev)}, {"ray_angle_deg", stdDevJson(r.rayAngleStdDev)}};
            c["extrinsic_std"] = {{"rotation_deg", stdDevJson(r.rotationStdDev)},
                                  {"translation_direction_deg", stdDevJson(r.translationDirectionStdDev)}};
            c["inliers"] = r.numInliers;
            c["rms_px"] = r.finalRms;
        }
        cams.push_back(c);
    }
    Json root;
    root["rig"] = cams;
    return root.dump(2) + "\n";
}

double held(const LensRecord&)
{
    return 180.0;
}

} // namespace

CameraFormat cvomniFormat()
{
    return {"cvomni", {}, detect, read, write, held, readRig, writeRig};
}

} // namespace io
} // namespace omni
} // namespace cv
