// convertCamera: one lens model in another, by a least-squares fit of the rays over the view field.
#include "opencv2/omni/lens.hpp"

#include "ceres_logging.hpp"
#include "lens/camera_frame.hpp"
#include "lens/lens_models.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cv {
namespace omni {

namespace {

// Pixels of the view field: a polar grid (spokes x radii, the centre and the rim included).
std::vector<Point2d> viewFieldGrid(const OmniCamera& c, int spokes, int radii)
{
    const Matx22d inv = c.affine.inv();
    std::vector<Point2d> px{c.center};
    for (int j = 1; j <= radii; ++j)
        for (int k = 0; k < spokes; ++k) {
            const double t = static_cast<double>(j) / radii, phi = 2 * CV_PI * (k + 0.5 * (j % 2)) / spokes;
            const double x = c.radius * t * std::cos(phi), y = c.radius * t * std::sin(phi);
            px.push_back(c.center + Point2d(inv(0, 0) * x + inv(0, 1) * y, inv(1, 0) * x + inv(1, 1) * y));
        }
    return px;
}

double angleBetween(const Vec3d& a, const Vec3d& b) { return std::atan2(norm(a.cross(b)), a.dot(b)); }

// The ray of a pixel through a model with parameters p (T: double or ceres::Jet) in the frame of camera c.
template <class M>
struct RayResidual {
    RayResidual(const Point2d& px, const Vec3d& ray, const OmniCamera& c, int n) : px_(px), ray_(ray), c_(c), n_(n) {}

    template <class T>
    bool operator()(T const* const* blocks, T* res) const
    {
        const T* p = blocks[0];
        lens::LensFrame<T> f = lens::frameOfCamera<T>(c_);
        if (M::kName == std::string("division") || M::kName == std::string("equidistant")) {
            f.cx = blocks[1][0];
            f.cy = blocks[1][1];
        }
        T r[3];
        if (!M::unproject(p, f, T(px_.x), T(px_.y), r))
            return false;
        for (int k = 0; k < 3; ++k)
            res[k] = r[k] - T(ray_[k]);
        return true;
    }

