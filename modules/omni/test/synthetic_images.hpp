// Synthetic fisheye, pinhole and equirectangular images for the image tests (view field, features, undistortion).
// The lens formulas are written out here again, independently of OmniCamera, so the tests check the library
// against the paper's equations rather than against itself.
#ifndef OMNI_TEST_SYNTHETIC_IMAGES_HPP
#define OMNI_TEST_SYNTHETIC_IMAGES_HPP

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <functional>

namespace omni_test {

using cv::Mat;
using cv::Matx22d;
using cv::Matx33d;
using cv::Point2d;
using cv::Size;
using cv::Vec3d;

/** A fisheye lens written out from the paper: x = A (u - c), r = |x| / scale, theta = a r / (1 + b r^2); the view
field is |x| <= radius. Camera frame: x right, y down, z the optical axis. */
struct TestLens {
    double a = 1.0, b = 0.0, scale = 1000.0;
    Point2d c;
    double radius = 1.0;
    Matx22d A = Matx22d::eye();

    /** Equidistant/division lens whose circle of radius `radius` spans `fovDeg` degrees. */
    static TestLens make(Point2d c, double radius, double fovDeg, double b = 0.0)
    {
        TestLens L;
        L.c = c;
        L.radius = radius;
        L.b = b;
        const double R = radius / L.scale;
        L.a = (1.0 + b * R * R) * (0.5 * fovDeg * CV_PI / 180.0) / R;
        return L;
    }

    bool ray(double u, double v, Vec3d& d) const
    {
        const double dx = u - c.x, dy = v - c.y;
        const double x = A(0, 0) * dx + A(0, 1) * dy, y = A(1, 0) * dx + A(1, 1) * dy;
        const double rho = std::hypot(x, y);
        if (rho > radius)
            return false;
        const double r = rho / scale;
        const double th = a * r / (1.0 + b * r * r);
        if (rho == 0.0) {
            d = Vec3d(0, 0, 1);
            return true;
        }
        d = Vec3d(std::sin(th) * x / rho, std::sin(th) * y / rho, std::cos(th));
        return true;
    }

    /** Pixel of a direction (closed-form inverse of theta(r)); false outside the view field. */
    bool pixel(const Vec3d& dir, Point2d& p) const
    {
        const double n = std::sqrt(dir.dot(dir));
        const double th = std::acos(std::max(-1.0, std::min(1.0, dir[2] / n)));
        const double disc = a * a - 4.0 * b * th * th;
        if (disc < 0)
            return false;
        const double rho = scale * 2.0 * th / (a + std::sqrt(disc));
        if (rho > radius)
            return false;
        const double xy = std::hypot(dir[0], dir[1]);
        const double x = xy > 0 ? rho * dir[0] / xy : 0.0, y = xy > 0 ? rho * dir[1] / xy : 0.0;
        const Matx22d Ai = A.inv();
        p = c + Point2d(Ai(0, 0) * x + Ai(0, 1) * y, Ai(1, 0) * x + Ai(1, 1) * y);
        return true;
    }
};

/** A scene: brightness (or colour) of a direction in the world frame. */
using Texture = std::function<cv::Vec3f(const Vec3d& worldDir)>;

/** Longitude (about the world y axis, 0 at +z, positive towards +x) and latitude (positive towards -y, up). */
inline void lonLat(const Vec3d& d, double& lon, double& lat)
{
    const double n = std::sqrt(d.dot(d));
    lon = std::atan2(d[0], d[2]);
    lat = std::asin(std::max(-1.0, std::min(1.0, -d[1] / n)));
}

/** A smooth checkerboard on the sphere in longitude/latitude cells of `cellDeg` degrees. */
inline Texture checkerTexture(double cellDeg, double sharpness = 4.0)
{
    return [=](const Vec3d& d) {
        double lon, lat;
        lonLat(d, lon, lat);
        const double k = 180.0 / cellDeg;
        const double s = std::sin(k * lon) * std::sin(k * lat + 0.3);
        const float v = static_cast<float>(0.5 + 0.4 * std::tanh(sharpness * s));
        return cv::Vec3f(v, 0.8f * v + 0.1f, 1.0f - 0.8f * v);
    };
}

/** Texture looked up in an equirectangular image (CV_32FC3, longitude across, latitude down), bilinear. */
inline Texture equirectTexture(const Mat& pano)
{
    return [pano](const Vec3d& d) {
        double lon, lat;
        lonLat(d, lon, lat);
        const double x = (lon + CV_PI) / (2 * CV_PI) * pano.cols - 0.5;
        const double y = (CV_PI / 2 - lat) / CV_PI * pano.rows - 0.5;
        const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
        const double fx = x - x0, fy = y - y0;
        auto at = [&](int xx, int yy) {
            xx = ((xx % pano.cols) + pano.cols) % pano.cols;
            yy = std::max(0, std::min(pano.rows - 1, yy));
            return pano.at<cv::Vec3f>(yy, xx);
        };
        return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0)) +
               fy * ((1 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1));
    };
}

