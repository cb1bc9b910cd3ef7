#include "rig.hpp"
#include "image_limits.hpp"

#include <opencv2/omni/lens.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

namespace fs = std::filesystem;

namespace cvomni {
namespace render {

Pose RigCamera::pose(const Pose& rig) const
{
    Pose p;
    p.R_cw = R_cr * rig.R_cw;
    p.t_cw = R_cr * rig.t_cw + t_cr;
    return p;
}

cv::Vec3d Rig::centre() const
{
    cv::Vec3d c(0, 0, 0);
    for (const RigCamera& cam : cameras)
        c += cam.centerInRig();
    return c * (1.0 / double(cameras.size()));
}

Pose Rig::poseAt(const Pose& motion) const
{
    Pose p = motion;
    p.t_cw = motion.t_cw + centre();
    return p;
}

namespace {

nlohmann::json matJson(const cv::Matx33d& R)
{
    return {{R(0, 0), R(0, 1), R(0, 2)}, {R(1, 0), R(1, 1), R(1, 2)}, {R(2, 0), R(2, 1), R(2, 2)}};
}

nlohmann::json vecJson(const cv::Vec3d& v) { return {v[0], v[1], v[2]}; }

/** Rotation about the vertical (y) by a multiple of 90 degrees, exactly: (x, y, z) -> (c x + s z, y, -s x + c z). */
cv::Matx33d quarterTurnsY(int k)
{
    const int c[4] = {1, 0, -1, 0}, s[4] = {0, 1, 0, -1};
    const int i = ((k % 4) + 4) % 4;
    return cv::Matx33d(c[i], 0, s[i], 0, 1, 0, -s[i], 0, c[i]);
}

/** A camera whose optical centre is C (rig frame) and whose camera-to-rig rotation is R_rc. */
RigCamera placeCamera(const std::string& name, const RenderCamera& cam, const cv::Matx33d& R_rc, const cv::Vec3d& C)
{
    RigCamera rc{name, cam};
    rc.R_cr = R_rc.t();
    rc.t_cr = -(rc.R_cr * C);
    return rc;
}

BodyBox box(const cv::Matx33d& R, const cv::Vec3d& centre, const cv::Vec3d& size)
{
    BodyBox b;
    b.R = R;
    b.center = centre;
    b.size = size;
    return b;
}

Rig ring4(const RenderCamera& cam)
{
    // Hub-centred coordinates h, then shifted into the rig frame (camera 0 at h = (0, 0, 0.08)).
    const double r = 0.08;
    const cv::Vec3d hub(0, 0, -r);
    Rig rig;
    rig.source = "ring4";
    for (int k = 0; k < 4; ++k) {
        const cv::Matx33d R = quarterTurnsY(k);
        const cv::Vec3d axis(R(0, 2), R(1, 2), R(2, 2));
        rig.cameras.push_back(placeCamera(cv::format("cam%d", k), cam, R, hub + r * axis));
        // The housing: 4 x 4 cm, from the hub's face (6 cm) to 8 mm behind the optical centre.
        rig.body.push_back(box(R, hub + 0.066 * axis, cv::Vec3d(0.04, 0.04, 0.012)));
    }
    rig.body.insert(rig.body.begin(), box(cv::Matx33d::eye(), hub, cv::Vec3d(0.12, 0.16, 0.12)));
    return rig;
}

Rig dual(const RenderCamera& cam)
{
    const double half = 0.015;
    const cv::Vec3d mid(0, 0, -half);
    Rig rig;
    rig.source = "dual";
    rig.cameras.push_back(placeCamera("cam0", cam, cv::Matx33d::eye(), mid + cv::Vec3d(0, 0, half)));
    rig.cameras.push_back(placeCamera("cam1", cam, quarterTurnsY(2), mid - cv::Vec3d(0, 0, half)));
    // The body between the lenses, 1.6 cm thick (each lens stands 7 mm proud of it), reaching 12 cm down as a
    // handle: the lenses see it at the bottom of their rims.
    rig.body.push_back(box(cv::Matx33d::eye(), mid + cv::Vec3d(0, 0.045, 0), cv::Vec3d(0.05, 0.15, 0.016)));
    return rig;
}

// ---- rig files ----

struct RigFileError {
    std::string file;
    [[noreturn]] void fail(const std::string& where, const std::string& what) const
    {
        CV_Error(cv::Error::StsBadArg, "rig file " + file + ": " + where + (where.empty() ? "" : ": ") + what);
    }

