// readCamera for cvomni's own files: calib.json (omni_calibrate) and ground_truth.json (omni_render).
#include "opencv2/omni/io.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <sstream>

namespace cv {
namespace omni {

namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& path, const std::string& what)
{
    CV_Error(Error::StsParseError, format("%s: %s", path.c_str(), what.c_str()));
}

double number(const json& o, const char* key, const std::string& path, const std::string& where)
{
    if (!o.contains(key))
        fail(path, format("%s has no \"%s\"", where.c_str(), key));
    const json& v = o.at(key);
    if (!v.is_number())
        fail(path, format("%s.%s must be a number", where.c_str(), key));
    const double x = v.get<double>();
    if (!std::isfinite(x))
        fail(path, format("%s.%s must be finite", where.c_str(), key));
    return x;
}

std::vector<double> numbers(const json& v, const std::string& path, const std::string& where, size_t count = 0)
{
    if (!v.is_array() || (count && v.size() != count))
        fail(path, count ? format("%s must be an array of %d numbers", where.c_str(), static_cast<int>(count))
                         : format("%s must be an array of numbers", where.c_str()));
    std::vector<double> out;
    for (size_t k = 0; k < v.size(); ++k) {
        if (!v[k].is_number() || !std::isfinite(v[k].get<double>()))
            fail(path, format("%s[%d] must be a finite number", where.c_str(), static_cast<int>(k)));
        out.push_back(v[k].get<double>());
    }
    return out;
}

OmniCamera cameraFromJson(const json& c, const std::string& path, const std::string& where)
{
    if (!c.is_object())
        fail(path, where + " must be an object");
    OmniCamera cam;
    if (c.contains("model")) {
        if (!c["model"].is_string())
            fail(path, where + ".model must be a string");
        cam.model = c["model"].get<std::string>();
    }
    if (cam.model == "pinhole" || cam.model == "equirect")
        fail(path, format("%s.model is \"%s\": a render-only projection, not a lens", where.c_str(), cam.model.c_str()));
    if (!c.contains("center"))
        fail(path, where + " has no \"center\"");
    const std::vector<double> ctr = numbers(c["center"], path, where + ".center", 2);
    cam.center = Point2d(ctr[0], ctr[1]);
    cam.radius = number(c, "radius", path, where);
    cam.fov = number(c, "fov_deg", path, where);
    if (c.contains("width"))
        cam.width = static_cast<int>(number(c, "width", path, where));
    if (c.contains("height"))
        cam.height = static_cast<int>(number(c, "height", path, where));
    if (c.contains("affine")) {
        const json& A = c["affine"];
        if (!A.is_array() || A.size() != 2)
            fail(path, where + ".affine must be a 2x2 array");
        const std::vector<double> r0 = numbers(A[0], path, where + ".affine[0]", 2);
        const std::vector<double> r1 = numbers(A[1], path, where + ".affine[1]", 2);
        cam.affine = Matx22d(r0[0], r0[1], r1[0], r1[1]);
    }
    if (cam.model == "division" || cam.model == "equidistant") {
        cam.a = number(c, "a", path, where);
        cam.b = cam.model == "division" ? number(c, "b", path, where) : 0.0;
        cam.scale = c.contains("scale") ? number(c, "scale", path, where) : 1000.0;
    } else {
        if (!c.contains("params"))
            fail(path, where + " has no \"params\"");
        cam.params = numbers(c["params"], path, where + ".params");
    }
    try {
        cam.validate();
    } catch (const cv::Exception& e) {
        fail(path, where + " is not a valid camera: " + e.err);
    }
    return cam;
}

} // namespace

OmniCamera readCamera(const std::string& path, const std::string& format, int index)
{
    if (!format.empty() && format != "cvomni")
        CV_Error(Error::StsBadArg, cv::format("readCamera: unknown format '%s' (known: cvomni)", format.c_str()));
    if (index < 0)
        CV_Error(Error::StsBadArg, cv::format("readCamera: index must be >= 0 (got %d)", index));
    std::ifstream in(path, std::ios::binary);
    if (!in)
        CV_Error(Error::StsError, cv::format("%s: cannot open the file", path.c_str()));
    std::stringstream ss;
    ss << in.rdbuf();
    json j;
    try {
        j = json::parse(ss.str());
    } catch (const json::exception& e) {
        fail(path, std::string("not valid JSON (") + e.what() + ")");
    }
    if (!j.is_object())
        fail(path, "the top level must be a JSON object");
    if (j.contains("rig")) {
        const json& rig = j["rig"];
        if (!rig.is_array() || rig.empty())
            fail(path, "\"rig\" must be a non-empty array of cameras");
        if (index >= static_cast<int>(rig.size()))
            fail(path, cv::format("index %d is past the rig's %d cameras", index, static_cast<int>(rig.size())));
        if (!rig[index].is_object() || !rig[index].contains("camera"))
            fail(path, cv::format("rig[%d] has no \"camera\"", index));
        return cameraFromJson(rig[index]["camera"], path, cv::format("rig[%d].camera", index));
    }
    if (!j.contains("camera"))
        fail(path, "no \"camera\" object (a calib.json or ground_truth.json of cvomni)");
    if (index != 0)
        fail(path, cv::format("index %d: the file holds one camera", index));
    return cameraFromJson(j["camera"], path, "camera");
}

} // namespace omni
} // namespace cv
