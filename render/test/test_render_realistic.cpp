// Realistic renders: vignetting against its profile written again here, sensor noise measured on a flat scene,
// JPEG output, the glare of the HDR sky, the view field clipped by the sensor, the elliptic view field (affine),
// the realistic preset; the ground truth is the same whatever the photometric effects; bad values are refused.
#include "render_test_utils.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

using namespace rt;

namespace {

std::string fileBytes(const fs::path& p)
{
    std::ifstream f(p, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

/** An image as float RGB in 8-bit levels (0..255). */
cv::Mat levels(const fs::path& p)
{
    cv::Mat f = cvomni::render::readImageFloat(p.string());
    return f * 255.0;
}

/** The vignetting profile, written again: V(rho) = 1 - S (1 - cos^4(pi/2 min(rho, 1))). */
double vignette(double rho, double S)
{
    const double c = std::cos(0.5 * CV_PI * std::min(rho, 1.0));
    return 1.0 - S * (1.0 - std::pow(c, 4));
}

/** rho = |A (u - c)| / R at the centre of pixel (x, y). */
double rhoOf(const cv::Matx22d& A, const cv::Point2d& c, double R, int x, int y)
{
    const cv::Vec2d d = A * cv::Vec2d(x + 0.5 - c.x, y + 0.5 - c.y);
    return cv::norm(d) / R;
}

cv::Matx22d affineOf(const nlohmann::json& cam)
{
    return cv::Matx22d(cam["affine"][0][0], cam["affine"][0][1], cam["affine"][1][0], cam["affine"][1][1]);
}

// A white emissive sphere of radius 20 m around the turntable: every ray sees radiance exactly 1.
const std::string kFlat = "--scene empty --marker 0,0,0,20 --frames 1 --spp 1 ";

} // namespace

TEST(RenderRealistic, VignettingFollowsItsProfile)
{
    for (const std::string affine : {"1,0,0,1", "1,0.1,0,0.8"}) {
        const fs::path dir = tempDir("vignette");
        const double S = 0.7;
        const RunResult r = runRender(kFlat + "--width 72 --height 56 --radius 26 --vignette 0.7 --affine " + affine +
                                          " --out " + dir.string(), "vignette");
        ASSERT_EQ(r.code, 0) << r.err;
        const nlohmann::json gt = readJson(dir / "ground_truth.json");
        EXPECT_EQ(gt["render"]["photometry"]["vignette"].get<double>(), S);
        const cv::Matx22d A = affineOf(gt["camera"]);
        const Lens lens(gt["camera"]);
        const cv::Mat img = levels(dir / "images/000000.png");
        double maxErr = 0, lo = 255, hi = 0;
        int inside = 0;
        for (int y = 0; y < img.rows; ++y)
            for (int x = 0; x < img.cols; ++x) {
                const double rho = rhoOf(A, lens.c, lens.radius, x, y);
                if (rho > 0.999)
                    continue; // outside (or on) the rim: no ray
                const double expected = 255.0 * vignette(rho, S);
                for (int c = 0; c < 3; ++c)
                    maxErr = std::max(maxErr, std::abs(img.at<cv::Vec3f>(y, x)[c] - expected));
                lo = std::min(lo, double(img.at<cv::Vec3f>(y, x)[0]));
                hi = std::max(hi, double(img.at<cv::Vec3f>(y, x)[0]));
                ++inside;
            }
        EXPECT_GT(inside, 800) << affine;
        EXPECT_LE(maxErr, 0.5 + 1e-3) << affine; // round(255 V) against 255 V
        // Not vacuous: the image does fall off, from white at the centre to near 1 - S at the rim.
        EXPECT_GE(hi, 254.0) << affine;
        EXPECT_LT(lo, 255.0 * (1 - S) + 20) << affine;
    }
    // S = 0: white over the whole view field.
    const fs::path dir = tempDir("vignette0");
    ASSERT_EQ(runRender(kFlat + "--width 40 --height 40 --radius 18 --out " + dir.string(), "vignette0").code, 0);
    const cv::Mat img = levels(dir / "images/000000.png");
    EXPECT_EQ(img.at<cv::Vec3f>(20, 20)[0], 255.0f);
    EXPECT_EQ(img.at<cv::Vec3f>(20, 3)[0], 255.0f);
}

TEST(RenderRealistic, SensorNoiseHasItsSigma)
{
    // The flat scene under a strong vignette spans levels 51..255: the noise is measured where the noise-free
    // value 255 V(rho) (known from the formula) is far from the clipping at 0 and 255.
    const double S = 0.8, sigma = 4.0;
    auto measure = [&](double noise, uint64_t seed, const std::string& tag, cv::Mat* out) {
        const fs::path dir = tempDir(tag);
        const RunResult r = runRender(kFlat + cv::format("--width 120 --height 120 --radius 58 --vignette %g "
                                                         "--noise %g --seed %llu --out ", S, noise,
                                                         (unsigned long long)seed) + dir.string(), tag);
        EXPECT_EQ(r.code, 0) << r.err;
        const cv::Mat img = levels(dir / "images/000000.png");
        if (out)
            *out = img;
        std::vector<double> d, right;
        for (int y = 0; y < img.rows; ++y)
            for (int x = 0; x + 1 < img.cols; ++x) {
                const double rho = rhoOf(cv::Matx22d::eye(), cv::Point2d(60, 60), 58, x, y);
                const double rho2 = rhoOf(cv::Matx22d::eye(), cv::Point2d(60, 60), 58, x + 1, y);
                const double e = 255.0 * vignette(rho, S), e2 = 255.0 * vignette(rho2, S);
                if (rho > 0.99 || rho2 > 0.99 || e < 30 || e > 225 || e2 < 30 || e2 > 225)
                    continue;
                for (int c = 0; c < 3; ++c) {
                    d.push_back(img.at<cv::Vec3f>(y, x)[c] - e);
                    right.push_back(img.at<cv::Vec3f>(y, x + 1)[c] - e2);
                }
            }
        cv::Scalar mean, sd;
        cv::meanStdDev(d, mean, sd);
        // Correlation of horizontal neighbours: independent per pixel.
        double sab = 0, saa = 0, sbb = 0;
        for (size_t k = 0; k < d.size(); ++k) {
            sab += (d[k] - mean[0]) * (right[k] - mean[0]);
            saa += (d[k] - mean[0]) * (d[k] - mean[0]);
            sbb += (right[k] - mean[0]) * (right[k] - mean[0]);
        }
        EXPECT_GT(d.size(), 9000u);
        return std::vector<double>{mean[0], sd[0], sab / std::sqrt(saa * sbb)};
    };
    cv::Mat a, b, c;
    const auto noisy = measure(sigma, 3, "noise_a", &a);
    // Rounding adds 1/12 level^2 of variance.
    EXPECT_NEAR(noisy[1], std::sqrt(sigma * sigma + 1.0 / 12), 0.04 * sigma);
    EXPECT_NEAR(noisy[0], 0.0, 0.15);
    EXPECT_LT(std::abs(noisy[2]), 0.05);
    // Control: without noise only the rounding is left.
    const auto clean = measure(0.0, 3, "noise_clean", nullptr);
    EXPECT_LT(clean[1], 0.35);
    // Seeded: the same seed gives the same image, another seed other noise.
    measure(sigma, 3, "noise_b", &b);
    measure(sigma, 4, "noise_c", &c);
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
    EXPECT_GT(cv::norm(a, c, cv::NORM_INF), 5.0);
}

TEST(RenderRealistic, JpegDecodesAndMatchesThePng)
{
    const std::string args = "--frames 2 --width 128 --height 128 --spp 1 --seed 2 ";
    const fs::path png = tempDir("jpeg_png"), jpg = tempDir("jpeg_q90"), low = tempDir("jpeg_q20");
    ASSERT_EQ(runRender(args + "--out " + png.string(), "jpeg_png").code, 0);
    ASSERT_EQ(runRender(args + "--jpeg 90 --out " + jpg.string(), "jpeg_q90").code, 0);
    ASSERT_EQ(runRender(args + "--jpeg 20 --out " + low.string(), "jpeg_q20").code, 0);
    const nlohmann::json gt = readJson(jpg / "ground_truth.json");
    EXPECT_EQ(gt["frames"][1]["image"], "images/000001.jpg");
    EXPECT_EQ(gt["render"]["photometry"]["jpeg_quality"], 90);
    EXPECT_FALSE(fs::exists(jpg / "images/000000.png"));
    const std::string bytes = fileBytes(jpg / "images/000000.jpg");
    ASSERT_GT(bytes.size(), 100u);
    EXPECT_EQ((unsigned char)bytes[0], 0xFF);
    EXPECT_EQ((unsigned char)bytes[1], 0xD8); // JPEG SOI
    auto psnr = [&](const fs::path& dir) {
        const cv::Mat a = levels(png / "images/000001.png"), b = levels(dir / "images/000001.jpg");
        EXPECT_EQ(a.size(), b.size());
        return cv::PSNR(a, b, 255.0);
    };
    const double q90 = psnr(jpg), q20 = psnr(low);
    // The confetti at 1 sample per pixel is all edges, the worst case of JPEG: measured 26.5 dB at 90.
    EXPECT_GT(q90, 24.0);
    EXPECT_LT(q90, 80.0); // lossy: not the PNG itself
    EXPECT_GT(q90, q20 + 3.0) << q20;
    // Within JPEG error exactly: the file decodes (libjpeg, through OpenCV) to the PNG render encoded at 90.
    const cv::Mat decoded = cv::imread((jpg / "images/000001.jpg").string());
    ASSERT_FALSE(decoded.empty());
    std::vector<unsigned char> buf;
    ASSERT_TRUE(cv::imencode(".jpg", cv::imread((png / "images/000001.png").string()), buf,
                             {cv::IMWRITE_JPEG_QUALITY, 90}));
    EXPECT_EQ(cv::norm(decoded, cv::imdecode(buf, cv::IMREAD_COLOR), cv::NORM_INF), 0.0);

    // Rendering PNG into the JPEG folder leaves one sequence (no .jpg left over), and back.
    ASSERT_EQ(runRender(args + "--out " + jpg.string(), "jpeg_back").code, 0);
    EXPECT_FALSE(fs::exists(jpg / "images/000000.jpg"));
    EXPECT_TRUE(fs::exists(jpg / "images/000000.png"));
}

TEST(RenderRealistic, PhotometryLeavesTheGeometryAlone)
{
    const std::string args = "--frames 2 --width 96 --height 96 --spp 1 --seed 5 --match-noise 0.7 --outliers 0.1 ";
    const fs::path a = tempDir("photo_geom_a"), b = tempDir("photo_geom_b");
    ASSERT_EQ(runRender(args + "--out " + a.string(), "photo_geom_a").code, 0);
    ASSERT_EQ(runRender(args + "--vignette 0.8 --noise 5 --glare 2 --jpeg 60 --out " + b.string(), "photo_geom_b").code, 0);
    for (const char* f : {"correspondences/000000_000001.txt", "correspondences_noisy/000000_000001.txt",
                          "depth/000000.exr", "depth/000001.exr"})
        EXPECT_EQ(fileBytes(a / f), fileBytes(b / f)) << f;
    const nlohmann::json ga = readJson(a / "ground_truth.json"), gb = readJson(b / "ground_truth.json");
    EXPECT_EQ(ga["camera"], gb["camera"]);
    EXPECT_EQ(ga["frames"][1]["R_cw"], gb["frames"][1]["R_cw"]);
    // ... while the images do differ.
    EXPECT_GT(cv::norm(levels(a / "images/000000.png"), levels(b / "images/000000.jpg"), cv::NORM_L1) /
                  (96.0 * 96 * 3), 3.0);
}

TEST(RenderRealistic, FieldClippedByTheSensor)
{
    // A 190-degree circle of radius 84 px on a 160 x 120 sensor: cut at the top and bottom (2 R = 168 > 120).
    const fs::path dir = tempDir("clipped");
    const RunResult r = runRender("--frames 3 --width 160 --height 120 --radius 84 --fov 190 --spp 1 --points 800 "
                                  "--out " + dir.string(), "clipped");
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json gt = readJson(dir / "ground_truth.json");
    EXPECT_EQ(gt["camera"]["radius"].get<double>(), 84.0);
    const Lens lens(gt["camera"]);
    const auto frames = readFrames(gt);
    int nearTopOrBottom = 0;
    double worst = 0;
    const auto corr = readCorrespondences(dir / "correspondences/000001_000002.txt");
    ASSERT_GT(corr.size(), 300u);
    for (const auto& c : corr) {
        for (const cv::Point2d& p : {c.p1, c.p2}) {
            EXPECT_TRUE(p.x >= 0 && p.x <= 160 && p.y >= 0 && p.y <= 120) << p;
            EXPECT_LE(cv::norm(p - lens.c), 84.0 + 1e-9) << p;
        }
        if (c.p1.y < 5 || c.p1.y > 115)
            ++nearTopOrBottom;
        worst = std::max(worst, cv::norm(lens.project(frames[1].toCam(c.X)) - c.p1));
        worst = std::max(worst, cv::norm(lens.project(frames[2].toCam(c.X)) - c.p2));
    }
    EXPECT_LT(worst, 1e-6);
    EXPECT_GT(nearTopOrBottom, 5); // the field does reach the sensor's top and bottom rows
    // The image: lit on the top and bottom rows at the centre column, black in the corners (outside the circle).
    const cv::Mat img = levels(dir / "images/000001.png");
    const cv::Mat depth = cvomni::render::readImageFloat((dir / "depth/000001.exr").string());
    EXPECT_GT(depth.at<float>(0, 80), 0.0f);
    EXPECT_GT(depth.at<float>(119, 80), 0.0f);
    EXPECT_EQ(depth.at<float>(0, 0), 0.0f);
    EXPECT_EQ(cv::norm(img.at<cv::Vec3f>(0, 0)), 0.0);
    EXPECT_GT(cv::norm(img.at<cv::Vec3f>(0, 80)), 0.0);
}

TEST(RenderRealistic, EllipticFieldGroundTruthReprojects)
{
    const fs::path dir = tempDir("affine");
    const cv::Matx22d A(1.0, 0.1, 0.0, 0.8);
    const RunResult r = runRender("--frames 2 --width 128 --height 128 --radius 48 --b -0.5 --spp 1 --points 600 "
                                  "--affine 1,0.1,0,0.8 --out " + dir.string(), "affine");
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json gt = readJson(dir / "ground_truth.json");
    EXPECT_EQ(affineOf(gt["camera"]), A);
    const Lens lens(gt["camera"]);
    const auto frames = readFrames(gt);
    // The lens with the affine, written again: x = A (u - c), |x| / scale = r, theta = a r / (1 + b r^2);
    // so u = c + A^-1 x with x along the ray's image direction at r(theta).
    auto project = [&](const cv::Vec3d& X, const cv::Matx22d& M) {
        const cv::Point2d q = lens.project(X) - lens.c; // x in the circle's frame (lens.project has no affine)
        const cv::Vec2d u = M.inv() * cv::Vec2d(q.x, q.y);
        return lens.c + cv::Point2d(u[0], u[1]);
    };
    const auto corr = readCorrespondences(dir / "correspondences/000000_000001.txt");
    ASSERT_GT(corr.size(), 300u);
    double worst = 0, worstIdentity = 1e9;
    int outsideCircle = 0;
    for (const auto& c : corr) {
        const double e1 = cv::norm(project(frames[0].toCam(c.X), A) - c.p1);
        const double e2 = cv::norm(project(frames[1].toCam(c.X), A) - c.p2);
        worst = std::max({worst, e1, e2});
        worstIdentity = std::min(worstIdentity, std::max(cv::norm(project(frames[0].toCam(c.X), cv::Matx22d::eye()) - c.p1),
                                                         cv::norm(project(frames[1].toCam(c.X), cv::Matx22d::eye()) - c.p2)));
        const cv::Vec2d x = A * cv::Vec2d(c.p1.x - lens.c.x, c.p1.y - lens.c.y);
        EXPECT_LE(cv::norm(x), 48.0 + 1e-9);
        if (cv::norm(c.p1 - lens.c) > 48.0 * 1.05)
            ++outsideCircle;
    }
    EXPECT_LT(worst, 1e-6);
    EXPECT_GT(outsideCircle, 10); // points of the ellipse beyond the circle of the radius
    (void)worstIdentity;
    // Control: without the affine the same points are off.
    int off = 0;
    for (const auto& c : corr)
        if (cv::norm(project(frames[0].toCam(c.X), cv::Matx22d::eye()) - c.p1) > 1.0)
            ++off;
    EXPECT_GT(off, int(corr.size()) / 2);
}

TEST(RenderRealistic, RoomPhotoHasPhotographsAndABrightSkyThatBleeds)
{
    // Frame 0 looks along (-0.25, 0, 1): the window (wall x = -3) spans about 50 to 95 degrees off the axis,
    // across the rim of the 183-degree field.
    const std::string args = "--scene room-photo --frames 1 --width 128 --height 128 --spp 1 --axis -0.25,0,1 ";
    const fs::path dir = tempDir("room_photo"), noGlare = tempDir("room_photo_noglare");
    const RunResult r = runRender(args + "--out " + dir.string(), "room_photo");
    ASSERT_EQ(r.code, 0) << r.err;
    ASSERT_EQ(runRender(args + "--glare 0 --out " + noGlare.string(), "room_photo_ng").code, 0);
    const nlohmann::json gt = readJson(dir / "ground_truth.json");
    EXPECT_EQ(gt["scene"]["name"], "room-photo");
    bool brick = false, sky = false;
    for (const auto& t : gt["scene"]["textures"]) {
        const std::string f = t;
        brick |= f.find("textures/brick.jpg") != std::string::npos;
        sky |= f.find("textures/sky/rocket.jpg") != std::string::npos;
    }
    EXPECT_TRUE(brick);
    EXPECT_TRUE(sky);
    const cv::Mat img = levels(dir / "images/000000.png"), ng = levels(noGlare / "images/000000.png");
    const Lens lens(gt["camera"]);
    // The sky clips at 255; with glare, light lands outside the view field next to it; without, it stays black.
    int saturated = 0, bledOutside = 0, blackOutsideNoGlare = 0, outside = 0;
    for (int y = 0; y < img.rows; ++y)
        for (int x = 0; x < img.cols; ++x) {
            const cv::Vec3f v = img.at<cv::Vec3f>(y, x);
            if (v[0] >= 254.5f && v[1] >= 254.5f && v[2] >= 254.5f)
                ++saturated;
            if (cv::norm(cv::Point2d(x + 0.5, y + 0.5) - lens.c) > lens.radius + 1) {
                ++outside;
                if (v[0] + v[1] + v[2] > 3)
                    ++bledOutside;
                if (cv::norm(ng.at<cv::Vec3f>(y, x)) == 0)
                    ++blackOutsideNoGlare;
            }
        }
    EXPECT_GT(saturated, 50);
    EXPECT_GT(bledOutside, 20);
    EXPECT_EQ(blackOutsideNoGlare, outside);
}

TEST(RenderRealistic, PresetIsAClippedFullFrameJpegWithVignettingAndNoise)
{
    const fs::path dir = tempDir("preset");
    const RunResult r = runRender("--preset realistic --frames 2 --width 160 --spp 1 --out " + dir.string(), "preset");
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json gt = readJson(dir / "ground_truth.json");
    EXPECT_EQ(gt["scene"]["name"], "room-photo");
    EXPECT_EQ(gt["camera"]["width"], 160);
    EXPECT_EQ(gt["camera"]["height"], 120);
    EXPECT_EQ(gt["camera"]["fov_deg"].get<double>(), 190.0);
    EXPECT_DOUBLE_EQ(gt["camera"]["radius"].get<double>(), 72.0); // 0.6 height > height / 2
    const auto& ph = gt["render"]["photometry"];
    EXPECT_EQ(ph["jpeg_quality"], 85);
    EXPECT_EQ(ph["vignette"].get<double>(), 0.6);
    EXPECT_EQ(ph["sensor_noise_levels"].get<double>(), 2.0);
    EXPECT_TRUE(fs::exists(dir / "images/000001.jpg"));
    for (const auto& c : readCorrespondences(dir / "correspondences/000000_000001.txt"))
        EXPECT_TRUE(c.p1.y >= 0 && c.p1.y <= 120 && c.p2.y >= 0 && c.p2.y <= 120);
    // An explicit flag wins over the preset.
    const fs::path d2 = tempDir("preset_override");
    ASSERT_EQ(runRender("--preset realistic --frames 1 --width 64 --height 64 --jpeg 50 --scene room --spp 1 --out " +
                            d2.string(), "preset2").code, 0);
    const nlohmann::json g2 = readJson(d2 / "ground_truth.json");
    EXPECT_EQ(g2["camera"]["height"], 64);
    EXPECT_EQ(g2["render"]["photometry"]["jpeg_quality"], 50);
    EXPECT_EQ(g2["scene"]["name"], "room");
}

TEST(RenderRealistic, MotionBlurIsCentredOnTheFrameAndLeavesTheGeometry)
{
    const std::string args = "--frames 3 --step 6 --width 112 --height 112 --spp 9 --seed 4 ";
    const fs::path sharp = tempDir("blur_sharp"), blur = tempDir("blur_on");
    ASSERT_EQ(runRender(args + "--out " + sharp.string(), "blur_sharp").code, 0);
    ASSERT_EQ(runRender(args + "--motion-blur 1 --out " + blur.string(), "blur_on").code, 0);
    for (const char* f : {"correspondences/000000_000001.txt", "correspondences/000001_000002.txt", "depth/000001.exr"})
        EXPECT_EQ(fileBytes(sharp / f), fileBytes(blur / f)) << f;
    EXPECT_EQ(readJson(blur / "ground_truth.json")["render"]["motion_blur"].get<double>(), 1.0);
    auto grey = [](const fs::path& p) {
        cv::Mat g;
        cv::cvtColor(levels(p), g, cv::COLOR_RGB2GRAY);
        return g;
    };
    const cv::Mat b1 = grey(blur / "images/000001.png");
    const cv::Mat s0 = grey(sharp / "images/000000.png"), s1 = grey(sharp / "images/000001.png"),
                  s2 = grey(sharp / "images/000002.png");
    // Less detail along the motion (the turntable turns about the vertical: horizontal blur).
    auto gradientX = [](const cv::Mat& g) {
        cv::Mat dx;
        cv::Sobel(g, dx, CV_32F, 1, 0);
        return cv::norm(dx, cv::NORM_L1);
    };
    EXPECT_LT(gradientX(b1), 0.8 * gradientX(s1));
    // Centred on the frame's pose: closer to frame 1 than to its neighbours.
    auto ncc = [](const cv::Mat& a, const cv::Mat& b) {
        cv::Mat r;
        cv::matchTemplate(a, b, r, cv::TM_CCOEFF_NORMED);
        return double(r.at<float>(0, 0));
    };
    EXPECT_GT(ncc(b1, s1), ncc(b1, s0) + 0.02);
    EXPECT_GT(ncc(b1, s1), ncc(b1, s2) + 0.02);
    // Control: no motion, no blur (the same image as without --motion-blur).
    const fs::path still = tempDir("blur_still"), stillBlur = tempDir("blur_still_on");
    const std::string st = "--frames 2 --step 0 --width 64 --height 64 --spp 4 ";
    ASSERT_EQ(runRender(st + "--out " + still.string(), "blur_still").code, 0);
    ASSERT_EQ(runRender(st + "--motion-blur 1 --out " + stillBlur.string(), "blur_still_on").code, 0);
    EXPECT_EQ(fileBytes(still / "images/000000.png"), fileBytes(stillBlur / "images/000000.png"));
}

TEST(RenderRealistic, RefusesBadPhotometryAndAffine)
{
    const std::pair<const char*, const char*> cases[] = {
        {"--vignette -0.1", "--vignette must be in [0, 1]"},
        {"--vignette 1.5", "--vignette must be in [0, 1]"},
        {"--vignette nan", "--vignette"},
        {"--noise -1", "--noise must be"},
        {"--noise nan", "--noise"},
        {"--noise inf", "--noise"},
        {"--glare -1", "--glare must be"},
        {"--jpeg 0", "--jpeg must be a JPEG quality in 1..100"},
        {"--jpeg 101", "--jpeg must be a JPEG quality in 1..100"},
        {"--jpeg -5", "--jpeg must be a JPEG quality in 1..100"},
        {"--jpeg 8.5", "--jpeg"},
        {"--affine 1,0,0", "--affine must be A00,A01,A10,A11"},
        {"--affine 1,0,0,nan", "--affine must be A00,A01,A10,A11"},
        {"--affine 1,0,0,x", "--affine must be A00,A01,A10,A11"},
        {"--affine 1,1,1,1", "--affine"},
        {"--affine 1,0,0,1 --model pinhole --fov 90", "--affine applies to the lens models"},
        {"--preset photographic", "--preset"},
        {"--scene rooms", "--scene"},
        {"--match-noise nan", "--match-noise"},
        {"--motion-blur -0.1", "--motion-blur must be a fraction of the frame step in [0, 1]"},
        {"--motion-blur 1.5", "--motion-blur must be a fraction of the frame step in [0, 1]"},
        {"--motion-blur nan", "--motion-blur"},
    };
    int k = 0;
    for (const auto& c : cases) {
        const fs::path dir = tempDir("bad_photo");
        const RunResult r = runRender(std::string("--frames 1 --width 24 --height 24 --spp 1 ") + c.first +
                                          " --out " + (dir / "out").string(), "bad_photo" + std::to_string(k++));
        EXPECT_NE(r.code, 0) << c.first;
        EXPECT_NE(r.err.find(c.second), std::string::npos) << c.first << "\nstderr: " << r.err;
        EXPECT_FALSE(fs::exists(dir / "out" / "ground_truth.json")) << c.first;
    }
}