/** A random scene rich in corners and blobs (for SIFT): an equirectangular panorama of random ellipses and
rectangles of random grey levels, lightly blurred. */
inline Mat randomPanorama(Size size, uint64_t seed, int shapes = 2500)
{
    cv::RNG rng(seed);
    Mat pano(size, CV_32FC3, cv::Scalar::all(0.5));
    for (int i = 0; i < shapes; ++i) {
        const auto ry = rng.uniform(0, size.height);
        const auto rx = rng.uniform(0, size.width);
        const cv::Point p(rx, ry);
        const int s = rng.uniform(3, std::max(4, size.width / 40));
        const float g = rng.uniform(0.05f, 0.95f);
        const cv::Scalar col(g, rng.uniform(0.05f, 0.95f), 1.0f - g);
        if (i % 2) {
            const double angle = rng.uniform(0.0, 180.0);
            const int h = rng.uniform(2, s + 1);
            cv::ellipse(pano, p, Size(s, h), angle, 0, 360, col, cv::FILLED, cv::LINE_AA);
        } else
            cv::rectangle(pano, cv::Rect(p.x, p.y, s, rng.uniform(2, s + 1)), col, cv::FILLED);
    }
    cv::GaussianBlur(pano, pano, Size(), 0.8);
    return pano;
}

/** Fisheye image of a texture: camera pose X_cam = R_cw X_world, ss x ss samples per pixel (anti-aliased rim),
black outside the view field. Returns CV_32FC3 in [0, 1]. */
inline Mat renderFisheye(Size size, const TestLens& lens, const Texture& tex, const Matx33d& Rcw = Matx33d::eye(),
                         int ss = 3)
{
    Mat img(size, CV_32FC3, cv::Scalar::all(0));
    const Matx33d Rwc = Rcw.t();
    cv::parallel_for_(cv::Range(0, size.height), [&](const cv::Range& rows) {
        for (int y = rows.start; y < rows.end; ++y)
            for (int x = 0; x < size.width; ++x) {
                cv::Vec3f acc(0, 0, 0);
                for (int sy = 0; sy < ss; ++sy)
                    for (int sx = 0; sx < ss; ++sx) {
                        const double u = x + (sx + 0.5) / ss, v = y + (sy + 0.5) / ss;
                        Vec3d d;
                        if (lens.ray(u, v, d))
                            acc += tex(Rwc * d);
                    }
                img.at<cv::Vec3f>(y, x) = acc / static_cast<float>(ss * ss);
            }
    });
    return img;
}

/** Pinhole image of a texture: pixel (u, v) -> ray (u - w/2, v - h/2, f), f = (w/2) / tan(fov/2), then
d_fisheye = R' d_virtual and d_world = Rcw' d_fisheye. CV_32FC3. */
inline Mat renderPinhole(Size size, double fovDeg, const Matx33d& R, const Texture& tex,
                         const Matx33d& Rcw = Matx33d::eye(), int ss = 3)
{
    Mat img(size, CV_32FC3);
    const double f = 0.5 * size.width / std::tan(0.5 * fovDeg * CV_PI / 180.0);
    const Matx33d M = Rcw.t() * R.t();
    cv::parallel_for_(cv::Range(0, size.height), [&](const cv::Range& rows) {
        for (int y = rows.start; y < rows.end; ++y)
            for (int x = 0; x < size.width; ++x) {
                cv::Vec3f acc(0, 0, 0);
                for (int sy = 0; sy < ss; ++sy)
                    for (int sx = 0; sx < ss; ++sx) {
                        const double u = x + (sx + 0.5) / ss, v = y + (sy + 0.5) / ss;
                        acc += tex(M * Vec3d(u - 0.5 * size.width, v - 0.5 * size.height, f));
                    }
                img.at<cv::Vec3f>(y, x) = acc / static_cast<float>(ss * ss);
            }
    });
    return img;
}

// ---------------------------------------------------------------------------------------------------------------
// What real sensors add to a fisheye image (applied to a CV_32FC3 render in [0, 1] of lens L; values may exceed 1
// until toSensor8 clips them, as a saturated sensor does).

