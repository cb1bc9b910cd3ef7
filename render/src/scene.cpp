#include "scene.hpp"
#include "image_limits.hpp"
#include "output.hpp"

#include <tiny_obj_loader.h>

#include <cerrno>
#include <chrono>
#include <cfloat>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string_view>
#include <filesystem>
#include <map>
#include <unordered_map>

namespace fs = std::filesystem;

namespace cvomni {
namespace render {

nlohmann::json SceneSettings::toJson() const
{
    nlohmann::json j;
    j["name"] = name;
    if (!file.empty()) j["file"] = file;
    if (!textureDir.empty()) j["texture_dir"] = textureDir;
    j["seed"] = seed;
    nlohmann::json m = nlohmann::json::array();
    for (const auto& v : markers)
        m.push_back({{"position", {v[0], v[1], v[2]}}, {"radius", v[3]}});
    j["markers"] = m;
    if (name == "room" || name == "room-photo") {
        j["room"] = {{"x", {-3.0, 3.0}}, {"y", {-1.5, 1.3}}, {"z", {-3.0, 3.0}},
                     {"note", "world frame: x right, y down (floor at y = 1.3), z forward, metres"}};
    }
    return j;
}

namespace {

cv::Vec3f rotY(const cv::Vec3f& p, float phi)
{
    const float c = std::cos(phi), s = std::sin(phi);
    return cv::Vec3f(c * p[0] + s * p[2], p[1], -s * p[0] + c * p[2]);
}

/** Embree's memory monitor: the bytes it holds now and at most. */
bool countEmbreeMemory(void* user, ssize_t bytes, bool)
{
    auto* m = static_cast<MemoryCount*>(user);
    const long long v = (m->now += bytes);
    long long p = m->peak.load();
    while (v > p && !m->peak.compare_exchange_weak(p, v)) {
    }
    return true;
}

double secondsSince(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void embreeError(void*, RTCError code, const char* str)
{
    // Reported again (as an exception) by the checks after each Embree call that can fail.
    (void)code;
    (void)str;
}

} // namespace

std::string textureCacheFor(const SceneSettings& s)
{
    if (!s.textureCache.empty())
        return s.textureCache;
    std::string cache = defaultTextureCache();
    try {
        ensureWritableFolder(cache, "texture cache folder");
    } catch (const cv::Exception&) { // e.g. a read-only home in CI: fall back to the temp folder
        cache = (fs::temp_directory_path() / "cvomni-textures").string();
    }
    return cache;
}

int Scene::addMaterial(const Material& m)
{
    materials_.push_back(m);
    return static_cast<int>(materials_.size()) - 1;
}

void Scene::addTriangle(const cv::Vec3f& p0, const cv::Vec3f& p1, const cv::Vec3f& p2, const cv::Vec2f& t0,
                        const cv::Vec2f& t1, const cv::Vec2f& t2, int material)
{
    const int base = static_cast<int>(verts_.size());
    verts_.push_back(p0); verts_.push_back(p1); verts_.push_back(p2);
    uvs_.push_back(t0); uvs_.push_back(t1); uvs_.push_back(t2);
    tris_.emplace_back(base, base + 1, base + 2);
    triMaterial_.push_back(material);
}

void Scene::addQuad(const cv::Vec3f& p0, const cv::Vec3f& p1, const cv::Vec3f& p2, const cv::Vec3f& p3,
                    float texScale, int material, cv::Vec2f off)
{
    // uv: metric coordinates along the edges p0->p1 and p0->p3 (the quads here are rectangles).
    const float w = static_cast<float>(cv::norm(p1 - p0)) / texScale;
    const float h = static_cast<float>(cv::norm(p3 - p0)) / texScale;
    const cv::Vec2f t0 = off, t1 = off + cv::Vec2f(w, 0), t2 = off + cv::Vec2f(w, h), t3 = off + cv::Vec2f(0, h);
    addTriangle(p0, p1, p2, t0, t1, t2, material);
    addTriangle(p0, p2, p3, t0, t2, t3, material);
}

namespace {

struct Builder {
    Scene& scene;
    std::vector<Obstacle>& obstacles;

    /** Box of size (w, h, d) whose bottom centre (local origin) is at `base`, turned by yaw about the
    vertical; local offset `o` inside the object's frame. */
    void box(const cv::Vec3f& base, float yaw, const cv::Vec3f& o, float w, float h, float d, int mat,
             float texScale, Obstacle* bounds)
    {
        cv::Vec3f c[8];
        for (int i = 0; i < 8; ++i) {
            const cv::Vec3f local(o[0] + ((i & 1) ? 0.5f : -0.5f) * w, o[1] - ((i & 2) ? h : 0.f),
                                  o[2] + ((i & 4) ? 0.5f : -0.5f) * d);
            c[i] = base + rotY(local, yaw);
            if (bounds)
                for (int k = 0; k < 3; ++k) {
                    bounds->lo[k] = std::min(bounds->lo[k], double(c[i][k]));
                    bounds->hi[k] = std::max(bounds->hi[k], double(c[i][k]));
                }
        }
        const float u = (w + d) / texScale; // offsets so that faces do not repeat the same patch
        scene.addQuad(c[0], c[1], c[3], c[2], texScale, mat, cv::Vec2f(0, 0));       // front (-z)
        scene.addQuad(c[5], c[4], c[6], c[7], texScale, mat, cv::Vec2f(u, 0));       // back (+z)
        scene.addQuad(c[4], c[0], c[2], c[6], texScale, mat, cv::Vec2f(2 * u, 0));   // left (-x)
        scene.addQuad(c[1], c[5], c[7], c[3], texScale, mat, cv::Vec2f(3 * u, 0));   // right (+x)
        scene.addQuad(c[2], c[3], c[7], c[6], texScale, mat, cv::Vec2f(0, 0.5f));    // top
        scene.addQuad(c[0], c[4], c[5], c[1], texScale, mat, cv::Vec2f(0.5f, 0.5f)); // bottom
    }

