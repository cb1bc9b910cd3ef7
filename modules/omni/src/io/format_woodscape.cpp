// WoodScape's calibration JSON (calibration/<name>.json of the dataset, read by read_cam_from_json in its
// scripts/calibration/projection.py):
//   {"extrinsic": {"quaternion": [x, y, z, w], "translation": [x, y, z]},
//    "intrinsic": {"aspect_ratio", "cx_offset", "cy_offset", "height", "k1", "k2", "k3", "k4",
//                  "model": "radial_poly", "poly_order": 4, "width"},
//    "name"}
// projection.py maps theta to rho = k1 theta + k2 theta^2 + k3 theta^3 + k4 theta^4 (pixels), then
// (u, v) = (rho cos phi, aspect_ratio rho sin phi) + (width / 2 + cx_offset - 0.5, height / 2 + cy_offset - 0.5)
// with pixel centres at integers: in cvomni's convention (+0.5) the principal point is (width / 2 + cx_offset,
// height / 2 + cy_offset), so the file's numbers are cvomni's radial_poly params [k1, k2, k3, k4, cx_offset,
// cy_offset, aspect_ratio] as they stand. A single camera is written with the identity extrinsic.
#include "camera_format.hpp"
#include "json_fields.hpp"

namespace cv {
namespace omni {
namespace io {
namespace {

bool detect(const std::string& text)
{
    return jsonHasMember(text, "intrinsic");
}

std::vector<LensRecord> read(const std::string& text, const std::string& path)
{
    const Json root = parseJson(text, path);
    const Json& in = member(root, "intrinsic", "", path);
    const std::string model = io::text(member(in, "model", "intrinsic", path), "intrinsic.model", path);
    if (model != "radial_poly")
        fileError(path, "intrinsic.model", "'" + model + "' is not WoodScape's radial_poly");
    if (in.contains("poly_order")) {
        const double order = numberAt(in, "poly_order", "intrinsic", path);
        if (order != 4)
            fileError(path, "intrinsic.poly_order", "must be 4 (k1 .. k4)");
    }
    LensRecord r;
    r.model = "radial_poly";
    for (const char* k : {"k1", "k2", "k3", "k4", "cx_offset", "cy_offset", "aspect_ratio"})
        r.params.push_back(numberAt(in, k, "intrinsic", path));
    r.width = imageSize(member(in, "width", "intrinsic", path), "intrinsic.width", path);
    r.height = imageSize(member(in, "height", "intrinsic", path), "intrinsic.height", path);
    if (r.width == 0 || r.height == 0)
        fileError(path, "intrinsic.width", "radial_poly needs the image size (its principal point is relative to it)");
    if (root.contains("name") && root.at("name").is_string())
        r.name = root.at("name").get<std::string>();
    return {r};
}

std::string write(const LensRecord& r)
{
    CV_Assert(r.model == "radial_poly" && r.params.size() == 7);
    const std::vector<double>& p = r.params;
    Json ext;
    ext["quaternion"] = {0.0, 0.0, 0.0, 1.0};
    ext["translation"] = {0.0, 0.0, 0.0};
    Json in;
    in["aspect_ratio"] = p[6];
    in["cx_offset"] = p[4];
    in["cy_offset"] = p[5];
    in["height"] = static_cast<double>(r.height);
    in["k1"] = p[0];
    in["k2"] = p[1];
    in["k3"] = p[2];
    in["k4"] = p[3];
    in["model"] = "radial_poly";
    in["poly_order"] = 4;
    in["width"] = static_cast<double>(r.width);
    Json root;
    root["extrinsic"] = ext;
    root["intrinsic"] = in;
    root["name"] = r.name.empty() ? "cam0" : r.name;
    return root.dump(4) + "\n";
}

double held(const LensRecord&)
{
    return 180.0;
}

} // namespace

CameraFormat woodscapeFormat()
{
    return {"woodscape", {"radial_poly"}, detect, read, write, held};
}

} // namespace io
} // namespace omni
} // namespace cv
