// COLMAP's cameras.txt (sparse/0/cameras.txt, as colmap model_converter writes it):
//   # Camera list with one line of data per camera:
//   #   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]
//   # Number of cameras: 1
//   1 OPENCV_FISHEYE 1024 768 fx fy cx cy k1 k2 k3 k4
// COLMAP's pixel centres are at +0.5 as cvomni's. Its fisheye models unproject to the plane z = 1 (CamFromImg returns
// (u, v) with the ray (u, v, 1)), so they hold rays below 90 degrees only. OPENCV_FISHEYE is exactly the
// Kannala-Brandt kb model and the one cvomni writes; SIMPLE_RADIAL_FISHEYE [f, cx, cy, k], RADIAL_FISHEYE
// [f, cx, cy, k1, k2] and THIN_PRISM_FISHEYE with zero tangential and prism terms are read as kb too.
#include "camera_format.hpp"

#include <cmath>
#include <sstream>

namespace cv {
namespace omni {
namespace io {
namespace {

const char* kModels[] = {"SIMPLE_PINHOLE",        "PINHOLE",         "SIMPLE_RADIAL",  "RADIAL",
                         "OPENCV",                "OPENCV_FISHEYE",  "FULL_OPENCV",    "FOV",
                         "SIMPLE_RADIAL_FISHEYE", "RADIAL_FISHEYE",  "THIN_PRISM_FISHEYE",
                         "RAD_TAN_THIN_PRISM_FISHEYE"};

bool isColmapModel(const std::string& s)
{
    for (const char* m : kModels)
        if (s == m)
            return true;
    return false;
}

bool detect(const std::string& text)
{
    if (text.find("# Camera list with one line of data per camera") != std::string::npos)
        return true;
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#')
            continue;
        std::istringstream t(line);
        std::string id, model;
        t >> id >> model;
        return !id.empty() && id.find_first_not_of("0123456789") == std::string::npos && isColmapModel(model);
    }
    return false;
}

std::vector<LensRecord> read(const std::string& text, const std::string& path)
{
    std::istringstream in(text);
    std::string line;
    std::vector<LensRecord> cams;
    int lineNo = 0;
    while (std::getline(in, line)) {
        ++lineNo;
        if (!line.empty() && line.back() == '\r')
            line.pop_back();
        if (line.find_first_not_of(" \t") == std::string::npos || line[line.find_first_not_of(" \t")] == '#')
            continue;
        const std::string key = "line " + std::to_string(lineNo);
        std::istringstream t(line);
        std::string id, model;
        t >> id >> model;
        const std::vector<double> v = readNumbers(t, key, path);
        if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
            fileError(path, key, "CAMERA_ID '" + id + "' is not a number");
        if (v.size() < 2)
            fileError(path, key, "needs CAMERA_ID MODEL WIDTH HEIGHT PARAMS[]");
        for (int k = 0; k < 2; ++k)
            if (v[k] < 0 || v[k] > 1e6 || v[k] != std::floor(v[k]))
                fileError(path, key, "WIDTH and HEIGHT must be image sizes in pixels");
        const std::vector<double> p(v.begin() + 2, v.end());
        auto need = [&](size_t n) {
            if (p.size() != n)
                fileError(path, key, model + " needs " + std::to_string(n) + " parameters, got " +
                                         std::to_string(p.size()));
        };
        LensRecord r;
        r.model = "kb";
        r.width = static_cast<int>(v[0]);
        r.height = static_cast<int>(v[1]);
        r.name = id;
        if (model == "OPENCV_FISHEYE") {
            need(8);
            r.params = p;
        } else if (model == "SIMPLE_RADIAL_FISHEYE") {
            need(4);
            r.params = {p[0], p[0], p[1], p[2], p[3], 0, 0, 0};
        } else if (model == "RADIAL_FISHEYE") {
            need(5);
            r.params = {p[0], p[0], p[1], p[2], p[3], p[4], 0, 0};
        } else if (model == "THIN_PRISM_FISHEYE") {
            need(12);  // fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, sx1, sy1
            if (p[6] != 0 || p[7] != 0 || p[10] != 0 || p[11] != 0)
                fileError(path, key, "THIN_PRISM_FISHEYE with tangential or thin-prism terms has no cvomni model");
            r.params = {p[0], p[1], p[2], p[3], p[4], p[5], p[8], p[9]};
        } else {
            fileError(path, key,
                      "model '" + model +
                          "' has no cvomni model (cvomni reads OPENCV_FISHEYE, SIMPLE_RADIAL_FISHEYE, RADIAL_FISHEYE "
                          "and THIN_PRISM_FISHEYE)");
        }
        cams.push_back(r);
    }
    if (cams.empty())
        fileError(path, "", "has no camera line (CAMERA_ID MODEL WIDTH HEIGHT PARAMS[])");
    return cams;
}

std::string write(const LensRecord& r)
{
    CV_Assert(r.model == "kb" && r.params.size() == 8);
    std::string s = "# Camera list with one line of data per camera:\n"
                    "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
                    "# Number of cameras: 1\n"
                    "1 OPENCV_FISHEYE " +
                    std::to_string(r.width) + " " + std::to_string(r.height);
    for (double p : r.params)
        s += " " + numberText(p);
    return s + "\n";
}

double held(const LensRecord& r)
{
    // CamFromImg gives the point on the plane z = 1: rays in front of the camera only; and the radius must still
    // increase with the angle for its Newton inversion.
    const double k[4] = {r.params.at(4), r.params.at(5), r.params.at(6), r.params.at(7)};
    return kbHeldAngleDeg(k, 1e300, 90.0);
}

} // namespace

CameraFormat colmapFormat()
{
    return {"colmap", {"kb"}, detect, read, write, held};
}

} // namespace io
} // namespace omni
} // namespace cv