    void cylinder(const cv::Vec3f& base, float r, float h, int mat, float texScale, Obstacle* bounds)
    {
        const int n = 48;
        for (int i = 0; i < n; ++i) {
            const float a0 = float(2 * CV_PI * i / n), a1 = float(2 * CV_PI * (i + 1) / n);
            const cv::Vec3f p0 = base + cv::Vec3f(r * std::cos(a0), 0, r * std::sin(a0));
            const cv::Vec3f p1 = base + cv::Vec3f(r * std::cos(a1), 0, r * std::sin(a1));
            const cv::Vec3f up(0, -h, 0);
            const float s0 = r * a0 / texScale, s1 = r * a1 / texScale, th = h / texScale;
            scene.addTriangle(p0, p1, p1 + up, cv::Vec2f(s0, 0), cv::Vec2f(s1, 0), cv::Vec2f(s1, th), mat);
            scene.addTriangle(p0, p1 + up, p0 + up, cv::Vec2f(s0, 0), cv::Vec2f(s1, th), cv::Vec2f(s0, th), mat);
            const cv::Vec3f top = base + up;
            auto uvTop = [&](const cv::Vec3f& p) {
                return cv::Vec2f((p[0] - base[0]) / texScale + 0.3f, (p[2] - base[2]) / texScale + 0.7f);
            };
            scene.addTriangle(top, p0 + up, p1 + up, uvTop(top), uvTop(p0 + up), uvTop(p1 + up), mat);
        }
        if (bounds) {
            bounds->lo = cv::Vec3d(base[0] - r, base[1] - h, base[2] - r);
            bounds->hi = cv::Vec3d(base[0] + r, base[1], base[2] + r);
        }
    }
};

Obstacle emptyBounds()
{
    return Obstacle{cv::Vec3d(1e30, 1e30, 1e30), cv::Vec3d(-1e30, -1e30, -1e30)};
}

/** Textures: 6 for the room, 18 for the objects; from the user's folder (cycled) or generated. */
std::vector<int> roomTextures(TextureLibrary& textures, const SceneSettings& s)
{
    const int nTex = 24;
    std::vector<int> tex(nTex);
    if (!s.textureDir.empty()) {
        const auto files = listTextureFiles(s.textureDir);
        std::vector<int> ids;
        for (const auto& f : files)
            ids.push_back(textures.add(f));
        cv::RNG rng(s.seed + 17);
        for (int i = 0; i < nTex; ++i)
            tex[i] = ids[(i + rng.uniform(0, int(ids.size()))) % ids.size()];
    } else {
        const std::string cache = textureCacheFor(s);
        for (int i = 0; i < nTex; ++i)
            tex[i] = textures.addGenerated(cache, s.seed, i);
    }
    return tex;
}

/** Where one object of the room stands, its three materials, and the box that bounds it. */
struct RoomObject {
    cv::Vec3f base;
    float phi;
    int m, m2, m3;
    Obstacle* bounds;
};

/** A box, sometimes with a smaller one on top. */
void addBoxObject(Builder& b, cv::RNG& rng, const RoomObject& o)
{
    const float w = float(rng.uniform(0.35, 0.7)), d = float(rng.uniform(0.3, 0.6));
    const float h = float(rng.uniform(0.4, 1.3));
    b.box(o.base, o.phi, cv::Vec3f(0, 0, 0), w, h, d, o.m, 0.6f, o.bounds);
    if (rng.uniform(0, 2))
        b.box(o.base, o.phi + 0.4f, cv::Vec3f(0, -h, 0), 0.6f * w, 0.3f, 0.6f * d, o.m2, 0.4f, o.bounds);
}

/** A cylinder (a column or a barrel). */
void addCylinderObject(Builder& b, cv::RNG& rng, const RoomObject& o)
{
    const float r = float(rng.uniform(0.15, 0.3)), h = float(rng.uniform(0.5, 2.0));
    b.cylinder(o.base, r, h, o.m, 0.5f, o.bounds);
}

/** A shelf with books, opening towards the centre. */
void addShelf(Builder& b, cv::RNG& rng, const RoomObject& o)
{
    const cv::Vec3f& base = o.base;
    const float phi = o.phi;
    const float w = 0.9f, d = 0.35f, h = 1.8f, t = 0.03f;
    const cv::Vec3f back(0, 0, 0.5f * d - 0.5f * t);
    b.box(base, phi, back, w, h, t, o.m, 0.8f, o.bounds);
    b.box(base, phi, cv::Vec3f(-0.5f * w + 0.5f * t, 0, 0), t, h, d, o.m, 0.8f, o.bounds);
    b.box(base, phi, cv::Vec3f(0.5f * w - 0.5f * t, 0, 0), t, h, d, o.m, 0.8f, o.bounds);
    for (int i = 0; i < 4; ++i) {
        const float y = -i * (h - t) / 3.0f;
        b.box(base, phi, cv::Vec3f(0, y, 0), w, t, d, o.m, 0.8f, o.bounds);
        if (i == 3)
            break;
        float x = -0.5f * w + t + 0.01f;
        while (true) { // books
            const float bw = float(rng.uniform(0.03, 0.09)), bh = float(rng.uniform(0.18, 0.4));
            if (x + bw > 0.5f * w - t - 0.01f)
                break;
            b.box(base, phi, cv::Vec3f(x + 0.5f * bw, y - t, 0.02f), bw, bh, 0.8f * d,
                  rng.uniform(0, 2) ? o.m2 : o.m3, 0.25f, nullptr);
            x += bw + float(rng.uniform(0.0, 0.03));
        }
    }
}

/** A table with a box and a cylinder on it. */
void addTable(Builder& b, cv::RNG& rng, const RoomObject& o)
{
    const cv::Vec3f& base = o.base;
    const float phi = o.phi;
    const float w = float(rng.uniform(0.6, 0.8)), d = float(rng.uniform(0.45, 0.6)), h = 0.72f;
    const float leg = 0.05f;
    for (int i = 0; i < 4; ++i)
        b.box(base, phi, cv::Vec3f((i & 1 ? 0.5f : -0.5f) * (w - leg), 0, (i & 2 ? 0.5f : -0.5f) * (d - leg)),
              leg, h - 0.04f, leg, o.m2, 0.5f, o.bounds);
    b.box(base, phi, cv::Vec3f(0, -(h - 0.04f), 0), w, 0.04f, d, o.m, 0.7f, o.bounds);
    b.box(base, phi + 0.3f, cv::Vec3f(-0.15f, -h, 0), 0.2f, 0.25f, 0.15f, o.m3, 0.3f, nullptr);
    b.cylinder(base + rotY(cv::Vec3f(0.2f, -h, 0.05f), phi), 0.06f, 0.3f, o.m2, 0.2f, nullptr);
}

} // namespace

void Scene::buildRoom(const SceneSettings& s)
{
    const float X = 3.0f, Z = 3.0f, floorY = 1.3f, ceilY = -1.5f;
    hasBounds_ = true;
    lo_ = cv::Vec3d(-X, ceilY, -Z);
    hi_ = cv::Vec3d(X, floorY, Z);
    light_ = cv::Vec3f(0.4f, -0.9f, -0.3f);

    const std::vector<int> tex = roomTextures(textures_, s);
    auto mat = [&](int t) { return addMaterial(Material{tex[t], cv::Vec3f(1, 1, 1), false}); };

    const cv::Vec3f A(-X, floorY, -Z), B(X, floorY, -Z), C(X, floorY, Z), D(-X, floorY, Z);
    const cv::Vec3f up(0, ceilY - floorY, 0);
    const float wallScale = 1.6f;
    addQuad(A, B, B + up, A + up, wallScale, mat(0)); // wall z = -Z
    addQuad(B, C, C + up, B + up, wallScale, mat(1)); // wall x = +X
    addQuad(C, D, D + up, C + up, wallScale, mat(2)); // wall z = +Z
    addQuad(D, A, A + up, D + up, wallScale, mat(3)); // wall x = -X
    addQuad(A, B, C, D, 1.2f, mat(4));                // floor
    addQuad(A + up, B + up, C + up, D + up, 2.0f, mat(5)); // ceiling

    // A dozen objects on a ring around the centre (the cameras' region), at different depths.
    cv::RNG rng(s.seed * 7919 + 3);
    Builder b{*this, obstacles_};
    for (int k = 0; k < 12; ++k) {
        const float phi = float((15.0 + 30.0 * k + rng.uniform(-6.0, 6.0)) * CV_PI / 180.0);
        const float dist = float(rng.uniform(1.9, 2.45));
        const cv::Vec3f base(dist * std::sin(phi), floorY, dist * std::cos(phi));
        const int m = mat(6 + k), m2 = mat(6 + (k + 5) % 18), m3 = mat(6 + (k + 11) % 18);
        Obstacle bounds = emptyBounds();
        const RoomObject object{base, phi, m, m2, m3, &bounds};
        switch ((k + int(s.seed)) % 4) {
        case 0: addBoxObject(b, rng, object); break;
        case 1: addCylinderObject(b, rng, object); break;
        case 2: addShelf(b, rng, object); break;
        default: addTable(b, rng, object); break;
        }
        obstacles_.push_back(bounds);
    }
}

namespace {

/** The file a name in the OBJ or its MTL (mtllib, map_Kd) stands for: relative names against the OBJ's folder. Unless
allowOutside, the file (symbolic links resolved) must lie inside that folder: ".." out of it and absolute paths
elsewhere are refused (a scene file from elsewhere must not make the renderer read /etc/passwd). */
fs::path resolveScenePath(const fs::path& objDir, const std::string& name, bool allowOutside, const std::string& what,
                          const std::string& objPath)
{
    if (name.empty())
        CV_Error(cv::Error::StsBadArg, "scene file " + objPath + ": an empty " + what + " name");
    const fs::path p(name);
    const fs::path candidate = p.is_absolute() ? p : objDir / p;
    if (allowOutside)
        return candidate;
    std::error_code ec;
    const fs::path root = fs::weakly_canonical(fs::absolute(objDir, ec), ec);
    const fs::path full = fs::weakly_canonical(fs::absolute(candidate, ec), ec);
    auto r = root.begin();
    auto f = full.begin();
    for (; r != root.end() && f != full.end() && *r == *f; ++r, ++f) {
    }
    const bool inside = r == root.end() || (std::next(r) == root.end() && r->empty());
    if (!inside || full == root)
        CV_Error(cv::Error::StsBadArg, "scene file " + objPath + ": " + what + " '" + name + "' is outside the "
                                       "OBJ's folder " + root.string() + "; --allow-outside-paths allows it");
    return candidate;
}

/** Reads an MTL named by mtllib through resolveScenePath; the first failure is kept for loadObj to report. */
class SceneMaterialReader : public tinyobj::MaterialReader {
public:
    SceneMaterialReader(fs::path dir, bool allowOutside, std::string objPath)
        : dir_(std::move(dir)), allowOutside_(allowOutside), objPath_(std::move(objPath))
    {
    }
    bool operator()(const std::string& matId, std::vector<tinyobj::material_t>* materials,
                    std::map<std::string, int>* matMap, std::string* warn, std::string* err) override
    {
        try {
            const fs::path file = resolveScenePath(dir_, matId, allowOutside_, "material library (mtllib)", objPath_);
            std::error_code ec;
            if (!fs::is_regular_file(file, ec))
                CV_Error(cv::Error::StsBadArg, "scene file " + objPath_ + " names a material library that cannot "
                                               "be read: '" + matId + "' (" + file.string() + ") is not a file");
            const std::vector<unsigned char> bytes = tools::readFileBytes(file.string(), uint64_t(1) << 28);
            std::istringstream in(std::string(bytes.begin(), bytes.end()));
            tinyobj::LoadMtl(matMap, materials, &in, warn, err);
            return true;
        } catch (const cv::Exception& e) {
            if (error.empty())
                error = e.err;
            return false;
        }
    }
    std::string error;

private:
    fs::path dir_;
    bool allowOutside_;
    std::string objPath_;
};

/** The numbers of a "v"/"vt"/"vn" line must be finite and fit a float (tinyobjloader reads "nan" and "1e999" as
something); the indices of an "f"/"l"/"p" line must be integers that name an element defined before the line
(1..n, or -n..-1 counting back), and a face has at most maxFaceVertices vertices. */
/** A stream over bytes in memory, without a copy. */
struct BytesBuffer : std::streambuf {
    explicit BytesBuffer(std::vector<unsigned char>& bytes)
    {
        char* p = reinterpret_cast<char*>(bytes.data());
        setg(p, p, p + bytes.size());
    }
};

/** The whitespace of an OBJ line (std::isspace in the C locale, '\n' excepted: it ends the line). */
inline bool isBlank(char c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

/** The next token of a line from pos (empty at the end of the line). */
std::string_view nextToken(std::string_view line, size_t& pos)
{
    while (pos < line.size() && isBlank(line[pos]))
        ++pos;
    const size_t start = pos;
    while (pos < line.size() && !isBlank(line[pos]))
        ++pos;
    return line.substr(start, pos - start);
}

/** True when t is a finite number that fits a float, as strtod reads the whole token. Plain decimals
([+-]digits[.digits], at most 30 digits before the point) are checked without strtod. */
bool isFiniteFloat(std::string_view t)
{
    size_t i = t[0] == '+' || t[0] == '-' ? 1 : 0;
    size_t intDigits = 0, fracDigits = 0;
    while (i < t.size() && t[i] >= '0' && t[i] <= '9') { ++i; ++intDigits; }
    if (i < t.size() && t[i] == '.')
        for (++i; i < t.size() && t[i] >= '0' && t[i] <= '9'; ++i) ++fracDigits;
    if (i == t.size() && intDigits + fracDigits > 0 && intDigits <= 30)
        return true;
    const std::string copy(t);
    char* end = nullptr;
    const double x = std::strtod(copy.c_str(), &end);
    return end != copy.c_str() && *end == '\0' && std::isfinite(x) && std::fabs(x) <= FLT_MAX;
}

//! Faces of more vertices than this are large polygons, whose vertices count against kMaxLargePolygonVertices.
const int kLargePolygon = 32;
/** The most vertices all large polygons of a file may hold together: tinyobjloader triangulates a polygon by ear
clipping, in time quadratic in its vertices, so many polygons near maxFaceVertices would take minutes while each
passes that limit. 10^5 bounds the work to that of ten polygons of 10^4; small faces (triangles, quads, up to
kLargePolygon vertices) cost time linear in the file. */
const long long kMaxLargePolygonVertices = 100000;

/** The numbers of a "v"/"vt"/"vn" line must be finite and fit a float (tinyobjloader reads "nan" and "1e999" as
something); the indices of an "f"/"l"/"p" line must be integers that name an element defined before the line
(1..n, or -n..-1 counting back); a face has at most maxFaceVertices vertices, and the large polygons of the file
(more than kLargePolygon vertices) at most kMaxLargePolygonVertices together. */
void checkObjText(std::string_view text, const std::string& path, int maxFaceVertices)
{
    long long largePolygonVertices = 0;
    long long counts[3] = {0, 0, 0};  // v, vt, vn so far
    const char* const names[3] = {"vertex", "texture coordinate", "normal"};
    long long lineNo = 0;
    auto fail = [&](const std::string& why) {
        CV_Error(cv::Error::StsBadArg, cv::format("scene file %s, line %lld: ", path.c_str(), lineNo) + why);
    };
    const std::string_view all = text;
    for (size_t begin = 0; begin < all.size();) {
        size_t eol = all.find('\n', begin);
        if (eol == std::string_view::npos)
            eol = all.size();
        const std::string_view line = all.substr(begin, eol - begin);
        begin = eol + 1;
        ++lineNo;
        size_t pos = 0;
        const std::string_view key = nextToken(line, pos);
        if (key.empty())
            continue;
        if (key == "v" || key == "vt" || key == "vn") {
            int k = 0;
            for (std::string_view t = nextToken(line, pos); !t.empty() && t[0] != '#'; t = nextToken(line, pos)) {
                if (!isFiniteFloat(t)) {
                    const std::string copy(t);
                    char* end = nullptr;
                    std::strtod(copy.c_str(), &end);
                    if (end == copy.c_str() || *end != '\0')
                        fail("'" + copy + "' is not a number");
                    fail("'" + copy + "' is not a finite number (or too large for a float)");
                }
                ++k;
            }
            const int need = key == "vt" ? 1 : 3;
            if (k < need)
                fail(cv::format("a '%s' line needs at least %d numbers", std::string(key).c_str(), need));
            ++counts[key == "v" ? 0 : key == "vt" ? 1 : 2];
        } else if (key == "f" || key == "l" || key == "p") {
            long long n = 0;
            for (std::string_view t = nextToken(line, pos); !t.empty() && t[0] != '#'; t = nextToken(line, pos)) {
                if (++n > maxFaceVertices && key == "f")
                    fail(cv::format("a face with more than %d vertices (the limit of a polygon)", maxFaceVertices));
                auto notIndex = [&] { fail("'" + std::string(t) + "' is not an index (an integer, or v/vt/vn integers)"); };
                size_t start = 0;
                for (int part = 0; part < 3 && start <= t.size(); ++part) {
                    const size_t slash = t.find('/', start);
                    const std::string_view idx = t.substr(start, slash == std::string_view::npos ? std::string_view::npos
                                                                                                 : slash - start);
                    start = slash == std::string_view::npos ? t.size() + 1 : slash + 1;
                    if (idx.empty() && part > 0)
                        continue;  // "1//3": no texture coordinate
                    const bool neg = !idx.empty() && idx[0] == '-';
                    const std::string_view digits = neg ? idx.substr(1) : idx;
                    if (digits.empty() || digits.size() > 18 || digits.find_first_not_of("0123456789") != std::string_view::npos)
                        notIndex();
                    long long i = 0;
                    for (char c : digits)
                        i = 10 * i + (c - '0');
                    if (neg)
                        i = -i;
                    if (i == 0 || i > counts[part] || -i > counts[part])
                        fail(cv::format("'%s' names %s %lld, but %lld are defined before this line",
                                        std::string(t).c_str(), names[part], i, counts[part]));
                    if (slash == std::string_view::npos)
                        break;
                }
                if (std::count(t.begin(), t.end(), '/') > 2)
                    notIndex();
            }
            if (key == "f" && n < 3)
                fail("a face needs at least 3 vertices");
            if (key == "f" && n > kLargePolygon && (largePolygonVertices += n) > kMaxLargePolygonVertices)
                fail(cv::format("the faces of more than %d vertices hold more than %lld vertices together (their "
                                "triangulation takes time quadratic in each face's vertices): split them into smaller "
                                "faces", kLargePolygon, kMaxLargePolygonVertices));
        }
    }
}

/** What tinyobjloader reads of an OBJ and its MTL. */
struct ObjData {
    tinyobj::attrib_t attrib;
    std::vector<tinyobj::shape_t> shapes;
    std::vector<tinyobj::material_t> mats;
};

/** Reads and checks the OBJ at `path` (checkObjText first) and its material libraries (through `dir`). */
ObjData readObj(const std::string& path, const fs::path& dir, const SceneSettings& settings)
{
    ObjData obj;
    std::string warn, err;
    std::vector<unsigned char> bytes = tools::readFileBytes(path, uint64_t(1) << 31);
    const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    checkObjText(text, path, settings.maxFaceVertices);
    BytesBuffer buffer(bytes);
    std::istream in(&buffer);
    SceneMaterialReader reader(dir, settings.allowOutsidePaths, path);
    if (!tinyobj::LoadObj(&obj.attrib, &obj.shapes, &obj.mats, &warn, &err, &in, &reader, true))
        CV_Error(cv::Error::StsBadArg, "cannot read scene file " + path + ": " + err);
    if (!reader.error.empty())
        CV_Error(cv::Error::StsBadArg, reader.error);
    const std::string msgs = warn + err;
    if (msgs.find("aterial file") != std::string::npos || msgs.find("Failed to load material") != std::string::npos)
        CV_Error(cv::Error::StsBadArg, "scene file " + path + " names a material library that cannot be read: " + msgs);
    return obj;
}

/** The scene's materials of the file's, in the file's order (map_Kd resolved through resolveScenePath). */
std::vector<int> addObjMaterials(Scene& scene, TextureLibrary& textures, const std::vector<tinyobj::material_t>& mats,
                                 const fs::path& dir, const std::string& path, bool allowOutside)
{
    std::error_code ec;
    std::vector<int> matIds;
    for (const auto& m : mats) {
        Material mm;
        mm.color = cv::Vec3f(m.diffuse[0], m.diffuse[1], m.diffuse[2]);
        if (!m.diffuse_texname.empty()) {
            const fs::path t = resolveScenePath(dir, m.diffuse_texname, allowOutside,
                                                "texture (map_Kd) of material '" + m.name + "'", path);
            if (!fs::is_regular_file(t, ec))
                CV_Error(cv::Error::StsBadArg, "material '" + m.name + "' of " + path +
                                                   " names a missing texture: " + t.string());
            mm.texture = textures.add(t.string());
            mm.color = cv::Vec3f(1, 1, 1);
        }
        matIds.push_back(scene.addMaterial(mm));
    }
    return matIds;
}

/** Reads corner `k` of face `f` of shape `sh`: its position p and texture coordinate t, checked (indices in range,
finite values); widens [lo, hi] to the position. */
void readFaceCorner(const tinyobj::attrib_t& attrib, const tinyobj::shape_t& sh, size_t off, size_t f, int k,
                    const std::string& path, cv::Vec3f& p, cv::Vec2f& t, cv::Vec3d& lo, cv::Vec3d& hi)
{
    const tinyobj::index_t idx = sh.mesh.indices[off + k];
    // tinyobjloader resolves negative (relative) indices but does not check the range.
    if (idx.vertex_index < 0 || size_t(idx.vertex_index) >= attrib.vertices.size() / 3)
        CV_Error(cv::Error::StsBadArg,
                 cv::format("scene file %s: face %d of '%s' uses vertex %d, but the file has %d vertices",
                            path.c_str(), int(f) + 1, sh.name.c_str(), idx.vertex_index + 1,
                            int(attrib.vertices.size() / 3)));
    if (idx.texcoord_index >= 0 && size_t(idx.texcoord_index) >= attrib.texcoords.size() / 2)
        CV_Error(cv::Error::StsBadArg,
                 cv::format("scene file %s: face %d of '%s' uses texture coordinate %d, but the file has "
                            "%d", path.c_str(), int(f) + 1, sh.name.c_str(), idx.texcoord_index + 1,
                            int(attrib.texcoords.size() / 2)));
    p = cv::Vec3f(attrib.vertices[3 * idx.vertex_index], attrib.vertices[3 * idx.vertex_index + 1],
                  attrib.vertices[3 * idx.vertex_index + 2]);
    if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])))
        CV_Error(cv::Error::StsBadArg,
                 cv::format("scene file %s: vertex %d is not finite (or too large for float)",
                            path.c_str(), idx.vertex_index + 1));
    t = idx.texcoord_index >= 0
            ? cv::Vec2f(attrib.texcoords[2 * idx.texcoord_index],
                        1.0f - attrib.texcoords[2 * idx.texcoord_index + 1])
            : cv::Vec2f(0, 0);
    if (!(std::isfinite(t[0]) && std::isfinite(t[1])))
        CV_Error(cv::Error::StsBadArg, cv::format("scene file %s: texture coordinate %d is not finite",
                                                  path.c_str(), idx.texcoord_index + 1));
    for (int c = 0; c < 3; ++c) {
        lo[c] = std::min(lo[c], double(p[c]));
        hi[c] = std::max(hi[c], double(p[c]));
    }
}

/** Each (vertex, texture coordinate) pair of the file is one vertex of the mesh, shared by the faces that use it. */
struct MeshVertices {
    std::vector<cv::Vec3f>& verts;
    std::vector<cv::Vec2f>& uvs;
    std::vector<int> meshVertex, meshVertexTex;
    std::unordered_map<uint64_t, int> otherPairs;

