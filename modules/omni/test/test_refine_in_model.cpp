// findOmniEssential in a lens model beside the paper's (RefineOptions::lensModel): on correspondences through real
// lens curves the division model cannot hold (TUM-VI's double sphere, a Kannala-Brandt lens), the refinement in a richer
// model recovers the lens well below the division estimate's error; "auto" keeps the division estimate on a division
// lens and leaves it on the others; the residual is the Sampson distance in pixels (written again here with the rays'
// derivatives by central differences); bad options are named.
#include "expect_error.hpp"
#include "omni_synthetic.hpp"
#include "opencv2/omni/essential.hpp"
#include "opencv2/omni/lens.hpp"
#include "refine_in_model.hpp"

#include <gtest/gtest.h>

using namespace cv;
using namespace cv::omni;
using namespace omni_test;

namespace {

// TUM-VI's 195-degree lens (Basalt's double-sphere calibration), its view field out to 195 degrees.
OmniCamera tumviLens()
{
    return OmniCamera::fromModel("ds", {158.286, 158.274, 254.961, 256.889, -0.17213, 0.59312}, 512, 512, -1, 195);
}

OmniCamera priorOf(const OmniCamera& c)
{
    OmniCamera p = OmniCamera::fromViewField(c.principalPoint(), c.radius, c.fov);
    p.width = c.width;
    p.height = c.height;
    return p;
}

struct Estimate {
    OmniCamera camera;
    Mat E, mask;
    OmniEssentialInfo info;
};

Estimate estimate(const TwoViews& d, const std::string& model, double fovPriorSigma = 0)
{
    Estimate e;
    RobustOptions robust;
    robust.seed = 3;
    OmniEssentialParams params;
    params.lensModel = model;
    params.fovPriorSigma = fovPriorSigma;
    e.E = findOmniEssential(d.x1, d.x2, priorOf(d.camera), e.camera, robust, params, e.mask, &e.info);
    return e;
}

// Recall and precision of a mask against the true inliers.
void recallPrecision(const Mat& mask, const std::vector<uchar>& truth, double& recall, double& precision)
{
    int tp = 0, pos = 0, sel = 0;
    for (size_t i = 0; i < truth.size(); ++i) {
        const bool m = mask.at<uchar>(static_cast<int>(i)) != 0;
        tp += m && truth[i];
        pos += truth[i];
        sel += m;
    }
    recall = double(tp) / std::max(pos, 1);
    precision = double(tp) / std::max(sel, 1);
}

Mat pixels(const std::vector<Point2d>& x) { return Mat(x, true).reshape(1); }

} // namespace

TEST(RefineInModel, ARealLensCurveIsRecoveredWhereTheDivisionModelMissesIt)
{
    const OmniCamera truth = tumviLens();
    const TwoViews d = makeTwoViews(truth, 600, 0.2, 0.3, 11, 25.0);
    const Estimate division = estimate(d, "division");
    ASSERT_FALSE(division.E.empty());
    const double divisionError = maxRayAngleBetween(truth, division.camera);
    EXPECT_GT(divisionError, 0.5); // the best division curve misses this lens by 0.6 degrees
    for (const std::string model : {"ds", "kb", "eucm"}) {
        SCOPED_TRACE(model);
        const Estimate e = estimate(d, model);
        ASSERT_FALSE(e.E.empty());
        EXPECT_EQ(e.camera.model, model);
        EXPECT_EQ(e.camera.width, truth.width);
        const double err = maxRayAngleBetween(truth, e.camera);
        EXPECT_LT(err, 0.2);
        EXPECT_LT(err, 0.25 * divisionError);
        // The motion: E = [t]x R with the true (R, t) up to sign.
        Matx33d Et = Matx33d(0, -d.t[2], d.t[1], d.t[2], 0, -d.t[0], -d.t[1], d.t[0], 0) * d.R;
        Matx33d Ee(e.E);
        const double s = Ee.dot(Et) >= 0 ? 1 : -1;
        EXPECT_LT(norm(Ee * (1.0 / norm(Ee)) - Et * (s / norm(Et))), 0.05);
        double recall, precision;
        recallPrecision(e.mask, d.inlier, recall, precision);
        EXPECT_GT(recall, 0.97);
        EXPECT_GT(precision, 0.99);
        EXPECT_EQ(e.info.numInliers, countNonZero(e.mask));
        // The noise scale of the richer model's residuals: the 0.3 px drawn, within the estimate's spread.
        EXPECT_NEAR(e.info.noiseSigma, 0.3, 0.06);
    }
}

TEST(RefineInModel, AutoKeepsTheDivisionEstimateOnADivisionLensAndLeavesItOnARealOne)
{
    const OmniCamera divisionLens = OmniCamera::fromFieldOfView(Point2d(512, 512), 480, 190, -0.15 / (0.48 * 0.48));
    const TwoViews dd = makeTwoViews(divisionLens, 500, 0.2, 0.5, 5, 25.0);
    const Estimate plain = estimate(dd, "division"), autoDivision = estimate(dd, "auto");
    EXPECT_EQ(autoDivision.camera.model, "division");
    EXPECT_EQ(autoDivision.camera.a, plain.camera.a);
    EXPECT_EQ(autoDivision.camera.b, plain.camera.b);
    EXPECT_EQ(norm(autoDivision.E, plain.E, NORM_INF), 0.0);
    EXPECT_EQ(norm(autoDivision.mask, plain.mask, NORM_INF), 0.0);

    const OmniCamera truth = tumviLens();
    const TwoViews d = makeTwoViews(truth, 600, 0.2, 0.3, 11, 25.0);
    const Estimate division = estimate(d, "division"), chosen = estimate(d, "auto");
    EXPECT_NE(chosen.camera.model, "division");
    EXPECT_LT(maxRayAngleBetween(truth, chosen.camera), 0.25 * maxRayAngleBetween(truth, division.camera));
}