/** |A (u - c)| / radius at the centre of pixel (x, y): 1 on the view-field boundary. */
inline double normalisedRadius(const TestLens& L, double u, double v)
{
    const double dx = u - L.c.x, dy = v - L.c.y;
    return std::hypot(L.A(0, 0) * dx + L.A(0, 1) * dy, L.A(1, 0) * dx + L.A(1, 1) * dy) / L.radius;
}

/** Azimuth of pixel (u, v) about the lens centre after the affine, degrees in [0, 360), v down. */
inline double azimuthDeg(const TestLens& L, double u, double v)
{
    const double dx = u - L.c.x, dy = v - L.c.y;
    double a = std::atan2(L.A(1, 0) * dx + L.A(1, 1) * dy, L.A(0, 0) * dx + L.A(0, 1) * dy) * 180.0 / CV_PI;
    return a < 0 ? a + 360.0 : a;
}

/** Whether azimuth a (degrees) lies in the arc [from, from + span) (wrapping at 360). */
inline bool inArc(double a, double from, double span)
{
    const double d = std::fmod(a - from + 720.0, 360.0);
    return d < span;
}

/** Vignetting that fades to rimGain of the brightness at the rim: gain(rho) = 1 - (1 - rimGain) rho^4
(rho = normalisedRadius), so the image darkens towards the border and the step at the rim is rimGain times the
scene. */
inline void applyVignetting(Mat& img, const TestLens& L, double rimGain)
{
    for (int y = 0; y < img.rows; ++y)
        for (int x = 0; x < img.cols; ++x) {
            const double r = std::min(1.0, normalisedRadius(L, x + 0.5, y + 0.5));
            img.at<cv::Vec3f>(y, x) *= static_cast<float>(1.0 - (1.0 - rimGain) * r * r * r * r);
        }
}

/** An indoor scene dark near the rim: the brightness falls smoothly from 1 at rho = from to gain at the rim over
the azimuths [az0, az0 + span). */
inline void darkenRim(Mat& img, const TestLens& L, double from, double gain, double az0 = 0, double span = 360)
{
    for (int y = 0; y < img.rows; ++y)
        for (int x = 0; x < img.cols; ++x) {
            const double r = normalisedRadius(L, x + 0.5, y + 0.5);
            if (r <= from || !inArc(azimuthDeg(L, x + 0.5, y + 0.5), az0, span))
                continue;
            const double t = std::min(1.0, (r - from) / (1.0 - from));
            const double s = t * t * (3 - 2 * t);
            img.at<cv::Vec3f>(y, x) *= static_cast<float>(1.0 - (1.0 - gain) * s);
        }
}

/** The camera's own body (or the operator) in front of the rim over the azimuths [az0, az0 + span): inside the
field where rho > 1 - depth * bulge(azimuth) (a rounded shape, deepest at the middle of the arc), the pixels take
the body's colour, modulated by a fixed pattern (its texture does not move with the scene). 3 x 3 samples a pixel
for the body's edge. */
inline void addBody(Mat& img, const TestLens& L, double az0, double span, double depth, cv::Vec3f colour,
                    double texture = 0.3)
{
    for (int y = 0; y < img.rows; ++y)
        for (int x = 0; x < img.cols; ++x) {
            const double rc = normalisedRadius(L, x + 0.5, y + 0.5);
            if (rc < 1.0 - depth - 0.02 || rc > 1.02)
                continue;
            int covered = 0, field = 0; // samples on the body, and in the view field
            for (int sy = 0; sy < 3; ++sy)
                for (int sx = 0; sx < 3; ++sx) {
                    const double u = x + (sx + 0.5) / 3, v = y + (sy + 0.5) / 3;
                    const double r = normalisedRadius(L, u, v);
                    if (r > 1.0)
                        continue;
                    ++field;
                    const double a = azimuthDeg(L, u, v);
                    if (!inArc(a, az0, span))
                        continue;
                    const double t = std::fmod(a - az0 + 720.0, 360.0) / span; // 0..1 along the arc
                    const double bulge = std::sqrt(std::max(0.0, std::sin(CV_PI * t)));
                    if (r > 1.0 - depth * bulge)
                        ++covered;
                }
            if (!covered)
                continue;
            const float pattern =
                static_cast<float>(1.0 + texture * std::sin(0.21 * x + 0.5 * std::sin(0.13 * y)) * std::cos(0.17 * y));
            // The body replaces the scene on its share of the pixel's view-field part (the scene was rendered with
            // the same coverage of the field).
            const float w = static_cast<float>(covered) / field;
            img.at<cv::Vec3f>(y, x) = (1 - w) * img.at<cv::Vec3f>(y, x) + (covered / 9.0f) * pattern * colour;
        }
}

