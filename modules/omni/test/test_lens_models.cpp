// The lens models (src/lens/*.hpp) through OmniCamera: one generic test over every model (round trips over the
// view field past 90 degrees, Jacobians against central differences, the projection against its formula written
// again here from the model's paper or file format), the validity rule, bad parameters, and convertCamera.
#include "opencv2/omni/camera.hpp"
#include "opencv2/omni/lens.hpp"

#include "lens/lens_models.hpp"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

namespace {

using cv::Point2d;
using cv::Vec3d;
using cv::omni::OmniCamera;

// Published or representative lenses of every model.
OmniCamera tumviDs() // Basalt's TUM-VI 512 ds calibration (its cx, cy are in Basalt's pixel convention: +0.5 here)
{
    return OmniCamera::fromModel("ds", {158.286, 158.274, 255.461, 257.389, -0.17213, 0.59312}, 512, 512, -1, 195);
}
OmniCamera woodscape() // WoodScape's front camera
{
    return OmniCamera::fromModel("radial_poly", {339.749, -31.988, 48.275, -7.201, 3.942, -3.093, 1.0}, 1280, 966, -1,
                                 190);
}
OmniCamera division183()
{
    return OmniCamera::fromFieldOfView(Point2d(512, 512), 490, 183, -0.24 / (0.49 * 0.49));
}

struct Case {
    const char* name;
    std::function<OmniCamera()> make;
    double minFovDeg; // the view field reaches past 90 degrees where the lens does
};

//! gtest prints a parameter by its name (its bytes otherwise).
void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

std::vector<Case> cases()
{
    return {
        {"division", division183, 183},
        {"equidistant", [] { return OmniCamera::fromModel("equidistant", {3.26}, 1024, 1024, 490); }, 180},
        {"kb", [] { return OmniCamera::fromModel("kb", {190.97, 191.2, 254.93, 256.9, 0.0034823, 0.000715,
                                                        -0.0020532, 0.00020293}, 512, 512, -1, 195); }, 180},
        {"ds", tumviDs, 180},
        {"eucm", [] { return OmniCamera::fromModel("eucm", {157.98, 157.97, 254.98, 256.89, 0.5973, 1.1206}, 512,
                                                   512); }, 180},
        {"mei", [] { return OmniCamera::fromModel("mei", {1.6, 690, 700, 0.5, 321, 242, -0.2, 0.05, 0.001, -0.0008},
                                                  640, 480); }, 90},
        {"ocam", [] { return OmniCamera::fromModel("ocam", {480.5, 640.2, 1.0003, 0.0004, -0.0002, 5, -260, 0, 1.4e-3,
                                                            -2e-7, 0, 460, 280, -9, 22, 5}, 1280, 960); }, 180},
        {"radial_poly", woodscape, 180},
    };
}

class LensModel : public ::testing::TestWithParam<Case> {};

// Pixels of the view field on a polar grid, the rim included.
std::vector<Point2d> grid(const OmniCamera& c, int spokes = 24, int radii = 12)
{
    std::vector<Point2d> px{c.center};
    const cv::Matx22d inv = c.affine.inv();
    for (int j = 1; j <= radii; ++j)
        for (int k = 0; k < spokes; ++k) {
            const double t = static_cast<double>(j) / radii, phi = 2 * CV_PI * k / spokes + 0.1 * j;
            const double x = c.radius * t * std::cos(phi), y = c.radius * t * std::sin(phi);
            px.push_back(c.center + Point2d(inv(0, 0) * x + inv(0, 1) * y, inv(1, 0) * x + inv(1, 1) * y));
        }
    return px;
}

TEST_P(LensModel, RoundTripsOverTheViewFieldPast90Degrees)
{
    const OmniCamera c = GetParam().make();
    EXPECT_EQ(c.model, GetParam().name);
    double widest = 0;
    for (const Point2d& px : grid(c)) {
        Vec3d ray;
        Point2d back;
        ASSERT_TRUE(c.pixelToRay(px, ray)) << px;
        EXPECT_NEAR(cv::norm(ray), 1.0, 1e-12);
        ASSERT_TRUE(c.rayToPixel(ray, back)) << px;
        EXPECT_LT(cv::norm(back - px), 1e-9) << px;
        widest = std::max(widest, std::atan2(std::hypot(ray[0], ray[1]), ray[2]) * 180 / CV_PI);
    }
    EXPECT_GT(2 * widest, GetParam().minFovDeg);
    EXPECT_GT(c.fov, 0);
    // The batch functions agree with the single ones.
    cv::Mat px(static_cast<int>(grid(c).size()), 2, CV_64F, const_cast<Point2d*>(grid(c).data())), rays, back, mask;
    const std::vector<Point2d> g = grid(c);
    px = cv::Mat(g).reshape(1).clone();
    c.pixelsToRays(px, rays, mask);
    EXPECT_EQ(cv::countNonZero(mask), px.rows);
    c.raysToPixels(rays, back);
    EXPECT_LT(cv::norm(back, px, cv::NORM_INF), 1e-9);
}

TEST_P(LensModel, ThetaAndRadiusOfAreInverses)
{
    const OmniCamera c = GetParam().make();
    for (double r : {0.1 * c.radius, 0.5 * c.radius, 0.9 * c.radius}) {
        const double th = c.theta(r);
        ASSERT_GT(th, 0);
        EXPECT_NEAR(c.radiusOf(th), r, 1e-6 * c.radius);
    }
    EXPECT_GT(c.maxTheta(), c.theta(0.5 * c.radius));
}

// Central differences of the projection (ray -> pixel) and of the unprojection against the automatic derivatives
// of the same templated code (ceres::Jet), in the ray and in every parameter.
TEST_P(LensModel, JacobiansMatchCentralDifferences)
{
    using cv::omni::lens::LensFrame;
    using cv::omni::lens::ModelId;
    using Jet = ceres::Jet<double, 24>;
    const OmniCamera c = GetParam().make();
    ModelId id;
    ASSERT_TRUE(cv::omni::lens::modelIdOf(c.model, id));
    const std::vector<double> p = c.lensParams();
    const int n = static_cast<int>(p.size());
    ASSERT_LE(n + 3, 24);
    LensFrame<double> fd;
    fd.cx = c.center.x, fd.cy = c.center.y, fd.affine = c.affine, fd.affineInv = c.affine.inv(), fd.scale = c.scale;
    fd.width = c.width, fd.height = c.height;
    LensFrame<Jet> fj;
    fj.cx = Jet(c.center.x), fj.cy = Jet(c.center.y), fj.affine = fd.affine, fj.affineInv = fd.affineInv;
    fj.scale = c.scale, fj.width = c.width, fj.height = c.height;
    int checked = 0;
    for (const Point2d& px : grid(c, 8, 4)) {
        Vec3d ray;
        ASSERT_TRUE(c.pixelToRay(px, ray));
        if (std::hypot(ray[0], ray[1]) < 1e-6)
            continue;
        // Projection: d(u, v) / d(ray, params).
        std::vector<Jet> pj(n);
        for (int k = 0; k < n; ++k)
            pj[k] = Jet(p[k], 3 + k);
        Jet rj[3] = {Jet(ray[0], 0), Jet(ray[1], 1), Jet(ray[2], 2)};
        Jet uj, vj;
        const bool ok = cv::omni::lens::visitModel(id, [&](auto m) {
            return decltype(m)::project(pj.data(), fj, rj, uj, vj);
        });
        ASSERT_TRUE(ok);
        auto projectD = [&](const std::vector<double>& q, const Vec3d& r, double& u, double& v) {
            const double rr[3] = {r[0], r[1], r[2]};
            return cv::omni::lens::visitModel(id, [&](auto m) { return decltype(m)::project(q.data(), fd, rr, u, v); });
        };
        for (int k = 0; k < 3 + n; ++k) {
            if (c.model == "ocam" && k == 3 + 5)
                continue; // N is a count
            std::vector<double> qp = p, qm = p;
            Vec3d rp = ray, rm = ray;
            // Relative steps in the parameters (ocam's high-order coefficients are tiny).
            const double h = k < 3 ? 1e-6 : 1e-4 / std::max(1e-12, std::abs(uj.v[k]) + std::abs(vj.v[k]));
            if (k < 3)
                rp[k] += h, rm[k] -= h;
            else
                qp[k - 3] += h, qm[k - 3] -= h;
            double up, vp, um, vm;
            ASSERT_TRUE(projectD(qp, rp, up, vp) && projectD(qm, rm, um, vm));
            const double du = (up - um) / (2 * h), dv = (vp - vm) / (2 * h);
            // Compared as the pixel change of the step: a step moves the image by about 1e-4 px.
            EXPECT_NEAR(uj.v[k] * h, du * h, 1e-8 + 1e-5 * std::abs(du * h)) << "d u / d " << k << " at " << px;
            EXPECT_NEAR(vj.v[k] * h, dv * h, 1e-8 + 1e-5 * std::abs(dv * h)) << "d v / d " << k << " at " << px;
        }
        // Unprojection: d ray / d (u, v).
        Jet r3[3];
        ASSERT_TRUE(cv::omni::lens::visitModel(id, [&](auto m) {
            return decltype(m)::unproject(pj.data(), fj, Jet(px.x, 0), Jet(px.y, 1), r3);
        }));
        for (int k = 0; k < 2; ++k) {
            const double h = 1e-5;
            Vec3d a, b;
            ASSERT_TRUE(c.pixelToRay(px + Point2d(k == 0 ? h : 0, k == 1 ? h : 0), a));
            ASSERT_TRUE(c.pixelToRay(px - Point2d(k == 0 ? h : 0, k == 1 ? h : 0), b));
            for (int j = 0; j < 3; ++j)
                EXPECT_NEAR(r3[j].v[k], (a[j] - b[j]) / (2 * h), 1e-6) << "d ray / d pixel at " << px;
        }
        ++checked;
    }
    EXPECT_GT(checked, 20);
}

// The projection written again from each model's paper or file format.
Point2d projectByFormula(const OmniCamera& c, const Vec3d& X)
{
    const std::vector<double> p = c.lensParams();
    const double x = X[0], y = X[1], z = X[2];
    const double th = std::atan2(std::hypot(x, y), z), phi = std::atan2(y, x);
    if (c.model == "division" || c.model == "equidistant") {
        const double a = p[0], b = c.model == "division" ? p[1] : 0.0;
        const double r = b == 0 ? th / a : (a - std::sqrt(a * a - 4 * b * th * th)) / (2 * b * th); // eq. 3 inverted
        const cv::Vec2d m = c.affine.inv() * cv::Vec2d(r * std::cos(phi), r * std::sin(phi)) * c.scale;
        return c.center + Point2d(m[0], m[1]);
    }
    if (c.model == "kb") { // OpenCV fisheye: theta_d = theta (1 + k1 theta^2 + ...), x' = theta_d / r a
        const double td = th * (1 + p[4] * th * th + p[5] * std::pow(th, 4) + p[6] * std::pow(th, 6) +
                                p[7] * std::pow(th, 8));
        return Point2d(p[0] * td * std::cos(phi) + p[2], p[1] * td * std::sin(phi) + p[3]);
    }
    if (c.model == "ds") { // Usenko et al. 2018, eq. 40-41
        const double xi = p[4], al = p[5], d1 = cv::norm(X), d2 = std::sqrt(x * x + y * y + std::pow(xi * d1 + z, 2));
        const double den = al * d2 + (1 - al) * (xi * d1 + z);
        return Point2d(p[0] * x / den + p[2], p[1] * y / den + p[3]);
    }
    if (c.model == "eucm") { // Khomenko et al. 2016
        const double al = p[4], be = p[5], d = std::sqrt(be * (x * x + y * y) + z * z);
        const double den = al * d + (1 - al) * z;
        return Point2d(p[0] * x / den + p[2], p[1] * y / den + p[3]);
    }
    if (c.model == "mei") { // OpenCV omnidir::projectPoints
        const Vec3d s = X / cv::norm(X);
        const double xu = s[0] / (s[2] + p[0]), yu = s[1] / (s[2] + p[0]), r2 = xu * xu + yu * yu;
        const double rad = 1 + p[6] * r2 + p[7] * r2 * r2;
        const double xd = xu * rad + 2 * p[8] * xu * yu + p[9] * (r2 + 2 * xu * xu);
        const double yd = yu * rad + p[8] * (r2 + 2 * yu * yu) + 2 * p[9] * xu * yu;
        return Point2d(p[1] * xd + p[3] * yd + p[4], p[2] * yd + p[5]);
    }
    if (c.model == "radial_poly") { // WoodScape: rho = k1 theta + ..., (cx, cy) = size / 2 + offset
        const double rho = p[0] * th + p[1] * th * th + p[2] * std::pow(th, 3) + p[3] * std::pow(th, 4);
        return Point2d(c.width / 2.0 + p[4] + rho * std::cos(phi), c.height / 2.0 + p[5] + p[6] * rho * std::sin(phi));
    }
    if (c.model == "ocam") { // OCamCalib's cam2world, inverted by bisection: the ray of (row, col) is (p, pol(|p|))
        const int N = static_cast<int>(p[5]);
        const double ox = y, oy = x; // OCamCalib's frame (its z = -z)
        double lo = 0, hi = 5000;
        auto angleAt = [&](double rho) {
            double zp = 0;
            for (int k = N - 1; k >= 0; --k)
                zp = zp * rho + p[6 + k];
            return std::atan2(rho, -zp);
        };
        for (int it = 0; it < 200; ++it)
            (angleAt(0.5 * (lo + hi)) < th ? lo : hi) = 0.5 * (lo + hi);
        const double rho = 0.5 * (lo + hi), n = std::hypot(ox, oy);
        const double xp = rho * ox / n, yp = rho * oy / n;
        return Point2d(xp * p[4] + yp + p[1], xp * p[2] + yp * p[3] + p[0]); // (col, row)
    }
    ADD_FAILURE() << "no formula for " << c.model;
    return Point2d();
}

TEST_P(LensModel, ProjectsAsItsPaperOrFileFormatSays)
{
    const OmniCamera c = GetParam().make();
    cv::RNG rng(7);
    int n = 0;
    for (const Point2d& px : grid(c, 12, 6)) {
        Vec3d ray;
        ASSERT_TRUE(c.pixelToRay(px, ray));
        if (std::hypot(ray[0], ray[1]) < 1e-9)
            continue;
        const Vec3d X = ray * rng.uniform(0.5, 20.0); // any point along the ray
        Point2d got;
        ASSERT_TRUE(c.rayToPixel(X, got));
        EXPECT_LT(cv::norm(got - projectByFormula(c, X)), 1e-6) << c.model << " at " << px;
        ++n;
    }
    EXPECT_GT(n, 50);
}

INSTANTIATE_TEST_SUITE_P(AllModels, LensModel, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<Case>& i) { return std::string(i.param.name); });

