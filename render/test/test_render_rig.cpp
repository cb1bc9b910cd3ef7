// Rigs (omni_render --rig): the extrinsics written are those of the definitions (written again here), the
// correspondences within a camera and between the cameras of an instant reproject through the ground truth's
// lenses and poses (formulas written again here: the division model in render_test_utils.hpp, Kannala-Brandt
// below), a rig file with two lens models, bad rig files, and the masks of the rig body (a ray-box test).
#include "render_test_utils.hpp"
#include "rig.hpp"

using namespace rt;

namespace {

cv::Matx33d mat3(const nlohmann::json& j)
{
    cv::Matx33d R;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
            R(r, c) = j[r][c];
    return R;
}

cv::Vec3d vec3(const nlohmann::json& j) { return cv::Vec3d(j[0], j[1], j[2]); }

/** Rotation about the vertical y by phi: (x, y, z) -> (cos x + sin z, y, -sin x + cos z). */
cv::Matx33d rotY(double phiDeg)
{
    const double p = phiDeg * CV_PI / 180, c = std::cos(p), s = std::sin(p);
    return cv::Matx33d(c, 0, s, 0, 1, 0, -s, 0, c);
}

/** The pixel of a camera-frame point through a ground-truth camera: division (Lens of render_test_utils.hpp) or
Kannala-Brandt, u = cx + fx d(theta) x / rho, v = cy + fy d(theta) y / rho, d = theta (1 + k1 theta^2 + k2 theta^4
+ k3 theta^6 + k4 theta^8). */
cv::Point2d project(const nlohmann::json& cam, const cv::Vec3d& X)
{
    if (cam["model"] == "kb") {
        std::vector<double> p = cam["params"];
        const double rho = std::hypot(X[0], X[1]), t = std::atan2(rho, X[2]), t2 = t * t;
        const double d = t * (1 + t2 * (p[4] + t2 * (p[5] + t2 * (p[6] + t2 * p[7]))));
        return cv::Point2d(p[2] + p[0] * d * X[0] / rho, p[3] + p[1] * d * X[1] / rho);
    }
    return Lens(cam).project(X);
}

double thetaDeg(const cv::Vec3d& X) { return std::atan2(std::hypot(X[0], X[1]), X[2]) * 180 / CV_PI; }

struct RigRun {
    fs::path dir;
    nlohmann::json gt;
    const nlohmann::json& camera(const std::string& name) const
    {
        for (const auto& c : gt["rig"])
            if (c["name"] == name)
                return c;
        throw std::runtime_error("no camera " + name);
    }
    /** X_cam = R_cr (R_rw X + t_rw) + t_cr, from the ground truth's extrinsics and rig poses. */
    cv::Vec3d toCamera(const std::string& name, int frame, const cv::Vec3d& X) const
    {
        const auto& c = camera(name);
        const auto& f = gt["frames"][frame];
        return mat3(c["R_cr"]) * (mat3(f["R_rw"]) * X + vec3(f["t_rw"])) + vec3(c["t_cr"]);
    }
};

RigRun render(const std::string& tag, const std::string& args)
{
    RigRun r;
    r.dir = tempDir(tag);
    const RunResult res = runRender(args + " --out " + r.dir.string(), tag);
    EXPECT_EQ(res.code, 0) << res.err;
    r.gt = readJson(r.dir / "ground_truth.json");
    return r;
}

const RigRun& ring4()
{
    static RigRun r = render("rig_ring4", "--rig ring4 --frames 2 --width 160 --spp 1 --points 200");
    return r;
}

const RigRun& dual()
{
    static RigRun r = render("rig_dual", "--rig dual --frames 2 --width 160 --spp 1 --points 300 --motion side "
                                         "--step 0.1 --all-pairs");
    return r;
}

/** Every pair file reprojects through the ground truth to 1e-6 px; returns the counts per pair "a_i__b_j". */
std::map<std::string, size_t> checkPairs(const RigRun& r)
{
    std::map<std::string, size_t> counts;
    for (const auto& p : r.gt["pairs"]) {
        const std::string a = p["camera_i"], b = p["camera_j"];
        const int i = p["frame_i"], j = p["frame_j"];
        const std::string file = p["file"];
        EXPECT_EQ(file, cv::format("correspondences/%s_%06d__%s_%06d.txt", a.c_str(), i, b.c_str(), j));
        const auto corr = readCorrespondences(r.dir / file);
        EXPECT_EQ(corr.size(), p["count"].get<size_t>());
        double worst = 0;
        for (const auto& c : corr) {
            const cv::Vec3d Xa = r.toCamera(a, i, c.X), Xb = r.toCamera(b, j, c.X);
            worst = std::max({worst, cv::norm(project(r.camera(a)["camera"], Xa) - c.p1),
                              cv::norm(project(r.camera(b)["camera"], Xb) - c.p2)});
        }
        EXPECT_LT(worst, 1e-6) << file;
        counts[a + "_" + std::to_string(i) + "__" + b + "_" + std::to_string(j)] = corr.size();
    }
    return counts;
}

/** Distance along the ray (o, d) to an oriented box {center, size, R} (rig frame), or -1: the slab test. */
double rayBox(const cv::Vec3d& o, const cv::Vec3d& d, const nlohmann::json& box)
{
    const cv::Matx33d R = mat3(box["R"]);
    const cv::Vec3d c = vec3(box["center"]), s = vec3(box["size"]);
    const cv::Vec3d ol = R.t() * (o - c), dl = R.t() * d;
    double t0 = -1e30, t1 = 1e30;
    for (int k = 0; k < 3; ++k) {
        if (std::abs(dl[k]) < 1e-15) {
            if (std::abs(ol[k]) > 0.5 * s[k])
                return -1;
            continue;
        }
        double a = (-0.5 * s[k] - ol[k]) / dl[k], b = (0.5 * s[k] - ol[k]) / dl[k];
        if (a > b)
            std::swap(a, b);
        t0 = std::max(t0, a);
        t1 = std::min(t1, b);
    }
    return t1 >= t0 && t0 > 0 ? t0 : -1;
}

/** The first body box a pixel's ray meets (distance, -1 for none); rays of the division model (Lens). */
double bodyHit(const nlohmann::json& gt, const nlohmann::json& rc, const cv::Point2d& p)
{
    const Lens lens(rc["camera"]);
    const cv::Matx33d R_cr = mat3(rc["R_cr"]);
    const cv::Vec3d o = -(R_cr.t() * vec3(rc["t_cr"])), d = R_cr.t() * lens.ray(p);
    double best = -1;
    for (const auto& box : gt["body"]["boxes"]) {
        const double t = rayBox(o, d, box);
        if (t > 0 && (best < 0 || t < best))
            best = t;
    }
    return best;
}

} // namespace

