// Kalibr's camchain YAML (kalibr_calibrate_cameras' camchain-*.yaml): one block per camera, cam0, cam1, ...,
// with the keys in the order yaml.dump writes them (sorted): T_cn_cnm1 (from cam1 on: the 4 x 4 rigid motion from
// camera n-1 to camera n, X_n = T_cn_cnm1 X_n-1), cam_overlaps, camera_model, distortion_coeffs, distortion_model,
// intrinsics, resolution, rostopic. A rig is written relative to cam0 (the chain's base; Kalibr has no other rig
// frame), with cam_overlaps the cameras whose view cones meet. Kalibr's pixel centres are at integer coordinates (OpenCV's corner detector): cu, cv are cvomni's minus
// 0.5. The camera/distortion pairs cvomni holds, with Kalibr's intrinsics order:
//   omni + radtan       [xi, fu, fv, pu, pv], [k1, k2, r1, r2]  -> mei (s = 0; a skew is not written)
//   ds + none           [xi, alpha, fu, fv, pu, pv]              -> ds
//   eucm + none         [alpha, beta, fu, fv, pu, pv]            -> eucm
//   pinhole + equidistant [fu, fv, pu, pv], [k1, k2, k3, k4]     -> kb (a pinhole projection first: rays in front
//                                                                  of the camera only, below 90 degrees)
#include "camera_format.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>