void expectError(const std::function<void()>& f, const std::string& text)
{
    try {
        f();
        ADD_FAILURE() << "expected an error containing '" << text << "'";
    } catch (const cv::Exception& e) {
        EXPECT_NE(e.err.find(text), std::string::npos) << e.err;
    }
}

TEST(LensModels, BadParametersGetClearErrors)
{
    expectError([] { OmniCamera::fromModel("fisheye62", {1, 2}, 100, 100); }, "unknown lens model 'fisheye62'");
    expectError([] { OmniCamera::fromModel("ds", {158, 158, 255, 257, -0.17}, 512, 512); },
                "ds lens takes 6 parameters (fx, fy, cx, cy, xi, alpha), got 5");
    expectError([] { OmniCamera::fromModel("ds", {158, 158, 255, 257, -0.17, NAN}, 512, 512); },
                "parameter alpha must be finite");
    expectError([] { OmniCamera::fromModel("kb", {-190, 190, 255, 257, 0, 0, 0, 0}, 512, 512); },
                "focal lengths fx, fy must be positive");
    expectError([] { OmniCamera::fromModel("eucm", {158, 158, 255, 257, 1.5, 1}, 512, 512); }, "alpha must lie in");
    expectError([] { OmniCamera::fromModel("ocam", {480, 640, 1, 0, 0, 9, -310, 0, 1e-3}, 1280, 960); },
                "N (the number of coefficients of pol)");
    expectError([] { OmniCamera::fromModel("ocam", {480, 640, 1, 0, 0, 2, 310, 0}, 1280, 960); }, "pol_0");
    expectError([] { OmniCamera::fromModel("kb", {190, 190, 255, 257, 0, 0, 0, 0}, 0, 512); }, "image size");
    // A view field beyond where the lens is valid: kb with k1 < 0 folds over at theta = sqrt(-1 / (3 k1)).
    expectError([] { OmniCamera::fromModel("kb", {190, 190, 256, 256, -0.2, 0, 0, 0}, 512, 512, 250); }, "kb lens");
    OmniCamera c = tumviDs();
    c.params[5] = 2.0;
    expectError([&] { c.validate(); }, "alpha must lie in [0, 1)");
}

