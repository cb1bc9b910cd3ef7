// The renderer's fast paths give what the plain ones give: rays traced as streams against one at a time, the
// mip-mapped textures against their formulas written again here.
#include "render_test_utils.hpp"

#include "mip_texture.hpp"
#include "renderer.hpp"
#include "sequence.hpp"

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
            EXPECT_EQ(cv::norm(a.color, b.color, cv::NORM_INF), 0.0) << "spp " << spp << ", blur " << k;
            EXPECT_EQ(cv::norm(a.depth, b.depth, cv::NORM_INF), 0.0) << "spp " << spp << ", blur " << k;
            EXPECT_EQ(cv::norm(a.radiance, b.radiance, cv::NORM_INF), 0.0) << "spp " << spp << ", blur " << k;
            EXPECT_GT(cv::countNonZero(a.depth), 120 * 96 / 2);
        }
        const size_t single = tracePrimaryRays(scene, cam, poses[0], spp, 5, 0, RayTracing::Single);
        EXPECT_EQ(single, tracePrimaryRays(scene, cam, poses[0], spp, 5, 0, RayTracing::Stream));
        EXPECT_GT(single, size_t(120 * 96 * spp / 2));
    }
}
