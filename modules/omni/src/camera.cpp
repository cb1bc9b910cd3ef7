// The division model of Micusik and Pajdla (CVPR 2003, eqs. 3-4): the one definition of the lens.
#include "opencv2/omni/camera.hpp"
#include "division_model.hpp"
#include "epipolar_residual.hpp"
#include "lens/camera_frame.hpp"
#include "lens/lens_models.hpp"

#include <algorithm>
#include <cmath>

namespace cv {
namespace omni {

namespace {

//! 2^31 px: no image reaches it (OpenCV's sizes are ints).
constexpr double kMaxPixelCoordinate = 2147483648.0;

Mat toPointsNd(InputArray input, int dims, const char* what)
{
    Mat m = input.getMat();
    if (m.empty())
        return Mat(0, dims, CV_64F);
    CV_Assert(m.dims <= 2);
    const int depth = m.depth();
    if (depth != CV_32F && depth != CV_64F)
        CV_Error(Error::StsUnsupportedFormat,
                 format("%s must be of type float32 or float64 (got depth %d)", what, depth));
    if (!m.isContinuous())
        m = m.clone();
    Mat flat;
    if (m.channels() == dims && (m.rows == 1 || m.cols == 1))
        flat = m.reshape(1, static_cast<int>(m.total()));
    else if (m.channels() == 1 && m.cols == dims)
        flat = m;
    else
        CV_Error(Error::StsBadSize,
                 format("%s must be an N x %d array (got %d x %d with %d channels)", what, dims, m.rows,
                        m.cols, m.channels()));
    Mat out;
    flat.convertTo(out, CV_64F);
    if (!checkRange(out, true, nullptr, -DBL_MAX, DBL_MAX))
        CV_Error(Error::StsBadArg, format("%s contains NaN or infinite values", what));
    return out;
}


bool isPaperModel(const std::string& m) { return m == "division" || m == "equidistant"; }

lens::ModelId modelIdOrThrow(const std::string& name)
{
    lens::ModelId id;
    if (!lens::modelIdOf(name, id))
        CV_Error(Error::StsBadArg,
                 format("unknown lens model '%s' (the models: division, equidistant, kb, ds, eucm, mei, ocam, "
                        "radial_poly)", name.c_str()));
    return id;
}

lens::LensFrame<double> frameOf(const OmniCamera& c) { return lens::frameOfCamera<double>(c); }

// The ray of a pixel and the pixel of a ray through a model other than the paper's (the lens types of lens/).
bool modelPixelToRay(lens::ModelId id, const double* p, const lens::LensFrame<double>& f, const Point2d& px,
                     Vec3d& ray)
{
    if (!(std::isfinite(px.x) && std::isfinite(px.y)))
        return false;
    double r[3];
    const bool ok = lens::visitModel(id, [&](auto m) { return decltype(m)::unproject(p, f, px.x, px.y, r); });
    if (!ok || !(std::isfinite(r[0]) && std::isfinite(r[1]) && std::isfinite(r[2])))
        return false;
    ray = Vec3d(r);
    return true;
}

bool modelRayToPixel(lens::ModelId id, const double* p, const lens::LensFrame<double>& f, const Vec3d& ray,
                     Point2d& px)
{
    if (!(std::isfinite(ray[0]) && std::isfinite(ray[1]) && std::isfinite(ray[2])))
        return false;
    // By the largest component first: the norm of a ray with a component near 1e308 overflows.
    const double m = std::max({std::abs(ray[0]), std::abs(ray[1]), std::abs(ray[2])});
    if (!(m > 0))
        return false;
    const Vec3d s = ray / m;
    const double n = norm(s);
    const double r[3] = {s[0] / n, s[1] / n, s[2] / n};
    double u, v;
    const bool ok = lens::visitModel(id, [&](auto m) { return decltype(m)::project(p, f, r, u, v); });
    if (!ok || !(std::isfinite(u) && std::isfinite(v)))
        return false;
    px = Point2d(u, v);
    return true;
}

// A point of the view field: spoke k of K at the fraction t of the radius (the ellipse through affine).
Point2d viewFieldPoint(const OmniCamera& c, const Matx22d& inv, int k, int K, double t)
{
    const double phi = 2.0 * CV_PI * k / K, x = c.radius * t * std::cos(phi), y = c.radius * t * std::sin(phi);
    return c.center + Point2d(inv(0, 0) * x + inv(0, 1) * y, inv(1, 0) * x + inv(1, 1) * y);
}

// "" when the lens of a model other than the paper's has a ray at every point of a polar grid over the view field
// and images it back there; otherwise what fails and where. The one validity rule of those models.
std::string modelFieldError(const OmniCamera& c, lens::ModelId id, double fraction = 1.0)
{
    const std::vector<double> p = c.params;
    const lens::LensFrame<double> f = frameOf(c);
    const Matx22d inv = c.affine.inv();
    const int K = 16, J = 16;
    for (int j = 0; j <= J; ++j)
        for (int k = 0; k < (j ? K : 1); ++k) {
            const Point2d px = viewFieldPoint(c, inv, k, K, fraction * j / J);
            Vec3d ray;
            Point2d back;
            if (!modelPixelToRay(id, p.data(), f, px, ray))
                return format("the %s lens has no ray at pixel (%.6g, %.6g) of the view field (centre (%.6g, %.6g), "
                              "radius %.6g px): it is not a lens over the whole field", c.model.c_str(), px.x, px.y,
                              c.center.x, c.center.y, c.radius);
            if (!modelRayToPixel(id, p.data(), f, ray, back) || norm(back - px) > 1e-6 * (1.0 + c.radius))
                return format("the %s lens does not image the ray of pixel (%.6g, %.6g) back to it: it folds over "
                              "inside the view field (centre (%.6g, %.6g), radius %.6g px)", c.model.c_str(), px.x,
                              px.y, c.center.x, c.center.y, c.radius);
        }
    return "";
}

// Twice the mean ray angle over the view field's rim, degrees.
double rimFov(const OmniCamera& c)
{
    const Matx22d inv = c.affine.inv();
    const int K = 64;
    double sum = 0;
    for (int k = 0; k < K; ++k) {
        Vec3d ray;
        if (!c.pixelToRay(viewFieldPoint(c, inv, k, K, 1.0), ray))
            CV_Error(Error::StsOutOfRange, format("the %s lens has no ray on the rim of its view field (radius %g px)",
                                                  c.model.c_str(), c.radius));
        sum += std::atan2(std::hypot(ray[0], ray[1]), ray[2]);
    }
    return std::min(359.999, 2.0 * sum / K * 180.0 / CV_PI);
}

// The n rows of a batch mapped one by one: out is made n x cols (CV_64F) and mask, when asked for, n x 1 (CV_8U);
// map(i, O) writes row i of O and says whether it could, which mask records.
template <class Map>
void mapRows(int n, int cols, OutputArray out, OutputArray mask, const Map& map)
{
    out.create(n, cols, CV_64F);
    Mat O = out.getMat();
    Mat M;
    if (mask.needed()) {
        mask.create(n, 1, CV_8U);
        M = mask.getMat();
    }
    for (int i = 0; i < n; ++i) {
        const bool ok = map(i, O);
        if (!M.empty())
            M.at<uchar>(i) = ok ? 1 : 0;
    }
}

} // namespace

Mat toPoints2d(InputArray points, const char* what) { return toPointsNd(points, 2, what); }
Mat toPoints3d(InputArray points, const char* what) { return toPointsNd(points, 3, what); }

OmniCamera::OmniCamera(double a_, double b_, Point2d center_, double radius_, double fov_, double scale_)
    : a(a_), b(b_), center(center_), radius(radius_), fov(fov_), scale(scale_)
{
    validate();
}

OmniCamera OmniCamera::fromViewField(Point2d center, double radius, double fov, double scale)
{
    return fromFieldOfView(center, radius, fov, 0.0, scale);
}

OmniCamera OmniCamera::fromFieldOfView(Point2d center, double radius, double fov, double b, double scale)
{
    if (!(std::isfinite(radius) && radius > 0))
        CV_Error(Error::StsOutOfRange, format("radius must be positive and finite (got %g)", radius));
    if (!(std::isfinite(scale) && scale > 0))
        CV_Error(Error::StsOutOfRange, format("scale must be positive and finite (got %g)", scale));
    if (!(std::isfinite(fov) && fov > 0 && fov < 360))
        CV_Error(Error::StsOutOfRange, format("fov must be in (0, 360) degrees (got %g)", fov));
    const double R = radius / scale;
    const double thetaM = 0.5 * fov * CV_PI / 180.0;
    return OmniCamera(lens::DivisionLens::aOfViewAngle(b, R, thetaM), b, center, radius, fov, scale);
}

void OmniCamera::validate() const
{
    // The view field first (findOmniEssential ignores a, b of its prior), then the model.
    if (!(std::isfinite(center.x) && std::isfinite(center.y)))
        CV_Error(Error::StsOutOfRange, "center must be finite");
    // The centre and the radius within an image's coordinates (OpenCV's sizes are ints): with the bounds on affine
    // below, every pixel of the view field then fits a float map (a centre at 1e300 px made the maps infinite).
    if (!(std::abs(center.x) < kMaxPixelCoordinate && std::abs(center.y) < kMaxPixelCoordinate))
        CV_Error(Error::StsOutOfRange,
                 format("center (%g, %g) must lie within 2^31 px of the origin (an image's coordinates)", center.x,
                        center.y));
    if (!(std::isfinite(radius) && radius > 0))
        CV_Error(Error::StsOutOfRange, format("radius must be positive and finite (got %g)", radius));
    if (!(radius < kMaxPixelCoordinate))
        CV_Error(Error::StsOutOfRange, format("radius %g px must be below 2^31 px (an image's coordinates)", radius));
    if (!(std::isfinite(fov) && fov > 0 && fov < 360))
        CV_Error(Error::StsOutOfRange, format("fov must be in (0, 360) degrees (got %g)", fov));
    if (!(std::isfinite(scale) && scale > 0))
        CV_Error(Error::StsOutOfRange, format("scale must be positive and finite (got %g)", scale));
    const double det = affine(0, 0) * affine(1, 1) - affine(0, 1) * affine(1, 0);
    if (!(std::isfinite(det) && std::abs(det) > 1e-12))
        CV_Error(Error::StsOutOfRange, "affine must be a finite, invertible 2x2 matrix");
    // Its singular values (the view-field ellipse's axes relative to the circle's radius), in closed form for 2x2:
    // s1 s2 = |det|, s1^2 + s2^2 = |A|_F^2. An ellipse of a lens is nearly a circle; [1e-3, 1e3] bounds the
    // round trip u -> A (u - c) -> u to rounding (entries of 1e308 made A^-1 infinite).
    const double f2 = affine(0, 0) * affine(0, 0) + affine(0, 1) * affine(0, 1) + affine(1, 0) * affine(1, 0) +
                      affine(1, 1) * affine(1, 1);
    const double gap = std::sqrt(std::max(0.0, f2 * f2 - 4.0 * det * det));
    const double sMax = std::sqrt(0.5 * (f2 + gap)), sMin = std::abs(det) / sMax;
    if (!(std::isfinite(f2) && sMax <= 1e3 && sMin >= 1e-3))
        CV_Error(Error::StsOutOfRange,
                 format("affine's singular values (%g, %g) must lie in [1e-3, 1e3]: it maps the view-field ellipse to "
                        "a circle, and a lens's ellipse is nearly one", sMin, sMax));
    if (!(width >= 0 && height >= 0))
        CV_Error(Error::StsOutOfRange, format("width and height must be >= 0 (got %d x %d; 0: unknown)", width, height));
    const double R = radius / scale;
    // Bounds far outside any lens (radii of 1 to 1e5 px at scale 1000 give R = 1e-3 .. 100), inside which the
    // model's arithmetic stays exact to rounding: R = 1e304 with a = 1e-304 overflowed R^2, a = 1e-301 lost theta.
    if (!(R >= 1e-6 && R <= 1e6))
        CV_Error(Error::StsOutOfRange,
                 format("radius / scale = %g must be in [1e-6, 1e6] (the view field's radius in model units; radius "
                        "%g px, scale %g px per unit)", R, radius, scale));
    if (!isPaperModel(model)) {
        const lens::ModelId id = modelIdOrThrow(model);
        const std::string e = lens::visitModel(
            id, [&](auto m) { return lens::checkModelParams(m, params.data(), static_cast<int>(params.size())); });
        if (!e.empty())
            CV_Error(Error::StsOutOfRange, e);
        if (id == lens::ModelId::RadialPoly && !(width > 0 && height > 0))
            CV_Error(Error::StsBadArg, "the radial_poly lens needs the image size (width, height > 0): its principal "
                                       "point is relative to the image centre");
        const std::string f = modelFieldError(*this, id);
        if (!f.empty())
            CV_Error(Error::StsOutOfRange, f);
        return;
    }
    if (model == "equidistant" && b != 0 && std::isfinite(a) && a > 0 && std::isfinite(b))
        CV_Error(Error::StsOutOfRange, format("the equidistant lens has b = 0 (got b = %g)", b));
    // The division lens's one validity rule over the view field (lens::DivisionLens::fieldProblem), with its reason.
    using Problem = lens::DivisionLens::FieldProblem;
    const double thetaR = detail::divisionTheta(R, a, b);
    switch (lens::DivisionLens::fieldProblem(a, b, R)) {
    case Problem::Ok: break;
    case Problem::BadA: CV_Error(Error::StsOutOfRange, format("a must be positive and finite (got %g)", a));
    case Problem::BadB: CV_Error(Error::StsOutOfRange, format("b must be finite (got %g)", b));
    case Problem::NotMonotonic:
        CV_Error(Error::StsOutOfRange,
                 format("b = %g makes theta(r) non-monotonic inside the view field (|b| R^2 = %g must be < 1, "
                        "R = radius / scale = %g)", b, std::abs(b) * R * R, R));
    case Problem::TooNarrow:
        CV_Error(Error::StsOutOfRange,
                 format("the lens a = %g, b = %g sees only %g rad at the view field's radius (theta(R) = a R / (1 + b "
                        "R^2) must be at least %g)", a, b, thetaR, lens::DivisionLens::kMinViewTheta));
    case Problem::PastPi:
        CV_Error(Error::StsOutOfRange,
                 format("the lens a = %g, b = %g reaches theta = %g rad at the view field's radius, past pi: a ray "
                        "has no angle beyond pi (theta(R) = a R / (1 + b R^2))", a, b, thetaR));
    }
}

double OmniCamera::theta(double r) const
{
    if (isPaperModel(model))
        return detail::divisionTheta(r / scale, a, b);
    Vec3d ray;
    if (!pixelToRay(principalPoint() + Point2d(r, 0), ray))
        return -1.0;
    return std::atan2(std::hypot(ray[0], ray[1]), ray[2]);
}

std::vector<double> OmniCamera::lensParams() const
{
    if (model == "division")
        return {a, b};
    if (model == "equidistant")
        return {a};
    return params;
}

Point2d OmniCamera::principalPoint() const
{
    if (isPaperModel(model))
        return center;
    Point2d px;
    if (!modelRayToPixel(modelIdOrThrow(model), params.data(), frameOf(*this), Vec3d(0, 0, 1), px))
        CV_Error(Error::StsBadArg, format("the %s lens does not image its optical axis", model.c_str()));
    return px;
}

OmniCamera OmniCamera::fromModel(const std::string& model, const std::vector<double>& params, int width, int height,
                                 double radius, double fov)
{
    const lens::ModelId id = modelIdOrThrow(model);
    if (!(width > 0 && height > 0))
        CV_Error(Error::StsBadArg, format("fromModel needs the image size (width, height > 0; got %d x %d)", width,
                                          height));
    if (!std::isfinite(radius) || !std::isfinite(fov))
        CV_Error(Error::StsBadArg, "fromModel: radius and fov must be finite (<= 0: from the lens)");
    OmniCamera c;
    c.model = model;
    c.width = width;
    c.height = height;
    c.center = Point2d(0.5 * width, 0.5 * height);
    const std::string e = lens::visitModel(
        id, [&](auto m) { return lens::checkModelParams(m, params.data(), static_cast<int>(params.size())); });
    if (!e.empty())
        CV_Error(Error::StsOutOfRange, e);
    if (isPaperModel(model)) {
        c.a = params[0];
        c.b = model == "division" ? params[1] : 0.0;
    } else {
        c.params = params;
        c.center = c.principalPoint();
    }
    if (radius <= 0 && fov > 0) {
        radius = c.radiusOf(0.5 * fov * CV_PI / 180.0);
        if (!(radius > 0))
            CV_Error(Error::StsOutOfRange, format("the %s lens does not reach %g degrees (fov / 2 = %g) along +u",
                                                  model.c_str(), fov, 0.5 * fov));
    } else if (radius <= 0) {
        // The largest circle about the principal point inside the image, shrunk to where the lens is valid.
        const Point2d pp = c.center;
        radius = std::min(std::min(pp.x, width - pp.x), std::min(pp.y, height - pp.y));
        if (!(radius > 0))
            CV_Error(Error::StsOutOfRange, format("the %s lens's principal point (%g, %g) lies outside the %d x %d "
                                                  "image", model.c_str(), pp.x, pp.y, width, height));
        c.radius = radius;
        c.fov = 180.0;
        auto valid = [&](double r) {
            OmniCamera t = c;
            t.radius = r;
            if (isPaperModel(model))
                return t.maxRadius() > r;
            return modelFieldError(t, id).empty();
        };
        if (!valid(radius)) {
            double lo = 0, hi = radius;
            for (int it = 0; it < 50; ++it)
                (valid(0.5 * (lo + hi)) ? lo : hi) = 0.5 * (lo + hi);
            radius = 0.999 * lo;
            if (!(radius > 0))
                CV_Error(Error::StsOutOfRange, format("the %s lens is valid nowhere around its principal point",
                                                      model.c_str()));
        }
    }
    c.radius = radius;
    c.fov = 180.0; // replaced below, once the field is known
    if (fov > 0) {
        c.fov = fov;
    } else if (isPaperModel(model)) {
        c.fov = std::min(359.999, 2.0 * c.theta(radius) * 180.0 / CV_PI);
    } else {
        const std::string f = modelFieldError(c, id);
        if (!f.empty())
            CV_Error(Error::StsOutOfRange, f);
        c.fov = rimFov(c);
    }
    c.validate();
    return c;
}

double OmniCamera::radiusOf(double th) const
{
    if (!(th >= 0.0 && th <= CV_PI))
        return -1.0;
    if (!isPaperModel(model)) {
        const Point2d pp = principalPoint();
        Point2d px;
        if (!rayToPixel(Vec3d(std::sin(th), 0.0, std::cos(th)), px))
            return -1.0;
        return norm(px - pp);
    }
    const double r = lens::DivisionLens::radiusOfAngle(th, a, b);
    return r < 0 ? -1.0 : scale * r;
}

double OmniCamera::maxTheta() const
{
    if (!isPaperModel(model)) {
        // The largest angle along +u the lens images (bisection on radiusOf).
        if (radiusOf(CV_PI) >= 0)
            return CV_PI;
        double lo = 0, hi = CV_PI;
        for (int it = 0; it < 60; ++it)
            (radiusOf(0.5 * (lo + hi)) >= 0 ? lo : hi) = 0.5 * (lo + hi);
        return lo;
    }
    if (b > 0)
        return std::min(CV_PI, a / (2.0 * std::sqrt(b)));
    return CV_PI;
}

double OmniCamera::maxRadius() const
{
    if (!isPaperModel(model))
        return radiusOf(maxTheta());
    // Where theta(r) peaks below pi (b > 0), the peak r = 1 / sqrt(b) is exact; radiusOf() there would take the
    // square root of a discriminant that is zero only up to rounding.
    if (b > 0 && a / (2.0 * std::sqrt(b)) <= CV_PI)
        return scale / std::sqrt(b);
    return radiusOf(CV_PI);
}

bool OmniCamera::pixelToRay(const Point2d& pixel, Vec3d& ray) const
{
    if (!isPaperModel(model)) {
        lens::ModelId id;
        return lens::modelIdOf(model, id) && modelPixelToRay(id, params.data(), frameOf(*this), pixel, ray);
    }
    const Point2d d = pixel - center;
    const double x = affine(0, 0) * d.x + affine(0, 1) * d.y;
    const double y = affine(1, 0) * d.x + affine(1, 1) * d.y;
    // The estimators' ray: polarOf, theta of lens::DivisionLens (the one definition of the lens), its sine and cosine.
    double r[3];
    if (!detail::rayOfPoint(detail::polarOf(x / scale, y / scale), a, b, r))
        return false;
    ray = Vec3d(r);
    return true;
}

bool OmniCamera::rayToPixel(const Vec3d& ray, Point2d& pixel) const
{
    lens::ModelId id = lens::ModelId::Division;
    if (!isPaperModel(model))
        return lens::modelIdOf(model, id) && modelRayToPixel(id, params.data(), frameOf(*this), ray, pixel);
    // The paper's lens is lens::DivisionLens with (a, b) (b = 0 for the equidistant one): its projection, the one
    // the bundle adjustments use.
    const double ab[2] = {a, b};
    return modelRayToPixel(id, ab, frameOf(*this), ray, pixel);
}

void OmniCamera::pixelsToRays(InputArray points, OutputArray rays, OutputArray mask) const
{
    validate();
    const Mat p = toPoints2d(points, "points");
    mapRows(p.rows, 3, rays, mask, [&](int i, Mat& R) {
        Vec3d ray(0, 0, 0);
        const bool ok = pixelToRay(Point2d(p.at<double>(i, 0), p.at<double>(i, 1)), ray);
        R.at<double>(i, 0) = ray[0];
        R.at<double>(i, 1) = ray[1];
        R.at<double>(i, 2) = ray[2];
        return ok;
    });
}

void OmniCamera::raysToPixels(InputArray rays, OutputArray points, OutputArray mask) const
{
    validate();
    const Mat r = toPoints3d(rays, "rays");
    mapRows(r.rows, 2, points, mask, [&](int i, Mat& P) {
        Point2d px(-1, -1);
        const bool ok = rayToPixel(Vec3d(r.at<double>(i, 0), r.at<double>(i, 1), r.at<double>(i, 2)), px);
        if (!ok)
            px = Point2d(-1, -1);
        P.at<double>(i, 0) = px.x;
        P.at<double>(i, 1) = px.y;
        return ok;
    });
}

} // namespace omni
} // namespace cv