TEST(LensModels, DefaultViewFieldStaysWhereTheLensIsValid)
{
    // kb with k1 < 0 folds over before the image border: fromModel's radius stops before the fold.
    const OmniCamera c = OmniCamera::fromModel("kb", {190, 190, 256, 256, -0.2, 0, 0, 0}, 512, 512);
    const double thetaFold = std::sqrt(1.0 / 0.6), rFold = 190 * thetaFold * (1 - 0.2 * thetaFold * thetaFold);
    EXPECT_LT(c.radius, rFold);
    EXPECT_GT(c.radius, 0.95 * rFold);
    EXPECT_NO_THROW(c.validate());
    // fov given: the radius is where the lens reaches fov / 2.
    const OmniCamera d = OmniCamera::fromModel("ds", {158.286, 158.274, 255.461, 257.389, -0.17213, 0.59312}, 512,
                                               512, -1, 190);
    EXPECT_NEAR(d.theta(d.radius), 95 * CV_PI / 180, 1e-9);
}

TEST(LensModels, NamesAndParameterNames)
{
    const std::vector<std::string> names = cv::omni::lensModelNames();
    EXPECT_EQ(names.size(), 8u);
    EXPECT_EQ(cv::omni::lensModelParamNames("eucm"),
              (std::vector<std::string>{"fx", "fy", "cx", "cy", "alpha", "beta"}));
    EXPECT_EQ(cv::omni::lensModelParamNames("division"), (std::vector<std::string>{"a", "b"}));
}

} // namespace

