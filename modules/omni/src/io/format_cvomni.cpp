// cvomni's own files: calib.json and ground_truth.json ({"camera": {...}} or {"rig": [{"name", "camera"}]}),
// whose "camera" object is {"model", "params", "center", "radius", "fov_deg", "width", "height", "affine" (when
// not identity), and for division also "a", "b", "scale"}. Files written before the lens models have no "model"
// and no "params": they are division lenses {"a", "b", "scale", ...}.
#include "camera_format.hpp"
#include "json_fields.hpp"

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

std::vector<LensRecord> read(const std::string& text, const std::string& path)
{
    const Json root = parseJson(text, path);
    if (!root.is_object())
        fileError(path, "", "is not a JSON object");
    std::vector<LensRecord> cams;
    if (root.contains("camera")) {
        cams.push_back(readCameraObject(root.at("camera"), "camera", path));
    } else {
        const Json& rig = member(root, "rig", "", path);
        if (!rig.is_array() || rig.empty())
            fileError(path, "rig", "is not a non-empty array of cameras");
        for (size_t i = 0; i < rig.size(); ++i) {
            const std::string where = "rig[" + std::to_string(i) + "]";
            LensRecord r = readCameraObject(member(rig[i], "camera", where, path), where + ".camera", path);
            if (rig[i].contains("name"))
                r.name = io::text(rig[i].at("name"), where + ".name", path);
            cams.push_back(r);
        }
    }
    return cams;
}

std::string write(const LensRecord& r)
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
    Json root;
    root["camera"] = cam;
    return root.dump(2) + "\n";
}

double held(const LensRecord&)
{
    return 180.0;
}

} // namespace

CameraFormat cvomniFormat()
{
    return {"cvomni", {}, detect, read, write, held};
}

} // namespace io
} // namespace omni
} // namespace cv
