// The renderer's fast paths give what the plain ones give: rays traced as streams against one at a time, the
// mip-mapped textures against their formulas written again here, a large OBJ mesh with shared vertices.
#include "render_test_utils.hpp"

#include "mip_texture.hpp"
#include "renderer.hpp"
#include "sequence.hpp"

#include <cmath>
#include <limits>

using namespace rt;
using namespace cvomni::render;

namespace {

RenderSettings smallSettings(int width, int height, int spp)
{
    RenderSettings s;
    s.width = width;
    s.height = height;
    s.spp = spp;
    s.motion.frames = 3;
    s.scene.textureCache = textureCache();
    return s;
}

} // namespace

TEST(RenderTracing, StreamsAndSingleRaysGiveTheSameImages)
{
    for (int spp : {1, 3, 4}) {
        const RenderSettings s = smallSettings(120, 96, spp);
        const Scene scene(s.scene);
        const RenderCamera cam = s.camera();
        const std::vector<Pose> poses = makeTrajectory(s.motion);
        MotionBlur blur;
        for (int k = 0; k < 2; ++k) {
            if (k == 1) { // the blurred path too
                blur.fraction = 0.5;
                blur.next = &poses[1];
            }
            const RenderedFrame a = renderFrame(scene, cam, poses[0], spp, 5, 0, blur, {}, RayTracing::Single);
            const RenderedFrame b = renderFrame(scene, cam, poses[0], spp, 5, 0, blur, {}, RayTracing::Stream);
            EXPECT_EQ(cv::norm(a.depth, b.depth, cv::NORM_INF), 0.0) << "spp " << spp << ", blur " << k;
            // Embree's packet kernels and its single-ray kernel may round a ray that grazes a triangle's edge
            // differently: a sample there can see the other side. A handful of pixels, by at most one sample.
            cv::Mat diff;
            cv::absdiff(a.radiance, b.radiance, diff);
            cv::Mat differs;
            cv::transform(diff, differs, cv::Matx13f(1, 1, 1));
            EXPECT_LE(cv::countNonZero(differs > 0), 120 * 96 / 1000) << "spp " << spp << ", blur " << k;
            double worst = 0;
            cv::minMaxLoc(diff.reshape(1), nullptr, &worst);
            EXPECT_LE(worst, 1.0 / spp + 1e-6) << "spp " << spp << ", blur " << k;
            EXPECT_GT(cv::countNonZero(a.depth), 120 * 96 / 2);
        }
        const size_t single = tracePrimaryRays(scene, cam, poses[0], spp, 5, 0, RayTracing::Single);
        EXPECT_EQ(single, tracePrimaryRays(scene, cam, poses[0], spp, 5, 0, RayTracing::Stream));
        EXPECT_GT(single, size_t(120 * 96 * spp / 2));
    }
}