    double number(const nlohmann::json& j, const std::string& key, const std::string& where) const
    {
        const nlohmann::json& v = j.at(key);
        if (!v.is_number())
            fail(where, "\"" + key + "\" must be a number (got " + v.dump() + ")");
        const double x = v.get<double>();
        if (!std::isfinite(x))
            fail(where, "\"" + key + "\" must be finite");
        return x;
    }

    int integer(const nlohmann::json& j, const std::string& key, const std::string& where) const
    {
        const nlohmann::json& v = j.at(key);
        if (!v.is_number_integer() || v.get<long long>() < 1 || v.get<long long>() > 32768)
            fail(where, "\"" + key + "\" must be an integer in 1..32768 (got " + v.dump() + ")");
        return int(v.get<long long>());
    }

    std::vector<double> numbers(const nlohmann::json& j, const std::string& key, size_t n,
                                const std::string& where) const
    {
        const nlohmann::json& v = j.at(key);
        const std::string want = n ? cv::format("a list of %d numbers", int(n)) : std::string("a list of numbers");
        if (!v.is_array() || (n && v.size() != n) || v.empty())
            fail(where, "\"" + key + "\" must be " + want + " (got " + v.dump() + ")");
        std::vector<double> out;
        for (const auto& x : v) {
            if (!x.is_number() || !std::isfinite(x.get<double>()))
                fail(where, "\"" + key + "\" must be " + want + " of finite numbers (got " + v.dump() + ")");
            out.push_back(x.get<double>());
        }
        return out;
    }

    cv::Matx33d rotation(const nlohmann::json& j, const std::string& key, const std::string& where) const
    {
        const nlohmann::json& v = j.at(key);
        const std::string want = "\"" + key + "\" must be a 3 x 3 rotation matrix, a list of 3 rows of 3 numbers";
        if (!v.is_array() || v.size() != 3)
            fail(where, want + " (got " + v.dump() + ")");
        cv::Matx33d R;
        for (int r = 0; r < 3; ++r) {
            if (!v[r].is_array() || v[r].size() != 3)
                fail(where, want + " (got " + v.dump() + ")");
            for (int c = 0; c < 3; ++c) {
                if (!v[r][c].is_number() || !std::isfinite(v[r][c].get<double>()))
                    fail(where, want + " (got " + v.dump() + ")");
                R(r, c) = v[r][c].get<double>();
            }
        }
        const double off = cv::norm(R.t() * R - cv::Matx33d::eye(), cv::NORM_INF);
        if (off > 1e-6 || cv::determinant(R) < 0)
            fail(where, cv::format("\"%s\" is not a rotation (|R^T R - I| = %.3g, det = %.6g; it must be "
                                   "orthonormal to 1e-6 with det +1)", key.c_str(), off, cv::determinant(R)));
        return R;
    }