// The division lens's one definition (lens::DivisionLens), which the estimators' rays, the SIMD residuals, the
// refinement, the covariance and OmniCamera call: against eq. (3) written again here, its derivatives against central
// differences, its inverse, and its two validity rules.
TEST(DivisionLens, TheOneDefinitionIsEquationThreeWithItsDerivativesAndRules)
{
    using L = cv::omni::lens::DivisionLens;
    const double lenses[3][2] = {{2.8, -0.65}, {3.3, -0.08}, {2.4, 0.9}};
    for (const auto& ab : lenses) {
        const double a = ab[0], b = ab[1];
        for (double r = 0.05; r < 0.5; r += 0.07) {
            const double th = a * r / (1 + b * r * r), g = a * (1 - b * r * r) / ((1 + b * r * r) * (1 + b * r * r));
            double br2, t, dthdr;
            L::angleAndRate(r * r, r, a, b, br2, t, dthdr);
            EXPECT_NEAR(L::theta(r, a, b), th, 1e-15);
            EXPECT_NEAR(t, th, 1e-15);
            EXPECT_NEAR(dthdr, g, 1e-14);
            EXPECT_NEAR(br2, b * r * r, 1e-16);
            EXPECT_TRUE(L::inDomain(br2, t, dthdr));
            const double h = 1e-6;
            EXPECT_NEAR(dthdr, (L::theta(r + h, a, b) - L::theta(r - h, a, b)) / (2 * h), 1e-8);
            double dth[2], dg[2];
            L::paramRates(r * r, r, a, b, dth, dg);
            auto rate = [&](double aa, double bb) { return aa * (1 - bb * r * r) / ((1 + bb * r * r) * (1 + bb * r * r)); };
            EXPECT_NEAR(dth[0], (L::theta(r, a + h, b) - L::theta(r, a - h, b)) / (2 * h), 1e-8);
            EXPECT_NEAR(dth[1], (L::theta(r, a, b + h) - L::theta(r, a, b - h)) / (2 * h), 1e-8);
            EXPECT_NEAR(dg[0], (rate(a + h, b) - rate(a - h, b)) / (2 * h), 1e-8);
            EXPECT_NEAR(dg[1], (rate(a, b + h) - rate(a, b - h)) / (2 * h), 1e-8);
            EXPECT_NEAR(L::radiusOfAngle(th, a, b), r, 1e-14);
        }
        // The one-parameter lens of a view angle reaches it at the radius.
        EXPECT_NEAR(L::theta(0.48, L::aOfViewAngle(b, 0.48, 1.6), b), 1.6, 1e-15);
    }
    // The point's rule: |b r^2| < 1, dtheta/dr > 0 and theta in [0, pi].
    double br2, t, g;
    L::angleAndRate(1.0, 1.0, 2.0, 1.0, br2, t, g); // b r^2 = 1: theta stops increasing
    EXPECT_FALSE(L::inDomain(br2, t, g));
    L::angleAndRate(1.0, 1.0, 4.0, 0.2, br2, t, g); // theta = 3.33 > pi
    EXPECT_FALSE(L::inDomain(br2, t, g));
    L::angleAndRate(0.04, 0.2, -1.0, 0.0, br2, t, g); // a < 0
    EXPECT_FALSE(L::inDomain(br2, t, g));
    EXPECT_LT(L::radiusOfAngle(2.0, 2.0, 1.0), 0); // past the peak a / (2 sqrt b) = 1
    // The lens's rule over the view field, with its reasons.
    using P = L::FieldProblem;
    EXPECT_EQ(L::fieldProblem(2.8, -0.65, 0.48), P::Ok);
    EXPECT_EQ(L::fieldProblem(0.0, 0.0, 0.48), P::BadA);
    EXPECT_EQ(L::fieldProblem(2.8, NAN, 0.48), P::BadB);
    EXPECT_EQ(L::fieldProblem(2.8, 1.01 / (0.48 * 0.48), 0.48), P::NotMonotonic);
    EXPECT_EQ(L::fieldProblem(1e-9, 0.0, 0.48), P::TooNarrow);
    EXPECT_EQ(L::fieldProblem(7.0, 0.0, 0.48), P::PastPi);
    EXPECT_EQ(L::fieldProblem(CV_PI / 0.48, 0.0, 0.48), P::Ok); // theta = pi at the rim is a lens
}

