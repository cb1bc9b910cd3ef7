// Appearance of the renders: patches around ground-truth correspondences look alike, renders are
// deterministic for a seed (whatever the thread count), user textures and OBJ scenes are used.
#include "render_test_utils.hpp"

#include "scene.hpp"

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

cv::Mat grey(const cv::Mat& rgb)
{
    cv::Mat g;
    cv::cvtColor(rgb, g, cv::COLOR_RGB2GRAY);
    return g;
}

} // namespace

TEST(RenderAppearance, PatchesAroundCorrespondencesAgree)
{
    const fs::path dir = tempDir("appearance_ncc");
    const RunResult r = runRender("--frames 2 --width 256 --height 256 --spp 4 --out " + dir.string(),
                                  "appearance_ncc");
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json gt = readJson(dir / "ground_truth.json");
    const Lens lens(gt["camera"]);
    const cv::Mat g0 = grey(cvomni::render::readImageFloat((dir / "images/000000.png").string()));
    const cv::Mat g1 = grey(cvomni::render::readImageFloat((dir / "images/000001.png").string()));
    const auto corr = readCorrespondences(dir / "correspondences/000000_000001.txt");
    ASSERT_GT(corr.size(), 300u);
    auto patch = [&](const cv::Mat& g, const cv::Point2d& c) {
        std::vector<double> v;
        for (int dy = -3; dy <= 3; ++dy)
            for (int dx = -3; dx <= 3; ++dx)
                v.push_back(bilinear(g, c + cv::Point2d(dx, dy))[0]);
        return v;
    };
    std::vector<double> same, shuffled;
    for (size_t k = 0; k < corr.size(); ++k) {
        const auto& c = corr[k];
        // Keep away from the rim, where the patch would straddle the black border.
        if (cv::norm(c.p1 - lens.c) > lens.radius - 6 || cv::norm(c.p2 - lens.c) > lens.radius - 6)
            continue;
        const auto a = patch(g0, c.p1), b = patch(g1, c.p2);
        same.push_back(ncc(a, b));
        shuffled.push_back(ncc(a, patch(g1, corr[(k + corr.size() / 2) % corr.size()].p2)));
    }
    ASSERT_GT(same.size(), 200u);
    const double m = median(same), ms = median(shuffled);
    std::printf("NCC of 7x7 patches: median %.3f over %zu correspondences (shuffled pairs: %.3f)\n", m,
                same.size(), ms);
    EXPECT_GT(m, 0.85);
    EXPECT_LT(ms, 0.3);
}

TEST(RenderAppearance, DeterministicForASeedWhateverTheThreads)
{
    const fs::path a = tempDir("det_a"), b = tempDir("det_b"), c = tempDir("det_c");
    const std::string args = "--frames 2 --width 96 --height 80 --spp 3 --seed 1 --match-noise 0.5 --outliers 0.2 ";
    ASSERT_EQ(runRender(args + "--threads 1 --out " + a.string(), "det_a").code, 0);
    ASSERT_EQ(runRender(args + "--threads 2 --out " + b.string(), "det_b").code, 0);
    ASSERT_EQ(runRender("--frames 2 --width 96 --height 80 --spp 3 --seed 2 --out " + c.string(), "det_c").code, 0);
    for (const char* f : {"images/000000.png", "images/000001.png", "depth/000001.exr",
                          "correspondences/000000_000001.txt", "correspondences_noisy/000000_000001.txt",
                          "ground_truth.json"}) {
        const std::string x = fileBytes(a / f);
        EXPECT_FALSE(x.empty()) << f;
        EXPECT_TRUE(x == fileBytes(b / f)) << f << " differs between --threads 1 and --threads 2";
    }
    EXPECT_FALSE(fileBytes(a / "images/000000.png") == fileBytes(c / "images/000000.png"))
        << "another seed should give another scene";
}

TEST(RenderAppearance, NoisyCorrespondencesHaveTheStatedNoiseAndOutliers)
{
    const fs::path dir = tempDir("noisy");
    ASSERT_EQ(runRender("--frames 2 --width 200 --height 200 --spp 1 --points 600 --match-noise 1.5 --outliers 0.25 "
                        "--out " + dir.string(), "noisy").code, 0);
    const auto exact = readCorrespondences(dir / "correspondences/000000_000001.txt");
    std::ifstream f(dir / "correspondences_noisy/000000_000001.txt");
    std::vector<double> d;
    int n = 0, out = 0;
    double u1, v1, u2, v2, X, Y, Z;
    int inlier;
    while (f >> u1 >> v1 >> u2 >> v2 >> X >> Y >> Z >> inlier) {
        ASSERT_LT(size_t(n), exact.size());
        EXPECT_EQ(X, exact[n].X[0]);
        if (inlier) {
            d.push_back(u1 - exact[n].p1.x);
            d.push_back(v2 - exact[n].p2.y);
        } else {
            ++out;
        }
        ++n;
    }
    ASSERT_EQ(size_t(n), exact.size());
    EXPECT_NEAR(double(out) / n, 0.25, 0.01);
    double s2 = 0;
    for (double x : d) s2 += x * x;
    EXPECT_NEAR(std::sqrt(s2 / d.size()), 1.5, 0.15);
}

