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
    } catch (const std::exception& e) {
        // OpenCV's parser lets some malformed input through as std::length_error and the like (found by fuzzing).
        fileError(path, "", std::string("not a valid OpenCV FileStorage YAML (") + e.what() + ")");
    }
    if (!fs.isOpened())
        fileError(path, "", "not a valid OpenCV FileStorage YAML");
    return fs;
}

/** The numbers of a FileStorage matrix (an !!opencv-matrix map {rows, cols, dt, data}, a plain list, or a
number), checked before anything is allocated from the file's rows and cols. */
std::vector<double> matrixNumbers(const FileNode& n, const std::string& name, const std::string& path)
{
    std::vector<double> v;
    FileNode data = n;
    size_t expected = 0;
    if (n.isReal() || n.isInt())
        return {static_cast<double>(n)};
    if (n.isMap()) {
        const FileNode rows = n["rows"], cols = n["cols"];
        if (!rows.isInt() || !cols.isInt())
            fileError(path, name + ".rows", "rows and cols must be integers");
        const int r = static_cast<int>(rows), c = static_cast<int>(cols);
        if (r < 1 || c < 1 || r > 16 || c > 16)
            fileError(path, name, "is not a small matrix (rows " + std::to_string(r) + ", cols " + std::to_string(c) +
                                      ")");
        expected = static_cast<size_t>(r) * c;
        data = n["data"];
        if (!data.isSeq())
            fileError(path, name + ".data", "missing or not a list");
    } else if (!n.isSeq()) {
        fileError(path, name, "is not a matrix of numbers");
    }
    if (data.size() > 256)
        fileError(path, name, "is not a small matrix");
    for (FileNodeIterator it = data.begin(); it != data.end(); ++it) {
        if (!(*it).isReal() && !(*it).isInt())
            fileError(path, name, "is not a matrix of numbers");
        v.push_back(static_cast<double>(*it));
    }
    if (expected && v.size() != expected)
        fileError(path, name + ".data", "has " + std::to_string(v.size()) + " numbers for " +
                                            std::to_string(expected) + " elements");
    return v;
}

/** The first present of the names: `count` finite numbers. */
std::vector<double> readMatrix(const FileStorage& fs, const std::vector<std::string>& names, size_t count,
                               const std::string& path)
{
    for (const std::string& name : names) {
        const FileNode n = fs[name];
        if (n.empty() || n.isNone())
            continue;
        std::vector<double> v;
        try {
            v = matrixNumbers(n, name, path);
        } catch (const cv::Exception& e) {
            if (e.code == Error::StsParseError)
                throw;
            fileError(path, name, "is not a matrix (" + e.err + ")");
        }
        if (v.size() != count)
            fileError(path, name, "needs " + std::to_string(count) + " elements, got " + std::to_string(v.size()));
        for (size_t i = 0; i < count; ++i)
            if (!std::isfinite(v[i]))
                fileError(path, name, "element " + std::to_string(i) + " is not finite");
        return v;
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

std::vector<double> readK(const FileStorage& fs, const std::string& path)
{
    const std::vector<double> K = readMatrix(fs, {"camera_matrix", "K"}, 9, path);
    const double* k = K.data();
    if (k[3] != 0 || k[6] != 0 || k[7] != 0 || k[8] != 1)
        fileError(path, "camera_matrix", "is not a camera matrix [fx s cx; 0 fy cy; 0 0 1]");
    return K;
}

std::vector<LensRecord> readOmnidir(const std::string& text, const std::string& path)
{
    FileStorage fs = openYaml(text, path);
    const std::vector<double> K = readK(fs, path);
    const std::vector<double> D = readMatrix(fs, {"distortion_coefficients", "D"}, 4, path);
    const std::vector<double> xi = readMatrix(fs, {"xi"}, 1, path);
    const double* k = K.data();
    const double* d = D.data();
    const double off = -kOpenCVPixelOffset;
    LensRecord r;
    r.model = "mei";
    r.params = {xi[0], k[0], k[4], k[1], k[2] + off, k[5] + off, d[0], d[1], d[2], d[3]};
    r.width = readSize(fs, "image_width", path);
    r.height = readSize(fs, "image_height", path);
    return {r};
}

std::vector<LensRecord> readFisheye(const std::string& text, const std::string& path)
{
    FileStorage fs = openYaml(text, path);
    const std::vector<double> K = readK(fs, path);
    for (const char* name : {"distortion_coefficients", "D"}) {
        const FileNode dn = fs[name];
        if (dn.empty() || dn.isNone())
            continue;
        const std::vector<double> D = matrixNumbers(dn, name, path);
        if (D.size() != 4)
            fileError(path, name, "has " + std::to_string(D.size()) +
                                      " coefficients: a pinhole calibration, not cv::fisheye's (k1, k2, k3, k4)");
        break;
    }
    const std::vector<double> D = readMatrix(fs, {"distortion_coefficients", "D"}, 4, path);
    const double* k = K.data();
    if (k[1] != 0)
        fileError(path, "camera_matrix", "has a skew; cvomni's kb model has none");
    const double* d = D.data();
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
