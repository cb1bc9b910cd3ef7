// Geometry of the renders, checked against the formulas written in render_test_utils.hpp (not the
// renderer's code): correspondences reproject exactly, depth maps agree between frames, a marker appears
// where the formulas put it, the view-field circle has the radius that theta(radius) = fov / 2 gives, and a
// pinhole render agrees with the fisheye render where they overlap.
#include "render_test_utils.hpp"

using namespace rt;

namespace {

struct Sequence {
    fs::path dir;
    nlohmann::json gt;
};

/** A small division-model turntable sequence (b != 0 so that the full model is exercised). */
const Sequence& turntable()
{
    static Sequence s = [] {
        Sequence q;
        q.dir = tempDir("geometry_turntable");
        const RunResult r = runRender("--frames 3 --width 128 --height 128 --spp 1 --b -0.5 --radius 60 "
                                      "--points 400 --all-pairs --out " + q.dir.string(), "geometry_turntable");
        EXPECT_EQ(r.code, 0) << r.err;
        q.gt = readJson(q.dir / "ground_truth.json");
        return q;
    }();
    return s;
}

} // namespace

TEST(RenderGeometry, GroundTruthCameraIsTheStatedLens)
{
    const Lens lens(turntable().gt["camera"]);
    EXPECT_EQ(lens.model, "division");
    EXPECT_EQ(lens.b, -0.5);
    EXPECT_EQ(lens.scale, 1000.0);
    EXPECT_EQ(lens.radius, 60.0);
    // theta(radius) = fov / 2 with theta = a r / (1 + b r^2), r in thousands of pixels.
    const double R = lens.radius / lens.scale;
    EXPECT_NEAR(lens.a * R / (1 + lens.b * R * R), 0.5 * 183.0 * CV_PI / 180.0, 1e-12);
}

TEST(RenderGeometry, CorrespondencesReprojectThroughTheStatedModelAndPoses)
{
    const Sequence& s = turntable();
    const Lens lens(s.gt["camera"]);
    const auto frames = readFrames(s.gt);
    ASSERT_EQ(frames.size(), 3u);
    ASSERT_EQ(s.gt["pairs"].size(), 3u); // --all-pairs: (0,1), (0,2), (1,2)
    for (const auto& pair : s.gt["pairs"]) {
        const int i = pair["i"], j = pair["j"];
        const auto corr = readCorrespondences(s.dir / pair["file"].get<std::string>());
        EXPECT_GE(corr.size(), 300u) << "pair " << i << "-" << j;
        EXPECT_EQ(corr.size(), pair["count"].get<size_t>());
        double worst = 0;
        int behind = 0;
        for (const auto& c : corr) {
            const cv::Vec3d Xi = frames[i].toCam(c.X), Xj = frames[j].toCam(c.X);
            worst = std::max(worst, cv::norm(lens.project(Xi) - c.p1));
            worst = std::max(worst, cv::norm(lens.project(Xj) - c.p2));
            EXPECT_TRUE(lens.inside(c.p1) && lens.inside(c.p2));
            if (Xi[2] < 0 || Xj[2] < 0)
                ++behind; // beyond 90 degrees from the optical axis
        }
        EXPECT_LT(worst, 1e-6) << "pair " << i << "-" << j;
        EXPECT_GT(behind, 5) << "no correspondences past 90 degrees in pair " << i << "-" << j;
    }
}

TEST(RenderGeometry, DepthMapsAgreeBetweenFrames)
{
    const Sequence& s = turntable();
    const Lens lens(s.gt["camera"]);
    const auto frames = readFrames(s.gt);
    const cv::Mat d0 = cvomni::render::readImageFloat((s.dir / "depth/000000.exr").string());
    const cv::Mat d1 = cvomni::render::readImageFloat((s.dir / "depth/000001.exr").string());
    ASSERT_EQ(d0.type(), CV_32FC1);
    int tested = 0, agree = 0, seeThrough = 0;
    for (int y = 0; y < d0.rows; ++y)
        for (int x = 0; x < d0.cols; ++x) {
            const cv::Point2d p(x + 0.5, y + 0.5);
            const float depth = d0.at<float>(y, x);
            if (!lens.inside(p)) {
                EXPECT_EQ(depth, 0.0f);
                continue;
            }
            ASSERT_GT(depth, 0.0f); // the room closes around the camera
            const cv::Vec3d dirW = frames[0].R.t() * lens.ray(p);
            const cv::Vec3d X = frames[0].center() + double(depth) * dirW;
            const cv::Vec3d Xc = frames[1].toCam(X);
            const cv::Point2d q = lens.project(Xc);
            if (!lens.inside(q) || cv::norm(q - lens.c) > lens.radius - 1.5)
                continue;
            // Interpolate frame 1's depth only where the four neighbours lie on one smooth surface.
            const int qx = int(std::floor(q.x - 0.5)), qy = int(std::floor(q.y - 0.5));
            float lo = 1e30f, hi = 0;
            for (int k = 0; k < 4; ++k) {
                const float v = d1.at<float>(qy + k / 2, qx + k % 2);
                lo = std::min(lo, v);
                hi = std::max(hi, v);
            }
            if (!(lo > 0) || hi > 1.02f * lo)
                continue;
            ++tested;
            const double expected = cv::norm(Xc), got = bilinear(d1, q)[0];
            if (std::abs(got - expected) < 0.005 * expected)
                ++agree;
            else if (got > expected * 1.005)
                ++seeThrough; // frame 1 would see farther than a surface frame 0 saw: impossible
        }
    ASSERT_GT(tested, 3000);
    std::printf("depth consistency: %d of %d agree within 0.5 %%, %d see through\n", agree, tested, seeThrough);
    EXPECT_GT(double(agree) / tested, 0.97) << agree << " of " << tested;
    EXPECT_LT(double(seeThrough) / tested, 0.005) << seeThrough << " of " << tested;
}

