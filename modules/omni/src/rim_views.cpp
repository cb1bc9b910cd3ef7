// Keypoints of the fisheye rim from perspective views: see rim_views.hpp and detectFeatures() in features.hpp.
#include "rim_views.hpp"
#include "opencv2/omni/undistort.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace cv {
namespace omni {
namespace detail {

namespace {

/** The rotation from the fisheye frame to a view looking along `axis` (unit, not the optical axis itself): rows
x' (tangential, horizontal in the view), y', z' = axis. */
Matx33d viewRotation(const Vec3d& axis)
{
    Vec3d x = Vec3d(0, 0, 1).cross(axis);
    x /= norm(x);
    const Vec3d y = axis.cross(x);
    return Matx33d(x[0], x[1], x[2], y[0], y[1], y[2], axis[0], axis[1], axis[2]);
}

double angleToAxis(const Vec3d& ray) { return std::acos(std::max(-1.0, std::min(1.0, ray[2] / norm(ray)))); }

/** The rim's pinhole views: their axes, intrinsics and size, and what each view's detection needs. */
struct RimViews {
    const Mat& gray;
    const Mat& usable; //!< the mask, or every pixel
    const OmniCamera& lens;
    Feature2D& sift;
    double rimAngle;
    Size size;
    Matx33d K, Kinv;
    std::vector<Vec3d> axes;
};

/** kRimViews pinhole views whose axes lie on the cone halfway between rimAngle and the edge, at the fisheye's
resolution (its radial pixels per radian, times 1.25 for the tangential detail the rim holds). */
RimViews rimViewGeometry(const Mat& gray, const Mat& usable, const OmniCamera& lens, Feature2D& sift,
                         double rimAngle, double thetaMax)
{
    const double beta = 0.5 * (rimAngle + thetaMax);
    const double f = 1.25 * lens.radius / thetaMax;
    const int side = std::max(32, static_cast<int>(std::lround(2.0 * f * std::tan(0.5 * kRimViewFov * CV_PI / 180.0))));
    const Matx33d K(f, 0, 0.5 * side, 0, f, 0.5 * side, 0, 0, 1);
    RimViews r{gray, usable, lens, sift, rimAngle, Size(side, side), K, K.inv(), std::vector<Vec3d>(kRimViews)};
    for (int v = 0; v < kRimViews; ++v) {
        const double phi = 2.0 * CV_PI * v / kRimViews;
        r.axes[v] = Vec3d(std::sin(beta) * std::cos(phi), std::sin(beta) * std::sin(phi), std::cos(beta));
    }
    return r;
}

/** The fisheye pixel of view v's keypoint, when its ray lies beyond rimAngle, in the view whose axis is nearest
it, and inside the fisheye's usable pixels. */
bool rimKeypointPixel(const RimViews& r, int v, const Matx33d& R, const KeyPoint& kp, Point2d& px)
{
    const Vec3d q(kp.pt.x + 0.5, kp.pt.y + 0.5, 1.0);
    Vec3d ray = R.t() * (r.Kinv * q);
    ray /= norm(ray);
    if (angleToAxis(ray) <= r.rimAngle)
        return false;
    int nearest = 0; // each direction from the view whose axis is nearest
    for (int w = 1; w < kRimViews; ++w)
        if (ray.dot(r.axes[w]) > ray.dot(r.axes[nearest]))
            nearest = w;
    if (nearest != v)
        return false;
    if (!r.lens.rayToPixel(ray, px))
        return false;
    const int x = static_cast<int>(std::floor(px.x)), y = static_cast<int>(std::floor(px.y));
    if (x < 0 || y < 0 || x >= r.gray.cols || y >= r.gray.rows || !r.usable.at<uchar>(y, x))
        return false;
    return true;
}

/** Detects in rim view v and appends its keypoints (in fisheye pixels) and their descriptors. */
void detectInRimView(const RimViews& r, int v, std::vector<KeyPoint>& keypoints, std::vector<Mat>& parts)
{
    const Matx33d R = viewRotation(r.axes[v]);
    Mat map1, map2, view, viewMask;
    initUndistortMap(r.lens, UNDISTORT_PERSPECTIVE, r.size, map1, map2, Mat(R), 0, Mat(r.K));
    remap(r.gray, view, map1, map2, INTER_LINEAR, BORDER_CONSTANT, Scalar(0));
    remap(r.usable, viewMask, map1, map2, INTER_NEAREST, BORDER_CONSTANT, Scalar(0));
    // Keep SIFT's support off the resampled mask's jagged edge.
    erode(viewMask, viewMask, getStructuringElement(MORPH_ELLIPSE, Size(7, 7)));
    if (countNonZero(viewMask) == 0)
        return;
    std::vector<KeyPoint> kv;
    Mat dv;
    r.sift.detectAndCompute(view, viewMask, kv, dv);
    std::vector<int> kept;
    for (int i = 0; i < static_cast<int>(kv.size()); ++i) {
        Point2d px;
        if (!rimKeypointPixel(r, v, R, kv[i], px))
            continue;
        KeyPoint k = kv[i];
        k.pt = Point2f(static_cast<float>(px.x - 0.5), static_cast<float>(px.y - 0.5));
        keypoints.push_back(k);
        kept.push_back(i);
    }
    Mat d(static_cast<int>(kept.size()), dv.cols, dv.type());
    for (size_t k = 0; k < kept.size(); ++k)
        dv.row(kept[k]).copyTo(d.row(static_cast<int>(k)));
    if (!d.empty())
        parts.push_back(d);
}

/** The non-empty descriptor blocks one below the other (empty when all are). */
Mat stackDescriptors(const std::vector<Mat>& parts)
{
    std::vector<Mat> nonEmpty;
    for (const Mat& d : parts)
        if (!d.empty())
            nonEmpty.push_back(d);
    Mat descriptors;
    if (!nonEmpty.empty())
        vconcat(nonEmpty, descriptors);
    return descriptors;
}

} // namespace

void detectWithRimViews(const Mat& gray, const Mat& mask, const OmniCamera& lens, double rimAngleDeg,
                        Feature2D& sift, std::vector<KeyPoint>& keypoints, Mat& descriptors)
{
    CV_Assert(gray.type() == CV_8UC1 && (mask.empty() || (mask.type() == CV_8UC1 && mask.size() == gray.size())));
    const double rimAngle = rimAngleDeg * CV_PI / 180.0;
    const double thetaMax = 0.5 * lens.fov * CV_PI / 180.0;

    // The centre: the fisheye image itself, the keypoints within rimAngle.
    std::vector<KeyPoint> all;
    Mat allDesc;
    sift.detectAndCompute(gray, mask, all, allDesc);
    keypoints.clear();
    std::vector<int> keep;
    for (int i = 0; i < static_cast<int>(all.size()); ++i) {
        Vec3d ray;
        if (lens.pixelToRay(Point2d(all[i].pt.x + 0.5, all[i].pt.y + 0.5), ray) && angleToAxis(ray) <= rimAngle)
            keep.push_back(i);
    }
    if (!(thetaMax > rimAngle)) { // no rim beyond rimAngle: the fisheye image alone
        keypoints = all;
        descriptors = allDesc;
        return;
    }
    Mat centreDesc(static_cast<int>(keep.size()), allDesc.cols, allDesc.type());
    for (size_t k = 0; k < keep.size(); ++k) {
        keypoints.push_back(all[keep[k]]);
        allDesc.row(keep[k]).copyTo(centreDesc.row(static_cast<int>(k)));
    }
    std::vector<Mat> parts{centreDesc};

    // The rim: the keypoints of the pinhole views beyond rimAngle.
    const Mat usable = mask.empty() ? Mat(gray.size(), CV_8U, Scalar(255)) : mask;
    const RimViews r = rimViewGeometry(gray, usable, lens, sift, rimAngle, thetaMax);
    for (int v = 0; v < kRimViews; ++v)
        detectInRimView(r, v, keypoints, parts);
    descriptors = stackDescriptors(parts);
}

} // namespace detail
} // namespace omni
} // namespace cv