TEST(RenderAppearance, UserTexturesAndObjScenes)
{
    // A texture folder with one flat red image: the room comes out red (times the shading).
    const fs::path tex = tempDir("user_textures"), out1 = tempDir("user_textures_out");
    cv::Mat red(16, 16, CV_8UC3, cv::Scalar(255, 0, 0));
    cvomni::render::writeImage8((tex / "red.png").string(), red);
    ASSERT_EQ(runRender("--frames 1 --width 64 --height 64 --spp 1 --texture-dir " + tex.string() + " --out " +
                        out1.string(), "user_textures").code, 0);
    const cv::Mat i1 = cvomni::render::readImageFloat((out1 / "images/000000.png").string());
    const cv::Vec3f c1 = i1.at<cv::Vec3f>(32, 32);
    EXPECT_GT(c1[0], 0.3f);
    EXPECT_EQ(c1[1], 0.0f);
    EXPECT_EQ(c1[2], 0.0f);

    // An OBJ scene: a textured quad facing the camera, green texture through the MTL file.
    const fs::path obj = tempDir("obj_scene"), out2 = tempDir("obj_out");
    cvomni::render::writeImage8((obj / "green.png").string(), cv::Mat(8, 8, CV_8UC3, cv::Scalar(0, 255, 0)));
    std::ofstream(obj / "quad.mtl") << "newmtl g\nKd 1 1 1\nmap_Kd green.png\n";
    std::ofstream(obj / "quad.obj") << "mtllib quad.mtl\nv -1 -1 2\nv 1 -1 2\nv 1 1 2\nv -1 1 2\n"
                                       "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl g\nf 1/1 2/2 3/3 4/4\n";
    const RunResult r = runRender("--scene-file " + (obj / "quad.obj").string() + " --frames 1 --width 64 "
                                  "--height 64 --spp 1 --turntable-radius 0 --out " + out2.string(), "obj_out");
    ASSERT_EQ(r.code, 0) << r.err;
    const cv::Mat i2 = cvomni::render::readImageFloat((out2 / "images/000000.png").string());
    const cv::Mat d2 = cvomni::render::readImageFloat((out2 / "depth/000000.exr").string());
    const cv::Vec3f c2 = i2.at<cv::Vec3f>(32, 32);
    EXPECT_EQ(c2[0], 0.0f);
    EXPECT_GT(c2[1], 0.3f);
    EXPECT_NEAR(d2.at<float>(32, 32), 2.0f, 0.01f); // the quad is at z = 2, the pixel near the axis
    EXPECT_EQ(i2.at<cv::Vec3f>(32, 2)[1], 0.0f);   // outside the quad (and the view field): black
}

namespace {

long residentKb()
{
    std::ifstream f("/proc/self/status");
    std::string key;
    long kb = -1;
    while (f >> key)
        if (key == "VmRSS:") {
            f >> kb;
            break;
        }
    return kb;
}

} // namespace

TEST(RenderAppearance, ScenesInOneProcessShareTexturesAndSeeThemFresh)
{
    // Many scenes in one process (Python's render(), the scene-loader fuzzer): each scene's textures go with it
    // (an OpenImageIO TextureSystem per scene once leaked about 25 KB at each destruction: 2000 scenes, +50 MB).
    // A texture rewritten between two scenes is read again, not served from an earlier read.
    const fs::path dir = tempDir("scenes_in_one_process");
    auto writeScene = [&](const cv::Scalar& rgb) {
        cvomni::render::writeImage8((dir / "t.png").string(), cv::Mat(8, 8, CV_8UC3, rgb));
        std::ofstream(dir / "q.mtl") << "newmtl m\nKd 1 1 1\nmap_Kd t.png\n";
        std::ofstream(dir / "q.obj") << "mtllib q.mtl\nv -1 -1 2\nv 1 -1 2\nv 1 1 2\nvt 0 0\nvt 1 0\nvt 1 1\n"
                                        "usemtl m\nf 1/1 2/2 3/3\n";
    };
    cvomni::render::SceneSettings s;
    s.name = "file";
    s.file = (dir / "q.obj").string();
    s.textureCache = textureCache();
    auto colourOf = [&](const cvomni::render::Scene& scene) {
        return scene.textures().lookup(scene.material(0).texture, 0.5f, 0.5f, 0, 0, 0, 0);
    };
    writeScene(cv::Scalar(255, 0, 0));
    {
        const cvomni::render::Scene red(s);
        EXPECT_GT(colourOf(red)[0], 0.9f);
        EXPECT_LT(colourOf(red)[1], 0.1f);
    }
    writeScene(cv::Scalar(0, 255, 0));
    {
        const cvomni::render::Scene green(s);
        EXPECT_LT(colourOf(green)[0], 0.1f);
        EXPECT_GT(colourOf(green)[1], 0.9f);
    }
#if defined(__SANITIZE_ADDRESS__) // GCC
    GTEST_SKIP() << "AddressSanitizer keeps freed memory in quarantine: resident memory says nothing here";
#elif defined(__has_feature) // clang
#if __has_feature(address_sanitizer)
    GTEST_SKIP() << "AddressSanitizer keeps freed memory in quarantine: resident memory says nothing here";
#endif
#endif
    for (int i = 0; i < 200; ++i) // the first scenes fill OpenImageIO's and the allocator's pools
        cvomni::render::Scene warm(s);
    const long before = residentKb();
    for (int i = 0; i < 2000; ++i)
        cvomni::render::Scene scene(s);
    const long grown = residentKb() - before;
    EXPECT_LT(grown, 10 * 1024) << "resident memory grew by " << grown << " KB over 2000 scenes";
}