TEST(RenderTracing, MipTextureFiltersAsItsFormulasSay)
{
    // Texels 0 / 255 in a checkerboard of 1-texel cells, 64 x 64.
    cv::Mat checker(64, 64, CV_8UC3);
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x)
            checker.at<cv::Vec3b>(y, x) = (x + y) % 2 ? cv::Vec3b(255, 255, 255) : cv::Vec3b(0, 0, 0);
    const MipTexture tex(checker);
    EXPECT_EQ(tex.levels(), 7); // 64, 32, ..., 1
    // A texel centre, no footprint: the texel itself; periodic in s and t.
    const float s = (5 + 0.5f) / 64, t = (2 + 0.5f) / 64; // x + y odd: white
    EXPECT_NEAR(tex.sample(s, t, 0, 0, 0, 0)[0], 1.0f, 1e-6);
    EXPECT_NEAR(tex.sample(s + 3, t - 2, 0, 0, 0, 0)[1], 1.0f, 1e-5);
    // Halfway between two texels: bilinear, the mean.
    EXPECT_NEAR(tex.sample(6.0f / 64, t, 0, 0, 0, 0)[2], 0.5f, 1e-5);
    // A footprint of 4 texels each way: level 2 (lod = log2 4), where the checker has averaged to 1/2 (8-bit
    // levels: 128 / 255).
    EXPECT_NEAR(tex.sample(s, t, 4.0f / 64, 0, 0, 4.0f / 64)[0], 128.0f / 255, 1e-5);
    // Along rows of constant colour (stripes varying in t only), an anisotropic footprint 8 texels long in s and
    // 1 texel in t keeps the stripe: probes along s, level 0.
    cv::Mat stripes(64, 64, CV_8UC1);
    for (int y = 0; y < 64; ++y)
        stripes.row(y).setTo(y % 2 ? 255 : 0);
    const MipTexture st(stripes);
    const cv::Vec3f v = st.sample(0.3f, (7 + 0.5f) / 64, 8.0f / 64, 0, 0, 1.0f / 64);
    EXPECT_NEAR(v[0], 1.0f, 1e-5);
    EXPECT_EQ(v[0], v[2]); // grey is replicated
    // The same footprint across the stripes (8 texels in t) averages them.
    EXPECT_NEAR(st.sample(0.3f, (7 + 0.5f) / 64, 1.0f / 64, 0, 0, 8.0f / 64)[0], 0.5f, 0.05);
    // A float texture keeps values above 1.
    const MipTexture hdr(cv::Mat(4, 4, CV_32FC3, cv::Scalar(6, 2, 0.5)));
    EXPECT_NEAR(hdr.sample(0.1f, 0.7f, 0.01f, 0, 0, 0.01f)[0], 6.0f, 1e-5);
    EXPECT_THROW(MipTexture{cv::Mat()}, cv::Exception);
    EXPECT_THROW(MipTexture(cv::Mat(4, 4, CV_16UC3)), cv::Exception);
}

TEST(RenderTracing, MipTextureWrapsEveryCoordinate)
{
    // Texel (x, y) holds x + 4 y, 16 x 16 (an 8-bit ramp): every texel distinct, so a wrong wrap shows.
    cv::Mat ramp(16, 16, CV_8UC1);
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 16; ++x)
            ramp.at<uchar>(y, x) = uchar(x + 4 * y);
    const MipTexture tex(ramp);
    auto at = [&](float s, float t) { return tex.sample(s, t, 0, 0, 0, 0)[0] * 255.0f; };
    // Texel centres, the value of the texel; whole periods added or taken away (exact in float) change nothing.
    const float s = (5 + 0.5f) / 16, t = (2 + 0.5f) / 16;
    EXPECT_NEAR(at(s, t), 5 + 4 * 2, 1e-4);
    EXPECT_EQ(at(s - 5, t - 3), at(s, t));
    EXPECT_EQ(at(s + 7, t + 1), at(s, t));
    // A negative coordinate just below a whole number: the texel before the period's end.
    EXPECT_NEAR(at(-0.5f / 16, t), 15 + 4 * 2, 1e-4);
    // Far from the origin, on both sides of 2^23 (where a float holds no fraction any more): -(2^23 - 0.5) is
    // 1/2 past a whole number, 3 2^23 is a whole number.
    EXPECT_EQ(at(-8388607.5f, t), at(0.5f, t));
    EXPECT_EQ(at(3 * 8388608.0f, t), at(0, t));
    EXPECT_EQ(at(-3 * 8388608.0f, t), at(0, t));
    // A coordinate that is not finite samples at 0.
    EXPECT_EQ(at(std::numeric_limits<float>::quiet_NaN(), t), at(0, t));
    EXPECT_EQ(at(s, std::numeric_limits<float>::infinity()), at(s, 0));
    // A footprint of any size gives a finite value within the texels' range: the probes' count stays within
    // [1, maxAnisotropy] and the level within the pyramid, also where the footprint's squared length overflows.
    for (float len : {0.5f / 16, 3.0f / 16, 40.0f, 1e20f, 3e38f}) {
        const cv::Vec3f v = tex.sample(s, t, len, 0, 0, len / 1000);
        EXPECT_TRUE(std::isfinite(v[0])) << len;
        EXPECT_GE(v[0], 0.0f) << len;
        EXPECT_LE(v[0], 75.0f / 255 + 1e-5f) << len;
    }
    // The largest footprints average the whole texture: the last level, the mean of the ramp.
    EXPECT_NEAR(tex.sample(s, t, 1e20f, 0, 0, 1e20f)[0] * 255.0f, cv::mean(ramp)[0], 1.5);
}