TEST(RenderRig, Ring4ExtrinsicsAreTheDefinition)
{
    const RigRun& r = ring4();
    ASSERT_EQ(r.gt["rig"].size(), 4u);
    const cv::Vec3d hub(0, 0, -0.08); // the hub's centre in the rig frame (camera 0 is 0.08 m in front of it)
    for (int k = 0; k < 4; ++k) {
        const auto& c = r.gt["rig"][k];
        EXPECT_EQ(c["name"], cv::format("cam%d", k));
        const cv::Matx33d R = mat3(c["R_cr"]);
        EXPECT_LT(cv::norm(R - rotY(90.0 * k).t(), cv::NORM_INF), 1e-12) << k;
        const cv::Vec3d C = -(R.t() * vec3(c["t_cr"])), axis = R.t() * cv::Vec3d(0, 0, 1);
        EXPECT_NEAR(cv::norm(C - hub), 0.08, 1e-12) << k;
        EXPECT_LT(cv::norm((C - hub) / 0.08 - axis), 1e-12) << k << ": the camera looks outward";
        EXPECT_NEAR(axis[1], 0, 1e-12);
        EXPECT_EQ(c["camera"]["fov_deg"], 220.0);
        EXPECT_EQ(c["mask"], cv::format("images/cam%d/mask.png", k));
        EXPECT_TRUE(fs::exists(r.dir / cv::format("images/cam%d/000001.png", k)));
        EXPECT_TRUE(fs::exists(r.dir / cv::format("depth/cam%d/000001.exr", k)));
    }
    // Each view's pose is the rig's pose composed with the extrinsics.
    for (const auto& f : r.gt["frames"])
        for (size_t k = 0; k < 4; ++k) {
            const auto& v = f["views"][k];
            const auto& c = r.gt["rig"][k];
            EXPECT_EQ(v["camera"], c["name"]);
            EXPECT_EQ(v["image"], "images/" + c["name"].get<std::string>() + "/" + f["name"].get<std::string>() + ".png");
            EXPECT_LT(cv::norm(mat3(v["R_cw"]) - mat3(c["R_cr"]) * mat3(f["R_rw"]), cv::NORM_INF), 1e-12);
            EXPECT_LT(cv::norm(vec3(v["t_cw"]) - (mat3(c["R_cr"]) * vec3(f["t_rw"]) + vec3(c["t_cr"]))), 1e-12);
        }
}