TEST(RefineInModel, TheSoftPriorPinsTheViewAngleOfARicherModel)
{
    const OmniCamera truth = OmniCamera::fromModel("kb", {250.0, 250.0, 400.5, 399.5, -0.05, 0.01, 0.0, 0.0}, 800,
                                                   800, 380, -1);
    const TwoViews d = makeTwoViews(truth, 400, 0.1, 0.5, 23, 20.0);
    const Estimate free = estimate(d, "kb");
    EXPECT_LT(std::abs(free.camera.fov - truth.fov), 0.3);
    // A prior one degree off and held to 0.01 degrees: the view angle (twice the mean ray angle over the rim) follows
    // it, as far as the correspondences' pull allows against such a weight.
    TwoViews shifted = d;
    shifted.camera.fov = truth.fov + 1.0;
    const Estimate pinned = estimate(shifted, "kb", 0.01);
    ASSERT_FALSE(pinned.E.empty());
    EXPECT_EQ(pinned.camera.model, "kb");
    EXPECT_NEAR(pinned.camera.fov, truth.fov + 1.0, 0.05);
}

TEST(RefineInModel, TheResidualIsTheSampsonDistanceOfThePixelPair)
{
    // The formula written again: q' E p / sqrt(|J1' E' q|^2 + |J2' E p|^2), J the rays' derivatives in the pixels by
    // central differences of the camera's pixelToRay.
    const OmniCamera cam = OmniCamera::fromModel("kb", {250.0, 251.0, 400.5, 399.5, -0.05, 0.01, 0.001, 0.0}, 800, 800,
                                                 380, -1);
    const TwoViews d = makeTwoViews(cam, 50, 0.2, 1.0, 31, 30.0);
    const std::vector<double> r = cv::omni::detail::epipolarResidualsInModel(pixels(d.x1), pixels(d.x2), cam, d.R, d.t);
    const Matx33d E = Matx33d(0, -d.t[2], d.t[1], d.t[2], 0, -d.t[0], -d.t[1], d.t[0], 0) * d.R;
    auto rayRate = [&](const Point2d& u, Vec3d& ray, Matx32d& J) {
        ASSERT_TRUE(cam.pixelToRay(u, ray));
        const double h = 1e-4;
        for (int k = 0; k < 2; ++k) {
            const Point2d du(k == 0 ? h : 0, k == 1 ? h : 0);
            Vec3d a, b;
            ASSERT_TRUE(cam.pixelToRay(u + du, a));
            ASSERT_TRUE(cam.pixelToRay(u - du, b));
            for (int i = 0; i < 3; ++i)
                J(i, k) = (a[i] - b[i]) / (2 * h);
        }
    };
    for (size_t i = 0; i < d.x1.size(); ++i) {
        Vec3d p, q;
        Matx32d J1, J2;
        rayRate(d.x1[i], p, J1);
        rayRate(d.x2[i], q, J2);
        const Vec2d g = J1.t() * (E.t() * q), h = J2.t() * (E * p);
        const double expected = std::abs(q.dot(E * p)) / std::sqrt(g.dot(g) + h.dot(h));
        EXPECT_NEAR(r[i], expected, 1e-6 * (1 + expected)) << i;
    }
    // The residual of a true match is its noise, in pixels: the median of |N(0, 1)|-like distances, 0.67 sigma.
    std::vector<double> in;
    for (size_t i = 0; i < r.size(); ++i)
        if (d.inlier[i])
            in.push_back(r[i]);
    std::nth_element(in.begin(), in.begin() + in.size() / 2, in.end());
    EXPECT_NEAR(in[in.size() / 2], 0.67, 0.25);
}

TEST(RefineInModel, BadLensModelsAreNamed)
{
    const OmniCamera truth = tumviLens();
    const TwoViews d = makeTwoViews(truth, 100, 0.0, 0.3, 2, 25.0);
    OmniCamera out;
    auto call = [&](const std::string& model, bool refine, double prior) {
        OmniEssentialParams p;
        p.lensModel = model;
        p.refine = refine;
        p.fovPriorSigma = prior;
        findOmniEssential(d.x1, d.x2, priorOf(truth), out, RobustOptions(), p);
    };
    expectThrowsWith([&] { call("fisheye", true, 0); }, "params.lensModel must be \"division\", \"auto\" or one of");
    expectThrowsWith([&] { call("equidistant", true, 0); }, "(got \"equidistant\")");
    expectThrowsWith([&] { call("kb", false, 0); }, "params.lensModel \"kb\" is refined from the division estimate");
    expectThrowsWith([&] { call("ds", true, -1); }, "takes a soft view-angle prior");
}