    MeshVertices(std::vector<cv::Vec3f>& v, std::vector<cv::Vec2f>& u, size_t fileVertices)
        : verts(v), uvs(u), meshVertex(fileVertices, -1), meshVertexTex(fileVertices, -1)
    {
    }

    /** The mesh vertex of a face corner; a new one the first time the pair is seen. */
    int of(const tinyobj::index_t& idx, const cv::Vec3f& p, const cv::Vec2f& t)
    {
        int& first = meshVertex[size_t(idx.vertex_index)];
        if (first >= 0 && meshVertexTex[size_t(idx.vertex_index)] == idx.texcoord_index)
            return first;
        int* slot = &first;
        if (first >= 0) {
            const uint64_t key = (uint64_t(uint32_t(idx.vertex_index)) << 32) | uint32_t(idx.texcoord_index);
            const auto it = otherPairs.find(key);
            if (it != otherPairs.end())
                return it->second;
            slot = &otherPairs[key];
        } else {
            meshVertexTex[size_t(idx.vertex_index)] = idx.texcoord_index;
        }
        *slot = int(verts.size());
        verts.push_back(p);
        uvs.push_back(t);
        return *slot;
    }
};
} // namespace

void Scene::loadObj(const std::string& path)
{
    std::error_code ec;
    if (!fs::is_regular_file(path, ec))
        CV_Error(cv::Error::StsBadArg, "scene file " + path + " does not exist");
    const fs::path dir = fs::path(path).has_parent_path() ? fs::path(path).parent_path() : fs::path(".");
    const ObjData obj = readObj(path, dir, settings_);
    const tinyobj::attrib_t& attrib = obj.attrib;
    const std::vector<int> matIds =
        addObjMaterials(*this, textures_, obj.mats, dir, path, settings_.allowOutsidePaths);
    const int grey = addMaterial(Material{-1, cv::Vec3f(0.7f, 0.7f, 0.7f), false});
    cv::Vec3d lo(1e30, 1e30, 1e30), hi(-1e30, -1e30, -1e30);
    MeshVertices vertices(verts_, uvs_, attrib.vertices.size() / 3);
    tris_.reserve(tris_.size() + attrib.vertices.size() / 3 * 2);
    for (const auto& sh : obj.shapes) {
        size_t off = 0;
        for (size_t f = 0; f < sh.mesh.num_face_vertices.size(); ++f) {
            const int nv = sh.mesh.num_face_vertices[f];
            if (nv != 3) { off += nv; continue; }
            cv::Vec3f p[3];
            cv::Vec2f t[3];
            for (int k = 0; k < 3; ++k)
                readFaceCorner(attrib, sh, off, f, k, path, p[k], t[k], lo, hi);
            const int mid = sh.mesh.material_ids.empty() ? -1 : sh.mesh.material_ids[f];
            int v[3];
            for (int k = 0; k < 3; ++k)
                v[k] = vertices.of(sh.mesh.indices[off + k], p[k], t[k]);
            tris_.emplace_back(v[0], v[1], v[2]);
            triMaterial_.push_back(mid >= 0 && mid < int(matIds.size()) ? matIds[mid] : grey);
            off += nv;
        }
    }
    if (tris_.empty())
        CV_Error(cv::Error::StsBadArg, "scene file " + path + " holds no triangles");
    light_ = cv::Vec3f(cv::Vec3d(0.5 * (lo + hi) + cv::Vec3d(0, -0.3 * (hi[1] - lo[1]), 0)));
}

