// Kalibr's camchain YAML (kalibr_calibrate_cameras' camchain-*.yaml): one block per camera, cam0, cam1, ...,
// with the keys in the order yaml.dump writes them (sorted): T_cn_cnm1 (from cam1 on: the 4 x 4 pose of camera
// n-1 in camera n), cam_overlaps, camera_model, distortion_coeffs, distortion_model, intrinsics, resolution,
// rostopic. Kalibr's pixel centres are at integer coordinates (OpenCV's corner detector): cu, cv are cvomni's minus
// 0.5. The camera/distortion pairs cvomni holds, with Kalibr's intrinsics order:
//   omni + radtan       [xi, fu, fv, pu, pv], [k1, k2, r1, r2]  -> mei (s = 0; a skew is not written)
//   ds + none           [xi, alpha, fu, fv, pu, pv]              -> ds
//   eucm + none         [alpha, beta, fu, fv, pu, pv]            -> eucm
//   pinhole + equidistant [fu, fv, pu, pv], [k1, k2, k3, k4]     -> kb (a pinhole projection first: rays in front
//                                                                  of the camera only, below 90 degrees)
#include "camera_format.hpp"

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

std::vector<LensRecord> read(const std::string& text, const std::string& path)
{
    const std::vector<std::pair<std::string, YamlBlock>> blocks = parseCamchain(text, path);
    std::vector<LensRecord> cams;
    // yaml.dump sorts the blocks (cam10 before cam2): cameras by their number.
    for (int i = 0;; ++i) {
        const std::string cam = "cam" + std::to_string(i);
        const YamlBlock* block = nullptr;
        for (const auto& b : blocks)
            if (b.first == cam)
                block = &b.second;
        if (!block)
            break;
        const YamlBlock& n = *block;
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
        cams.push_back(r);
    }
    if (cams.empty())
        fileError(path, "cam0", "missing (a Kalibr camchain has one block per camera: cam0, cam1, ...)");
    return cams;
}

std::string list(const std::vector<double>& v)
{
    std::string s = "[";
    for (size_t i = 0; i < v.size(); ++i)
        s += (i ? ", " : "") + numberText(v[i]);
    return s + "]";
}

std::string write(const LensRecord& r)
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
    std::string s;
    s += "cam0:\n";
    s += "  cam_overlaps: []\n";
    s += "  camera_model: " + model + "\n";
    s += "  distortion_coeffs: " + list(d) + "\n";
    s += "  distortion_model: " + dist + "\n";
    s += "  intrinsics: " + list(in) + "\n";
    s += "  resolution: [" + std::to_string(r.width) + ", " + std::to_string(r.height) + "]\n";
    s += "  rostopic: /cam0/image_raw\n";
    return s;
}

double held(const LensRecord& r)
{
    // pinhole-equidistant: Kalibr projects through the pinhole first (z > 0).
    return r.model == "kb" ? 90.0 : 180.0;
}

} // namespace

CameraFormat kalibrFormat()
{
    return {"kalibr", {"mei", "eucm", "ds", "kb"}, detect, read, write, held};
}

} // namespace io
} // namespace omni
} // namespace cv