TEST(RenderRig, Ring4CorrespondencesBetweenCamerasAndOverTimeReproject)
{
    const auto counts = checkPairs(ring4());
    // Each instant: all 6 camera pairs; each camera: frames 0-1. Neighbours overlap by 130 degrees, opposite
    // cameras by a 40-degree band.
    EXPECT_EQ(counts.size(), 2u * 6 + 4);
    EXPECT_GE(counts.at("cam0_0__cam1_0"), 150u);
    EXPECT_GE(counts.at("cam0_1__cam3_1"), 150u);
    EXPECT_GE(counts.at("cam0_0__cam2_0"), 30u);
    EXPECT_GE(counts.at("cam2_0__cam2_1"), 150u);
}

TEST(RenderRig, DualIsBackToBackAndOverlapsAtTheRims)
{
    const RigRun& r = dual();
    ASSERT_EQ(r.gt["rig"].size(), 2u);
    const auto& c1 = r.gt["rig"][1];
    EXPECT_LT(cv::norm(mat3(r.gt["rig"][0]["R_cr"]) - cv::Matx33d::eye(), cv::NORM_INF), 0.0 + 1e-15);
    EXPECT_LT(cv::norm(mat3(c1["R_cr"]) - rotY(180).t(), cv::NORM_INF), 1e-12);
    const cv::Vec3d C1 = -(mat3(c1["R_cr"]).t() * vec3(c1["t_cr"]));
    EXPECT_LT(cv::norm(C1 - cv::Vec3d(0, 0, -0.03)), 1e-12);
    EXPECT_EQ(c1["camera"]["fov_deg"], 200.0);
    const auto counts = checkPairs(r);
    // --all-pairs: the two cameras at each instant, each camera over time, and each camera with the other one at
    // the other instant.
    EXPECT_EQ(counts.size(), 6u);
    EXPECT_GE(counts.at("cam0_0__cam1_0"), 50u);
    EXPECT_GE(counts.at("cam1_0__cam0_1"), 50u);
    // No correspondence is hidden by the body: a pixel's ray does not meet a body box before the point.
    for (const auto& p : r.gt["pairs"]) {
        const std::string a = p["camera_i"], b = p["camera_j"];
        const int i = p["frame_i"], j = p["frame_j"];
        int hidden = 0;
        for (const auto& c : readCorrespondences(r.dir / p["file"].get<std::string>())) {
            const double ta = bodyHit(r.gt, r.camera(a), c.p1), tb = bodyHit(r.gt, r.camera(b), c.p2);
            hidden += (ta > 0 && ta < cv::norm(r.toCamera(a, i, c.X))) || (tb > 0 && tb < cv::norm(r.toCamera(b, j, c.X)));
        }
        EXPECT_EQ(hidden, 0) << p["file"];
    }
    // Between the two lenses of an instant the points lie in the rim band both see: theta near 90 degrees.
    for (const auto& p : r.gt["pairs"]) {
        if (p["frame_i"] != p["frame_j"])
            continue;
        for (const auto& c : readCorrespondences(r.dir / p["file"].get<std::string>())) {
            const int k = p["frame_i"];
            EXPECT_GT(thetaDeg(r.toCamera("cam0", k, c.X)), 75.0);
            EXPECT_GT(thetaDeg(r.toCamera("cam1", k, c.X)), 75.0);
        }
    }
}