void Scene::addMarker(const cv::Vec4d& m)
{
    if (!(std::isfinite(m[0]) && std::isfinite(m[1]) && std::isfinite(m[2]) && m[3] > 0 && std::isfinite(m[3])))
        CV_Error(cv::Error::StsBadArg, "a marker needs a finite position and a positive radius");
    const int mat = addMaterial(Material{-1, cv::Vec3f(1, 1, 1), true});
    // An icosphere (2 subdivisions) of the given radius.
    const float g = float((1 + std::sqrt(5.0)) / 2);
    std::vector<cv::Vec3f> v = {{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0}, {0, -1, g}, {0, 1, g},
                                {0, -1, -g}, {0, 1, -g}, {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
    std::vector<cv::Vec3i> f = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                                {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                                {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
    for (auto& p : v) p = p / cv::norm(p);
    for (int s = 0; s < 2; ++s) {
        std::vector<cv::Vec3i> nf;
        std::map<std::pair<int, int>, int> mid;
        auto midpoint = [&](int a, int b2) {
            const auto key = std::make_pair(std::min(a, b2), std::max(a, b2));
            auto it = mid.find(key);
            if (it != mid.end()) return it->second;
            cv::Vec3f p = v[a] + v[b2];
            v.push_back(p / cv::norm(p));
            return mid[key] = int(v.size()) - 1;
        };
        for (const auto& t : f) {
            const int ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
            nf.push_back({t[0], ab, ca}); nf.push_back({t[1], bc, ab});
            nf.push_back({t[2], ca, bc}); nf.push_back({ab, bc, ca});
        }
        f = nf;
    }
    const cv::Vec3f c{float(m[0]), float(m[1]), float(m[2])};
    const float r = float(m[3]);
    for (const auto& t : f)
        addTriangle(c + r * v[t[0]], c + r * v[t[1]], c + r * v[t[2]], {0, 0}, {0, 0}, {0, 0}, mat);
}

Scene::Scene(const SceneSettings& s, const std::vector<BodyBox>& rigBody) : settings_(s)
{
    const auto t0 = std::chrono::steady_clock::now();
    textures_.setMaxPixels(s.maxImagePixels);
    if (s.name == "room")
        buildRoom(s);
    else if (s.name == "room-photo")
        buildRoomPhoto(s);
    else if (s.name == "file") {
        if (s.file.empty())
            CV_Error(cv::Error::StsBadArg, "--scene file needs --scene-file PATH.obj");
        loadObj(s.file);
    } else if (s.name != "empty")
        CV_Error(cv::Error::StsBadArg, "unknown scene '" + s.name + "' (expected room, room-photo, empty or file)");
    for (const auto& m : s.markers)
        addMarker(m);
    if (!rigBody.empty())
        addRigBody(rigBody);
    if (tris_.empty())
        CV_Error(cv::Error::StsBadArg, "the scene is empty: scene 'empty' needs at least one --marker");
    loadSeconds_ = secondsSince(t0);
    const auto t1 = std::chrono::steady_clock::now();
    commit();
    bvhSeconds_ = secondsSince(t1);
}

SceneStats Scene::stats() const
{
    SceneStats st;
    st.loadSeconds = loadSeconds_;
    st.bvhSeconds = bvhSeconds_;
    st.embreeBytes = size_t(std::max(0LL, embreeMemory_.now.load()));
    st.embreePeakBytes = size_t(std::max(0LL, embreeMemory_.peak.load()));
    return st;
}

void Scene::addRigBody(const std::vector<BodyBox>& boxes)
{
    // Generated textures past the room's 24, light grey, so that the body carries
    // corners and blobs like the scene: a calibrator that ignored the masks would match them.
    const std::string cache = textureCacheFor(settings_);
    const int textures[2] = {textures_.addGenerated(cache, settings_.seed, 24), textures_.addGenerated(cache, settings_.seed, 25)};
    bodyFirstTriangle_ = tris_.size();
    bodyFirstVertex_ = verts_.size();
    for (size_t k = 0; k < boxes.size(); ++k) {
        const BodyBox& b = boxes[k];
        const int mat = addMaterial(Material{textures[k % 2], cv::Vec3f(0.9f, 0.9f, 0.95f), false});
        cv::Vec3f c[8];
        for (int i = 0; i < 8; ++i) {
            const cv::Vec3d local((i & 1 ? 0.5 : -0.5) * b.size[0], (i & 2 ? 0.5 : -0.5) * b.size[1],
                                  (i & 4 ? 0.5 : -0.5) * b.size[2]);
            c[i] = cv::Vec3f(b.R * local + b.center);
        }
        // Six faces, counter-clockwise seen from outside; 5 cm texture tiles (the body is a few cm across).
        const float tex = 0.05f;
        addQuad(c[0], c[2], c[3], c[1], tex, mat); // -z
        addQuad(c[4], c[5], c[7], c[6], tex, mat); // +z
        addQuad(c[0], c[4], c[6], c[2], tex, mat); // -x
        addQuad(c[1], c[3], c[7], c[5], tex, mat); // +x
        addQuad(c[0], c[1], c[5], c[4], tex, mat); // -y
        addQuad(c[2], c[6], c[7], c[3], tex, mat); // +y
    }
    bodyTriangles_ = tris_.size() - bodyFirstTriangle_;
    for (size_t i = bodyFirstVertex_; i < verts_.size(); ++i)
        bodyVertices_.push_back(cv::Vec3d(verts_[i]));
}

void Scene::placeRigBody(const cv::Matx33d& R_rw, const cv::Vec3d& t_rw)
{
    if (bodyTriangles_ == 0)
        return;
    RTCGeometry geom = rtcGetGeometry(scene_, 0);
    const cv::Matx33d R_wr = R_rw.t();
    for (size_t i = 0; i < bodyVertices_.size(); ++i) // the buffer Embree shares
        verts_[bodyFirstVertex_ + i] = cv::Vec3f(R_wr * (bodyVertices_[i] - t_rw));
    computeNormals(bodyFirstTriangle_);
    rtcUpdateGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0);
    rtcCommitGeometry(geom);
    rtcCommitScene(scene_);
    const RTCError e = rtcGetDeviceError(device_);
    if (e != RTC_ERROR_NONE)
        CV_Error(cv::Error::StsError, cv::format("Embree failed to rebuild the scene around the rig (error %d)", int(e)));
}

void Scene::commit()
{
    computeNormals(0);
    device_ = rtcNewDevice(nullptr);
    if (!device_)
        CV_Error(cv::Error::StsError, cv::format("cannot create an Embree device (error %d)", rtcGetDeviceError(nullptr)));
    rtcSetDeviceErrorFunction(device_, embreeError, nullptr);
    rtcSetDeviceMemoryMonitorFunction(device_, countEmbreeMemory, &embreeMemory_);
    scene_ = rtcNewScene(device_);
    rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
    RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    // Embree reads the mesh's own arrays (no copies). It may read a vertex as 16 bytes: the vertex array keeps
    // room for one more, and is not resized after this (placeRigBody moves vertices in place).
    verts_.push_back(cv::Vec3f(0, 0, 0));
    verts_.pop_back();
    rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, verts_.data(), 0, sizeof(cv::Vec3f),
                               verts_.size());
    rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, tris_.data(), 0, sizeof(cv::Vec3i),
                               tris_.size());
    if (rtcGetDeviceError(device_) != RTC_ERROR_NONE)
        CV_Error(cv::Error::StsNoMem, "Embree could not take the scene buffers");
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene_, geom);
    rtcReleaseGeometry(geom);
    rtcCommitScene(scene_);
    const RTCError e = rtcGetDeviceError(device_);
    if (e != RTC_ERROR_NONE)
        CV_Error(cv::Error::StsError, cv::format("Embree failed to build the scene (error %d)", int(e)));
}

