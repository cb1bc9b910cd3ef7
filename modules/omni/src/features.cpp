// Point correspondences between two fisheye images: SIFT (RootSIFT) inside the view field, ratio test, mutual check.
#include "image_features.hpp"
#include "rim_views.hpp"
#include "root_sift.hpp"
#include "opencv2/omni/view_field.hpp"

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace cv {
namespace omni {

namespace {

/** The image as 8-bit grey, as SIFT wants it. */
Mat toGray8(InputArray input, const std::string& name)
{
    const Mat image = input.getMat();
    if (image.empty())
        CV_Error(Error::StsBadArg, format("matchFeatures: %s is empty", name.c_str()));
    const int depth = image.depth(), cn = image.channels();
    if (image.dims != 2 || (cn != 1 && cn != 3 && cn != 4))
        CV_Error(Error::StsUnsupportedFormat,
                 format("matchFeatures: %s must be a 2-D image with 1, 3 or 4 channels (got %d channels)",
                        name.c_str(), cn));
    if (depth != CV_8U && depth != CV_16U && depth != CV_32F && depth != CV_64F)
        CV_Error(Error::StsUnsupportedFormat,
                 format("matchFeatures: %s must be CV_8U, CV_16U, CV_32F or CV_64F (got %s)", name.c_str(),
                        typeToString(image.type()).c_str()));
    Mat gray;
    if (cn == 1)
        gray = image;
    else if (depth == CV_64F) {
        Mat f;
        image.convertTo(f, CV_32F);
        cvtColor(f, gray, cn == 3 ? COLOR_BGR2GRAY : COLOR_BGRA2GRAY);
    } else
        cvtColor(image, gray, cn == 3 ? COLOR_BGR2GRAY : COLOR_BGRA2GRAY);
    Mat out;
    if (depth == CV_8U)
        out = gray;
    else if (depth == CV_16U)
        gray.convertTo(out, CV_8U, 1.0 / 257.0);
    else {
        if (!checkRange(gray))
            CV_Error(Error::StsBadArg, format("matchFeatures: %s contains NaN or infinite values", name.c_str()));
        double lo, hi;
        minMaxLoc(gray, &lo, &hi);
        gray.convertTo(out, CV_8U, 255.0 / std::max(1.0, hi));
    }
    return out;
}

/** The detection mask: the view field less a band at the rim. */
Mat viewFieldMask(Size size, Point2d c, double radius, const Matx22d& A, double rimMargin)
{
    Mat mask(size, CV_8U);
    const double r = radius * (1.0 - rimMargin) - 3.0;
    const double r2 = r > 0 ? r * r : -1.0;
    for (int y = 0; y < size.height; ++y) {
        uchar* row = mask.ptr<uchar>(y);
        for (int x = 0; x < size.width; ++x) {
            const double dx = x + 0.5 - c.x, dy = y + 0.5 - c.y;
            const double u = A(0, 0) * dx + A(0, 1) * dy, v = A(1, 0) * dx + A(1, 1) * dy;
            row[x] = u * u + v * v < r2 ? 255 : 0;
        }
    }
    return mask;
}

/** The user's mask of usable pixels (MatchFeaturesParams::mask), eroded so that a keypoint keeps 4 px from the
unusable ones; empty when there is none. */
Mat usableFor(const Mat& gray, const MatchFeaturesParams& p, const std::string& name)
{
    if (p.mask.empty())
        return Mat();
    if (p.mask.size() != gray.size() || p.mask.type() != CV_8UC1)
        CV_Error(Error::StsBadArg, format("matchFeatures: the mask must be CV_8UC1 of the size of %s, %d x %d (got "
                                          "%s, %d x %d)", name.c_str(), gray.cols, gray.rows,
                                          typeToString(p.mask.type()).c_str(), p.mask.cols, p.mask.rows));
    Mat usable;
    erode(p.mask != 0, usable, getStructuringElement(MORPH_ELLIPSE, Size(9, 9)), Point(-1, -1), 1, BORDER_CONSTANT,
          Scalar(255));
    return usable;
}

Mat maskFor(InputArray image, const Mat& gray, const MatchFeaturesParams& p, const std::string& name)
{
    const Mat usable = usableFor(gray, p, name);
    if (!p.useViewField) {
        if (!usable.empty() && countNonZero(usable) == 0)
            CV_Error(Error::StsBadArg, format("matchFeatures: the mask leaves no usable pixel of %s", name.c_str()));
        return usable;
    }
    Point2d c = p.center;
    double radius = p.radius;
    Matx22d A = p.affine;
    if (radius <= 0) {
        try {
            const ViewField vf = detectViewField(image);
            c = vf.center;
            radius = vf.radius;
            A = vf.affine;
        } catch (const cv::Exception& e) {
            CV_Error(e.code, format("matchFeatures: %s: %s (pass the view field, or useViewField = false for "
                                    "images without a dark surround)", name.c_str(), e.err.c_str()));
        }
    }
    Mat mask = viewFieldMask(gray.size(), c, radius, A, p.rimMargin);
    if (!usable.empty())
        mask &= usable;
    if (countNonZero(mask) == 0)
        CV_Error(Error::StsBadArg, format("matchFeatures: the view field (centre (%.1f, %.1f), radius %.1f)%s "
                                          "leaves no pixel of %s (%d x %d)",
                                          c.x, c.y, radius, usable.empty() ? "" : " and the mask", name.c_str(),
                                          gray.cols, gray.rows));
    return mask;
}

} // namespace

namespace detail {

/** See image_features.hpp. */
void writePointsOut(const Mat& m, OutputArray out)
{
    if (!out.needed())
        return;
    if (m.empty()) {
        out.create(0, out.fixedType() && CV_MAT_CN(out.type()) > 1 ? 1 : m.cols,
                   out.fixedType() ? out.type() : CV_64F);
        return;
    }
    if (out.fixedType()) {
        const int type = out.type();
        const int cn = CV_MAT_CN(type);
        Mat shaped = cn == 1 ? m : m.reshape(cn, m.rows);
        Mat conv;
        shaped.convertTo(conv, CV_MAT_DEPTH(type));
        conv.copyTo(out);
    } else {
        m.copyTo(out);
    }
}


void checkMatchFeaturesParams(const MatchFeaturesParams& params)
{
    if (params.maxFeatures < 0)
        CV_Error(Error::StsOutOfRange, format("matchFeatures: maxFeatures must be >= 0 (got %d)", params.maxFeatures));
    if (!(params.ratio > 0 && params.ratio <= 1))
        CV_Error(Error::StsOutOfRange, format("matchFeatures: ratio must be in (0, 1] (got %g)", params.ratio));
    if (!(params.rimMargin >= 0 && params.rimMargin < 1))
        CV_Error(Error::StsOutOfRange, format("matchFeatures: rimMargin must be in [0, 1) (got %g)", params.rimMargin));
    if (params.useViewField && params.radius > 0 &&
        !(std::isfinite(params.center.x) && std::isfinite(params.center.y) && std::isfinite(params.radius)))
        CV_Error(Error::StsOutOfRange, "matchFeatures: the view field centre and radius must be finite");
    if (params.perspectiveRim) {
        if (!(params.radius > 0) || !params.useViewField)
            CV_Error(Error::StsBadArg, "matchFeatures: perspectiveRim needs the view field (useViewField, center and "
                                       "radius > 0)");
        if (!(params.fov > 0 && params.fov < 360))
            CV_Error(Error::StsOutOfRange, format("matchFeatures: perspectiveRim needs fov, the view angle at radius, in "
                                                  "(0, 360) degrees (got %g)", params.fov));
        if (!(params.rimAngle > 0 && params.rimAngle < 90))
            CV_Error(Error::StsOutOfRange,
                     format("matchFeatures: rimAngle must be in (0, 90) degrees (got %g)", params.rimAngle));
    }
}

ImageFeatures detectImageFeatures(InputArray image, const MatchFeaturesParams& params, const std::string& name)
{
    checkMatchFeaturesParams(params);
    const Mat gray = toGray8(image, name);
    const Mat mask = maskFor(image, gray, params, name);
    // OpenCV's defaults but 8-bit descriptors: SIFT rounds its descriptor values to [0, 255] for both types, so
    // the matches are the same and the kept features take a quarter of the memory.
    Ptr<SIFT> sift = SIFT::create(params.maxFeatures, 3, 0.04, 10, 1.6, CV_8U);
    std::vector<KeyPoint> keypoints;
    Mat descriptors;
    if (params.perspectiveRim) {
        const OmniCamera lens = OmniCamera::fromViewField(params.center, params.radius, params.fov);
        OmniCamera withAffine = lens;
        withAffine.affine = params.affine;
        detectWithRimViews(gray, mask, withAffine, params.rimAngle, *sift, keypoints, descriptors);
    } else
        sift->detectAndCompute(gray, mask, keypoints, descriptors);
    if (keypoints.size() < 2)
        CV_Error(Error::StsError,
                 format("matchFeatures: found only %d SIFT keypoints in %s%s: the image has no texture to match",
                        static_cast<int>(keypoints.size()), name.c_str(),
                        params.useViewField ? " inside the view field" : ""));
    ImageFeatures f;
    f.descriptors = params.rootSift ? rootSiftDescriptors(descriptors) : descriptors;
    f.rootSift = params.rootSift;
    f.points.reserve(keypoints.size());
    for (const KeyPoint& k : keypoints)
        f.points.emplace_back(k.pt.x + 0.5, k.pt.y + 0.5); // OpenCV's integer pixel centres -> the +0.5 convention
    return f;
}

Mat matchableDescriptors(const ImageFeatures& f, const std::string& function, const std::string& name)
{
    const Mat& d = f.descriptors;
    if (d.rows != static_cast<int>(f.points.size()) || (!d.empty() && (d.channels() != 1 || d.cols < 1)))
        CV_Error(Error::StsBadArg, format("%s: %s must have one single-channel descriptor row per point (got %d "
                                          "points, %d x %d %s descriptors)", function.c_str(), name.c_str(),
                                          static_cast<int>(f.points.size()), d.rows, d.cols,
                                          typeToString(d.type()).c_str()));
    if (!d.empty() && d.depth() != CV_8U && d.depth() != CV_32F)
        CV_Error(Error::StsUnsupportedFormat, format("%s: %s's descriptors must be CV_8U or CV_32F (got %s)",
                                                     function.c_str(), name.c_str(), typeToString(d.type()).c_str()));
    for (const Point2d& p : f.points)
        if (!(std::isfinite(p.x) && std::isfinite(p.y)))
            CV_Error(Error::StsBadArg, format("%s: %s has a point with NaN or infinite coordinates", function.c_str(),
                                              name.c_str()));
    Mat out;
    d.convertTo(out, CV_32F);
    if (!checkRange(out))
        CV_Error(Error::StsBadArg, format("%s: %s's descriptors contain NaN or infinite values", function.c_str(),
                                          name.c_str()));
    return out;
}

int matchImageFeatures(const ImageFeatures& f1, const ImageFeatures& f2, OutputArray points1, OutputArray points2,
                       OutputArray scores, const MatchFeaturesParams& params)
{
    checkMatchFeaturesParams(params);
    const Mat d1 = matchableDescriptors(f1, "matchFeatures", "features1"); // L2 matching on float descriptors
    const Mat d2 = matchableDescriptors(f2, "matchFeatures", "features2");
    if (d1.cols != d2.cols || f1.rootSift != f2.rootSift)
        CV_Error(Error::StsBadArg, format("matchFeatures: features1 and features2 must have descriptors of one type "
                                          "and length (got %s of length %d and %s of length %d: SIFT and RootSIFT mixed?)",
                                          f1.rootSift ? "RootSIFT" : "SIFT", d1.cols, f2.rootSift ? "RootSIFT" : "SIFT",
                                          d2.cols));
    if (d1.rows < 2 || d2.rows < 2) {
        writePointsOut(Mat(), points1);
        writePointsOut(Mat(), points2);
        writePointsOut(Mat(), scores);
        return 0;
    }
    const std::vector<Point2d>& k1 = f1.points;
    const std::vector<Point2d>& k2 = f2.points;

    BFMatcher matcher(NORM_L2);
    std::vector<std::vector<DMatch>> forward;
    matcher.knnMatch(d1, d2, forward, 2);
    std::vector<DMatch> backward;
    if (params.crossCheck)
        matcher.match(d2, d1, backward);

    struct Candidate {
        double score;
        int i, j;
    };
    std::vector<Candidate> kept;
    for (const std::vector<DMatch>& m : forward) {
        if (m.size() < 2)
            continue;
        const double ratio = m[1].distance > 0 ? m[0].distance / m[1].distance : 1.0;
        if (!(ratio < params.ratio))
            continue;
        if (params.crossCheck && backward[m[0].trainIdx].trainIdx != m[0].queryIdx)
            continue;
        kept.push_back({ratio, m[0].queryIdx, m[0].trainIdx});
    }
    std::stable_sort(kept.begin(), kept.end(), [](const Candidate& a, const Candidate& b) { return a.score < b.score; });

    // One match per pair of locations (SIFT repeats a keypoint for each dominant orientation).
    std::set<std::pair<long long, long long>> seen;
    auto key = [](const Point2d& p) {
        return (static_cast<long long>(std::lround(p.x * 100.0)) << 32) ^ std::lround(p.y * 100.0);
    };
    std::vector<Candidate> unique;
    for (const Candidate& c : kept)
        if (seen.insert({key(k1[c.i]), key(k2[c.j])}).second)
            unique.push_back(c);

    const int n = static_cast<int>(unique.size());
    Mat p1(n, 2, CV_64F), p2(n, 2, CV_64F), s(n, 1, CV_64F);
    for (int r = 0; r < n; ++r) {
        const Point2d a = k1[unique[r].i], b = k2[unique[r].j];
        p1.at<double>(r, 0) = a.x;
        p1.at<double>(r, 1) = a.y;
        p2.at<double>(r, 0) = b.x;
        p2.at<double>(r, 1) = b.y;
        s.at<double>(r) = 1.0 - unique[r].score; // distinctiveness: higher is better
    }
    writePointsOut(p1, points1);
    writePointsOut(p2, points2);
    writePointsOut(s, scores);
    return n;
}

} // namespace detail

ImageFeatures detectFeatures(InputArray image, const MatchFeaturesParams& params)
{
    return detail::detectImageFeatures(image, params, "image");
}

int matchFeatures(const ImageFeatures& features1, const ImageFeatures& features2, OutputArray points1,
                  OutputArray points2, OutputArray scores, const MatchFeaturesParams& params)
{
    return detail::matchImageFeatures(features1, features2, points1, points2, scores, params);
}

int matchFeatures(InputArray image1, InputArray image2, OutputArray points1, OutputArray points2,
                  OutputArray scores, const MatchFeaturesParams& params)
{
    const detail::ImageFeatures f1 = detail::detectImageFeatures(image1, params, "image1");
    const detail::ImageFeatures f2 = detail::detectImageFeatures(image2, params, "image2");
    return detail::matchImageFeatures(f1, f2, points1, points2, scores, params);
}

} // namespace omni
} // namespace cv
