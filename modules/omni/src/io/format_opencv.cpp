// OpenCV's calibration files (FileStorage YAML), the two formats that share the reader:
// - opencv-omnidir: what opencv_contrib's omni_calibration sample writes after cv::omnidir::calibrate:
//   calibration_time, flags, camera_matrix (K = [fx s cx; 0 fy cy; 0 0 1]), distortion_coefficients
//   (D = [k1, k2, p1, p2]), xi; cvomni adds image_width, image_height (as OpenCV's calibration sample does).
//   -> mei [xi, fx, fy, s, cx, cy, k1, k2, p1, p2].
// - opencv-fisheye: the cv::fisheye calibration, as OpenCV's camera calibration tutorial writes it:
//   calibration_time, image_width, image_height, flags, fisheye_model: 1, camera_matrix, distortion_coefficients
//   (D = [k1, k2, k3, k4]) -> kb [fx, fy, cx, cy, k1, k2, k3, k4].
// The reader also takes the short names K and D. OpenCV's pixel centres are at integer coordinates: cx, cy are
// cvomni's minus 0.5.
#include "camera_format.hpp"

#include <cmath>
#include <ctime>

namespace cv {
namespace omni {
namespace io {
namespace {

bool isFileStorageYaml(const std::string& text)
{
    return text.rfind("%YAML", 0) == 0;
}

bool hasTopLevelKey(const std::string& text, const std::string& key)
{
    return text.find("\n" + key + ":") != std::string::npos;
}

bool detectOmnidir(const std::string& text)
{
    return isFileStorageYaml(text) && hasTopLevelKey(text, "xi");
}

bool detectFisheye(const std::string& text)
{
    return isFileStorageYaml(text) && !hasTopLevelKey(text, "xi") &&
           (hasTopLevelKey(text, "camera_matrix") || hasTopLevelKey(text, "K"));
}

FileStorage openYaml(const std::string& text, const std::string& path)
{
    FileStorage fs;
    try {
        fs.open(text, FileStorage::READ | FileStorage::MEMORY | FileStorage::FORMAT_YAML);
    } catch (const cv::Exception& e) {
        fileError(path, "", "not a valid OpenCV FileStorage YAML (" + e.err + ")");
    }
    if (!fs.isOpened())
        fileError(path, "", "not a valid OpenCV FileStorage YAML");
    return fs;
}

/** The first present of the names, read as a CV_64F matrix of `count` elements. */
Mat readMatrix(const FileStorage& fs, const std::vector<std::string>& names, int count, const std::string& path)
{
    for (const std::string& name : names) {
        const FileNode n = fs[name];
        if (n.empty() || n.isNone())
            continue;
        Mat m;
        try {
            if (n.isReal() || n.isInt())
                m = Mat(1, 1, CV_64F, Scalar(static_cast<double>(n)));
            else
                n >> m;
        } catch (const cv::Exception& e) {
            fileError(path, name, "is not a matrix (" + e.err + ")");
        }
        if (m.empty() || m.channels() != 1)
            fileError(path, name, "is not a matrix of numbers");
        m.convertTo(m, CV_64F);
        if (static_cast<int>(m.total()) != count)
            fileError(path, name, "needs " + std::to_string(count) + " elements, got " + std::to_string(m.total()));
        for (int i = 0; i < count; ++i)
            if (!std::isfinite(m.at<double>(i)))
                fileError(path, name, "element " + std::to_string(i) + " is not finite");
        return m.reshape(1, 1);
    }
    fileError(path, names[0], "missing");
}

int readSize(const FileStorage& fs, const char* name, const std::string& path)
{
    const FileNode n = fs[name];
    if (n.empty() || n.isNone())
        return 0;
    if (!n.isInt() && !n.isReal())
        fileError(path, name, "is not a number");
    const double x = static_cast<double>(n);
    if (!(x >= 0 && x <= 1e6 && x == std::floor(x)))
        fileError(path, name, "is not an image size in pixels");
    return static_cast<int>(x);
}

Mat readK(const FileStorage& fs, const std::string& path)
{
    Mat K = readMatrix(fs, {"camera_matrix", "K"}, 9, path);
    const double* k = K.ptr<double>();
    if (k[3] != 0 || k[6] != 0 || k[7] != 0 || k[8] != 1)
        fileError(path, "camera_matrix", "is not a camera matrix [fx s cx; 0 fy cy; 0 0 1]");
    return K;
}

std::vector<LensRecord> readOmnidir(const std::string& text, const std::string& path)
{
    FileStorage fs = openYaml(text, path);
    const Mat K = readK(fs, path);
    const Mat D = readMatrix(fs, {"distortion_coefficients", "D"}, 4, path);
    const Mat xi = readMatrix(fs, {"xi"}, 1, path);
    const double* k = K.ptr<double>();
    const double* d = D.ptr<double>();
    const double off = -kOpenCVPixelOffset;
    LensRecord r;
    r.model = "mei";
    r.params = {xi.at<double>(0), k[0], k[4], k[1], k[2] + off, k[5] + off, d[0], d[1], d[2], d[3]};
    r.width = readSize(fs, "image_width", path);
    r.height = readSize(fs, "image_height", path);
    return {r};
}

std::vector<LensRecord> readFisheye(const std::string& text, const std::string& path)
{
    FileStorage fs = openYaml(text, path);
    const Mat K = readK(fs, path);
    const FileNode dn = fs["distortion_coefficients"].empty() ? fs["D"] : fs["distortion_coefficients"];
    if (!dn.empty() && !dn.isNone()) {
        Mat D;
        try {
            dn >> D;
        } catch (const cv::Exception&) {
        }
        if (!D.empty() && D.total() != 4)
            fileError(path, "distortion_coefficients",
                      "has " + std::to_string(D.total()) +
                          " coefficients: a pinhole calibration, not cv::fisheye's (k1, k2, k3, k4)");
    }
    const Mat D = readMatrix(fs, {"distortion_coefficients", "D"}, 4, path);
    const double* k = K.ptr<double>();
    if (k[1] != 0)
        fileError(path, "camera_matrix", "has a skew; cvomni's kb model has none");
    const double* d = D.ptr<double>();
    const double off = -kOpenCVPixelOffset;
    LensRecord r;
    r.model = "kb";
    r.params = {k[0], k[4], k[2] + off, k[5] + off, d[0], d[1], d[2], d[3]};
    r.width = readSize(fs, "image_width", path);
    r.height = readSize(fs, "image_height", path);
    return {r};
}

std::string nowText()
{
    const std::time_t t = std::time(nullptr);
    char buf[64];
    std::strftime(buf, sizeof(buf), "%c", std::localtime(&t));
    return buf;
}

std::string writeFileStorage(const LensRecord& r, bool omnidir)
{
    const std::vector<double>& p = r.params;
    const double off = kOpenCVPixelOffset;
    Matx33d K;
    Mat D(1, 4, CV_64F);
    if (omnidir) {
        CV_Assert(r.model == "mei" && p.size() == 10);
        K = Matx33d(p[1], p[3], p[4] + off, 0, p[2], p[5] + off, 0, 0, 1);
        for (int i = 0; i < 4; ++i)
            D.at<double>(i) = p[6 + i];
    } else {
        CV_Assert(r.model == "kb" && p.size() == 8);
        K = Matx33d(p[0], 0, p[2] + off, 0, p[1], p[3] + off, 0, 0, 1);
        for (int i = 0; i < 4; ++i)
            D.at<double>(i) = p[4 + i];
    }
    FileStorage fs(".yml", FileStorage::WRITE | FileStorage::MEMORY | FileStorage::FORMAT_YAML);
    fs << "calibration_time" << nowText();
    fs << "image_width" << r.width;
    fs << "image_height" << r.height;
    fs << "flags" << 0;
    if (!omnidir)
        fs << "fisheye_model" << 1;
    fs << "camera_matrix" << Mat(K);
    fs << "distortion_coefficients" << D;
    if (omnidir)
        fs << "xi" << p[0];
    return fs.releaseAndGetString();
}

std::string writeOmnidir(const LensRecord& r)
{
    return writeFileStorage(r, true);
}

std::string writeFisheye(const LensRecord& r)
{
    return writeFileStorage(r, false);
}

double heldOmnidir(const LensRecord&)
{
    return 180.0;
}

double heldFisheye(const LensRecord& r)
{
    // cv::fisheye::projectPoints takes theta = atan(|(x, y)| / z) (rays in front only) and undistortPoints clamps the
    // distorted radius d(theta) to pi / 2.
    const double k[4] = {r.params.at(4), r.params.at(5), r.params.at(6), r.params.at(7)};
    return kbHeldAngleDeg(k, CV_PI / 2, 90.0);
}

} // namespace

CameraFormat opencvOmnidirFormat()
{
    return {"opencv-omnidir", {"mei"}, detectOmnidir, readOmnidir, writeOmnidir, heldOmnidir};
}

CameraFormat opencvFisheyeFormat()
{
    return {"opencv-fisheye", {"kb"}, detectFisheye, readFisheye, writeFisheye, heldFisheye};
}

} // namespace io
} // namespace omni
} // namespace cv
