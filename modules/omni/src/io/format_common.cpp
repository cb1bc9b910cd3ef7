// The registry of camera file formats and the helpers they share.
#include "camera_format.hpp"
#include "json_fields.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cctype>

namespace cv {
namespace omni {
namespace io {

void fileError(const std::string& path, const std::string& key, const std::string& what)
{
    std::string msg = "'" + path + "': ";
    if (!key.empty())
        msg += "key '" + key + "': ";
    CV_Error(Error::StsParseError, msg + what);
}

void checkParams(const LensRecord& record, size_t n, const std::string& path)
{
    if (record.params.size() != n)
        fileError(path, "", record.model + " needs " + std::to_string(n) + " parameters, got " +
                                std::to_string(record.params.size()));
    for (size_t i = 0; i < n; ++i)
        if (!std::isfinite(record.params[i]))
            fileError(path, "", record.model + " parameter " + std::to_string(i) + " is not finite");
}

std::vector<double> readNumbers(std::istream& in, const std::string& key, const std::string& path)
{
    std::vector<double> v;
    std::string tok;
    while (in >> tok) {
        char* end = nullptr;
        const double x = std::strtod(tok.c_str(), &end);
        if (end == tok.c_str() || *end != '\0')
            fileError(path, key, "'" + tok + "' is not a number");
        if (!std::isfinite(x))
            fileError(path, key, "'" + tok + "' is not finite");
        v.push_back(x);
    }
    return v;
}

std::string numberText(double x)
{
    char buf[40];
    std::snprintf(buf, sizeof(buf), "%.17g", x);
    std::string s(buf);
    // "%.17g" gives the exact double; a shorter form reads back the same when it does.
    for (int precision = 6; precision < 17; ++precision) {
        std::snprintf(buf, sizeof(buf), "%.*g", precision, x);
        if (std::strtod(buf, nullptr) == x) {
            s = buf;
            break;
        }
    }
    // YAML and JSON readers take "1" as an integer: keep a real number recognisable.
    if (s.find_first_of(".eEn") == std::string::npos)
        s += ".0";
    return s;
}

double kbHeldAngleDeg(const double k[4], double dMax, double thetaMaxDeg)
{
    const int steps = 20000;
    double prev = 0;
    for (int i = 1; i <= steps; ++i) {
        const double t = thetaMaxDeg * CV_PI / 180.0 * i / steps;
        const double t2 = t * t;
        const double d = t * (1 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))));
        if (d >= dMax || d <= prev) {
            if (d <= prev)  // stops increasing: the last increasing angle
                return thetaMaxDeg * (i - 1) / steps;
            // linear interpolation to d = dMax
            const double f = (dMax - prev) / (d - prev);
            return thetaMaxDeg * (i - 1 + f) / steps;
        }
        prev = d;
    }
    return thetaMaxDeg;
}

void checkRotation(const Matx33d& R, const std::string& key, const std::string& path)
{
    for (int i = 0; i < 9; ++i)
        if (!std::isfinite(R.val[i]))
            fileError(path, key, "is not finite");
    const double off = norm(R.t() * R - Matx33d::eye(), NORM_INF);
    if (off > 1e-6)
        fileError(path, key, "is not a rotation (R^T R differs from the identity by " + numberText(off) + ")");
    if (determinant(R) < 0)
        fileError(path, key, "is not a rotation (a reflection: its determinant is -1)");
}

Vec4d quaternionOf(const Matx33d& R)
{
    // Shepperd's method: from the largest of the four squared components, the others by the off-diagonal terms.
    const double tr = R(0, 0) + R(1, 1) + R(2, 2);
    Vec4d q;  // x, y, z, w
    if (tr >= R(0, 0) && tr >= R(1, 1) && tr >= R(2, 2)) {
        const double s = 2 * std::sqrt(1 + tr);
        q = Vec4d((R(2, 1) - R(1, 2)) / s, (R(0, 2) - R(2, 0)) / s, (R(1, 0) - R(0, 1)) / s, s / 4);
    } else if (R(0, 0) >= R(1, 1) && R(0, 0) >= R(2, 2)) {
        const double s = 2 * std::sqrt(1 + R(0, 0) - R(1, 1) - R(2, 2));
        q = Vec4d(s / 4, (R(0, 1) + R(1, 0)) / s, (R(0, 2) + R(2, 0)) / s, (R(2, 1) - R(1, 2)) / s);
    } else if (R(1, 1) >= R(2, 2)) {
        const double s = 2 * std::sqrt(1 - R(0, 0) + R(1, 1) - R(2, 2));
        q = Vec4d((R(0, 1) + R(1, 0)) / s, s / 4, (R(1, 2) + R(2, 1)) / s, (R(0, 2) - R(2, 0)) / s);
    } else {
        const double s = 2 * std::sqrt(1 - R(0, 0) - R(1, 1) + R(2, 2));
        q = Vec4d((R(0, 2) + R(2, 0)) / s, (R(1, 2) + R(2, 1)) / s, s / 4, (R(1, 0) - R(0, 1)) / s);
    }
    if (q[3] < 0)
        q = -q;
    return q / norm(q);
}

Matx33d rotationOf(const Vec4d& q)
{
    const double x = q[0], y = q[1], z = q[2], w = q[3];
    return Matx33d(1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),
                   2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
                   2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y));
}

bool startsWith(const std::string& text, char c)
{
    for (char ch : text) {
        if (std::isspace(static_cast<unsigned char>(ch)))
            continue;
        return ch == c;
    }
    return false;
}

const std::vector<CameraFormat>& cameraFormats()
{
    static const std::vector<CameraFormat> formats = {
        cvomniFormat(),        basaltFormat(),        woodscapeFormat(), kalibrFormat(),
        opencvOmnidirFormat(), opencvFisheyeFormat(), ocamcalibFormat(), colmapFormat(),
    };
    return formats;
}

const CameraFormat& cameraFormat(const std::string& name)
{
    std::string names;
    for (const CameraFormat& f : cameraFormats()) {
        if (f.name == name)
            return f;
        names += (names.empty() ? "" : ", ") + f.name;
    }
    CV_Error(Error::StsBadArg, "unknown camera file format '" + name + "' (formats: " + names + ")");
}

const CameraFormat& detectCameraFormat(const std::string& text, const std::string& path)
{
    for (const CameraFormat& f : cameraFormats())
        if (f.detect(text))
            return f;
    if (startsWith(text, '{'))
        parseJson(text, path); // a broken JSON file: say where it breaks
    std::string names;
    for (const CameraFormat& f : cameraFormats())
        names += (names.empty() ? "" : ", ") + f.name;
    fileError(path, "", "not a camera file of a known format (" + names + "); give the format to read it as");
}

} // namespace io
} // namespace omni
} // namespace cv