Scene::~Scene()
{
    if (scene_) rtcReleaseScene(scene_);
    if (device_) rtcReleaseDevice(device_);
}

cv::Vec2f Scene::uvAt(unsigned prim, float b1, float b2) const
{
    const cv::Vec3i& t = tris_[prim];
    return (1 - b1 - b2) * uvs_[t[0]] + b1 * uvs_[t[1]] + b2 * uvs_[t[2]];
}

cv::Matx23f Scene::uvGradient(unsigned prim) const
{
    // Barycentrics of p + dp: b + G^-1 (e1 . dp, e2 . dp), G the Gram matrix of the edges; uv moves by U db.
    const cv::Vec3i& t = tris_[prim];
    const cv::Vec3f e1 = verts_[t[1]] - verts_[t[0]], e2 = verts_[t[2]] - verts_[t[0]];
    const float d00 = e1.dot(e1), d01 = e1.dot(e2), d11 = e2.dot(e2);
    const float den = d00 * d11 - d01 * d01;
    if (!(std::abs(den) > 0))
        return cv::Matx23f::zeros();
    const cv::Matx22f Ginv(d11 / den, -d01 / den, -d01 / den, d00 / den);
    const cv::Vec2f u1 = uvs_[t[1]] - uvs_[t[0]], u2 = uvs_[t[2]] - uvs_[t[0]];
    const cv::Matx22f U(u1[0], u2[0], u1[1], u2[1]);
    const cv::Matx23f E(e1[0], e1[1], e1[2], e2[0], e2[1], e2[2]);
    return (U * Ginv) * E;
}