TEST(RenderTracing, ObjMeshSharesItsVerticesAndKeepsItsTextureCoordinates)
{
    // An n x n grid of quads on the plane z = 2, x in [-1, 1], y in [-1, 1]; vt = (i / n, j / n), except that the
    // last column's faces name a second set of texture coordinates (a seam): the vertices of column n - 1, used with
    // both, are duplicated; those of column n are used with the second set only.
    const int n = 60;
    const fs::path dir = tempDir("obj_grid");
    cvomni::render::writeImage8((dir / "t.png").string(), cv::Mat(8, 8, CV_8UC3, cv::Scalar(200, 100, 50)));
    std::ofstream(dir / "g.mtl") << "newmtl m\nKd 1 1 1\nmap_Kd t.png\n";
    {
        std::ofstream o(dir / "g.obj");
        o << "mtllib g.mtl\n";
        for (int j = 0; j <= n; ++j)
            for (int i = 0; i <= n; ++i)
                o << "v " << -1 + 2.0 * i / n << " " << -1 + 2.0 * j / n << " 2\nvt " << double(i) / n << " "
                  << double(j) / n << "\n";
        for (int j = 0; j <= n; ++j)
            o << "vt " << 0.5 + double(n - 1) / n << " " << double(j) / n << "\n"  // seam: column n - 1, shifted
              << "vt " << 0.5 + 1.0 << " " << double(j) / n << "\n";               // and column n
        o << "usemtl m\n";
        const int m = n + 1, seam = m * m + 1;
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                const int a = 1 + j * m + i, b = a + 1, c = a + m + 1, d = a + m;
                int ta = a, tb = b, tc = c, td = d;
                if (i == n - 1) {
                    ta = seam + 2 * j; tb = seam + 2 * j + 1; tc = seam + 2 * (j + 1) + 1; td = seam + 2 * (j + 1);
                }
                o << "f " << a << "/" << ta << " " << b << "/" << tb << " " << c << "/" << tc << "\n"
                  << "f " << a << "/" << ta << " " << c << "/" << tc << " " << d << "/" << td << "\n";
            }
    }
    SceneSettings ss;
    ss.name = "file";
    ss.file = (dir / "g.obj").string();
    const Scene scene(ss);
    EXPECT_EQ(scene.triangleCount(), size_t(2 * n * n));
    EXPECT_EQ(scene.vertexCount(), size_t((n + 1) * (n + 1) + (n + 1)));
    EXPECT_GT(scene.stats().embreeBytes, 0u);
    // Rays from the origin: the hit is on z = 2, and uv is the grid's (v flipped: the loader's t = 1 - vt).
    cv::RNG rng(7);
    for (int k = 0; k < 200; ++k) {
        const double x = rng.uniform(-0.99, 0.99), y = rng.uniform(-0.99, 0.99);
        const cv::Vec3d X(x, y, 2);
        unsigned prim = 0;
        float b1 = 0, b2 = 0;
        const double dist = traceRay(scene, cv::Vec3d(0, 0, 0), X / cv::norm(X), &prim, &b1, &b2);
        ASSERT_NEAR(dist, cv::norm(X), 1e-5);
        EXPECT_NEAR(std::abs(scene.normal(prim)[2]), 1.0, 1e-6);
        const double gi = (x + 1) / 2 * n, gj = (y + 1) / 2 * n; // grid coordinates
        const cv::Vec2f uv = scene.uvAt(prim, b1, b2);
        const double su = gi >= n - 1 ? 0.5 + gi / n : gi / n;
        EXPECT_NEAR(uv[0], su, 1e-5) << x << " " << y;
        EXPECT_NEAR(uv[1], 1 - gj / n, 1e-5) << x << " " << y;
    }
}
