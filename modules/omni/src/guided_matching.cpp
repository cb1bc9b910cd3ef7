// Guided matching: candidate matches within the epipolar bound of a first estimate, ratio test among them (see
// guided_matching.hpp).
#include "opencv2/omni/guided_matching.hpp"
#include "image_features.hpp"

#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace cv {
namespace omni {

namespace {

const char* const kFn = "guidedMatchFeatures";

/** The ray of each point and its 3 x 2 derivative by pixel (central differences of h px, one-sided where a
neighbour has no ray); valid[i] = 0 where the point itself or both neighbours of a direction have no ray. */
struct RaysWithDerivative {
    std::vector<Vec3d> ray;
    std::vector<Matx32d> J;
    std::vector<uchar> valid;
};

RaysWithDerivative raysOf(const std::vector<Point2d>& pts, const OmniCamera& camera)
{
    const int n = static_cast<int>(pts.size());
    const double h = 0.5;
    const Point2d offsets[5] = {Point2d(0, 0), Point2d(h, 0), Point2d(-h, 0), Point2d(0, h), Point2d(0, -h)};
    Mat all(5 * n, 2, CV_64F);
    for (int i = 0; i < n; ++i)
        for (int k = 0; k < 5; ++k) {
            all.at<double>(5 * i + k, 0) = pts[i].x + offsets[k].x;
            all.at<double>(5 * i + k, 1) = pts[i].y + offsets[k].y;
        }
    Mat rays, mask;
    camera.pixelsToRays(all, rays, mask);
    RaysWithDerivative out;
    out.ray.resize(n);
    out.J.resize(n);
    out.valid.assign(n, 0);
    auto rayAt = [&](int row) { return Vec3d(rays.at<double>(row, 0), rays.at<double>(row, 1), rays.at<double>(row, 2)); };
    for (int i = 0; i < n; ++i) {
        if (!mask.at<uchar>(5 * i))
            continue;
        const Vec3d r0 = rayAt(5 * i);
        bool ok = true;
        for (int axis = 0; axis < 2 && ok; ++axis) {
            const int plus = 5 * i + 1 + 2 * axis, minus = plus + 1;
            const bool hp = mask.at<uchar>(plus) != 0, hm = mask.at<uchar>(minus) != 0;
            Vec3d d;
            if (hp && hm)
                d = (rayAt(plus) - rayAt(minus)) * (0.5 / h);
            else if (hp)
                d = (rayAt(plus) - r0) * (1.0 / h);
            else if (hm)
                d = (r0 - rayAt(minus)) * (1.0 / h);
            else
                ok = false;
            for (int c = 0; c < 3; ++c)
                out.J[i](c, axis) = d[c];
        }
        if (!ok)
            continue;
        out.ray[i] = r0;
        out.valid[i] = 1;
    }
    return out;
}

void checkParams(const GuidedMatchParams& p)
{
    if (!(p.sigmas > 0 && std::isfinite(p.sigmas)))
        CV_Error(Error::StsOutOfRange, format("%s: params.sigmas must be positive and finite (got %g)", kFn, p.sigmas));
    if (!(p.minThreshold >= 0 && std::isfinite(p.minThreshold)))
        CV_Error(Error::StsOutOfRange,
                 format("%s: params.minThreshold must be >= 0 and finite (got %g)", kFn, p.minThreshold));
    if (!(p.rivalFactor >= 1 && std::isfinite(p.rivalFactor)))
        CV_Error(Error::StsOutOfRange,
                 format("%s: params.rivalFactor must be >= 1 and finite (got %g)", kFn, p.rivalFactor));
    if (!(p.ratio > 0 && p.ratio <= 1))
        CV_Error(Error::StsOutOfRange, format("%s: params.ratio must be in (0, 1] (got %g)", kFn, p.ratio));
}

Matx33d essentialFrom(InputArray E)
{
    if (E.empty())
        CV_Error(Error::StsBadArg, format("%s: E is empty (no first estimate?): it must be a 3 x 3 matrix", kFn));
    const Mat e = E.getMat();
    if (e.dims != 2 || e.rows != 3 || e.cols != 3 || e.channels() != 1)
        CV_Error(Error::StsBadSize, format("%s: E must be a 3 x 3 single-channel matrix (got %d x %d, %d channels)",
                                           kFn, e.rows, e.cols, e.channels()));
    if (e.depth() != CV_32F && e.depth() != CV_64F)
        CV_Error(Error::StsUnsupportedFormat,
                 format("%s: E must be CV_32F or CV_64F (got %s)", kFn, typeToString(e.type()).c_str()));
    Mat d;
    e.convertTo(d, CV_64F);
    if (!checkRange(d))
        CV_Error(Error::StsBadArg, format("%s: E contains NaN or infinite values", kFn));
    const double n = norm(d);
    if (!(n > 0))
        CV_Error(Error::StsBadArg, format("%s: E is zero", kFn));
    return Matx33d(d) * (1.0 / n);
}

/** Squared L2 distance of two float rows of length n. */
inline float distance2(const float* a, const float* b, int n)
{
    float s = 0;
    for (int k = 0; k < n; ++k) {
        const float d = a[k] - b[k];
        s += d * d;
    }
    return s;
}

/** The best candidate of one keypoint (squared descriptor distance d1) and the best rival's (d2). */
struct Best {
    int index = -1;
    float d1 = std::numeric_limits<float>::infinity(), d2 = std::numeric_limits<float>::infinity();
};

/** The descriptors of both images, checked to be matchable with each other, and noiseSigma checked. */
void checkedDescriptors(const ImageFeatures& features1, const ImageFeatures& features2, double noiseSigma, Mat& d1,
                        Mat& d2)
{
    if (features1.points.empty())
        CV_Error(Error::StsBadArg, format("%s: features1 is empty (no keypoints)", kFn));
    if (features2.points.empty())
        CV_Error(Error::StsBadArg, format("%s: features2 is empty (no keypoints)", kFn));
    d1 = detail::matchableDescriptors(features1, kFn, "features1");
    d2 = detail::matchableDescriptors(features2, kFn, "features2");
    if (d1.cols != d2.cols || features1.rootSift != features2.rootSift)
        CV_Error(Error::StsBadArg, format("%s: features1 and features2 must have descriptors of one type and length "
                                          "(got %s of length %d and %s of length %d: SIFT and RootSIFT mixed?)", kFn,
                                          features1.rootSift ? "RootSIFT" : "SIFT", d1.cols,
                                          features2.rootSift ? "RootSIFT" : "SIFT", d2.cols));
    if (!(noiseSigma >= 0 && std::isfinite(noiseSigma)))
        CV_Error(Error::StsOutOfRange, format("%s: noiseSigma must be >= 0 and finite (got %g)", kFn, noiseSigma));
}

/** A keypoint of image 2 near the epipolar curve of one of image 1, with their descriptor distance. */
struct Candidate {
    int j;
    float distance;
    bool inBound; // within the bound (a match); otherwise a rival only (within rivalFactor times it)
};

/** A match kept by the ratio test: keypoints i, j and the ratio of their distance to the best rival's. */
struct Match {
    double ratio;
    int i, j;
};

/** The two images' keypoints and descriptors, and the parameters of the matching. */
struct GuidedInput {
    const ImageFeatures& features1;
    const ImageFeatures& features2;
    const Mat& d1;
    const Mat& d2;
    const GuidedMatchParams& params;
};

/** The candidates of each keypoint of image 1 with their descriptor distances (rows in parallel): the keypoints of
image 2 within rivalFactor times the bound of its epipolar curve, the algebraic error over its first-order gradient
(the Sampson distance on the rays), the bound max(sigmas * noiseSigma, minThreshold) pixels. */
std::vector<std::vector<Candidate>> epipolarCandidates(const GuidedInput& g, const OmniCamera& camera,
                                                       const Matx33d& Em, double noiseSigma)
{
    const GuidedMatchParams& params = g.params;
    const RaysWithDerivative r1 = raysOf(g.features1.points, camera), r2 = raysOf(g.features2.points, camera);
    const int n1 = static_cast<int>(g.features1.points.size()), n2 = static_cast<int>(g.features2.points.size());
    const double bound = std::max(params.sigmas * noiseSigma, params.minThreshold);
    const double bound2 = bound * bound;
    std::vector<Vec3d> a(n1), b(n2); // a = E x, b = E' y
    for (int i = 0; i < n1; ++i)
        a[i] = Em * r1.ray[i];
    for (int j = 0; j < n2; ++j)
        b[j] = Em.t() * r2.ray[j];

    std::vector<std::vector<Candidate>> cand(n1);
    const double rival2 = bound2 * params.rivalFactor * params.rivalFactor;
    const Mat& d1 = g.d1;
    const Mat& d2 = g.d2;
    const int len = d1.cols;
    parallel_for_(Range(0, n1), [&](const Range& range) {
        for (int i = range.start; i < range.end; ++i) {
            if (!r1.valid[i])
                continue;
            const Vec3d& ai = a[i];
            const Matx32d& Jp = r1.J[i];
            const float* di = d1.ptr<float>(i);
            for (int j = 0; j < n2; ++j) {
                if (!r2.valid[j])
                    continue;
                const double f = r2.ray[j].dot(ai);
                const Vec3d& bj = b[j];
                const Matx32d& Jq = r2.J[j];
                const double g1x = Jp(0, 0) * bj[0] + Jp(1, 0) * bj[1] + Jp(2, 0) * bj[2];
                const double g1y = Jp(0, 1) * bj[0] + Jp(1, 1) * bj[1] + Jp(2, 1) * bj[2];
                const double g2x = Jq(0, 0) * ai[0] + Jq(1, 0) * ai[1] + Jq(2, 0) * ai[2];
                const double g2y = Jq(0, 1) * ai[0] + Jq(1, 1) * ai[1] + Jq(2, 1) * ai[2];
                const double g = g1x * g1x + g1y * g1y + g2x * g2x + g2y * g2y;
                if (f * f < rival2 * g)
                    cand[i].push_back({j, distance2(di, d2.ptr<float>(j), len), f * f < bound2 * g});
            }
        }
    });
    return cand;
}

/** The best candidate within the bound of each keypoint, both ways; for image 1's keypoints also the best rival at
another location (SIFT repeats a keypoint for each dominant orientation; its twin is not a rival). */
void bestCandidates(const GuidedInput& g, const std::vector<std::vector<Candidate>>& cand, std::vector<Best>& forward,
                    std::vector<Best>& backward)
{
    const int n1 = static_cast<int>(g.features1.points.size()), n2 = static_cast<int>(g.features2.points.size());
    forward.assign(n1, Best());
    backward.assign(n2, Best());
    for (int i = 0; i < n1; ++i)
        for (const Candidate& c : cand[i])
            if (c.inBound) {
                if (c.distance < forward[i].d1) {
                    forward[i].d1 = c.distance;
                    forward[i].index = c.j;
                }
                if (c.distance < backward[c.j].d1) {
                    backward[c.j].d1 = c.distance;
                    backward[c.j].index = i;
                }
            }
    for (int i = 0; i < n1; ++i) {
        Best& f = forward[i];
        if (f.index < 0)
            continue;
        for (const Candidate& c : cand[i])
            if (c.j != f.index && c.distance < f.d2 &&
                norm(g.features2.points[c.j] - g.features2.points[f.index]) > 1e-3)
                f.d2 = c.distance;
    }
}

/** The ratio test (a best candidate without a rival passes at the ratio itself) and, with crossCheck, the mutual
check; the matches in increasing ratio. */
std::vector<Match> ratioTest(const GuidedInput& g, const std::vector<Best>& forward, const std::vector<Best>& backward)
{
    const GuidedMatchParams& params = g.params;
    const int n1 = static_cast<int>(forward.size());
    std::vector<Match> kept;
    const double ratio2 = params.ratio * params.ratio;
    for (int i = 0; i < n1; ++i) {
        const Best& f = forward[i];
        if (f.index < 0)
            continue;
        const bool single = !std::isfinite(f.d2);
        if (!single && !(f.d1 < ratio2 * f.d2))
            continue;
        // The mutual check by location, so that SIFT's twin keypoints of one location do not fail it.
        if (params.crossCheck && norm(g.features1.points[backward[f.index].index] - g.features1.points[i]) > 1e-3)
            continue;
        kept.push_back({single ? params.ratio : std::sqrt(f.d1 / f.d2), i, f.index});
    }
    std::stable_sort(kept.begin(), kept.end(), [](const Match& x, const Match& y) { return x.ratio < y.ratio; });
    return kept;
}

/** One match per pair of locations (to a hundredth of a pixel), the first (the lowest ratio) kept. */
std::vector<Match> uniqueLocations(const GuidedInput& g, const std::vector<Match>& kept)
{
    std::set<std::pair<std::pair<double, double>, std::pair<double, double>>> seen;
    std::vector<Match> unique;
    for (const Match& m : kept) {
        const Point2d& p = g.features1.points[m.i];
        const Point2d& q = g.features2.points[m.j];
        if (seen.insert({{std::round(p.x * 100), std::round(p.y * 100)}, {std::round(q.x * 100), std::round(q.y * 100)}})
                .second)
            unique.push_back(m);
    }
    return unique;
}

/** The matches' points and scores (1 - ratio) written out; returns their number. */
int writeMatches(const GuidedInput& g, const std::vector<Match>& unique, OutputArray points1, OutputArray points2,
                 OutputArray scores)
{
    const int n = static_cast<int>(unique.size());
    Mat p1(n, 2, CV_64F), p2(n, 2, CV_64F), s(n, 1, CV_64F);
    for (int r = 0; r < n; ++r) {
        const Point2d& p = g.features1.points[unique[r].i];
        const Point2d& q = g.features2.points[unique[r].j];
        p1.at<double>(r, 0) = p.x;
        p1.at<double>(r, 1) = p.y;
        p2.at<double>(r, 0) = q.x;
        p2.at<double>(r, 1) = q.y;
        s.at<double>(r) = 1.0 - unique[r].ratio;
    }
    detail::writePointsOut(p1, points1);
    detail::writePointsOut(p2, points2);
    detail::writePointsOut(s, scores);
    return n;
}

} // namespace

int guidedMatchFeatures(const ImageFeatures& features1, const ImageFeatures& features2, const OmniCamera& camera,
                        InputArray E, double noiseSigma, OutputArray points1, OutputArray points2, OutputArray scores,
                        const GuidedMatchParams& params)
{
    checkParams(params);
    Mat d1, d2;
    checkedDescriptors(features1, features2, noiseSigma, d1, d2);
    const Matx33d Em = essentialFrom(E);
    camera.validate();

    const GuidedInput g{features1, features2, d1, d2, params};
    const std::vector<std::vector<Candidate>> cand = epipolarCandidates(g, camera, Em, noiseSigma);
    std::vector<Best> forward, backward;
    bestCandidates(g, cand, forward, backward);
    const std::vector<Match> kept = ratioTest(g, forward, backward);
    return writeMatches(g, uniqueLocations(g, kept), points1, points2, scores);
}

int guidedMatchFeatures(InputArray image1, InputArray image2, const OmniCamera& camera, InputArray E,
                        double noiseSigma, OutputArray points1, OutputArray points2, OutputArray scores,
                        const GuidedMatchParams& params, const MatchFeaturesParams& featureParams)
{
    checkParams(params);
    const ImageFeatures f1 = detail::detectImageFeatures(image1, featureParams, "image1");
    const ImageFeatures f2 = detail::detectImageFeatures(image2, featureParams, "image2");
    return guidedMatchFeatures(f1, f2, camera, E, noiseSigma, points1, points2, scores, params);
}

} // namespace omni
} // namespace cv
