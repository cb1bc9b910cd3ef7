// Undistortion of omnidirectional images: for every pixel of a perspective, equirectangular or cubemap view, its
// direction, the fisheye ray R' d and, through OmniCamera::rayToPixel (the one definition of the lens), the
// fisheye pixel to sample with cv::remap.
#include "opencv2/omni/undistort.hpp"
#include "essential_input.hpp"
#include "in_view_field.hpp"

#include <opencv2/imgproc.hpp>

#include <climits>
#include <cmath>

namespace cv {
namespace omni {

namespace {

/** Where the maps send output pixels the lens does not see: far enough outside the source image for any
interpolation kernel (Lanczos4 reaches 4 pixels), and within CV_16S for convertMaps. */
const float kOutside = -100.f;

/** A face's cell in the 4 x 3 horizontal cross (column, row). */
const Point kFaceCell[6] = {Point(1, 1), Point(2, 1), Point(3, 1), Point(0, 1), Point(1, 0), Point(1, 2)};

Matx33d rotationOrIdentity(InputArray R) { return R.empty() ? Matx33d::eye() : detail::rotationArgument(R); }

/** Everything a view needs to turn an output pixel into a fisheye ray and back. */
struct View {
    int mode = UNDISTORT_PERSPECTIVE;
    Size size;
    Matx33d R = Matx33d::eye();     // fisheye -> virtual
    Matx33d K = Matx33d::eye();     // PERSPECTIVE
    Matx33d Kinv = Matx33d::eye();
    double lonSpan = 2 * CV_PI, latSpan = CV_PI; // EQUIRECTANGULAR, radians
    int face = 0;                   // CUBEMAP face side s
    Matx33d faceR[6];               // CUBEMAP: d_face = faceR[k] * d_cube
};

View makeView(int mode, Size size, InputArray R, double fov, InputArray K, const char* fn)
{
    View v;
    v.mode = mode;
    v.size = size;
    if (size.width <= 0 || size.height <= 0)
        CV_Error(Error::StsBadSize, format("%s: size must be positive (got %d x %d)", fn, size.width, size.height));
    if (!std::isfinite(fov))
        CV_Error(Error::StsOutOfRange, format("%s: fov must be finite", fn));
    if (fov < 0)
        CV_Error(Error::StsOutOfRange, format("%s: fov must be positive, or 0 for the mode's default (got %g)", fn, fov));
    v.R = rotationOrIdentity(R);
    switch (mode) {
    case UNDISTORT_PERSPECTIVE: {
        if (!K.empty()) {
            const Mat k = K.getMat();
            if (k.total() != 9 || k.channels() != 1 || (k.depth() != CV_32F && k.depth() != CV_64F))
                CV_Error(Error::StsBadArg, format("%s: K must be a 3x3 CV_32F or CV_64F matrix", fn));
            Mat kd;
            k.reshape(1, 3).convertTo(kd, CV_64F);
            v.K = Matx33d(kd.ptr<double>());
            if (!checkRange(kd) || !(std::abs(determinant(v.K)) > 1e-12))
                CV_Error(Error::StsBadArg, format("%s: K must be finite and invertible", fn));
        } else {
            const double f = fov <= 0 ? 90.0 : fov;
            if (!(f > 0 && f < 180))
                CV_Error(Error::StsOutOfRange,
                         format("%s: a UNDISTORT_PERSPECTIVE view needs fov in (0, 180) degrees (got %g)", fn, fov));
            v.K = perspectiveCameraMatrix(size, f);
        }
        v.Kinv = v.K.inv();
        break;
    }
    case UNDISTORT_EQUIRECTANGULAR: {
        const double f = fov <= 0 ? 360.0 : fov;
        if (!(f > 0 && f <= 360))
            CV_Error(Error::StsOutOfRange,
                     format("%s: a UNDISTORT_EQUIRECTANGULAR view needs fov in (0, 360] degrees (got %g)", fn, fov));
        v.lonSpan = f * CV_PI / 180.0;
        v.latSpan = v.lonSpan * size.height / size.width;
        if (!(v.latSpan <= CV_PI * (1 + 1e-12)))
            CV_Error(Error::StsBadSize,
                     format("%s: UNDISTORT_EQUIRECTANGULAR latitude span fov * height / width = %g degrees exceeds "
                            "180 (use width >= 2 height for the whole sphere)", fn, v.latSpan * 180.0 / CV_PI));
        break;
    }
    case UNDISTORT_CUBEMAP: {
        if (size.width % 4 != 0 || size.height % 3 != 0 || size.width / 4 != size.height / 3)
            CV_Error(Error::StsBadSize, format("%s: a UNDISTORT_CUBEMAP view (horizontal cross) needs size (4 s, 3 s) "
                                               "(got %d x %d)",
                                               fn, size.width, size.height));
        v.face = size.width / 4;
        for (int k = 0; k < 6; ++k)
            v.faceR[k] = cubemapFaceRotation(CubemapFace(k));
        break;
    }
    default:
        CV_Error(Error::StsBadFlag, format("%s: unknown mode %d (expected UNDISTORT_PERSPECTIVE = 1, "
                                           "UNDISTORT_EQUIRECTANGULAR = 2 or UNDISTORT_CUBEMAP = 3)", fn, mode));
    }
    return v;
}

/** Direction in the virtual frame of the output pixel (u, v) (project convention); false for the empty cells of
a cubemap. */
inline bool viewDirection(const View& v, double u, double w, Vec3d& d)
{
    switch (v.mode) {
    case UNDISTORT_PERSPECTIVE:
        d = v.Kinv * Vec3d(u, w, 1.0);
        return true;
    case UNDISTORT_EQUIRECTANGULAR: {
        const double lon = (u / v.size.width - 0.5) * v.lonSpan;
        const double lat = (w / v.size.height - 0.5) * v.latSpan;
        const double cl = std::cos(lat);
        d = Vec3d(cl * std::sin(lon), std::sin(lat), cl * std::cos(lon));
        return true;
    }
    default: { // CUBEMAP
        const int s = v.face;
        const int cx = std::min(3, static_cast<int>(u / s)), cy = std::min(2, static_cast<int>(w / s));
        for (int k = 0; k < 6; ++k)
            if (kFaceCell[k].x == cx && kFaceCell[k].y == cy) {
                const Vec3d df(u - cx * s - 0.5 * s, w - cy * s - 0.5 * s, 0.5 * s);
                d = v.faceR[k].t() * df;
                return true;
            }
        return false;
    }
    }
}


} // namespace

Matx33d cubemapFaceRotation(CubemapFace face)
{
    // Rows: the face camera's x, y, z axes in the cube frame.
    switch (face) {
    case CUBEMAP_FRONT: return Matx33d(1, 0, 0, 0, 1, 0, 0, 0, 1);
    case CUBEMAP_RIGHT: return Matx33d(0, 0, -1, 0, 1, 0, 1, 0, 0);
    case CUBEMAP_BACK: return Matx33d(-1, 0, 0, 0, 1, 0, 0, 0, -1);
    case CUBEMAP_LEFT: return Matx33d(0, 0, 1, 0, 1, 0, -1, 0, 0);
    case CUBEMAP_UP: return Matx33d(1, 0, 0, 0, 0, 1, 0, -1, 0);
    case CUBEMAP_DOWN: return Matx33d(1, 0, 0, 0, 0, -1, 0, 1, 0);
    default:
        CV_Error(Error::StsOutOfRange, format("cubemap face must be in 0..5 (got %d)", face));
    }
}

Rect cubemapFaceRect(CubemapFace face, Size size)
{
    if (face < 0 || face > 5)
        CV_Error(Error::StsOutOfRange, format("cubemap face must be in 0..5 (got %d)", face));
    if (size.width <= 0 || size.width % 4 != 0 || size.height % 3 != 0 || size.width / 4 != size.height / 3)
        CV_Error(Error::StsBadSize, format("a UNDISTORT_CUBEMAP view (horizontal cross) needs size (4 s, 3 s) "
                                           "(got %d x %d)",
                                           size.width, size.height));
    const int s = size.width / 4;
    return Rect(kFaceCell[face].x * s, kFaceCell[face].y * s, s, s);
}

Matx33d perspectiveCameraMatrix(Size size, double fov)
{
    if (!(fov > 0 && fov < 180))
        CV_Error(Error::StsOutOfRange, format("a perspective view needs fov in (0, 180) degrees (got %g)", fov));
    if (size.width <= 0 || size.height <= 0)
        CV_Error(Error::StsBadSize, format("size must be positive (got %d x %d)", size.width, size.height));
    const double f = 0.5 * size.width / std::tan(0.5 * fov * CV_PI / 180.0);
    return Matx33d(f, 0, 0.5 * size.width, 0, f, 0.5 * size.height, 0, 0, 1);
}

void initUndistortMap(const OmniCamera& camera, UndistortMode mode, Size size, OutputArray map1, OutputArray map2,
                      InputArray R, double fov, InputArray K, int m1type)
{
    camera.validate();
    if (m1type != CV_32FC1 && m1type != CV_32FC2 && m1type != CV_16SC2)
        CV_Error(Error::StsBadArg, format("initUndistortMap: m1type must be CV_32FC1, CV_32FC2 or CV_16SC2 (got %s)",
                                          typeToString(m1type).c_str()));
    const View v = makeView(mode, size, R, fov, K, "initUndistortMap");
    const Matx33d Rt = v.R.t();
    // PERSPECTIVE: the fisheye ray is linear in the pixel, R' K^-1 (u, v, 1), so it is stepped along the row.
    const Matx33d M = Rt * v.Kinv;
    const Vec3d step(M(0, 0), M(1, 0), M(2, 0));
    Mat mx(size, CV_32F), my(size, CV_32F);
    parallel_for_(Range(0, size.height), [&](const Range& rows) {
        for (int y = rows.start; y < rows.end; ++y) {
            float* px = mx.ptr<float>(y);
            float* py = my.ptr<float>(y);
            const Vec3d rowStart = M * Vec3d(0.5, y + 0.5, 1.0);
            for (int x = 0; x < size.width; ++x) {
                Vec3d d;
                Point2d p;
                bool seen;
                if (v.mode == UNDISTORT_PERSPECTIVE)
                    seen = camera.rayToPixel(rowStart + static_cast<double>(x) * step, p);
                else
                    seen = viewDirection(v, x + 0.5, y + 0.5, d) && camera.rayToPixel(Rt * d, p);
                if (seen && detail::inViewField(camera, p)) {
                    px[x] = static_cast<float>(p.x - 0.5); // cv::remap's coordinates: pixel centres at integers
                    py[x] = static_cast<float>(p.y - 0.5);
                } else {
                    px[x] = py[x] = kOutside;
                }
            }
        }
    });
    if (m1type == CV_32FC1) {
        map1.assign(mx);
        map2.assign(my);
    } else if (m1type == CV_32FC2) {
        Mat both;
        merge(std::vector<Mat>{mx, my}, both);
        map1.assign(both);
        if (map2.needed())
            map2.release();
    } else {
        Mat m1, m2;
        convertMaps(mx, my, m1, m2, CV_16SC2);
        map1.assign(m1);
        map2.assign(m2);
    }
}

void undistortImage(InputArray image, OutputArray undistorted, const OmniCamera& camera, UndistortMode mode, Size size,
                    InputArray R, double fov, InputArray K, int interpolation, int borderMode,
                    const Scalar& borderValue)
{
    if (image.empty())
        CV_Error(Error::StsBadArg, "undistortImage: image is empty");
    if (interpolation != INTER_NEAREST && interpolation != INTER_LINEAR && interpolation != INTER_CUBIC &&
        interpolation != INTER_LANCZOS4)
        CV_Error(Error::StsBadArg, format("undistortImage: interpolation must be INTER_NEAREST, INTER_LINEAR, "
                                          "INTER_CUBIC or INTER_LANCZOS4 (got %d)", interpolation));
    if (image.channels() > 4)
        CV_Error(Error::StsBadArg, format("undistortImage: image must have 1 to 4 channels (got %d)", image.channels()));
    Mat m1, m2;
    if (borderMode != BORDER_CONSTANT && borderMode != BORDER_REPLICATE && borderMode != BORDER_REFLECT &&
        borderMode != BORDER_WRAP && borderMode != BORDER_REFLECT_101 && borderMode != BORDER_TRANSPARENT)
        CV_Error(Error::StsBadArg, format("undistortImage: borderMode must be BORDER_CONSTANT, BORDER_REPLICATE, "
                                          "BORDER_REFLECT, BORDER_WRAP, BORDER_REFLECT_101 or BORDER_TRANSPARENT "
                                          "(got %d)", borderMode));
    initUndistortMap(camera, mode, size, m1, m2, R, fov, K, CV_32FC1);
    const Mat src = image.getMat();
    // cv::remap interpolates 8U, 16U, 16S, 32F and 64F only: the other depths go through a wider one that holds
    // their values exactly, and back (rounded and saturated, as remap does for its own integer depths).
    const int depth = src.depth();
    const int work = depth == CV_8S ? CV_16S : depth == CV_32S ? CV_64F : depth == CV_16F ? CV_32F : depth;
    Mat in = src, dst;
    if (work != depth)
        src.convertTo(in, work);
    if (borderMode == BORDER_TRANSPARENT && undistorted.needed() && undistorted.size() == size &&
        undistorted.type() == src.type()) {  // remap keeps the pixels it does not write
        if (work == depth)
            dst = undistorted.getMat();
        else
            undistorted.getMat().convertTo(dst, work);
    }
    remap(in, dst, m1, m2, interpolation, borderMode, borderValue);
    if (work == depth) {
        undistorted.assign(dst);
    } else {
        if (depth == CV_32S) {  // convertTo rounds double to int without saturating
            max(dst, static_cast<double>(INT_MIN), dst);
            min(dst, static_cast<double>(INT_MAX), dst);
        }
        Mat out;
        dst.convertTo(out, depth);
        undistorted.assign(out);
    }
}

void undistortPoints(InputArray points, OutputArray undistorted, const OmniCamera& camera, UndistortMode mode,
                     Size size, InputArray R, double fov, InputArray K, OutputArray mask)
{
    camera.validate();
    const View v = makeView(mode, size, R, fov, K, "undistortPoints");
    const Mat p = toPoints2d(points, "points");
    const int n = p.rows;
    Mat out(n, 2, CV_64F), m(n, 1, CV_8U);
    for (int i = 0; i < n; ++i) {
        const Point2d px(p.at<double>(i, 0), p.at<double>(i, 1));
        Point2d q(-1, -1);
        bool defined = false;
        Vec3d ray;
        if (detail::inViewField(camera, px) && camera.pixelToRay(px, ray)) {
            const Vec3d d = v.R * ray;
            switch (v.mode) {
            case UNDISTORT_PERSPECTIVE: {
                const Vec3d h = v.K * d;
                // A ray grazing the view's plane (d_z of 1e-300) projects beyond the doubles: not defined.
                if (d[2] > 0 && h[2] != 0 && std::isfinite(h[0] / h[2]) && std::isfinite(h[1] / h[2])) {
                    q = Point2d(h[0] / h[2], h[1] / h[2]);
                    defined = true;
                }
                break;
            }
            case UNDISTORT_EQUIRECTANGULAR: {
                const double lon = std::atan2(d[0], d[2]);
                const double lat = std::asin(std::max(-1.0, std::min(1.0, d[1] / std::sqrt(d.dot(d)))));
                q = Point2d((lon / v.lonSpan + 0.5) * size.width, (lat / v.latSpan + 0.5) * size.height);
                defined = true;
                break;
            }
            default: { // CUBEMAP: the face the ray points to is the one whose axis it is closest to
                int best = 0;
                double bestZ = -DBL_MAX;
                Vec3d df;
                for (int k = 0; k < 6; ++k) {
                    const Vec3d t = v.faceR[k] * d;
                    if (t[2] > bestZ) {
                        bestZ = t[2];
                        best = k;
                        df = t;
                    }
                }
                const double s = v.face;
                q = Point2d(kFaceCell[best].x * s + 0.5 * s * (1.0 + df[0] / df[2]),
                            kFaceCell[best].y * s + 0.5 * s * (1.0 + df[1] / df[2]));
                defined = true;
                break;
            }
            }
        }
        out.at<double>(i, 0) = q.x;
        out.at<double>(i, 1) = q.y;
        m.at<uchar>(i) = defined && q.x >= 0 && q.y >= 0 && q.x <= size.width && q.y <= size.height ? 1 : 0;
    }
    undistorted.assign(out);
    if (mask.needed())
        mask.assign(m);
}

} // namespace omni
} // namespace cv