    Point2d px_;
    Vec3d ray_;
    const OmniCamera& c_;
    int n_;
};

// The local focal lengths (pixels per radian along u and v) of a camera at its principal point.
void localFocal(const OmniCamera& c, const Point2d& pp, double& fu, double& fv)
{
    Vec3d r0, ru, rv;
    const double h = std::max(1e-3, 1e-3 * c.radius);
    if (!c.pixelToRay(pp, r0) || !c.pixelToRay(pp + Point2d(h, 0), ru) || !c.pixelToRay(pp + Point2d(0, h), rv))
        CV_Error(Error::StsBadArg, "convertCamera: the source lens has no rays at its principal point");
    fu = h / angleBetween(r0, ru);
    fv = h / angleBetween(r0, rv);
}

// Linear least squares A x = y, A: rows x cols.
std::vector<double> leastSquares(const std::vector<std::vector<double>>& A, const std::vector<double>& y)
{
    const int m = static_cast<int>(A.size()), n = static_cast<int>(A[0].size());
    Mat Am(m, n, CV_64F), ym(m, 1, CV_64F), x;
    for (int i = 0; i < m; ++i) {
        for (int j = 0; j < n; ++j)
            Am.at<double>(i, j) = A[i][j];
        ym.at<double>(i) = y[i];
    }
    solve(Am, ym, x, DECOMP_SVD);
    return std::vector<double>(x.begin<double>(), x.end<double>());
}

struct Samples {
    std::vector<Point2d> px;
    std::vector<Vec3d> ray;
    std::vector<double> theta; //!< angle to the axis
};

/** What the starting points of the fit are drawn from: the source camera, its samples, its principal point and
its local focal lengths there. */
struct StartBasis {
    const OmniCamera& src;
    const Samples& s;
    const Point2d& pp;
    double fu, fv;
};

/** The lenses through the widest sample's angle at its radius (the paper's one-parameter lens), of b R^2 in a few
values, in the model units of the fit's frame (src.scale). */
std::vector<std::vector<double>> divisionStarts(lens::ModelId id, const StartBasis& q)
{
    std::vector<std::vector<double>> out;
    double thetaMax = 0, rMax = 0;
    for (size_t i = 0; i < q.s.px.size(); ++i)
        if (q.s.theta[i] > thetaMax)
            thetaMax = q.s.theta[i], rMax = norm(q.src.affine * (q.s.px[i] - q.pp));
    const double R = rMax / q.src.scale;
    if (id == lens::ModelId::Equidistant)
        return {{lens::DivisionLens::aOfViewAngle(0.0, R, thetaMax)}};
    for (double bR2 : {0.0, -0.2, 0.2, -0.5}) {
        const double b = bR2 / (R * R);
        out.push_back({lens::DivisionLens::aOfViewAngle(b, R, thetaMax), b});
    }
    return out;
}

/** Kannala-Brandt: the polynomial's coefficients by least squares, and the equidistant lens. */
std::vector<std::vector<double>> kannalaBrandtStarts(const StartBasis& q)
{
    const Samples& s = q.s;
    std::vector<std::vector<double>> A;
    std::vector<double> y;
    for (size_t i = 0; i < s.px.size(); ++i) {
        const double mx = (s.px[i].x - q.pp.x) / q.fu, my = (s.px[i].y - q.pp.y) / q.fv, t = s.theta[i];
        const double t2 = t * t;
        A.push_back({t * t2, t * t2 * t2, t * t2 * t2 * t2, t * t2 * t2 * t2 * t2});
        y.push_back(std::hypot(mx, my) - t);
    }
    const std::vector<double> k = leastSquares(A, y);
    return {{q.fu, q.fv, q.pp.x, q.pp.y, k[0], k[1], k[2], k[3]}, {q.fu, q.fv, q.pp.x, q.pp.y, 0, 0, 0, 0}};
}

/** radial_poly: the radius as a polynomial of the angle, by least squares. */
std::vector<std::vector<double>> radialPolyStarts(const StartBasis& q)
{
    const Samples& s = q.s;
    const double aspect = q.fv / q.fu;
    std::vector<std::vector<double>> A;
    std::vector<double> y;
    for (size_t i = 0; i < s.px.size(); ++i) {
        const double t = s.theta[i];
        A.push_back({t, t * t, t * t * t, t * t * t * t});
        y.push_back(std::hypot(s.px[i].x - q.pp.x, (s.px[i].y - q.pp.y) / aspect));
    }
    const std::vector<double> k = leastSquares(A, y);
    return {{k[0], k[1], k[2], k[3], q.pp.x - 0.5 * q.src.width, q.pp.y - 0.5 * q.src.height, aspect}};
}

/** rho cos(theta) + pol(rho) sin(theta) = 0 is linear in pol's coefficients (OCamCalib's pixels: the affine
[c d; e 1] with c = the aspect, d = e = 0); one start per degree N of 5..8. */
std::vector<std::vector<double>> ocamStarts(const StartBasis& q)
{
    const Samples& s = q.s;
    std::vector<std::vector<double>> out;
    const double c = q.fv / q.fu;
    for (int N = 5; N <= 8; ++N) {
        std::vector<std::vector<double>> A;
        std::vector<double> y;
        for (size_t i = 0; i < s.px.size(); ++i) {
            const double xp = (s.px[i].y - q.pp.y) / c, yp = s.px[i].x - q.pp.x, rho = std::hypot(xp, yp);
            std::vector<double> row(N);
            for (int k = 0; k < N; ++k)
                row[k] = std::pow(rho, k) * std::sin(s.theta[i]);
            A.push_back(row);
            y.push_back(-rho * std::cos(s.theta[i]));
        }
        const std::vector<double> pol = leastSquares(A, y);
        std::vector<double> p = {q.pp.y, q.pp.x, c, 0, 0, static_cast<double>(N)};
        p.insert(p.end(), pol.begin(), pol.end());
        out.push_back(p);
    }
    return out;
}

// Starting points of the fit in the model id.
std::vector<std::vector<double>> startsFor(lens::ModelId id, const OmniCamera& src, const Samples& s,
                                           const Point2d& pp, double fu, double fv)
{
    const StartBasis q{src, s, pp, fu, fv};
    std::vector<std::vector<double>> out;
    switch (id) {
    case lens::ModelId::Division:
    case lens::ModelId::Equidistant:
        return divisionStarts(id, q);
    case lens::ModelId::KannalaBrandt:
        return kannalaBrandtStarts(q);
    case lens::ModelId::DoubleSphere:
        for (double xi : {-0.3, -0.1, 0.0, 0.2, 0.5})
            for (double alpha : {0.45, 0.55, 0.6, 0.65, 0.75})
                out.push_back({fu * (1 + xi), fv * (1 + xi), pp.x, pp.y, xi, alpha});
        return out;
    case lens::ModelId::Eucm:
        for (double alpha : {0.45, 0.55, 0.65, 0.75})
            for (double beta : {0.6, 1.0, 1.5})
                out.push_back({fu, fv, pp.x, pp.y, alpha, beta});
        return out;
    case lens::ModelId::Mei:
        for (double xi : {0.5, 1.0, 1.5, 2.0, 3.0})
            out.push_back({xi, fu * (1 + xi), fv * (1 + xi), 0, pp.x, pp.y, 0, 0, 0, 0});
        return out;
    case lens::ModelId::RadialPoly:
        return radialPolyStarts(q);
    case lens::ModelId::Ocam:
        return ocamStarts(q);
    }
    return out;
}

// OCamCalib's world2cam polynomial of an ocam lens: rho as a polynomial of the elevation atan(z / |(x, y)|) (its
// own frame, theta - pi/2 in cvomni's), fitted over the view field's angles, of the degree that holds it to 0.01 px
// (at most 20; the most accurate degree otherwise).
std::vector<double> fitInversePolynomial(const std::vector<double>& p, double thetaMax)
{
    const int n = static_cast<int>(p[5]);
    std::vector<double> el, rho;
    for (int i = 0; i <= 400; ++i) {
        const double th = thetaMax * i / 400.0;
        // rho of theta: solve rho cos(th) + pol(rho) sin(th) = 0 by bisection on [0, rhoMax].
        double lo = 0, hi = 1;
        auto g = [&](double r) {
            double z = 0;
            for (int k = n - 1; k >= 0; --k)
                z = z * r + p[6 + k];
            return r * std::cos(th) + z * std::sin(th);
        };
        while (g(hi) < 0 && hi < 1e7)
            hi *= 2;
        for (int it = 0; it < 100; ++it)
            (g(0.5 * (lo + hi)) < 0 ? lo : hi) = 0.5 * (lo + hi);
        el.push_back(th - CV_PI / 2);
        rho.push_back(0.5 * (lo + hi));
    }
    std::vector<double> best;
    double bestWorst = std::numeric_limits<double>::infinity();
    for (int deg = 4; deg <= 20; ++deg) {
        std::vector<std::vector<double>> A;
        for (double e : el) {
            std::vector<double> row(deg + 1);
            for (int k = 0; k <= deg; ++k)
                row[k] = std::pow(e, k);
            A.push_back(row);
        }
        const std::vector<double> c = leastSquares(A, rho);
        double worst = 0;
        for (size_t i = 0; i < el.size(); ++i) {
            double r = 0;
            for (int k = deg; k >= 0; --k)
                r = r * el[i] + c[k];
            worst = std::max(worst, std::abs(r - rho[i]));
        }
        if (worst < bestWorst) {
            best = c;
            bestWorst = worst;
        }
        if (worst < 0.01)
            break;
    }
    return best;
}

template <class M>
bool fitFrom(const OmniCamera& src, const Samples& s, std::vector<double>& p, Point2d& centre)
{
    const int n = static_cast<int>(p.size());
    ceres::Problem problem;
    const bool paper = M::kName == std::string("division") || M::kName == std::string("equidistant");
    double c[2] = {centre.x, centre.y};
    for (size_t i = 0; i < s.px.size(); ++i) {
        auto* cost = new ceres::DynamicAutoDiffCostFunction<RayResidual<M>, 4>(
            new RayResidual<M>(s.px[i], s.ray[i], src, n));
        cost->AddParameterBlock(n);
        if (paper)
            cost->AddParameterBlock(2);
        cost->SetNumResiduals(3);
        if (paper)
            problem.AddResidualBlock(cost, nullptr, p.data(), c);
        else
            problem.AddResidualBlock(cost, nullptr, p.data());
    }
    if (M::kName == std::string("ocam")) // N is a count, not a parameter
        problem.SetManifold(p.data(), new ceres::SubsetManifold(n, {5}));
    ceres::Solver::Options o;
    o.max_num_iterations = 200;
    o.function_tolerance = 1e-14;
    o.gradient_tolerance = 1e-16;
    o.parameter_tolerance = 1e-14;
    o.linear_solver_type = ceres::DENSE_QR;
    o.logging_type = ceres::SILENT;
    ceres::Solver::Summary sum;
    detail::quietUninitialisedGlog();
    // Every residual must be evaluable at the start.
    double cost0 = 0;
    if (!problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost0, nullptr, nullptr, nullptr) ||
        !std::isfinite(cost0))
        return false;
    ceres::Solve(o, &problem, &sum);
    centre = Point2d(c[0], c[1]);
    return sum.IsSolutionUsable();
}

/** The view field's grid pixels that have rays, with their rays and angles to the axis. */
Samples viewFieldSamples(const OmniCamera& camera)
{
    Samples s;
    for (const Point2d& px : viewFieldGrid(camera, 36, 20)) {
        Vec3d r;
        if (!camera.pixelToRay(px, r))
            continue;
        s.px.push_back(px);
        s.ray.push_back(r);
        s.theta.push_back(std::atan2(std::hypot(r[0], r[1]), r[2]));
    }
    return s;
}

/** The camera of a fit: the source with the model's parameters p (and, for the paper's models, the fitted centre
and a view field covering the source's). */
OmniCamera cameraOfFit(const OmniCamera& camera, const std::string& model, lens::ModelId id, bool paper,
                       const std::vector<double>& p, const Point2d& centre, const Samples& s)
{
    OmniCamera c = camera;
    c.model = model;
    if (paper) {
        c.a = p[0];
        c.b = id == lens::ModelId::Division ? p[1] : 0.0;
        c.params.clear();
        // The view field of the paper's models is centred on the principal point: cover the source's field.
        double R = 0;
        for (const Point2d& px : viewFieldGrid(camera, 128, 1))
            R = std::max(R, norm(camera.affine * (px - centre)));
        c.center = centre;
        c.radius = R;
    } else {
        c.params = p;
        if (id == lens::ModelId::Ocam) {
            const std::vector<double> inv = fitInversePolynomial(
                p, std::min(CV_PI, 1.02 * *std::max_element(s.theta.begin(), s.theta.end())));
            c.params.resize(6 + static_cast<size_t>(p[5]));
            c.params.insert(c.params.end(), inv.begin(), inv.end());
        }
    }
    return c;
}

/** Sets the fitted camera's fov and validates it (throws when the fit is not a valid camera). */
void setFittedFov(OmniCamera& c, bool paper)
{
    c.fov = 180.0;
    c.validate();
    // fov: as the source's definition, twice the mean angle over the rim
    double sum = 0;
    const std::vector<Point2d> rim = viewFieldGrid(c, 64, 1);
    for (size_t i = 1; i < rim.size(); ++i) {
        Vec3d r;
        CV_Assert(c.pixelToRay(rim[i], r));
        sum += std::atan2(std::hypot(r[0], r[1]), r[2]);
    }
    c.fov = paper ? std::min(359.999, 2.0 * c.theta(c.radius) * 180.0 / CV_PI)
                  : std::min(359.999, 2.0 * sum / (rim.size() - 1) * 180.0 / CV_PI);
    c.validate();
}

} // namespace