TEST(RenderRig, MaskMarksThePixelsThatSeeTheBody)
{
    const RigRun& r = dual();
    for (const auto& rc : r.gt["rig"]) {
        const std::string name = rc["name"];
        const cv::Mat mask = cvomni::render::readImageFloat((r.dir / rc["mask"].get<std::string>()).string());
        const cv::Mat d0 = cvomni::render::readImageFloat((r.dir / ("depth/" + name + "/000000.exr")).string());
        const cv::Mat d1 = cvomni::render::readImageFloat((r.dir / ("depth/" + name + "/000001.exr")).string());
        const Lens lens(rc["camera"]);
        int body = 0, field = 0, wrongDepth = 0, unmaskedBody = 0, maskedClear = 0;
        for (int y = 0; y < mask.rows; ++y)
            for (int x = 0; x < mask.cols; ++x) {
                const cv::Point2d c(x + 0.5, y + 0.5);
                const bool usable = mask.ptr<float>(y)[x * mask.channels()] > 0.5f;
                if (!lens.inside(c)) {
                    EXPECT_FALSE(usable) << name << " " << x << "," << y << " is outside the view field";
                    continue;
                }
                ++field;
                const double t = bodyHit(r.gt, rc, c);
                if (t > 0) {
                    ++body;
                    unmaskedBody += usable;
                    // The body is what the pixel sees, at the same distance in every frame (it moves with the rig).
                    wrongDepth += std::abs(d0.at<float>(y, x) - t) > 1e-5 * t + 1e-6 ||
                                  std::abs(d1.at<float>(y, x) - t) > 1e-5 * t + 1e-6;
                } else if (!usable) {
                    // Masked without its centre ray meeting the body: a corner's ray must.
                    bool corner = false;
                    for (int k = 0; k < 4; ++k)
                        corner = corner || bodyHit(r.gt, rc, cv::Point2d(x + (k & 1), y + (k >> 1))) > 0;
                    maskedClear += !corner;
                }
            }
        EXPECT_GT(body, field / 100) << name << ": the handle covers the bottom of the rim";
        EXPECT_EQ(unmaskedBody, 0) << name;
        EXPECT_EQ(wrongDepth, 0) << name;
        EXPECT_EQ(maskedClear, 0) << name;
    }
}

TEST(RenderRig, RigFileWithTwoLensModels)
{
    const fs::path dir = tempDir("rig_file");
    // "left" (camera 0, the rig frame): division, 190 degrees, an off-centre view field; "right": Kannala-Brandt,
    // turned by 90 degrees about the vertical (R_cr = Ry(90)^T), its centre at (0.05, 0, -0.05): t_cr = -R_cr C.
    const nlohmann::json file = {
        {"cameras",
         {{{"name", "right"}, {"model", "kb"}, {"params", {34, 34, 80, 64, 0.01, -0.002, 0, 0}}, {"fov", 200},
           {"width", 160}, {"height", 128}, {"R_cr", {{0, 0, -1}, {0, 1, 0}, {1, 0, 0}}}, {"t_cr", {-0.05, 0, -0.05}}},
          {{"name", "left"}, {"fov", 190}, {"b", -0.2}, {"radius", 58}, {"center", {82, 63}}, {"width", 160},
           {"height", 128}}}},
        {"body", nlohmann::json::array({{{"center", {0.02, 0, -0.04}}, {"size", {0.03, 0.03, 0.03}}}})}};
    std::ofstream(dir / "rig.json") << file.dump(2);
    const RigRun r = render("rig_file_out", "--rig " + (dir / "rig.json").string() + " --frames 2 --spp 1 --points 200");
    ASSERT_EQ(r.gt["rig"].size(), 2u);
    EXPECT_EQ(r.gt["rig"][0]["name"], "left");
    EXPECT_EQ(r.gt["rig"][1]["name"], "right");
    const auto& left = r.gt["rig"][0]["camera"];
    const auto& right = r.gt["rig"][1]["camera"];
    EXPECT_EQ(left["model"], "division");
    EXPECT_EQ(left["b"], -0.2);
    EXPECT_EQ(left["center"][0], 82.0);
    EXPECT_EQ(left["width"], 160);
    EXPECT_EQ(left["height"], 128);
    EXPECT_EQ(right["model"], "kb");
    EXPECT_EQ(right["params"], file["cameras"][0]["params"]);
    EXPECT_LT(cv::norm(mat3(r.gt["rig"][1]["R_cr"]) - rotY(90).t(), cv::NORM_INF), 1e-15);
    EXPECT_LT(cv::norm(vec3(r.gt["rig"][1]["t_cr"]) - cv::Vec3d(-0.05, 0, -0.05)), 1e-15);
    EXPECT_EQ(r.gt["body"]["boxes"].size(), 1u);
    const auto counts = checkPairs(r);
    EXPECT_GE(counts.at("left_0__right_0"), 100u);
    EXPECT_GE(counts.at("right_0__right_1"), 100u);
}