struct MarkerCase {
    const char* name;
    const char* camera;               // omni_render flags of the camera
    std::vector<cv::Vec2d> thetaPhi;  // marker directions: angle to the optical axis, azimuth (degrees)
};

//! gtest prints a parameter by its name (its bytes otherwise).
void PrintTo(const MarkerCase& c, std::ostream* os) { *os << c.name; }

class RenderMarkers : public ::testing::TestWithParam<MarkerCase> {};

TEST_P(RenderMarkers, AppearWhereTheFormulasPutThem)
{
    // Markers 1.5 m from a camera at the origin looking along +z; their blobs' centroids against the
    // projection of their centres by the formulas of render_test_utils.hpp.
    const MarkerCase& mc = GetParam();
    const fs::path dir = tempDir(std::string("geometry_markers_") + mc.name);
    std::string args = std::string("--scene empty --frames 1 --turntable-radius 0 --spp 16 ") + mc.camera +
                       " --out " + dir.string();
    std::vector<cv::Vec3d> X;
    for (const auto& tp : mc.thetaPhi) {
        const double t = tp[0] * CV_PI / 180, p = tp[1] * CV_PI / 180, dist = 1.5;
        X.push_back(dist * cv::Vec3d(std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t)));
        args += cv::format(" --marker %.17g,%.17g,%.17g,0.05", X.back()[0], X.back()[1], X.back()[2]);
    }
    const RunResult r = runRender(args, std::string("geometry_markers_") + mc.name);
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json gt = readJson(dir / "ground_truth.json");
    const Lens lens(gt["camera"]);
    const auto frames = readFrames(gt);
    const cv::Mat img = cvomni::render::readImageFloat((dir / "images/000000.png").string());
    double total = 0;
    for (int y = 0; y < img.rows; ++y)
        for (int x = 0; x < img.cols; ++x)
            total += img.at<cv::Vec3f>(y, x)[0];
    double blobs = 0;
    for (size_t k = 0; k < X.size(); ++k) {
        const cv::Point2d pred = lens.project(frames[0].toCam(X[k]));
        ASSERT_TRUE(lens.inside(pred)) << pred;
        // Intensity-weighted centroid in a window around the prediction.
        double sw = 0, sx = 0, sy = 0;
        for (int y = int(pred.y) - 8; y <= int(pred.y) + 8; ++y)
            for (int x = int(pred.x) - 8; x <= int(pred.x) + 8; ++x) {
                if (x < 0 || y < 0 || x >= img.cols || y >= img.rows)
                    continue;
                const double w = img.at<cv::Vec3f>(y, x)[0];
                sw += w;
                sx += w * (x + 0.5);
                sy += w * (y + 0.5);
            }
        ASSERT_GT(sw, 4.0) << "marker " << k << " not found near " << pred;
        blobs += sw;
        const cv::Point2d centroid(sx / sw, sy / sw);
        std::printf("%s marker %zu (theta %.0f deg): |centroid - predicted| = %.3f px\n", mc.name, k,
                    mc.thetaPhi[k][0], cv::norm(centroid - pred));
        EXPECT_LT(cv::norm(centroid - pred), 0.5) << "marker " << k << ": centroid " << centroid << ", predicted "
                                                  << pred;
    }
    EXPECT_NEAR(blobs, total, 1e-6 * total) << "light outside the predicted windows";
}

INSTANTIATE_TEST_SUITE_P(
    Cameras, RenderMarkers,
    ::testing::Values(
        MarkerCase{"division220", "--width 200 --height 200 --fov 220 --b 0.3 --radius 95",
                   {{30, 20}, {90, 150}, {100, -100}}},
        MarkerCase{"equidistant183", "--width 160 --height 160 --model equidistant --fov 183",
                   {{0, 0}, {60, 45}, {88, -30}}},
        MarkerCase{"pinhole", "--width 160 --height 120 --model pinhole --fov 100", {{0, 0}, {30, 20}, {40, -150}}},
        MarkerCase{"equirect", "--width 256 --height 128 --model equirect --fov 360",
                   {{20, 0}, {90, 45}, {120, 180}, {150, -70}}}),
    [](const ::testing::TestParamInfo<MarkerCase>& i) { return std::string(i.param.name); });