namespace cv {
namespace omni {
namespace io {
namespace {

bool detect(const std::string& text)
{
    // A camchain: a YAML mapping whose first camera block is cam0.
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#' || line[0] == '%' || line.rfind("---", 0) == 0)
            continue;
        return line.rfind("cam0:", 0) == 0;
    }
    return false;
}

// Kalibr writes its YAML with PyYAML (yaml.dump): block sequences at the indentation of their key ("  T_cn_cnm1:\n
//  - [..]"), long flow lists wrapped over lines. OpenCV's FileStorage reads neither, so the camchain subset is read
// here: top-level "camN:" blocks of "key: value" lines, the value a scalar, a flow list [a, b, ...] (possibly over
// several lines), or a block sequence of flow lists.
struct YamlValue {
    std::string scalar;
    std::vector<YamlValue> list;
    bool isList = false;
};

using YamlBlock = std::vector<std::pair<std::string, YamlValue>>;

std::string trim(const std::string& s)
{
    const size_t a = s.find_first_not_of(" \t\r");
    if (a == std::string::npos)
        return std::string();
    const size_t b = s.find_last_not_of(" \t\r");
    return s.substr(a, b - a + 1);
}

/** A flow value ([a, [b, c]] or a scalar) from text; pos advances past it. */
YamlValue parseFlow(const std::string& t, size_t& pos, const std::string& key, const std::string& path)
{
    while (pos < t.size() && std::isspace(static_cast<unsigned char>(t[pos])))
        ++pos;
    YamlValue v;
    if (pos < t.size() && t[pos] == '[') {
        v.isList = true;
        ++pos;
        while (true) {
            while (pos < t.size() && std::isspace(static_cast<unsigned char>(t[pos])))
                ++pos;
            if (pos >= t.size())
                fileError(path, key, "a list is not closed (']' missing)");
            if (t[pos] == ']') {
                ++pos;
                break;
            }
            v.list.push_back(parseFlow(t, pos, key, path));
            while (pos < t.size() && std::isspace(static_cast<unsigned char>(t[pos])))
                ++pos;
            if (pos < t.size() && t[pos] == ',')
                ++pos;
            else if (pos < t.size() && t[pos] != ']')
                fileError(path, key, "a list item is not followed by ',' or ']'");
        }
        return v;
    }
    const size_t end = t.find_first_of(",]", pos);
    v.scalar = trim(t.substr(pos, end == std::string::npos ? std::string::npos : end - pos));
    pos = end == std::string::npos ? t.size() : end;
    return v;
}

int bracketDepth(const std::string& s)
{
    int d = 0;
    for (char c : s)
        d += c == '[' ? 1 : c == ']' ? -1 : 0;
    return d;
}

/** The camN blocks of a camchain, in file order. */
std::vector<std::pair<std::string, YamlBlock>> parseCamchain(const std::string& text, const std::string& path)
{
    std::vector<std::string> lines;
    {
        std::istringstream in(text);
        std::string line;
        while (std::getline(in, line)) {
            const size_t hash = line.find(" #");
            if (hash != std::string::npos)
                line = line.substr(0, hash);
            if (!line.empty() && line[0] == '#')
                continue;
            if (!line.empty() && line.back() == '\r')
                line.pop_back();
            if (trim(line).empty() || line[0] == '%' || line.rfind("---", 0) == 0)
                continue;
            lines.push_back(line);
        }
    }
    std::vector<std::pair<std::string, YamlBlock>> blocks;
    for (size_t i = 0; i < lines.size();) {
        const std::string& l = lines[i];
        if (!std::isspace(static_cast<unsigned char>(l[0]))) {
            const std::string t = trim(l);
            if (t.empty() || t.back() != ':')
                fileError(path, t.substr(0, t.find(':')), "is not a camera block ('camN:' on a line of its own)");
            blocks.emplace_back(t.substr(0, t.size() - 1), YamlBlock());
            ++i;
            continue;
        }
        if (blocks.empty())
            fileError(path, "", "an indented line before the first camera block");
        const std::string t = trim(l);
        if (t.rfind("- ", 0) == 0)
            fileError(path, blocks.back().first, "a list item without its key");
        const size_t colon = t.find(':');
        if (colon == std::string::npos)
            fileError(path, blocks.back().first, "'" + t + "' is not 'key: value'");
        const std::string key = t.substr(0, colon);
        const std::string keyPath = blocks.back().first + "." + key;
        std::string rest = trim(t.substr(colon + 1));
        ++i;
        YamlValue v;
        if (rest.empty()) {
            // A block sequence of flow values.
            v.isList = true;
            while (i < lines.size() && trim(lines[i]).rfind("-", 0) == 0) {
                std::string item = trim(trim(lines[i]).substr(1));
                ++i;
                while (bracketDepth(item) > 0 && i < lines.size())
                    item += " " + trim(lines[i++]);
                size_t pos = 0;
                v.list.push_back(parseFlow(item, pos, keyPath, path));
            }
        } else {
            while (bracketDepth(rest) > 0 && i < lines.size() && std::isspace(static_cast<unsigned char>(lines[i][0])) &&
                   trim(lines[i]).find(": ") == std::string::npos)
                rest += " " + trim(lines[i++]);
            size_t pos = 0;
            v = parseFlow(rest, pos, keyPath, path);
        }
        blocks.back().second.emplace_back(key, v);
    }
    return blocks;
}

const YamlValue* find(const YamlBlock& b, const std::string& key)
{
    for (const auto& kv : b)
        if (kv.first == key)
            return &kv.second;
    return nullptr;
}

double scalarNumber(const YamlValue& v, const std::string& key, const std::string& path)
{
    if (v.isList)
        fileError(path, key, "is a list, not a number");
    std::string lower = v.scalar;
    for (char& c : lower)
        c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (lower == ".nan" || lower == ".inf" || lower == "+.inf" || lower == "-.inf")  // YAML's non-finite numbers
        fileError(path, key, "'" + v.scalar + "' is not finite");
    char* end = nullptr;
    const double x = std::strtod(v.scalar.c_str(), &end);
    if (v.scalar.empty() || *end != '\0')
        fileError(path, key, "'" + v.scalar + "' is not a number");
    if (!std::isfinite(x))
        fileError(path, key, "'" + v.scalar + "' is not finite");
    return x;
}

std::vector<double> readNumbers(const YamlBlock& b, const std::string& cam, const std::string& key,
                                const std::string& path)
{
    const std::string keyPath = cam + "." + key;
    const YamlValue* v = find(b, key);
    if (!v)
        fileError(path, keyPath, "missing");
    if (!v->isList)
        fileError(path, keyPath, "is not a list of numbers");
    std::vector<double> out;
    for (size_t i = 0; i < v->list.size(); ++i)
        out.push_back(scalarNumber(v->list[i], keyPath + "[" + std::to_string(i) + "]", path));
    return out;
}

std::string readString(const YamlBlock& b, const std::string& cam, const std::string& key, const std::string& path)
{
    const YamlValue* v = find(b, key);
    if (!v)
        fileError(path, cam + "." + key, "missing");
    if (v->isList || v->scalar.empty())
        fileError(path, cam + "." + key, "is not a name");
    std::string s = v->scalar;
    if (s.size() >= 2 && (s[0] == '\'' || s[0] == '"') && s.back() == s[0])
        s = s.substr(1, s.size() - 2);
    return s;
}

void needSize(const std::vector<double>& v, size_t n, const std::string& key, const std::string& what,
              const std::string& path)
{
    if (v.size() != n)
        fileError(path, key, what + " needs " + std::to_string(n) + " values, got " + std::to_string(v.size()));
}

/** The camera blocks cam0, cam1, ... in camera order (yaml.dump sorts them as text: cam10 before cam2); a camN
past a missing number is an error. */
std::vector<const YamlBlock*> cameraBlocks(const std::vector<std::pair<std::string, YamlBlock>>& blocks,
                                           const std::string& path)
{
    std::vector<const YamlBlock*> cams;
    for (int i = 0;; ++i) {
        const std::string cam = "cam" + std::to_string(i);
        const YamlBlock* block = nullptr;
        for (const auto& b : blocks)
            if (b.first == cam)
                block = &b.second;
        if (!block)
            break;
        cams.push_back(block);
    }
    for (const auto& b : blocks) {
        const std::string& name = b.first;
        if (name.size() > 3 && name.rfind("cam", 0) == 0 &&
            name.find_first_not_of("0123456789", 3) == std::string::npos && std::stoul(name.substr(3, 7)) >= cams.size())
            fileError(path, "cam" + std::to_string(cams.size()),
                      "missing (the file has " + name + "; a camchain numbers its cameras cam0, cam1, ... without gaps)");
    }
    if (cams.empty())
        fileError(path, "cam0", "missing (a Kalibr camchain has one block per camera: cam0, cam1, ...)");
    return cams;
}

LensRecord lensOf(const YamlBlock& n, const std::string& cam, const std::string& path)
{
    const std::string model = readString(n, cam, "camera_model", path);
    const std::string dist = readString(n, cam, "distortion_model", path);
    const std::vector<double> in = readNumbers(n, cam, "intrinsics", path);
    const std::vector<double> d = dist == "none" && !find(n, "distortion_coeffs")
                                      ? std::vector<double>()
                                      : readNumbers(n, cam, "distortion_coeffs", path);
    const std::vector<double> res = readNumbers(n, cam, "resolution", path);
    needSize(res, 2, cam + ".resolution", "[width, height]", path);
    LensRecord r;
    r.name = cam;
    const double off = -kOpenCVPixelOffset;
    if (model == "omni" && (dist == "radtan" || dist == "none")) {
        needSize(in, 5, cam + ".intrinsics", "omni [xi, fu, fv, pu, pv]", path);
        needSize(d, dist == "none" ? 0 : 4, cam + ".distortion_coeffs", dist, path);
        r.model = "mei";
        r.params = {in[0], in[1], in[2], 0.0, in[3] + off, in[4] + off};
        for (int k = 0; k < 4; ++k)
            r.params.push_back(d.empty() ? 0.0 : d[k]);
    } else if (model == "ds" && dist == "none") {
        needSize(in, 6, cam + ".intrinsics", "ds [xi, alpha, fu, fv, pu, pv]", path);
        r.model = "ds";
        r.params = {in[2], in[3], in[4] + off, in[5] + off, in[0], in[1]};
    } else if (model == "eucm" && dist == "none") {
        needSize(in, 6, cam + ".intrinsics", "eucm [alpha, beta, fu, fv, pu, pv]", path);
        r.model = "eucm";
        r.params = {in[2], in[3], in[4] + off, in[5] + off, in[0], in[1]};
    } else if (model == "pinhole" && dist == "equidistant") {
        needSize(in, 4, cam + ".intrinsics", "pinhole [fu, fv, pu, pv]", path);
        needSize(d, 4, cam + ".distortion_coeffs", "equidistant", path);
        r.model = "kb";
        r.params = {in[0], in[1], in[2] + off, in[3] + off, d[0], d[1], d[2], d[3]};
    } else {
        fileError(path, cam + ".camera_model",
                  "'" + model + "' with distortion_model '" + dist +
                      "' has no cvomni model (cvomni reads omni-radtan, omni-none, ds-none, eucm-none and "
                      "pinhole-equidistant)");
    }
    for (int k = 0; k < 2; ++k)
        if (res[k] < 0 || res[k] > 1e6 || res[k] != std::floor(res[k]))
            fileError(path, cam + ".resolution", "is not an image size in pixels");
    r.width = static_cast<int>(res[0]);
    r.height = static_cast<int>(res[1]);
    return r;
}

std::vector<LensRecord> read(const std::string& text, const std::string& path)
{
    std::vector<LensRecord> cams;
    const std::vector<std::pair<std::string, YamlBlock>> parsed = parseCamchain(text, path);
    const std::vector<const YamlBlock*> blocks = cameraBlocks(parsed, path);
    for (size_t i = 0; i < blocks.size(); ++i)
        cams.push_back(lensOf(*blocks[i], "cam" + std::to_string(i), path));
    return cams;
}

/** cam<n>.T_cn_cnm1: the 4 x 4 rigid motion from camera n-1 to camera n (X_n = R X_n-1 + t). */
void readMotion(const YamlBlock& b, const std::string& cam, const std::string& path, Matx33d& R, Vec3d& t)
{
    const std::string key = cam + ".T_cn_cnm1";
    const YamlValue* v = find(b, "T_cn_cnm1");
    if (!v)
        fileError(path, key, "missing (the motion from the previous camera to this one)");
    if (!v->isList || v->list.size() != 4)
        fileError(path, key, "is not a 4 x 4 matrix (4 rows of 4 numbers)");
    Matx44d T;
    for (int r = 0; r < 4; ++r) {
        const YamlValue& row = v->list[r];
        const std::string rk = key + "[" + std::to_string(r) + "]";
        if (!row.isList || row.list.size() != 4)
            fileError(path, rk, "is not a row of 4 numbers");
        for (int c = 0; c < 4; ++c)
            T(r, c) = scalarNumber(row.list[c], rk + "[" + std::to_string(c) + "]", path);
    }
    if (norm(Vec4d(T(3, 0), T(3, 1), T(3, 2), T(3, 3) - 1), NORM_INF) > 1e-9)
        fileError(path, key + "[3]", "is not [0, 0, 0, 1]: not a rigid motion");
    R = T.get_minor<3, 3>(0, 0);
    t = Vec3d(T(0, 3), T(1, 3), T(2, 3));
    checkRotation(R, key, path);
}

std::vector<RigRecord> readRig(const std::string& text, const std::string& path)
{
    const std::vector<std::pair<std::string, YamlBlock>> parsed = parseCamchain(text, path);
    const std::vector<const YamlBlock*> blocks = cameraBlocks(parsed, path);
    std::vector<RigRecord> rig;
    for (size_t i = 0; i < blocks.size(); ++i) {
        const std::string cam = "cam" + std::to_string(i);
        RigRecord r;
        r.lens = lensOf(*blocks[i], cam, path);
        if (i > 0) {
            // Camera i from the rig (cam0): X_i = R_{i,i-1} (R_{i-1} X_0 + t_{i-1}) + t_{i,i-1}.
            Matx33d R;
            Vec3d t;
            readMotion(*blocks[i], cam, path, R, t);
            r.R_cr = R * rig.back().R_cr;
            r.t_cr = R * rig.back().t_cr + t;
        }
        rig.push_back(r);
    }
    return rig;
}

std::string list(const std::vector<double>& v)
{
    std::string s = "[";
    for (size_t i = 0; i < v.size(); ++i)
        s += (i ? ", " : "") + numberText(v[i] + 0.0);  // + 0.0: no negative zeros
    return s + "]";
}

/** The block of one camera (without its name line and T_cn_cnm1), its keys sorted as yaml.dump sorts them. */
std::string cameraBlock(const LensRecord& r, int index, const std::vector<int>& overlaps)
{
    const std::vector<double>& p = r.params;
    const double off = kOpenCVPixelOffset;
    std::string model, dist;
    std::vector<double> in, d;
    if (r.model == "mei") {
        CV_Assert(p.size() == 10);
        // Kalibr's omni projection has no skew: written without it (writeCamera measures what that costs).
        model = "omni";
        dist = "radtan";
        in = {p[0], p[1], p[2], p[4] + off, p[5] + off};
        d = {p[6], p[7], p[8], p[9]};
    } else if (r.model == "ds") {
        CV_Assert(p.size() == 6);
        model = "ds";
        dist = "none";
        in = {p[4], p[5], p[0], p[1], p[2] + off, p[3] + off};
    } else if (r.model == "eucm") {
        CV_Assert(p.size() == 6);
        model = "eucm";
        dist = "none";
        in = {p[4], p[5], p[0], p[1], p[2] + off, p[3] + off};
    } else {
        CV_Assert(r.model == "kb" && p.size() == 8);
        model = "pinhole";
        dist = "equidistant";
        in = {p[0], p[1], p[2] + off, p[3] + off};
        d = {p[4], p[5], p[6], p[7]};
    }
    std::string o = "[";
    for (size_t k = 0; k < overlaps.size(); ++k)
        o += (k ? ", " : "") + std::to_string(overlaps[k]);
    std::string s;
    s += "  cam_overlaps: " + o + "]\n";
    s += "  camera_model: " + model + "\n";
    s += "  distortion_coeffs: " + list(d) + "\n";
    s += "  distortion_model: " + dist + "\n";
    s += "  intrinsics: " + list(in) + "\n";
    s += "  resolution: [" + std::to_string(r.width) + ", " + std::to_string(r.height) + "]\n";
    s += "  rostopic: /cam" + std::to_string(index) + "/image_raw\n";
    return s;
}

/** Per camera, the other cameras whose view cones meet its own: the angle between the optical axes (in the rig) is
below the sum of the half view angles. */
std::vector<std::vector<int>> overlaps(const std::vector<RigRecord>& rig)
{
    std::vector<std::vector<int>> o(rig.size());
    for (size_t i = 0; i < rig.size(); ++i)
        for (size_t j = 0; j < rig.size(); ++j) {
            if (i == j)
                continue;
            const Vec3d ai = rig[i].R_cr.t() * Vec3d(0, 0, 1), aj = rig[j].R_cr.t() * Vec3d(0, 0, 1);
            const double angle = std::acos(std::max(-1.0, std::min(1.0, ai.dot(aj)))) * 180.0 / CV_PI;
            if (angle < 0.5 * (rig[i].lens.fovDeg + rig[j].lens.fovDeg))
                o[i].push_back(static_cast<int>(j));
        }
    return o;
}

std::string writeRig(const std::vector<RigRecord>& rig)
{
    CV_Assert(!rig.empty());
    const std::vector<std::vector<int>> o = overlaps(rig);
    std::vector<std::pair<std::string, std::string>> blocks;
    for (size_t n = 0; n < rig.size(); ++n) {
        CV_Assert(rig[n].extrinsicKnown);
        std::string b;
        if (n > 0) {
            // From camera n-1 to camera n: X_n = R_n R_{n-1}^T X_{n-1} + t_n - R_n R_{n-1}^T t_{n-1}.
            const Matx33d R = rig[n].R_cr * rig[n - 1].R_cr.t();
            const Vec3d t = rig[n].t_cr - R * rig[n - 1].t_cr;
            b += "  T_cn_cnm1:\n";
            for (int r = 0; r < 3; ++r)
                b += "  - " + list({R(r, 0), R(r, 1), R(r, 2), t[r]}) + "\n";
            b += "  - [0.0, 0.0, 0.0, 1.0]\n";
        }
        b += cameraBlock(rig[n].lens, static_cast<int>(n), o[n]);
        blocks.emplace_back("cam" + std::to_string(n), b);
    }
    std::sort(blocks.begin(), blocks.end());  // yaml.dump's order of the keys
    std::string s;
    for (const auto& b : blocks)
        s += b.first + ":\n" + b.second;
    return s;
}

std::string write(const LensRecord& r)
{
    RigRecord c;
    c.lens = r;
    return writeRig({c});
}

double held(const LensRecord& r)
{
    // pinhole-equidistant: Kalibr projects through the pinhole first (z > 0).
    return r.model == "kb" ? 90.0 : 180.0;
}

} // namespace

CameraFormat kalibrFormat()
{
    return {"kalibr", {"mei", "eucm", "ds", "kb"}, detect, read, write, held, readRig, writeRig};
}

} // namespace io
} // namespace omni
} // namespace cv
