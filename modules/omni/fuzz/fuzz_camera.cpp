// libFuzzer harness of the lens and the undistortion: raw bytes -> an OmniCamera (through its constructor, the two
// factories, or members set directly and validate()), then theta / radiusOf, pixelsToRays / raysToPixels and
// initUndistortMap / undistortPoints with fuzzed points, rays, modes, sizes, rotations and view angles.
// Contract: a camera is refused with a cv::Exception or it is usable: theta is finite and increasing over the view
// field and radiusOf inverts it; a pixel the lens maps gets a finite unit ray whose pixel is the pixel again; every
// output point is finite or the documented (-1, -1) with mask 0; the maps are of the requested size and type with
// finite entries; a bad mode, size, view angle, rotation or camera matrix is a cv::Exception.
#include "fuzz_common.hpp"

#include "opencv2/omni/camera.hpp"
#include "opencv2/omni/undistort.hpp"

#include <fuzzer/FuzzedDataProvider.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace {

using cv::omni::OmniCamera;
using cvomni_fuzz::anyDouble;

/** A plausible value most of the time (so that the deep paths are reached), any double otherwise. */
double value(FuzzedDataProvider& fdp, double lo, double hi)
{
    return fdp.ConsumeBool() ? fdp.ConsumeFloatingPointInRange<double>(lo, hi) : anyDouble(fdp);
}

bool makeCamera(FuzzedDataProvider& fdp, OmniCamera& cam)
{
    const cv::Point2d c(value(fdp, -100, 3000), value(fdp, -100, 3000));
    const double radius = value(fdp, 1, 3000), fov = value(fdp, 1, 359);
    const double scale = fdp.ConsumeBool() ? 1000.0 : value(fdp, 1, 1e4);
    try {
        switch (fdp.ConsumeIntegralInRange<int>(0, 3)) {
        case 0: cam = OmniCamera::fromViewField(c, radius, fov, scale); break;
        case 1: cam = OmniCamera::fromFieldOfView(c, radius, fov, value(fdp, -5, 5), scale); break;
        case 2: cam = OmniCamera(value(fdp, 0.01, 10), value(fdp, -5, 5), c, radius, fov, scale); break;
        default:
            // Members set directly, as a user deserialising a camera would: validate() is the gate.
            cam.a = value(fdp, 0.01, 10);
            cam.b = value(fdp, -5, 5);
            cam.center = c;
            cam.radius = radius;
            cam.fov = fov;
            cam.scale = scale;
            if (fdp.ConsumeBool())
                cam.affine = cv::Matx22d(value(fdp, 0.5, 2), value(fdp, -0.5, 0.5), value(fdp, -0.5, 0.5),
                                         value(fdp, 0.5, 2));
            cam.validate();
        }
    } catch (const cv::Exception&) {
        return false;
    }
    return true;
}

//! The camera in full precision, printed before a contract check fails (to triage the input).
std::string describe(const OmniCamera& c)
{
    return cv::format("camera a %.17g b %.17g centre (%.17g, %.17g) radius %.17g scale %.17g affine [%.17g %.17g; "
                      "%.17g %.17g]", c.a, c.b, c.center.x, c.center.y, c.radius, c.scale, c.affine(0, 0),
                      c.affine(0, 1), c.affine(1, 0), c.affine(1, 1));
}