    void onlyKeys(const nlohmann::json& j, const std::set<std::string>& keys, const std::string& where) const
    {
        for (const auto& kv : j.items())
            if (!keys.count(kv.key())) {
                std::string list;
                for (const std::string& k : keys)
                    list += (list.empty() ? "" : ", ") + k;
                fail(where, "unknown key \"" + kv.key() + "\" (expected " + list + ")");
            }
    }
};

void checkName(const RigFileError& e, const std::string& name, const std::string& where)
{
    bool ok = !name.empty() && name.size() <= 64 && name[0] != '.' && name.find("__") == std::string::npos;
    for (char c : name)
        ok = ok && (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.');
    if (!ok)
        e.fail(where, "\"name\" '" + name + "' must be 1 to 64 letters, digits, '_', '-' or '.', not start with '.' "
                      "and not contain \"__\" (it names the camera's folders and correspondence files)");
}

/** A division / equidistant camera with its a as given (and b, radius, centre of s): the field of view follows,
2 theta(radius) (OmniCamera::theta). */
RenderCamera lensOfA(const RenderSettings& s, double a)
{
    const double R = std::isnan(s.radius) ? 0.48 * std::min(s.width, s.height) : s.radius;
    const cv::Point2d c = s.center.x >= 0 && s.center.y >= 0 ? s.center : cv::Point2d(0.5 * s.width, 0.5 * s.height);
    cv::omni::OmniCamera lens(a, s.b, c, R, 180.0); // the lens checked, then its own view angle
    lens.fov = 2 * lens.theta(R) * 180.0 / CV_PI;
    lens.validate();
    lens.model = s.model;
    lens.width = s.width;
    lens.height = s.height;
    RenderCamera cam(lens);
    if (s.affine != cv::Matx22d::eye())
        cam.setAffine(s.affine);
    return cam;
}

/** The lens of one camera of a rig file (render/README.md, "Rigs"). */
RenderCamera fileCamera(const RigFileError& e, const nlohmann::json& j, const RenderSettings& defaults,
                        const fs::path& dir, const std::string& where)
{
    RenderSettings s = defaults;
    s.model = "division";
    s.params.clear();
    s.lensFile.clear();
    s.b = 0;
    s.radius = std::nan("");
    s.center = cv::Point2d(-1, -1);
    s.affine = cv::Matx22d::eye();
    s.fovGiven = j.contains("fov");
    if (j.contains("width")) s.width = e.integer(j, "width", where);
    if (j.contains("height")) s.height = e.integer(j, "height", where);
    if (j.contains("fov")) s.fov = e.number(j, "fov", where);
    if (j.contains("radius")) s.radius = e.number(j, "radius", where);
    if (j.contains("b")) s.b = e.number(j, "b", where);
    if (j.contains("center")) {
        const std::vector<double> c = e.numbers(j, "center", 2, where);
        s.center = cv::Point2d(c[0], c[1]);
    }
    if (j.contains("affine")) {
        const std::vector<double> a = e.numbers(j, "affine", 4, where);
        s.affine = cv::Matx22d(a[0], a[1], a[2], a[3]);
    }
    if (j.contains("model")) {
        if (!j["model"].is_string())
            e.fail(where, "\"model\" must be a string (got " + j["model"].dump() + ")");
        s.model = j["model"].get<std::string>();
    }
    const std::vector<std::string> lensModels = cv::omni::lensModelNames();
    const bool known = s.model == "pinhole" || s.model == "equirect" ||
                       std::find(lensModels.begin(), lensModels.end(), s.model) != lensModels.end();
    if (!known) {
        std::string list = "pinhole, equirect";
        for (const std::string& m : lensModels)
            list += ", " + m;
        e.fail(where, "\"model\" '" + s.model + "' is not a model the renderer knows (" + list + ")");
    }
    const bool paper = s.model == "division" || s.model == "equidistant";
    const bool hasParams = !paper && s.model != "pinhole" && s.model != "equirect";
    if (j.contains("params")) {
        if (!hasParams)
            e.fail(where, "\"params\" is for the lens models kb, ds, eucm, mei, ocam and radial_poly; \"model\" " +
                              s.model + " takes \"fov\" (or \"a\"), \"radius\" and \"b\"");
        s.params = e.numbers(j, "params", 0, where);
    } else if (hasParams) {
        std::string names;
        for (const std::string& n : cv::omni::lensModelParamNames(s.model))
            names += (names.empty() ? "" : ",") + n;
        e.fail(where, "\"model\" " + s.model + " needs \"params\" [" + names + "]");
    }
    if (j.contains("a") && !paper)
        e.fail(where, "\"a\" is a parameter of the division and equidistant models, not of " + s.model);
    if (j.contains("lens")) {
        for (const char* k : {"model", "params", "a", "b", "fov", "radius", "center", "affine"})
            if (j.contains(k))
                e.fail(where, std::string("\"lens\" names a camera file; \"") + k + "\" cannot be given with it");
        if (!j["lens"].is_string() || j["lens"].get<std::string>().empty())
            e.fail(where, "\"lens\" must be the path of a camera file (got " + j["lens"].dump() + ")");
        const fs::path p(j["lens"].get<std::string>());
        s.lensFile = (p.is_absolute() ? p : dir / p).string();
    }
    if (paper && !j.contains("lens") && !j.contains("fov") && !j.contains("a"))
        e.fail(where, "the " + s.model + " model needs \"fov\" (degrees at \"radius\") or \"a\"");
    try {
        if (j.contains("a")) {
            if (j.contains("fov"))
                e.fail(where, "give \"a\" or \"fov\", not both (the field of view follows from a, b and radius)");
            if (s.model == "equidistant" && s.b != 0)
                e.fail(where, "the equidistant model has b = 0; use \"model\": \"division\"");
            return lensOfA(s, e.number(j, "a", where));
        }
        return s.camera();
    } catch (const cv::Exception& ex) {
        if (ex.err.rfind("rig file ", 0) == 0)
            throw;
        e.fail(where, ex.err);
    }
}

/** The "body" of a rig file: boxes in the rig frame, none of which may hold an optical centre. */
std::vector<BodyBox> readBody(const RigFileError& e, const nlohmann::json& body, const std::vector<RigCamera>& cameras)
{
    if (!body.is_array())
        e.fail("", "\"body\" must be a list of boxes {\"center\", \"size\", \"R\"} (rig frame, metres)");
    std::vector<BodyBox> out;
    for (size_t k = 0; k < body.size(); ++k) {
        const std::string where = cv::format("body box %d", int(k));
        const nlohmann::json& j = body[k];
        if (!j.is_object())
            e.fail(where, "must be an object {\"center\", \"size\", \"R\"} (got " + j.dump() + ")");
        e.onlyKeys(j, {"center", "size", "R"}, where);
        if (!j.contains("center") || !j.contains("size"))
            e.fail(where, "needs \"center\" and \"size\" (metres, rig frame)");
        const std::vector<double> c = e.numbers(j, "center", 3, where), sz = e.numbers(j, "size", 3, where);
        for (double v : sz)
            if (!(v > 0 && v < 100))
                e.fail(where, "\"size\" must be three lengths in (0, 100) metres");
        const BodyBox b = box(j.contains("R") ? e.rotation(j, "R", where) : cv::Matx33d::eye(),
                              cv::Vec3d(c[0], c[1], c[2]), cv::Vec3d(sz[0], sz[1], sz[2]));
        for (const RigCamera& cam : cameras) {
            const cv::Vec3d local = b.R.t() * (cam.centerInRig() - b.center);
            bool inside = true;
            for (int i = 0; i < 3; ++i)
                inside = inside && std::abs(local[i]) < 0.5 * b.size[i];
            if (inside)
                e.fail(where, "camera '" + cam.name + "' has its optical centre inside this box (it would see "
                              "nothing else)");
        }
        out.push_back(b);
    }
    return out;
}

Rig readRigFile(const std::string& path, const RenderSettings& defaults)
{
    const RigFileError e{path};
    std::error_code ec;
    if (!fs::is_regular_file(path, ec))
        CV_Error(cv::Error::StsBadArg, "rig file " + path + " does not exist (--rig takes ring4, dual or a rig file "
                                       "FILE.json)");
    const std::vector<unsigned char> bytes = tools::readFileBytes(path, uint64_t(1) << 24);
    nlohmann::json root;
    try {
        root = nlohmann::json::parse(bytes.begin(), bytes.end());
    } catch (const nlohmann::json::exception& ex) {
        e.fail("", std::string("not valid JSON (") + ex.what() + ")");
    }
    nlohmann::json cams;
    Rig rig;
    rig.source = path;
    bool hasBody = false;
    nlohmann::json body;
    if (root.is_array()) {
        cams = root;
    } else if (root.is_object()) {
        e.onlyKeys(root, {"cameras", "body"}, "");
        if (!root.contains("cameras"))
            e.fail("", "no \"cameras\" (a list of cameras, each with a name, its lens, R_cr and t_cr)");
        cams = root["cameras"];
        hasBody = root.contains("body");
        if (hasBody)
            body = root["body"];
    } else {
        e.fail("", "expected an object {\"cameras\": [...], \"body\": [...]} or a list of cameras");
    }
    if (!cams.is_array() || cams.empty())
        e.fail("", "\"cameras\" must be a non-empty list of cameras");
    if (cams.size() > 64)
        e.fail("", cv::format("%d cameras: at most 64", int(cams.size())));
    const fs::path dir = fs::path(path).has_parent_path() ? fs::path(path).parent_path() : fs::path(".");
    std::set<std::string> names;
    for (size_t i = 0; i < cams.size(); ++i) {
        const nlohmann::json& j = cams[i];
        std::string where = cv::format("camera %d", int(i));
        if (!j.is_object())
            e.fail(where, "must be an object (got " + j.dump() + ")");
        if (!j.contains("name") || !j["name"].is_string())
            e.fail(where, "needs a \"name\" (a string)");
        const std::string name = j["name"].get<std::string>();
        checkName(e, name, where);
        where = "camera '" + name + "'";
        e.onlyKeys(j, {"name", "lens", "model", "params", "a", "b", "fov", "radius", "center", "width", "height",
                       "affine", "R_cr", "t_cr"}, where);
        if (!names.insert(name).second)
            e.fail(where, "the name is used twice");
        RigCamera cam{name, fileCamera(e, j, defaults, dir, where)};
        if (j.contains("R_cr")) cam.R_cr = e.rotation(j, "R_cr", where);
        if (j.contains("t_cr")) {
            const std::vector<double> t = e.numbers(j, "t_cr", 3, where);
            cam.t_cr = cv::Vec3d(t[0], t[1], t[2]);
        }
        rig.cameras.push_back(cam);
    }
    std::sort(rig.cameras.begin(), rig.cameras.end(),
              [](const RigCamera& a, const RigCamera& b) { return a.name < b.name; });
    const RigCamera& first = rig.cameras[0];
    if (cv::norm(first.R_cr - cv::Matx33d::eye(), cv::NORM_INF) > 1e-12 || cv::norm(first.t_cr) > 0)
        e.fail("camera '" + first.name + "'", "the first camera in name order is the rig frame: its \"R_cr\" must be "
                                              "the identity and its \"t_cr\" zero (or left out)");
    for (size_t a = 0; a < rig.cameras.size(); ++a)
        for (size_t b = a + 1; b < rig.cameras.size(); ++b)
            if (cv::norm(rig.cameras[a].centerInRig() - rig.cameras[b].centerInRig()) < 1e-3)
                e.fail("cameras '" + rig.cameras[a].name + "' and '" + rig.cameras[b].name + "'",
                       "their optical centres are less than 1 mm apart (\"t_cr\")");
    if (hasBody)
        rig.body = readBody(e, body, rig.cameras);
    return rig;
}

} // namespace

double rigDefaultFov(const std::string& spec)
{
    return spec == "ring4" ? 220.0 : spec == "dual" ? 200.0 : 0.0;
}

Rig makeRig(const std::string& spec, const RenderSettings& lens)
{
    if (spec == "ring4" || spec == "dual") {
        RenderSettings s = lens;
        if (!s.fovGiven)
            s.fov = rigDefaultFov(spec);
        const RenderCamera cam = s.camera();
        return spec == "ring4" ? ring4(cam) : dual(cam);
    }
    return readRigFile(spec, lens);
}

nlohmann::json Rig::bodyJson() const
{
    nlohmann::json boxes = nlohmann::json::array();
    for (const BodyBox& b : body)
        boxes.push_back({{"center", vecJson(b.center)}, {"size", vecJson(b.size)}, {"R", matJson(b.R)}});
    return {{"boxes", boxes},
            {"note", "rig frame, metres: a box spans [-size/2, size/2] along its axes, X_rig = R X_box + center"}};
}

} // namespace render
} // namespace cvomni