TEST(RenderRig, BadRigFilesAreClearErrors)
{
    const fs::path dir = tempDir("rig_bad");
    const std::string good = R"("name": "a", "fov": 200)";
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"{ not json", "not valid JSON"},
        {R"({"cameras": []})", "\"cameras\" must be a non-empty list"},
        {R"({"cams": [{}]})", "unknown key \"cams\""},
        {R"([{"fov": 200}])", "camera 0: needs a \"name\""},
        {R"([{"name": "a/b", "fov": 200}])", "\"name\" 'a/b' must be"},
        {"[{" + good + "}, {" + good + "}]", "camera 'a': the name is used twice"},
        {R"([{"name": "a", "fov": 200, "focal": 3}])", "camera 'a': unknown key \"focal\""},
        {R"([{"name": "a"}])", "camera 'a': the division model needs \"fov\""},
        {R"([{"name": "a", "fov": "wide"}])", "camera 'a': \"fov\" must be a number"},
        {R"([{"name": "a", "fov": 400}])", "camera 'a': fov must be in (0, 360]"},
        {R"([{"name": "a", "model": "kb", "fov": 200}])", "camera 'a': \"model\" kb needs \"params\""},
        {R"([{"name": "a", "model": "fancy", "fov": 200}])", "camera 'a': \"model\" 'fancy' is not a model"},
        {R"([{"name": "a", "fov": 200, "params": [1]}])", "camera 'a': \"params\" is for the lens models"},
        {R"([{"name": "a", "lens": "missing.json"}])", "missing.json"},
        {"[{" + good + R"(}, {"name": "b", "fov": 200, "R_cr": [[1, 0, 0], [0, 1, 0], [0, 0, 2]]}])",
         "camera 'b': \"R_cr\" is not a rotation"},
        {"[{" + good + R"(}, {"name": "b", "fov": 200, "t_cr": [1, 0]}])", "camera 'b': \"t_cr\" must be a list of 3"},
        {"[{" + good + R"(, "t_cr": [0.1, 0, 0]}, {"name": "b", "fov": 200}])",
         "camera 'a': the first camera in name order is the rig frame"},
        {"[{" + good + R"(}, {"name": "b", "fov": 200, "t_cr": [0.0001, 0, 0]}])", "less than 1 mm apart"},
        {R"({"cameras": [{)" + good + R"(}], "body": [{"center": [0, 0, 0], "size": [0.1, 0.1, 0.1]}]})",
         "body box 0: camera 'a' has its optical centre inside this box"},
        {R"({"cameras": [{)" + good + R"(}], "body": [{"center": [0, 0, 1], "size": [0.1, -1, 0.1]}]})",
         "body box 0: \"size\" must be three lengths"},
    };
    cvomni::render::RenderSettings lens;
    lens.width = lens.height = 64;
    for (size_t k = 0; k < cases.size(); ++k) {
        const fs::path f = dir / cv::format("bad%d.json", int(k));
        std::ofstream(f) << cases[k].first;
        try {
            cvomni::render::makeRig(f.string(), lens);
            ADD_FAILURE() << "accepted " << cases[k].first;
        } catch (const cv::Exception& e) {
            EXPECT_NE(e.err.find("rig file " + f.string()), std::string::npos) << cases[k].first << "\n" << e.err;
            EXPECT_NE(e.err.find(cases[k].second), std::string::npos) << cases[k].first << "\n" << e.err;
        }
    }
    // Through the program: exit code 2 and the message.
    const fs::path f = dir / "bad0.json";
    const RunResult bad = runRender("--rig " + f.string() + " --frames 1 --width 64 --out " + (dir / "out").string(),
                                    "rig_bad_cli");
    EXPECT_EQ(bad.code, 2);
    EXPECT_NE(bad.err.find("omni_render: error: rig file " + f.string() + ": not valid JSON"), std::string::npos)
        << bad.err;
    const RunResult missing = runRender("--rig ring5 --frames 1 --out " + (dir / "out").string(), "rig_bad_name");
    EXPECT_EQ(missing.code, 2);
    EXPECT_NE(missing.err.find("rig file ring5 does not exist (--rig takes ring4, dual or a rig file"),
              std::string::npos) << missing.err;
    const RunResult blur = runRender("--rig dual --motion-blur 0.5 --frames 2 --width 64 --out " + (dir / "out").string(),
                                     "rig_bad_blur");
    EXPECT_EQ(blur.code, 2);
    EXPECT_NE(blur.err.find("--motion-blur is not supported with --rig"), std::string::npos) << blur.err;
}

