// The view field of a fisheye image (Micusik and Pajdla, CVPR 2003, algorithm step 1): the circle or ellipse that
// bounds the illuminated part of the sensor, from radial brightness profiles and a robust conic fit.
#include "opencv2/omni/view_field.hpp"

#include "robust_estimator.hpp"
#include "view_field_brightness.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

namespace cv {
namespace omni {

OmniCamera ViewField::camera(double fov, double scale) const
{
    OmniCamera cam = OmniCamera::fromViewField(center, radius, fov, scale);
    cam.affine = affine;
    cam.validate();
    return cam;
}

namespace detail {

/** Brightness of the image as CV_32F, one channel: the brightest colour channel, integers scaled to [0, 1]. */
Mat viewFieldBrightness(InputArray input, const char* caller)
{
    const Mat image = input.getMat();
    if (image.empty())
        CV_Error(Error::StsBadArg, format("%s: image is empty", caller));
    if (image.dims != 2)
        CV_Error(Error::StsBadArg, format("%s: image must be 2-dimensional (got %d dims)", caller, image.dims));
    const int depth = image.depth(), cn = image.channels();
    if (depth != CV_8U && depth != CV_16U && depth != CV_32F && depth != CV_64F)
        CV_Error(Error::StsUnsupportedFormat,
                 format("%s: image depth must be CV_8U, CV_16U, CV_32F or CV_64F (got %s)", caller,
                        typeToString(image.type()).c_str()));
    if (cn != 1 && cn != 3 && cn != 4)
        CV_Error(Error::StsUnsupportedFormat, format("%s: image must have 1, 3 or 4 channels (got %d)", caller, cn));
    if (image.rows < 16 || image.cols < 16)
        CV_Error(Error::StsBadSize, format("%s: image is too small (%d x %d, at least 16 x 16)", caller, image.cols,
                                           image.rows));
    const double unit = depth == CV_8U ? 1.0 / 255.0 : depth == CV_16U ? 1.0 / 65535.0 : 1.0;
    Mat f;
    image.convertTo(f, CV_MAKETYPE(CV_32F, cn), unit);
    if ((depth == CV_32F || depth == CV_64F) && !checkRange(f, true, nullptr, -FLT_MAX, FLT_MAX))
        CV_Error(Error::StsBadArg, format("%s: image contains NaN or infinite values (or values beyond the float "
                                          "range)", caller));
    if (cn == 1)
        return f;
    std::vector<Mat> planes;
    split(f, planes);
    Mat b = max(planes[0], planes[1]);
    return max(b, planes[2]);
}

void checkViewFieldMask(const Mat& mask, Size size, const char* caller)
{
    if (mask.size() != size || mask.type() != CV_8UC1)
        CV_Error(Error::StsBadArg, format("%s: the mask must be CV_8UC1 of the image's size %d x %d (got %s, %d x %d)",
                                          caller, size.width, size.height, typeToString(mask.type()).c_str(),
                                          mask.cols, mask.rows));
}

} // namespace detail

namespace {

//! The most rays detectViewField casts (ViewFieldParams::rays): far more than one per pixel of the rim.
const int kMaxViewFieldRays = 65536;

// ---------------------------------------------------------------------------------------------------------------
// Image preparation

/** Bilinear sample at (u, v) in the project's convention (pixel centres at +0.5); (u, v) must lie inside. */
inline float sampleAt(const Mat& m, double u, double v)
{
    const double x = u - 0.5, y = v - 0.5;
    const int x0 = std::min(std::max(static_cast<int>(std::floor(x)), 0), m.cols - 2);
    const int y0 = std::min(std::max(static_cast<int>(std::floor(y)), 0), m.rows - 2);
    const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
    const float* r0 = m.ptr<float>(y0) + x0;
    const float* r1 = m.ptr<float>(y0 + 1) + x0;
    return (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
}

/** Median of a sample of values (nth_element on a copy). */
double medianOf(std::vector<float> v)
{
    if (v.empty())
        return 0.0;
    const size_t mid = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
    return v[mid];
}

/** Pixels of m (every stride-th row and column) inside (inside = true) or outside the circle (c, r), on usable
pixels only (usable: CV_8U, non-zero = usable; empty = all). */
std::vector<float> samplesRelativeTo(const Mat& m, Point2d c, double r, bool inside, const Mat& usable)
{
    const int stride = std::max(1, static_cast<int>(std::sqrt(static_cast<double>(m.total()) / 250000.0)));
    std::vector<float> out;
    for (int y = 0; y < m.rows; y += stride) {
        const float* row = m.ptr<float>(y);
        for (int x = 0; x < m.cols; x += stride) {
            const double d = std::hypot(x + 0.5 - c.x, y + 0.5 - c.y);
            if ((d < r) == inside && (usable.empty() || usable.at<uchar>(y, x)))
                out.push_back(row[x]);
        }
    }
    return out;
}

// ---------------------------------------------------------------------------------------------------------------
// Conics: the boundary as { u : (u - c)' M (u - c) = 1 }, M symmetric positive definite.

struct Conic {
    Point2d c;
    double m11 = 0, m12 = 0, m22 = 0;
};

/** First-order geometric distance of p to the conic: (sqrt(q) - 1) sqrt(q) / |M d|, q = d' M d (exact for a
circle, accurate to second order in the eccentricity for an ellipse). */
inline double conicDistance(const Conic& e, const Point2d& p)
{
    const double dx = p.x - e.c.x, dy = p.y - e.c.y;
    const double gx = e.m11 * dx + e.m12 * dy, gy = e.m12 * dx + e.m22 * dy;
    const double q = dx * gx + dy * gy;
    const double g = std::hypot(gx, gy);
    if (!(q > 0) || !(g > 0))
        return 1e30;
    const double s = std::sqrt(q);
    return (s - 1.0) * s / g;
}

bool conicIsValidEllipse(const Conic& e)
{
    return std::isfinite(e.c.x) && std::isfinite(e.c.y) && e.m11 > 0 && e.m22 > 0 &&
           e.m11 * e.m22 - e.m12 * e.m12 > 0;
}

/** Semi-axes (s1 >= s2) and the direction (radians) of s1. */
void conicAxes(const Conic& e, double& s1, double& s2, double& angle)
{
    const Matx22d M(e.m11, e.m12, e.m12, e.m22);
    Matx21d w;
    Matx22d V;
    eigen(M, w, V); // descending eigenvalues; rows of V are eigenvectors
    s1 = 1.0 / std::sqrt(w(1)); // smallest eigenvalue -> largest axis
    s2 = 1.0 / std::sqrt(w(0));
    angle = std::atan2(V(1, 1), V(1, 0));
}

Conic circleConic(Point2d c, double r)
{
    Conic e;
    e.c = c;
    e.m11 = e.m22 = 1.0 / (r * r);
    return e;
}

/** Circle through three points; false when they are (nearly) collinear. */
bool circleFrom3(const Point2d& a, const Point2d& b, const Point2d& c, Point2d& centre, double& r)
{
    const double bx = b.x - a.x, by = b.y - a.y, cx = c.x - a.x, cy = c.y - a.y;
    const double d = 2.0 * (bx * cy - by * cx);
    const double scaleSq = (bx * bx + by * by) * (cx * cx + cy * cy);
    if (!(std::abs(d) * std::abs(d) > 1e-12 * scaleSq) || scaleSq == 0)
        return false;
    const double b2 = bx * bx + by * by, c2 = cx * cx + cy * cy;
    const double ux = (cy * b2 - by * c2) / d, uy = (bx * c2 - cx * b2) / d;
    centre = Point2d(a.x + ux, a.y + uy);
    r = std::hypot(ux, uy);
    return true;
}

/** Ellipse through five points (points normalised by origin o and scale s for conditioning). */
bool ellipseFrom5(const std::vector<Point2d>& pts, const int* idx, Point2d o, double s, Conic& e)
{
    Matx<double, 5, 6> D;
    for (int i = 0; i < 5; ++i) {
        const double x = (pts[idx[i]].x - o.x) / s, y = (pts[idx[i]].y - o.y) / s;
        D(i, 0) = x * x;
        D(i, 1) = x * y;
        D(i, 2) = y * y;
        D(i, 3) = x;
        D(i, 4) = y;
        D(i, 5) = 1.0;
    }
    Mat w, u, vt;
    SVD::compute(Mat(D), w, u, vt, SVD::FULL_UV);
    const double* k = vt.ptr<double>(5);
    const double A = k[0], B = k[1], C = k[2], Dx = k[3], Ey = k[4], F = k[5];
    const double det = 4.0 * A * C - B * B;
    if (!(det > 1e-12 * (A * A + C * C)))
        return false;
    // Centre: gradient zero. 2A x + B y + D = 0, B x + 2C y + E = 0.
    const double x0 = (B * Ey - 2.0 * C * Dx) / det, y0 = (B * Dx - 2.0 * A * Ey) / det;
    const double q0 = A * x0 * x0 + B * x0 * y0 + C * y0 * y0 + Dx * x0 + Ey * y0 + F;
    if (!(std::abs(q0) > 0))
        return false;
    // (x - x0)' [A B/2; B/2 C] (x - x0) + q0 = 0  ->  M = -[A B/2; B/2 C] / q0, back in pixels.
    e.c = Point2d(o.x + s * x0, o.y + s * y0);
    e.m11 = -A / q0 / (s * s);
    e.m12 = -0.5 * B / q0 / (s * s);
    e.m22 = -C / q0 / (s * s);
    return conicIsValidEllipse(e);
}

// ---------------------------------------------------------------------------------------------------------------
// Least squares on the geometric distance: a small Levenberg-Marquardt with a numeric Jacobian.

using ConicFromParams = std::function<Conic(const double*)>;

void refineConic(const std::vector<Point2d>& pts, const std::vector<int>& use, std::vector<double>& params,
                 const ConicFromParams& toConic, const std::vector<double>& steps)
{
    const int np = static_cast<int>(params.size());
    const int n = static_cast<int>(use.size());
    if (n < np + 2)
        return;
    auto cost = [&](const std::vector<double>& p, Mat* res) {
        const Conic e = toConic(p.data());
        double s = 0;
        for (int i = 0; i < n; ++i) {
            const double d = conicDistance(e, pts[use[i]]);
            if (res)
                res->at<double>(i) = d;
            s += d * d;
        }
        return s;
    };
    double lambda = 1e-3;
    Mat r(n, 1, CV_64F), J(n, np, CV_64F), rp(n, 1, CV_64F), rm(n, 1, CV_64F);
    double current = cost(params, &r);
    for (int iter = 0; iter < 30; ++iter) {
        for (int k = 0; k < np; ++k) {
            std::vector<double> pp = params, pm = params;
            pp[k] += steps[k];
            pm[k] -= steps[k];
            cost(pp, &rp);
            cost(pm, &rm);
            Mat col = J.col(k);
            col = (rp - rm) / (2.0 * steps[k]);
        }
        const Mat JtJ = J.t() * J, Jtr = J.t() * r;
        bool improved = false;
        for (int tries = 0; tries < 10 && !improved; ++tries) {
            Mat Aug = JtJ.clone();
            for (int k = 0; k < np; ++k)
                Aug.at<double>(k, k) *= 1.0 + lambda;
            Mat delta;
            if (!solve(Aug, -Jtr, delta, DECOMP_CHOLESKY) && !solve(Aug, -Jtr, delta, DECOMP_SVD))
                break;
            std::vector<double> trial = params;
            for (int k = 0; k < np; ++k)
                trial[k] += delta.at<double>(k);
            Mat rt(n, 1, CV_64F);
            const double c = cost(trial, &rt);
            if (std::isfinite(c) && c < current) {
                const double gain = current - c;
                params = trial;
                r = rt;
                current = c;
                lambda = std::max(lambda / 10.0, 1e-12);
                improved = true;
                if (gain < 1e-12 * (current + 1e-30))
                    return;
            } else {
                lambda *= 10.0;
            }
        }
        if (!improved)
            return;
    }
}

Conic conicFromEllipseParams(const double* p) // (cx, cy, m11, m12, m22) with m scaled by 1/R0^2 outside
{
    Conic e;
    e.c = Point2d(p[0], p[1]);
    e.m11 = p[2];
    e.m12 = p[3];
    e.m22 = p[4];
    return e;
}

// ---------------------------------------------------------------------------------------------------------------
// The robust fit: RANSAC on minimal samples, then iteratively reweighted refinement with 3-sigma rejection.

struct FitResult {
    Conic conic;
    std::vector<int> inliers;
    double rms = 0;
    double score = 0; // fitScore of the refined curve at the RANSAC threshold
};

std::vector<double> distancesTo(const Conic& e, const std::vector<Point2d>& pts)
{
    std::vector<double> d(pts.size());
    for (size_t i = 0; i < pts.size(); ++i)
        d[i] = conicDistance(e, pts[i]);
    return d;
}

/** MSAC score with the outermost-edge prior: a point inside the curve (dark scene at the rim) costs t^2 like any
outlier, a point outside it costs kOutsidePenalty t^2, since nothing bright lies beyond the view field. */
const double kOutsidePenalty = 4.0;

double fitScore(const Conic& e, const std::vector<Point2d>& pts, double t, double stopAbove, int* inliers)
{
    const double t2 = t * t;
    double score = 0;
    int inl = 0;
    for (size_t i = 0; i < pts.size() && score < stopAbove; ++i) {
        const double d = conicDistance(e, pts[i]);
        if (d * d < t2) {
            score += d * d;
            ++inl;
        } else {
            score += d > 0 ? kOutsidePenalty * t2 : t2;
        }
    }
    if (inliers)
        *inliers = inl;
    return score;
}

/** The circle (3-point samples) or the ellipse (5-point samples) through boundary points, as an Estimator of the
project's robust loop (robust_estimator.hpp): residual = the geometric distance to the curve, in pixels. Only
plausible view fields are hypotheses: a centre near the rough one, a size comparable to it, mild ellipticity. */
class ConicEstimator {
public:
    using Model = Conic;

    ConicEstimator(const std::vector<Point2d>& pts, bool ellipse, Point2d roughCentre, double roughRadius)
        : pts_(pts), ellipse_(ellipse), c0_(roughCentre), r0_(roughRadius)
    {
    }

    int numData() const { return static_cast<int>(pts_.size()); }
    int sampleSize() const { return ellipse_ ? 5 : 3; }

    int generate(const int* idx, std::vector<Conic>& models) const
    {
        Conic e;
        if (ellipse_) {
            if (!ellipseFrom5(pts_, idx, c0_, r0_, e))
                return 0;
        } else {
            Point2d c;
            double r;
            if (!circleFrom3(pts_[idx[0]], pts_[idx[1]], pts_[idx[2]], c, r))
                return 0;
            e = circleConic(c, r);
        }
        double s1, s2, ang;
        conicAxes(e, s1, s2, ang);
        if (!(s2 > 0.2 * r0_ && s1 < 5.0 * r0_ && s2 > 0.5 * s1) || norm(e.c - c0_) > 2.0 * r0_)
            return 0;
        models.push_back(e);
        return 1;
    }

    double residual2(const Conic& e, int i) const
    {
        const double d = conicDistance(e, pts_[i]);
        return d * d;
    }

    bool polish(Conic&) const { return true; }

    /** Least squares on the geometric distance of the inliers (local optimisation). */
    bool refine(Conic& e, std::vector<uchar>& inlier, double*) const
    {
        std::vector<int> use;
        for (int i = 0; i < numData(); ++i)
            if (inlier[i])
                use.push_back(i);
        if (static_cast<int>(use.size()) < sampleSize() + 3)
            return false;
        return refineOn(use, e);
    }

    /** Levenberg-Marquardt on the geometric distance of the points `use`, from e; false when it gives no valid
    curve. */
    bool refineOn(const std::vector<int>& use, Conic& e) const
    {
        double s1, s2, ang;
        conicAxes(e, s1, s2, ang);
        const double s = r0_; // steps relative to the size of the field
        if (ellipse_) {
            std::vector<double> p{e.c.x, e.c.y, e.m11, e.m12, e.m22};
            const double mStep = 1e-6 / (s1 * s2);
            refineConic(pts_, use, p, conicFromEllipseParams, {1e-6 * s, 1e-6 * s, mStep, mStep, mStep});
            const Conic refined = conicFromEllipseParams(p.data());
            if (!conicIsValidEllipse(refined))
                return false;
            e = refined;
            return true;
        }
        std::vector<double> p{e.c.x, e.c.y, std::sqrt(s1 * s2)};
        refineConic(pts_, use, p, [](const double* q) { return circleConic(Point2d(q[0], q[1]), q[2]); },
                    {1e-6 * s, 1e-6 * s, 1e-6 * s});
        if (!(p[2] > 0))
            return false;
        e = circleConic(Point2d(p[0], p[1]), p[2]);
        return true;
    }

private:
    const std::vector<Point2d>& pts_;
    bool ellipse_;
    Point2d c0_;
    double r0_;
};

FitResult robustFit(const std::vector<Point2d>& pts, bool ellipse, Point2d roughCentre, double roughRadius,
                    double threshold)
{
    const int n = static_cast<int>(pts.size());
    const int sampleSize = ellipse ? 5 : 3;
    ConicEstimator est(pts, ellipse, roughCentre, roughRadius);
    detail::LoopSettings opt;
    opt.threshold = threshold;
    opt.prob = 0.9999;
    opt.maxIters = ellipse ? 3000 : 1000;
    opt.seed = 0x5eed0f1e1dULL;
    Conic best;
    std::vector<uchar> mask;
    FitResult out;
    out.score = DBL_MAX;
    if (!detail::robustEstimate(est, opt, best, mask) ||
        static_cast<int>(std::count(mask.begin(), mask.end(), 1)) < sampleSize + 3)
        return out;

    // Iteratively reweighted refinement: fit the geometric distance on the inliers, re-select with 3 sigma.
    Conic e = best;
    std::vector<int> use;
    double cut = threshold;
    for (int round = 0; round < 6; ++round) {
        const std::vector<double> d = distancesTo(e, pts);
        std::vector<int> next;
        for (int i = 0; i < n; ++i)
            if (std::abs(d[i]) < cut)
                next.push_back(i);
        if (static_cast<int>(next.size()) < sampleSize + 3)
            break;
        const bool same = next == use;
        use.swap(next);
        if (same && round > 1)
            break;
        est.refineOn(use, e);
        // Robust spread of the residuals of the points used; the next round keeps those within 3 sigma.
        std::vector<float> absd;
        for (int i : use)
            absd.push_back(static_cast<float>(std::abs(conicDistance(e, pts[i]))));
        const double sigma = 1.4826 * medianOf(absd);
        cut = std::min(threshold, std::max(3.0 * sigma, 0.2));
    }
    out.conic = e;
    out.inliers = use;
    double ss = 0;
    for (int i : use) {
        const double d = conicDistance(e, pts[i]);
        ss += d * d;
    }
    out.rms = use.empty() ? 0.0 : std::sqrt(ss / use.size());
    out.score = fitScore(e, pts, threshold, DBL_MAX, nullptr);
    return out;
}

// ---------------------------------------------------------------------------------------------------------------
// Boundary points along rays.

struct Levels {
    double background = 0; // brightness outside the field
    double threshold = 0;  // brightness that counts as inside the field
    double minSlope = 0;   // smallest radial slope of a boundary, brightness per pixel
    double minStep = 0;    // smallest brightness step across the boundary (guided search)
};

inline Point2d c2p(Point2d c, double r, double dx, double dy) { return Point2d(c.x + r * dx, c.y + r * dy); }

/** Unit direction of ray k of `rays`, evenly spaced, half a step off the axes. */
inline Point2d rayDirection(int k, int rays)
{
    const double alpha = 2.0 * CV_PI * (k + 0.5) / rays;
    return Point2d(std::cos(alpha), std::sin(alpha));
}

/** Distance along (dx, dy) from c to the border of the image (kept `margin` pixels inside). */
double distanceToBorder(Point2d c, double dx, double dy, Size size, double margin)
{
    double t = DBL_MAX;
    const double lo[2] = {margin, margin}, hi[2] = {size.width - margin, size.height - margin};
    const double o[2] = {c.x, c.y}, d[2] = {dx, dy};
    for (int k = 0; k < 2; ++k) {
        if (d[k] > 1e-12)
            t = std::min(t, (hi[k] - o[k]) / d[k]);
        else if (d[k] < -1e-12)
            t = std::min(t, (lo[k] - o[k]) / d[k]);
    }
    return t;
}

/** One boundary point per ray where the ray, walked from the outside in, rises from the background into the
field; located at the peak of the radial derivative (parabola through three samples). */
std::vector<Point2d> boundaryPoints(const Mat& smooth, const Mat& gx, const Mat& gy, Point2d c, double rMin,
                                    double rMax, int rays, const Levels& lv)
{
    const double h = 0.5;                     // sampling step along the ray, pixels
    const int needInside = 4;                 // samples above threshold to accept an entry into the field
    const int needOutside = static_cast<int>(3.0 / h); // background samples required beyond the boundary
    const int maxClimb = static_cast<int>(20.0 / h);   // how far in the slope peak may lie
    std::vector<Point2d> out;
    out.reserve(rays);
    const Size size = smooth.size();
    for (int k = 0; k < rays; ++k) {
        const Point2d d = rayDirection(k, rays);
        const double dx = d.x, dy = d.y;
        // Centre may lie outside the image when the field is cut: start where the ray enters the image.
        const double rEnd = std::min(rMax, distanceToBorder(c, dx, dy, size, 1.0));
        if (!(rEnd > rMin + 10.0))
            continue;
        const int count = static_cast<int>((rEnd - rMin) / h);
        int hit = -1, run = 0;
        for (int j = 0; j <= count; ++j) { // j = 0 at the outer end
            const double r = rEnd - j * h;
            const Point2d p = c + r * Point2d(dx, dy);
            if (p.x < 1.0 || p.y < 1.0 || p.x > size.width - 1.0 || p.y > size.height - 1.0)
                break;
            if (sampleAt(smooth, p.x, p.y) > lv.threshold) {
                if (++run >= needInside) {
                    hit = j - needInside + 1;
                    break;
                }
            } else {
                run = 0;
            }
        }
        if (hit < needOutside)
            continue; // no entry, or the field reaches the image border on this ray
        // Climb the radial slope -dI/dr inwards from just outside the entry to its first local maximum.
        auto slope = [&](int j) {
            const Point2d p = c + (rEnd - j * h) * Point2d(dx, dy);
            return -(sampleAt(gx, p.x, p.y) * dx + sampleAt(gy, p.x, p.y) * dy);
        };
        int j = std::max(0, hit - static_cast<int>(2.0 / h));
        double sPrev = slope(j), sCur = slope(j + 1);
        int last = std::min(count - 1, hit + maxClimb);
        int peak = -1;
        for (++j; j < last; ++j) {
            const double sNext = slope(j + 1);
            if (sCur >= sPrev && sCur > sNext && sCur > lv.minSlope) {
                peak = j;
                const double den = sPrev - 2.0 * sCur + sNext;
                const double delta = den < 0 ? 0.5 * (sPrev - sNext) / den : 0.0; // in samples, inward positive
                const double r = rEnd - (peak + delta) * h;
                out.push_back(c + r * Point2d(dx, dy));
                break;
            }
            sPrev = sCur;
            sCur = sNext;
        }
    }
    return out;
}

/** Angular coverage (degrees, in 10-degree bins) of the inliers around the centre. */
int coverageDegrees(const std::vector<Point2d>& pts, const std::vector<int>& use, Point2d c)
{
    bool bins[36] = {false};
    for (int i : use) {
        double a = std::atan2(pts[i].y - c.y, pts[i].x - c.x) * 180.0 / CV_PI;
        if (a < 0)
            a += 360.0;
        bins[std::min(35, static_cast<int>(a / 10.0))] = true;
    }
    return 10 * static_cast<int>(std::count(bins, bins + 36, true));
}

/** Radius of the conic along the unit direction (dx, dy) from its centre: 1 / sqrt(d' M d). */
inline double conicRadiusAlong(const Conic& e, double dx, double dy)
{
    return 1.0 / std::sqrt(e.m11 * dx * dx + 2.0 * e.m12 * dx * dy + e.m22 * dy * dy);
}

/** Boundary points near a known curve: on each ray from its centre, walked inwards over [rho - window, rho +
window] (rho the curve's radius on that ray), the outermost local maximum of the radial slope -dI/dr where the
brightness steps up by at least lv.minStep across 5 px. Unlike boundaryPoints() no brightness level decides: a dim
rim (vignetting, a dark scene) still shows a step, which is what marks the boundary. */
std::vector<Point2d> guidedBoundaryPoints(const Mat& smooth, const Mat& gx, const Mat& gy, const Conic& e, int rays,
                                          double window, const Levels& lv)
{
    const double h = 0.5;
    const double across = 2.5; // half the distance over which the step is measured, pixels
    std::vector<Point2d> out;
    out.reserve(rays);
    const Size size = smooth.size();
    for (int k = 0; k < rays; ++k) {
        const Point2d d = rayDirection(k, rays);
        const double dx = d.x, dy = d.y;
        const double rho = conicRadiusAlong(e, dx, dy);
        const double border = distanceToBorder(e.c, dx, dy, size, 1.0);
        const double rOut = rho + window;
        if (!(border > rOut + across + 1.0))
            continue; // the boundary on this ray is at or beyond the image border: nothing to see
        const double rIn = std::max(across + 1.0, rho - window);
        const int count = static_cast<int>((rOut - rIn) / h);
        if (count < 3)
            continue;
        auto at = [&](double r) { return c2p(e.c, r, dx, dy); };
        auto slope = [&](int j) {
            const Point2d p = at(rOut - j * h);
            return -(sampleAt(gx, p.x, p.y) * dx + sampleAt(gy, p.x, p.y) * dy);
        };
        // The first (outermost) slope maximum with a step across it, then the strongest maximum within the step's
        // width inwards of it: on a faint rim, noise puts weak maxima on the flank of the edge.
        std::vector<double> sl(count + 1);
        for (int j = 0; j <= count; ++j)
            sl[j] = slope(j);
        int first = -1;
        for (int j = 1; j < count && first < 0; ++j)
            if (sl[j] >= sl[j - 1] && sl[j] > sl[j + 1] && sl[j] > lv.minSlope) {
                const double r = rOut - j * h;
                const Point2d pIn = at(r - across), pOut = at(r + across);
                if (sampleAt(smooth, pIn.x, pIn.y) - sampleAt(smooth, pOut.x, pOut.y) > lv.minStep)
                    first = j;
            }
        if (first < 0)
            continue;
        int peak = first;
        const int last = std::min(count - 1, first + static_cast<int>(2.0 * across / h));
        for (int j = first + 1; j <= last; ++j)
            if (sl[j] >= sl[j - 1] && sl[j] > sl[j + 1] && sl[j] > sl[peak])
                peak = j;
        const double den = sl[peak - 1] - 2.0 * sl[peak] + sl[peak + 1];
        const double delta = den < 0 ? 0.5 * (sl[peak - 1] - sl[peak + 1]) / den : 0.0;
        out.push_back(at(rOut - (peak + delta) * h));
    }
    return out;
}

/** The points of pts that lie on usable pixels (usable: CV_8U, non-zero = usable; empty = all). */
std::vector<Point2d> usablePoints(const std::vector<Point2d>& pts, const Mat& usable)
{
    if (usable.empty())
        return pts;
    std::vector<Point2d> out;
    out.reserve(pts.size());
    for (const Point2d& p : pts) {
        const int x = static_cast<int>(std::floor(p.x)), y = static_cast<int>(std::floor(p.y));
        if (x >= 0 && y >= 0 && x < usable.cols && y < usable.rows && usable.at<uchar>(y, x))
            out.push_back(p);
    }
    return out;
}

void checkViewFieldParams(const ViewFieldParams& params)
{
    if (params.rays < 0 || params.rays > kMaxViewFieldRays)
        CV_Error(Error::StsOutOfRange, format("detectViewField: rays must be in [0, %d] (0 chooses about one ray "
                                              "per 2 px of circumference; got %d)", kMaxViewFieldRays, params.rays));
    if (!(params.ellipseTolerance >= 0 && params.ellipseTolerance < 1e6) ||
        !(params.minContrast > 0 && params.minContrast < 1))
        CV_Error(Error::StsOutOfRange, format("detectViewField: need ellipseTolerance in [0, 1e6) px and "
                                              "minContrast in (0, 1) (got %g and %g)", params.ellipseTolerance,
                                              params.minContrast));
}

/** The pixels where boundary points may lie (empty: all): those whose 2.5 px neighbourhood is usable in mask (the
step across the boundary), for a non-empty mask. */
Mat usablePixels(const Mat& mask, Size size)
{
    Mat usable;
    if (mask.empty())
        return usable;
    detail::checkViewFieldMask(mask, size, "detectViewField");
    erode(mask != 0, usable, getStructuringElement(MORPH_ELLIPSE, Size(7, 7)), Point(-1, -1), 1, BORDER_CONSTANT,
          Scalar(255));
    if (countNonZero(mask) == 0)
        CV_Error(Error::StsBadArg, "detectViewField: the mask marks no pixel as usable");
    return usable;
}

/** The brightness scaled to [0, 1] over the usable pixels of mask (empty: all); an error without contrast. */
Mat normalizedBrightness(const Mat& bright, const Mat& mask)
{
    double lo, hi;
    if (mask.empty())
        minMaxLoc(bright, &lo, &hi);
    else
        minMaxLoc(bright, &lo, &hi, nullptr, nullptr, mask);
    if (!(hi - lo > 1e-6 * std::max(1.0, std::abs(hi))))
        CV_Error(Error::StsBadArg,
                 format("detectViewField: image has no contrast (every%s pixel is %g): no view field to detect "
                        "(an all-black or all-white image?)", mask.empty() ? "" : " usable", lo));
    return (bright - lo) / (hi - lo);
}

/** Step 1, a rough circle (centre c0, radius r0): convex hull of the largest bright region (Otsu) of smooth, outside
the pixels that userMask (non-empty) marks unusable, its smallest enclosing circle. Dark scene content at the rim is
inside the hull as long as most of the rim is bright. */
void roughCircle(const Mat& smooth, const Mat& userMask, Point2d& c0, double& r0)
{
    Mat u8;
    smooth.convertTo(u8, CV_8U, 255.0);
    Mat mask;
    const double otsu = threshold(u8, mask, 0, 255, THRESH_BINARY | THRESH_OTSU);
    threshold(u8, mask, std::max(1.0, 0.5 * otsu), 255, THRESH_BINARY);
    if (!userMask.empty())
        mask.setTo(0, userMask == 0);
    morphologyEx(mask, mask, MORPH_OPEN, getStructuringElement(MORPH_ELLIPSE, Size(5, 5)));
    std::vector<std::vector<Point>> contours;
    findContours(mask, contours, RETR_EXTERNAL, CHAIN_APPROX_SIMPLE);
    if (contours.empty())
        CV_Error(Error::StsError, "detectViewField: no bright region found: no view field in this image");
    size_t largest = 0;
    double largestArea = -1;
    for (size_t i = 0; i < contours.size(); ++i) {
        const double a = contourArea(contours[i]);
        if (a > largestArea) {
            largestArea = a;
            largest = i;
        }
    }
    std::vector<Point> hull;
    convexHull(contours[largest], hull);
    Point2f c0f;
    float r0f;
    minEnclosingCircle(hull, c0f, r0f);
    c0 = Point2d(c0f.x + 0.5, c0f.y + 0.5); // OpenCV's integer pixel centres -> the project's +0.5 convention
    r0 = r0f;
    if (!(r0 >= 8.0))
        CV_Error(Error::StsError,
                 format("detectViewField: the bright region is tiny (radius %.1f px): no view field found", r0));
}

/** Step 2, the brightness levels: the background outside the rough circle (c0, r0), the field inside it. */
Levels brightnessLevels(const Mat& smooth, Point2d c0, double r0, const ViewFieldParams& params)
{
    const std::vector<float> outside = samplesRelativeTo(smooth, c0, 1.03 * r0 + 3.0, false, params.mask);
    if (outside.size() < 50)
        CV_Error(Error::StsError, "detectViewField: the bright area fills the image, there is no dark border "
                                  "around it: no view field found");
    const double bg = medianOf(outside);
    std::vector<float> dev(outside.size());
    for (size_t i = 0; i < outside.size(); ++i)
        dev[i] = static_cast<float>(std::abs(outside[i] - bg));
    const double noise = 1.4826 * medianOf(dev);
    const double fg = medianOf(samplesRelativeTo(smooth, c0, 0.9 * r0, true, params.mask));
    if (!(fg - bg > std::max(6.0 * noise, 0.02)))
        CV_Error(Error::StsError,
                 format("detectViewField: the field is not brighter than its surroundings (median %.3f inside, "
                        "%.3f outside, noise %.3f on a 0-1 scale): no view field found", fg, bg, noise));
    Levels lv;
    lv.background = bg;
    lv.threshold = bg + std::max(5.0 * noise, params.minContrast * (fg - bg));
    lv.minSlope = 0.05 * (lv.threshold - bg);
    // A step at the rim: well above the noise of the smoothed background, and at least 1 % of the field's
    // contrast (also when the background is free of noise).
    lv.minStep = std::max(5.0 * noise, 0.01 * (fg - bg));
    return lv;
}

/** The images the boundary search reads: the smoothed brightness with its gradient, and the finer gradient of the
guided search. */
struct BoundaryImages {
    Mat smooth, gx, gy;
    Mat fineGx, fineGy;
    Mat usable; // the pixels where boundary points may lie (empty: all)
    Levels lv;
};

/** The fits of step 3 and the points they were made from. */
struct BoundaryFits {
    FitResult circle, ellipse;
    std::vector<Point2d> pts, outline; // outline: the points of the first search, from the image border inwards
    double threshold = 0;              // the robust fits' inlier threshold, px
};

/** Step 3: rays from the rough centre c0, robust fit; then once more from the fitted centre, searching near it; then
(with refineAtStep) twice near the fitted curve for the step that marks the boundary (guidedBoundaryPoints), in a
window that shrinks with the fit's spread. */
BoundaryFits fitBoundary(const BoundaryImages& im, Point2d c0, double r0, const ViewFieldParams& params)
{
    const Size size = im.smooth.size();
    const double diag = std::hypot(size.width, size.height);
    Point2d c = c0;
    double rMin = 0.2 * r0, rMax = 2.0 * diag;
    BoundaryFits bf;
    FitResult& circle = bf.circle;
    FitResult& ellipse = bf.ellipse;
    std::vector<Point2d>& pts = bf.pts;
    const double threshold = std::max(1.5, 0.0015 * r0);
    bf.threshold = threshold;
    const FitResult* used = nullptr;
    for (int pass = 0; pass < (params.refineAtStep ? 4 : 2); ++pass) {
        const int rays = params.rays > 0 ? params.rays
                                         : std::min(4096, std::max(360, static_cast<int>(CV_PI * r0)));
        if (pass < 2) {
            pts = usablePoints(boundaryPoints(im.smooth, im.gx, im.gy, c, rMin, rMax, rays, im.lv), im.usable);
            if (pass == 0)
                bf.outline = pts;
        } else {
            const double window = pass == 2 ? std::max(6.0, 0.06 * r0) : std::max(3.0, 4.0 * used->rms + 1.5);
            std::vector<Point2d> guided = usablePoints(guidedBoundaryPoints(im.smooth, im.fineGx, im.fineGy,
                                                                            used->conic, rays, window, im.lv),
                                                       im.usable);
            if (guided.size() < 12)
                break; // no step near the curve: keep the fit of the previous pass
            pts.swap(guided);
        }
        if (pts.size() < 12)
            CV_Error(Error::StsError,
                     format("detectViewField: the view-field boundary was found on only %d of %d rays: no "
                            "circular field with a dark surround in this image", static_cast<int>(pts.size()),
                            rays));
        circle = robustFit(pts, false, c, r0, threshold);
        if (params.allowEllipse)
            ellipse = robustFit(pts, true, c, r0, threshold);
        used = (params.allowEllipse && !ellipse.inliers.empty() && ellipse.score < circle.score) ? &ellipse : &circle;
        if (used->inliers.empty())
            CV_Error(Error::StsError, format("detectViewField: no circle or ellipse fits the %d boundary points "
                                             "found", static_cast<int>(pts.size())));
        double s1, s2, ang;
        conicAxes(used->conic, s1, s2, ang);
        c = used->conic.c;
        r0 = std::sqrt(s1 * s2);
        if (!(s1 < diag && Rect2d(0, 0, size.width, size.height).contains(c)))
            CV_Error(Error::StsError,
                     format("detectViewField: the best %s through the boundary points (centre (%.1f, %.1f), "
                            "semi-axes %.1f and %.1f px) is not a plausible view field: no view field found",
                            used == &ellipse ? "ellipse" : "circle", c.x, c.y, s1, s2));
        rMin = 0.5 * s2;
        rMax = 1.1 * s1 + 5.0;
    }
    return bf;
}

/** Step 4, circle or ellipse: the ellipse only when its semi-axes differ by more than the tolerance; an error when
the chosen fit has too few points, too short an arc, or too many points of the outline outside it. */
const FitResult& chosenFit(const BoundaryFits& bf, const ViewFieldParams& params)
{
    const FitResult* chosen = &bf.circle;
    if (params.allowEllipse && !bf.ellipse.inliers.empty()) {
        double s1, s2, ang;
        conicAxes(bf.ellipse.conic, s1, s2, ang);
        if (bf.ellipse.score < bf.circle.score && (s1 - s2 > params.ellipseTolerance || bf.circle.inliers.empty()))
            chosen = &bf.ellipse;
    }
    if (chosen->inliers.empty())
        CV_Error(Error::StsError, format("detectViewField: no circle fits the %d boundary points found",
                                         static_cast<int>(bf.pts.size())));
    const int minInliers = 12;
    if (static_cast<int>(chosen->inliers.size()) < minInliers)
        CV_Error(Error::StsError, format("detectViewField: only %d boundary points fit one circle or ellipse "
                                         "(need %d)", static_cast<int>(chosen->inliers.size()), minInliers));
    const int arc = coverageDegrees(bf.pts, chosen->inliers, chosen->conic.c);
    if (arc < 90)
        CV_Error(Error::StsError, format("detectViewField: the boundary was found on only %d degrees of arc (need "
                                         "90): cannot fit the view field reliably", arc));
    // The view field's boundary is the outermost edge: dark scene content puts boundary points inside the curve,
    // never outside. Many points well outside mean the bright region is not a circle or an ellipse.
    // The points of the first search, from the image border inwards, see the whole outline of the bright region: a
    // dark scene over most of the rim must not pass for a smaller field inside the real one.
    int beyond = 0;
    for (const Point2d& p : bf.outline)
        if (conicDistance(chosen->conic, p) > std::max(3.0, 4.0 * bf.threshold))
            ++beyond;
    if (beyond > 0.1 * static_cast<double>(bf.outline.size()))
        CV_Error(Error::StsError, format("detectViewField: %d of %d boundary points lie outside the best %s: the "
                                         "bright region is not a circular or elliptic view field", beyond,
                                         static_cast<int>(bf.outline.size()),
                                         chosen == &bf.ellipse ? "ellipse" : "circle"));
    return *chosen;
}

/** The view field of the chosen fit (elliptic: the ellipse was chosen) from pts. */
ViewField viewFieldOf(const FitResult& chosen, bool elliptic, const std::vector<Point2d>& pts)
{
    ViewField vf;
    vf.boundaryPoints = static_cast<int>(pts.size());
    double s1, s2, ang;
    conicAxes(chosen.conic, s1, s2, ang);
    vf.center = chosen.conic.c;
    vf.radius = std::sqrt(s1 * s2);
    vf.elliptic = elliptic;
    vf.rms = chosen.rms;
    vf.inliers = static_cast<int>(chosen.inliers.size());
    if (vf.elliptic) {
        // A = V diag(rho / s1, rho / s2) V', symmetric with det 1, maps the ellipse onto the circle of radius rho.
        const double ca = std::cos(ang), sa = std::sin(ang);
        const double k1 = vf.radius / s1, k2 = vf.radius / s2;
        vf.affine = Matx22d(k1 * ca * ca + k2 * sa * sa, (k1 - k2) * ca * sa,
                            (k1 - k2) * ca * sa, k1 * sa * sa + k2 * ca * ca);
        vf.ellipse = RotatedRect(Point2f(static_cast<float>(vf.center.x), static_cast<float>(vf.center.y)),
                                 Size2f(static_cast<float>(2 * s1), static_cast<float>(2 * s2)),
                                 static_cast<float>(ang * 180.0 / CV_PI));
    } else {
        vf.affine = Matx22d::eye();
        vf.ellipse = RotatedRect(Point2f(static_cast<float>(vf.center.x), static_cast<float>(vf.center.y)),
                                 Size2f(static_cast<float>(2 * vf.radius), static_cast<float>(2 * vf.radius)), 0.f);
    }
    return vf;
}

} // namespace

ViewField detectViewField(InputArray image, const ViewFieldParams& params)
{
    checkViewFieldParams(params);
    const Mat bright = detail::viewFieldBrightness(image, "detectViewField");
    BoundaryImages im;
    im.usable = usablePixels(params.mask, bright.size());
    const Mat norm01 = normalizedBrightness(bright, params.mask);

    GaussianBlur(norm01, im.smooth, Size(), 1.0, 1.0, BORDER_REPLICATE);
    Point2d c0;
    double r0;
    roughCircle(im.smooth, params.mask, c0, r0);
    im.lv = brightnessLevels(im.smooth, c0, r0, params);

    Sobel(im.smooth, im.gx, CV_32F, 1, 0, 3, 1.0 / 8.0, 0, BORDER_REPLICATE);
    Sobel(im.smooth, im.gy, CV_32F, 0, 1, 3, 1.0 / 8.0, 0, BORDER_REPLICATE);
    // The guided search locates the step on a finer gradient: smoothing moves the slope's peak towards the side
    // that slopes (by sigma^2 slope / step: vignetting inside the rim, glare outside it).
    Mat fine;
    GaussianBlur(norm01, fine, Size(), 0.5, 0.5, BORDER_REPLICATE);
    Sobel(fine, im.fineGx, CV_32F, 1, 0, 1, 0.5, 0, BORDER_REPLICATE);
    Sobel(fine, im.fineGy, CV_32F, 0, 1, 1, 0.5, 0, BORDER_REPLICATE);

    const BoundaryFits bf = fitBoundary(im, c0, r0, params);
    const FitResult& chosen = chosenFit(bf, params);
    return viewFieldOf(chosen, &chosen == &bf.ellipse, bf.pts);
}

RotatedRect detectViewField(InputArray image, Point2d& center, double& radius, OutputArray affine,
                            bool allowEllipse)
{
    ViewFieldParams params;
    params.allowEllipse = allowEllipse;
    const ViewField vf = detectViewField(image, params);
    center = vf.center;
    radius = vf.radius;
    if (affine.needed())
        Mat(vf.affine).copyTo(affine);
    return vf.ellipse;
}

} // namespace omni
} // namespace cv