void Scene::computeNormals(size_t first)
{
    normals_.resize(tris_.size());
    for (size_t i = first; i < tris_.size(); ++i) {
        const cv::Vec3i& t = tris_[i];
        const cv::Vec3f n = (verts_[t[1]] - verts_[t[0]]).cross(verts_[t[2]] - verts_[t[0]]);
        const float l = static_cast<float>(cv::norm(n));
        normals_[i] = l > 0 ? n / l : cv::Vec3f(0, 0, 1);
    }
}

void Scene::checkCameraPosition(const cv::Vec3d& c, int frame) const
{
    const double m = 0.05;
    if (hasBounds_)
        for (int k = 0; k < 3; ++k)
            if (!(c[k] > lo_[k] + m && c[k] < hi_[k] - m))
                CV_Error(cv::Error::StsOutOfRange,
                         cv::format("frame %d: the camera centre (%.4g, %.4g, %.4g) is outside the room "
                                    "x [%.1f, %.1f], y [%.1f, %.1f], z [%.1f, %.1f]; shorten the path "
                                    "(--frames, --step; --turntable-radius on a turntable) or move its start",
                                    frame, c[0], c[1], c[2], lo_[0], hi_[0], lo_[1], hi_[1], lo_[2], hi_[2]));
    for (const auto& o : obstacles_) {
        bool inside = true;
        for (int k = 0; k < 3; ++k)
            inside = inside && c[k] > o.lo[k] - m && c[k] < o.hi[k] + m;
        if (inside)
            CV_Error(cv::Error::StsOutOfRange,
                     cv::format("frame %d: the camera centre (%.4g, %.4g, %.4g) is inside an object of the scene; "
                                "shorten the path (--frames, --step; --turntable-radius on a turntable) or move its start",
                                frame, c[0], c[1], c[2]));
    }
}

} // namespace render
} // namespace cvomni