TEST(RenderGeometry, ViewFieldCircleHasTheRadiusThatThetaGives)
{
    const fs::path dir = tempDir("geometry_viewfield");
    const RunResult r = runRender("--frames 1 --width 160 --height 120 --spp 4 --fov 200 --radius 50 --b 0.2 "
                                  "--out " + dir.string(), "geometry_viewfield");
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json gt = readJson(dir / "ground_truth.json");
    const Lens lens(gt["camera"]);
    EXPECT_EQ(lens.c, cv::Point2d(80, 60));
    const double R = 50.0 / lens.scale;
    EXPECT_NEAR(lens.a * R / (1 + lens.b * R * R), 100.0 * CV_PI / 180.0, 1e-12);
    const cv::Mat img = cvomni::render::readImageFloat((dir / "images/000000.png").string());
    const cv::Mat depth = cvomni::render::readImageFloat((dir / "depth/000000.exr").string());
    double rMax = 0;
    for (int y = 0; y < img.rows; ++y)
        for (int x = 0; x < img.cols; ++x) {
            const double rr = std::hypot(x + 0.5 - 80, y + 0.5 - 60);
            const cv::Vec3f c = img.at<cv::Vec3f>(y, x);
            const bool lit = c[0] + c[1] + c[2] > 0;
            if (lit)
                rMax = std::max(rMax, rr);
            if (rr > 50 + 0.75) { // wholly outside (half the pixel diagonal)
                EXPECT_FALSE(lit) << x << "," << y;
            }
            EXPECT_EQ(depth.at<float>(y, x) > 0, rr <= 50) << x << "," << y;
        }
    EXPECT_NEAR(rMax, 50.0, 0.75);
}

TEST(RenderGeometry, PinholeAgreesWithFisheyeWhereTheyOverlap)
{
    const fs::path fish = tempDir("geometry_fish"), pin = tempDir("geometry_pin");
    const std::string common = " --frames 1 --spp 9 --seed 1 --turntable-radius 0.3 --start-angle 40 ";
    RunResult r = runRender(common + "--width 320 --height 320 --b -0.2 --out " + fish.string(), "geometry_fish");
    ASSERT_EQ(r.code, 0) << r.err;
    r = runRender(common + "--model pinhole --fov 70 --width 80 --height 60 --out " + pin.string(), "geometry_pin");
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json gf = readJson(fish / "ground_truth.json"), gp = readJson(pin / "ground_truth.json");
    const Lens lf(gf["camera"]), lp(gp["camera"]);
    EXPECT_NEAR(lp.focal, 40.0 / std::tan(35.0 * CV_PI / 180.0), 1e-9);
    const Frame ff = readFrames(gf)[0], fp = readFrames(gp)[0];
    EXPECT_LT(cv::norm(cv::Mat(ff.R - fp.R)) + cv::norm(ff.t - fp.t), 1e-12);
    const cv::Mat If = cvomni::render::readImageFloat((fish / "images/000000.png").string());
    const cv::Mat Ip = cvomni::render::readImageFloat((pin / "images/000000.png").string());
    std::vector<double> a, b;
    double absDiff = 0;
    for (int y = 0; y < Ip.rows; ++y)
        for (int x = 0; x < Ip.cols; ++x) {
            const cv::Vec3d ray = lp.ray(cv::Point2d(x + 0.5, y + 0.5));
            const cv::Point2d q = lf.project(ray);
            ASSERT_TRUE(lf.inside(q));
            const cv::Vec3f cf = bilinear(If, q), cp = Ip.at<cv::Vec3f>(y, x);
            for (int k = 0; k < 3; ++k) {
                a.push_back(cf[k]);
                b.push_back(cp[k]);
                absDiff += std::abs(cf[k] - cp[k]);
            }
        }
    absDiff /= a.size();
    const double n = ncc(a, b);
    std::printf("pinhole vs fisheye: NCC %.3f, mean |difference| %.4f\n", n, absDiff);
    EXPECT_GT(n, 0.95) << "mean |difference| " << absDiff;
    EXPECT_LT(absDiff, 0.03);
    // Control: the same comparison with the pinhole view shifted by 8 pixels is much worse.
    std::vector<double> a2, b2;
    for (int y = 0; y < Ip.rows; ++y)
        for (int x = 8; x < Ip.cols; ++x) {
            const cv::Point2d q = lf.project(lp.ray(cv::Point2d(x + 0.5, y + 0.5)));
            const cv::Vec3f cf = bilinear(If, q), cp = Ip.at<cv::Vec3f>(y, x - 8);
            for (int k = 0; k < 3; ++k) { a2.push_back(cf[k]); b2.push_back(cp[k]); }
        }
    std::printf("shifted control: NCC %.3f\n", ncc(a2, b2));
    EXPECT_LT(ncc(a2, b2), n - 0.3);
}