TEST(RenderRig, RealisticOptionsPerCameraAndAFolderReused)
{
    // JPEG, vignetting, noise and a view field larger than the image, for every camera of the rig.
    const RigRun r = render("rig_realistic", "--rig dual --scene room-photo --jpeg 90 --vignette 0.5 --noise 2 "
                                             "--frames 2 --width 128 --height 96 --radius 60 --spp 1 --points 100");
    for (const std::string cam : {"cam0", "cam1"}) {
        EXPECT_TRUE(fs::exists(r.dir / ("images/" + cam + "/000001.jpg")));
        EXPECT_FALSE(fs::exists(r.dir / ("images/" + cam + "/000001.png")));
        EXPECT_TRUE(fs::exists(r.dir / ("images/" + cam + "/mask.png")));
        EXPECT_EQ(r.camera(cam)["camera"]["radius"], 60.0);
    }
    for (const auto& p : r.gt["pairs"])
        for (const auto& c : readCorrespondences(r.dir / p["file"].get<std::string>()))
            for (const cv::Point2d& q : {c.p1, c.p2})
                EXPECT_TRUE(q.x >= 0 && q.x <= 128 && q.y >= 0 && q.y <= 96) << q;
    checkPairs(r);
    // ring4 then dual into one folder: the files of cam2 and cam3 and their pairs go.
    const fs::path dir = tempDir("rig_reuse");
    ASSERT_EQ(runRender("--rig ring4 --frames 1 --width 64 --spp 1 --points 20 --out " + dir.string(), "rig_reuse1").code, 0);
    ASSERT_TRUE(fs::exists(dir / "images/cam3/000000.png"));
    ASSERT_EQ(runRender("--rig dual --frames 1 --width 64 --spp 1 --points 20 --out " + dir.string(), "rig_reuse2").code, 0);
    EXPECT_FALSE(fs::exists(dir / "images/cam3"));
    EXPECT_FALSE(fs::exists(dir / "depth/cam2"));
    EXPECT_FALSE(fs::exists(dir / "correspondences/cam0_000000__cam2_000000.txt"));
    EXPECT_TRUE(fs::exists(dir / "correspondences/cam0_000000__cam1_000000.txt"));
}