double maxRayAngleBetween(const OmniCamera& reference, const OmniCamera& other)
{
    double worst = 0;
    for (const Point2d& px : viewFieldGrid(reference, 128, 64)) {
        Vec3d a, b;
        if (!reference.pixelToRay(px, a) || !other.pixelToRay(px, b))
            return 180.0;
        worst = std::max(worst, angleBetween(a, b));
    }
    return worst * 180.0 / CV_PI;
}

double convertCamera(const OmniCamera& camera, const std::string& model, OmniCamera& converted)
{
    camera.validate();
    lens::ModelId id;
    if (!lens::modelIdOf(model, id))
        CV_Error(Error::StsBadArg, format("convertCamera: unknown lens model '%s'", model.c_str()));
    if (model == camera.model) {
        converted = camera;
        return 0.0;
    }
    const Samples s = viewFieldSamples(camera);
    const Point2d pp = camera.principalPoint();
    double fu, fv;
    localFocal(camera, pp, fu, fv);
    if (id == lens::ModelId::RadialPoly && !(camera.width > 0 && camera.height > 0))
        CV_Error(Error::StsBadArg, "convertCamera: radial_poly needs the image size (camera.width, camera.height)");
    const bool paper = id == lens::ModelId::Division || id == lens::ModelId::Equidistant;
    double bestErr = std::numeric_limits<double>::infinity();
    std::string lastError = "no start converged";
    for (std::vector<double> p : startsFor(id, camera, s, pp, fu, fv)) {
        Point2d centre = pp;
        const bool ok = lens::visitModel(id, [&](auto m) { return fitFrom<decltype(m)>(camera, s, p, centre); });
        if (!ok)
            continue;
        OmniCamera c = cameraOfFit(camera, model, id, paper, p, centre, s);
        try {
            setFittedFov(c, paper);
        } catch (const cv::Exception& e) {
            lastError = e.err;
            continue;
        }
        const double err = maxRayAngleBetween(camera, c);
        if (err < bestErr) {
            bestErr = err;
            converted = c;
        }
    }
    if (!std::isfinite(bestErr))
        CV_Error(Error::StsError, format("convertCamera: no fit of the %s lens is valid over the view field (%s)",
                                         model.c_str(), lastError.c_str()));
    return bestErr;
}

} // namespace omni
} // namespace cv