/** Bright windows at the rim over the azimuths [az0, az0 + span) (rho in [1 - depth, 1], brightness `level`, far
above the sensor's saturation) whose glare bleeds across the boundary: glare * Gaussian(sigma) of the windows is
added everywhere, outside the field too. */
inline void addBleeding(Mat& img, const TestLens& L, double az0, double span, double depth, double level,
                        double sigma, double glare)
{
    Mat windows(img.size(), CV_32FC3, cv::Scalar::all(0));
    for (int y = 0; y < img.rows; ++y)
        for (int x = 0; x < img.cols; ++x) {
            const double r = normalisedRadius(L, x + 0.5, y + 0.5);
            if (r > 1.0 - depth && r <= 1.0 && inArc(azimuthDeg(L, x + 0.5, y + 0.5), az0, span))
                windows.at<cv::Vec3f>(y, x) = cv::Vec3f::all(static_cast<float>(level));
        }
    Mat bloom;
    cv::GaussianBlur(windows, bloom, Size(), sigma);
    img = cv::max(img, windows) + glare * bloom;
}

/** An 8-bit sensor: Gaussian noise of sigma (in 8-bit levels) over a black level, then rounding and clipping. */
inline Mat toSensor8(const Mat& img, double sigma, uint64_t seed, double blackLevel = 2.0)
{
    Mat noise(img.size(), CV_32FC3);
    cv::RNG rng(seed);
    rng.fill(noise, cv::RNG::NORMAL, cv::Scalar::all(blackLevel), cv::Scalar::all(sigma));
    Mat u8;
    Mat(img * 255.0 + noise).convertTo(u8, CV_8UC3);
    return u8;
}

/** Normalised cross-correlation of two single-channel or multi-channel images over a mask (CV_8U). */
inline double ncc(const Mat& a, const Mat& b, const Mat& mask)
{
    Mat fa, fb;
    a.convertTo(fa, CV_64F);
    b.convertTo(fb, CV_64F);
    fa = fa.reshape(1, static_cast<int>(a.total()));
    fb = fb.reshape(1, static_cast<int>(b.total()));
    const Mat m = mask.reshape(1, static_cast<int>(mask.total()));
    double sa = 0, sb = 0, n = 0;
    for (int i = 0; i < fa.rows; ++i)
        if (m.at<uchar>(i))
            for (int k = 0; k < fa.cols; ++k) {
                sa += fa.at<double>(i, k);
                sb += fb.at<double>(i, k);
                n += 1;
            }
    if (n == 0)
        return 0;
    const double ma = sa / n, mb = sb / n;
    double sab = 0, saa = 0, sbb = 0;
    for (int i = 0; i < fa.rows; ++i)
        if (m.at<uchar>(i))
            for (int k = 0; k < fa.cols; ++k) {
                const double da = fa.at<double>(i, k) - ma, db = fb.at<double>(i, k) - mb;
                sab += da * db;
                saa += da * da;
                sbb += db * db;
            }
    return sab / std::sqrt(saa * sbb);
}

/** PSNR (dB) of b against a over a mask (CV_8U), for images in [0, 1]. */
inline double psnr(const Mat& a, const Mat& b, const Mat& mask)
{
    Mat d;
    cv::absdiff(a, b, d);
    d.convertTo(d, CV_64F);
    const Mat dd = d.reshape(1, static_cast<int>(d.total()));
    const Mat m = mask.reshape(1, static_cast<int>(mask.total()));
    double se = 0, n = 0;
    for (int i = 0; i < dd.rows; ++i)
        if (m.at<uchar>(i))
            for (int k = 0; k < dd.cols; ++k) {
                se += dd.at<double>(i, k) * dd.at<double>(i, k);
                n += 1;
            }
    return n > 0 ? 10.0 * std::log10(1.0 / std::max(1e-30, se / n)) : 0.0;
}

/** Rotation about the y axis by deg degrees: rotY(deg) * (0, 0, 1) = (sin, 0, cos), +z turns towards +x. */
inline Matx33d rotY(double deg)
{
    const double t = deg * CV_PI / 180.0, c = std::cos(t), s = std::sin(t);
    return Matx33d(c, 0, s, 0, 1, 0, -s, 0, c);
}

/** Rotation about the x axis by deg degrees. */
inline Matx33d rotX(double deg)
{
    const double t = deg * CV_PI / 180.0, c = std::cos(t), s = std::sin(t);
    return Matx33d(1, 0, 0, 0, c, -s, 0, s, c);
}

} // namespace omni_test

#endif