void checkPoints(const cv::Mat& out, const cv::Mat& mask, int n, const char* what)
{
    FUZZ_CHECK(out.rows == n && out.cols == 2 && out.type() == CV_64F, what);
    FUZZ_CHECK(mask.total() == size_t(n) && mask.type() == CV_8U, "mask N x 1 CV_8U");
    for (int i = 0; i < n; ++i) {
        const double u = out.at<double>(i, 0), v = out.at<double>(i, 1);
        FUZZ_CHECK(mask.at<uchar>(i) <= 1, "mask values are 0/1");
        if (!(std::isfinite(u) && std::isfinite(v)))
            std::fprintf(stderr, "%s: point %d is (%g, %g), mask %d\n", what, i, u, v, mask.at<uchar>(i));
        FUZZ_CHECK(std::isfinite(u) && std::isfinite(v), "output points are finite");
        if (!mask.at<uchar>(i) && std::string(what) == "raysToPixels")
            FUZZ_CHECK(u == -1 && v == -1, "a ray without an image gets (-1, -1)");
    }
}

} // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***)
{
    cv::setNumThreads(1);
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    FuzzedDataProvider fdp(data, size);
    OmniCamera cam;
    if (!makeCamera(fdp, cam))
        return 0;
    try {
        cam.validate(); // what the factories return is valid
    } catch (const cv::Exception& e) {
        std::fprintf(stderr, "%s\n", e.what());
        FUZZ_CHECK(false, "a constructed camera validates");
    }

    // theta over the view field: finite, increasing, inverted by radiusOf where it is at most pi.
    double prev = -1;
    for (int k = 0; k <= 8; ++k) {
        const double r = cam.radius * k / 8.0, th = cam.theta(r);
        if (!(std::isfinite(th) && th >= 0))
            std::fprintf(stderr, "%s: theta(%.17g) = %.17g\n", describe(cam).c_str(), r, th);
        FUZZ_CHECK(std::isfinite(th) && th >= 0, "theta(r) finite and >= 0 in the view field");
        FUZZ_CHECK(th >= prev, "theta(r) increasing in the view field");
        prev = th;
        if (th <= CV_PI) {
            const double back = cam.radiusOf(th);
            if (!(back >= 0 && std::fabs(back - r) <= 1e-7 * cam.radius + 1e-9))
                std::fprintf(stderr, "%s: r %.17g, theta %.17g, radiusOf %.17g\n", describe(cam).c_str(), r, th, back);
            FUZZ_CHECK(back >= 0 && std::fabs(back - r) <= 1e-7 * cam.radius + 1e-9, "radiusOf(theta(r)) = r");
        }
    }
    FUZZ_CHECK(std::isfinite(cam.maxTheta()) && cam.maxTheta() > 0 && cam.maxTheta() <= CV_PI, "maxTheta in (0, pi]");
    FUZZ_CHECK(cam.maxRadius() >= 0, "maxRadius >= 0");

    // Pixels -> rays -> pixels.
    const int n = fdp.ConsumeIntegralInRange<int>(0, 16);
    std::vector<cv::Point2d> px;
    for (int i = 0; i < n; ++i) {
        const double s = fdp.ConsumeFloatingPointInRange<double>(-1.5, 1.5) * cam.radius;
        const double ph = fdp.ConsumeFloatingPointInRange<double>(0, 2 * CV_PI);
        px.push_back(cam.center + cv::Point2d(s * std::cos(ph), s * std::sin(ph)));
    }
    if (!px.empty()) {
        cv::Mat rays, mask;
        cam.pixelsToRays(px, rays, mask);
        FUZZ_CHECK(rays.rows == n && rays.cols == 3 && rays.type() == CV_64F, "rays N x 3 CV_64F");
        for (int i = 0; i < n; ++i) {
            const cv::Vec3d ray(rays.ptr<double>(i));
            if (!mask.at<uchar>(i)) {
                FUZZ_CHECK(cv::norm(ray) == 0, "a pixel without a ray gets the zero vector");
                continue;
            }
            FUZZ_CHECK(std::fabs(cv::norm(ray) - 1) < 1e-9, "rays are unit vectors");
            cv::Point2d back;
            // A ray at the very rim of a lens that sees all around (theta = pi) has no unique pixel.
            if (std::acos(std::min(1.0, std::max(-1.0, ray[2]))) < CV_PI - 1e-6) {
                FUZZ_CHECK(cam.rayToPixel(ray, back), "the ray of a pixel has a pixel");
                if (!(cv::norm(back - px[i]) <= 1e-6 * cam.radius + 1e-6))
                    std::fprintf(stderr, "%s: pixel (%.17g, %.17g), ray (%.17g, %.17g, %.17g), back (%.17g, %.17g)\n",
                                 describe(cam).c_str(), px[i].x, px[i].y, ray[0], ray[1], ray[2], back.x, back.y);
                FUZZ_CHECK(cv::norm(back - px[i]) <= 1e-6 * cam.radius + 1e-6, "rayToPixel(pixelToRay(u)) = u");
            }
        }
    }
    // Arbitrary rays (zero, huge, tiny, non-finite) -> pixels: finite or (-1, -1), or an exception.
    const int m = fdp.ConsumeIntegralInRange<int>(0, 8);
    if (m > 0) {
        cv::Mat r(m, 3, CV_64F);
        for (int i = 0; i < m; ++i)
            for (int j = 0; j < 3; ++j)
                r.at<double>(i, j) = value(fdp, -1, 1);
        try {
            cv::Mat out, mask;
            cam.raysToPixels(r, out, mask);
            for (int i = 0; i < m; ++i)
                if (!(std::isfinite(out.at<double>(i, 0)) && std::isfinite(out.at<double>(i, 1))))
                    std::fprintf(stderr, "%s: ray (%.17g, %.17g, %.17g)\n", describe(cam).c_str(), r.at<double>(i, 0),
                                 r.at<double>(i, 1), r.at<double>(i, 2));
            checkPoints(out, mask, m, "raysToPixels");
        } catch (const cv::Exception&) {
        }
    }

    // The undistortion: maps and points of a fuzzed view (small sizes: every input must stay fast).
    using cv::omni::UndistortMode;
    const UndistortMode modes[] = {cv::omni::UNDISTORT_PERSPECTIVE, cv::omni::UNDISTORT_EQUIRECTANGULAR,
                                   cv::omni::UNDISTORT_CUBEMAP, UndistortMode(0), UndistortMode(7)};
    const UndistortMode mode = modes[fdp.ConsumeIntegralInRange<int>(0, 4)];
    const int side = fdp.ConsumeIntegralInRange<int>(0, 24);
    cv::Size sz = mode == cv::omni::UNDISTORT_CUBEMAP && fdp.ConsumeBool() ? cv::Size(4 * side, 3 * side)
                                                                  : cv::Size(fdp.ConsumeIntegralInRange<int>(-1, 48),
                                                                             fdp.ConsumeIntegralInRange<int>(-1, 48));
    const double fov = fdp.ConsumeBool() ? 0.0 : value(fdp, 1, 360);
    cv::Mat R, K;
    switch (fdp.ConsumeIntegralInRange<int>(0, 3)) {
    case 1: {
        const cv::Vec3d w(value(fdp, -4, 4), value(fdp, -4, 4), value(fdp, -4, 4));
        if (std::isfinite(w[0]) && std::isfinite(w[1]) && std::isfinite(w[2]) && cv::norm(w) < 1e6)
            cv::Rodrigues(w, R);
        break;
    }
    case 2:
        R = cv::Mat(3, 3, CV_64F);
        for (int k = 0; k < 9; ++k)
            R.at<double>(k / 3, k % 3) = anyDouble(fdp);
        break;
    case 3:
        K = (cv::Mat_<double>(3, 3) << value(fdp, 1, 100), 0, value(fdp, 0, 48), 0, value(fdp, 1, 100),
             value(fdp, 0, 48), 0, 0, 1);
        break;
    default: break;
    }
    const int m1types[] = {CV_32FC1, CV_32FC2, CV_16SC2, CV_8U};
    const int m1type = m1types[fdp.ConsumeIntegralInRange<int>(0, 3)];
    try {
        cv::Mat map1, map2;
        cv::omni::initUndistortMap(cam, mode, sz, map1, map2, R, fov, K, m1type);
        FUZZ_CHECK(map1.size() == sz && map1.type() == m1type, "map1 of the requested size and type");
        if (m1type == CV_32FC1)
            FUZZ_CHECK(map2.size() == sz && map2.type() == CV_32FC1, "map2 CV_32FC1");
        if (m1type == CV_16SC2)
            FUZZ_CHECK(map2.size() == sz && map2.type() == CV_16UC1, "map2 CV_16UC1");
        if (m1type != CV_16SC2)
            FUZZ_CHECK(cvomni_fuzz::allFinite(map1) && cvomni_fuzz::allFinite(map2), "maps are finite");
    } catch (const cv::Exception&) {
    }
    if (!px.empty()) {
        try {
            cv::Mat out, mask;
            cv::omni::undistortPoints(px, out, cam, mode, sz, R, fov, K, mask);
            checkPoints(out, mask, n, "undistortPoints");
        } catch (const cv::Exception&) {
        }
    }
    return 0;
}