// The division lens's projection for the bundle adjustments' automatic derivatives (lens::DivisionLens::project with
// ceres::Jet): the image of eq. (3) inverted, written again here, on both hemispheres; the derivatives in a and b
// against central differences, at b = 0 too (the sequence adjustment's equidistant start); and OmniCamera's rule:
// no image of an angle past the peak a / (2 sqrt b), nor of the backward axis.
TEST(DivisionLens, JetProjectionIsTheCameraOneWithDerivativesAtBZero)
{
    using L = cv::omni::lens::DivisionLens;
    using Jet = ceres::Jet<double, 2>;
    const double scale = 1000.0;
    const Point2d centre(401.5, 398.0);
    const cv::Matx22d affine(1.02, 0.01, 0.0, 0.98);
    cv::omni::lens::LensFrame<Jet> fj;
    fj.cx = Jet(centre.x), fj.cy = Jet(centre.y), fj.affine = affine, fj.affineInv = affine.inv(), fj.scale = scale;
    const double lenses[3][2] = {{3.1, -1.2}, {3.3, 0.0}, {2.9, 0.8}};
    auto imageOf = [&](double a, double b, const Vec3d& X) { // eq. (3) inverted, then the view field's frame
        const double th = std::atan2(std::hypot(X[0], X[1]), X[2]), phi = std::atan2(X[1], X[0]);
        const double r = 2 * th / (a + std::sqrt(a * a - 4 * b * th * th)); // (a - sqrt(.)) / (2 b theta), no cancellation
        const cv::Vec2d m = affine.inv() * cv::Vec2d(r * std::cos(phi), r * std::sin(phi)) * scale;
        return centre + Point2d(m[0], m[1]);
    };
    for (const auto& ab : lenses) {
        const double a = ab[0], b = ab[1];
        OmniCamera cam(a, b, centre, 400.0, 190.0);
        cam.affine = affine;
        for (double th : {0.3, 1.2, 1.6, 1.9}) { // beyond 90 degrees too, below the peak a / (2 sqrt b)
            if (b > 0 && th >= a / (2 * std::sqrt(b)))
                continue;
            const Vec3d X(std::sin(th) * std::cos(0.7), std::sin(th) * std::sin(0.7), std::cos(th));
            const Jet p[2] = {Jet(a, 0), Jet(b, 1)}, q[3] = {Jet(X[0]), Jet(X[1]), Jet(X[2])};
            Jet u, v;
            ASSERT_TRUE(L::project(p, fj, q, u, v)) << a << " " << b << " " << th;
            const Point2d want = imageOf(a, b, X);
            EXPECT_NEAR(u.a, want.x, 1e-9);
            EXPECT_NEAR(v.a, want.y, 1e-9);
            Point2d px;
            ASSERT_TRUE(cam.rayToPixel(X, px));
            EXPECT_NEAR(u.a, px.x, 1e-9);
            EXPECT_NEAR(v.a, px.y, 1e-9);
            const double h = 1e-7;
            const Point2d da = (imageOf(a + h, b, X) - imageOf(a - h, b, X)) / (2 * h);
            const Point2d db = (imageOf(a, b + h, X) - imageOf(a, b - h, X)) / (2 * h);
            ASSERT_TRUE(std::isfinite(u.v[1]) && std::isfinite(v.v[1]));
            EXPECT_NEAR(u.v[0], da.x, 1e-5 * (1 + std::abs(da.x)));
            EXPECT_NEAR(v.v[0], da.y, 1e-5 * (1 + std::abs(da.y)));
            EXPECT_NEAR(u.v[1], db.x, 1e-5 * (1 + std::abs(db.x)));
            EXPECT_NEAR(v.v[1], db.y, 1e-5 * (1 + std::abs(db.y)));
        }
    }
    // Past the peak of theta(r) (b = 0.8, a = 2.9: a / (2 sqrt b) = 1.62 rad) neither has an image.
    const Jet p[2] = {Jet(2.9, 0), Jet(0.8, 1)};
    const Vec3d far(std::sin(1.7), 0.0, std::cos(1.7));
    const Jet q[3] = {Jet(far[0]), Jet(far[1]), Jet(far[2])}, back[3] = {Jet(0), Jet(0), Jet(-1)};
    Jet u, v;
    EXPECT_FALSE(L::project(p, fj, q, u, v));
    Point2d px;
    EXPECT_FALSE(OmniCamera(2.9, 0.8, centre, 400.0, 150.0).rayToPixel(far, px));
    EXPECT_FALSE(L::project(p, fj, back, u, v));
}
