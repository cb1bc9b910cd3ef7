// Benchmark (not a test): rays per second of a full render (camera model, primary ray, ray differentials,
// filtered texture lookups, shading) against a bare Embree primary-ray loop over the same rays, same run.
// Usage: perf_render [width=1024] [spp=4] [repeats=2]   (183 degrees, the default room, seed 0)
#include "renderer.hpp"
#include "sequence.hpp"

#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <string>

using namespace cvomni::render;

int main(int argc, char** argv)
{
    const int width = argc > 1 ? std::atoi(argv[1]) : 1024;
    const int spp = argc > 2 ? std::atoi(argv[2]) : 4;
    const int repeats = argc > 3 ? std::atoi(argv[3]) : 2;
    try {
        RenderSettings s;
        s.width = s.height = width;
        s.spp = spp;
        s.motion.frames = 1;
        const RenderCamera cam = s.camera();
        const Pose pose = makeTrajectory(s.motion)[0];
        using clock = std::chrono::steady_clock;
        auto t0 = clock::now();
        const Scene scene(s.scene);
        const double build = std::chrono::duration<double>(clock::now() - t0).count();
        renderFrame(scene, cam, pose, spp, 0, 0); // warm-up: texture files opened and mip-mapped
        tracePrimaryRays(scene, cam, pose, spp, 0, 0);
        // Wall time (best of the repeats) and process CPU time (all threads; less sensitive to a busy machine).
        double full = 1e30, bare = 1e30, fullCpu = 1e30, bareCpu = 1e30;
        size_t hits = 0;
        for (int r = 0; r < repeats; ++r) {
            t0 = clock::now();
            std::clock_t c0 = std::clock();
            renderFrame(scene, cam, pose, spp, 0, 0);
            fullCpu = std::min(fullCpu, double(std::clock() - c0) / CLOCKS_PER_SEC);
            full = std::min(full, std::chrono::duration<double>(clock::now() - t0).count());
            t0 = clock::now();
            c0 = std::clock();
            hits = tracePrimaryRays(scene, cam, pose, spp, 0, 0);
            bareCpu = std::min(bareCpu, double(std::clock() - c0) / CLOCKS_PER_SEC);
            bare = std::min(bare, std::chrono::duration<double>(clock::now() - t0).count());
        }
        const double samples = double(width) * width * spp;
        std::printf("perf_render: %dx%d, %d spp, %.0f deg %s, room (%zu triangles, BVH build %.3f s)\n", width, width,
                    spp, s.fov, s.model.c_str(), scene.triangleCount(), build);
        std::printf("  rays traced per frame: %zu primary sample rays hit (the view field covers %.1f %% of the image)\n",
                    hits, 100.0 * hits / samples);
        std::printf("  full render : %.3f s wall, %.3f s CPU  %.2f M samples/s (%.2f M per CPU-s; + 1 depth ray per "
                    "pixel)\n", full, fullCpu, samples / full * 1e-6, samples / fullCpu * 1e-6);
        std::printf("  bare Embree : %.3f s wall, %.3f s CPU  %.2f M samples/s (%.2f M per CPU-s; camera model + "
                    "rtcIntersect1)\n", bare, bareCpu, samples / bare * 1e-6, samples / bareCpu * 1e-6);
        std::printf("  ratio full / bare: %.2f wall, %.2f CPU (the cost of shading, ray differentials and texture "
                    "filtering)\n", full / bare, fullCpu / bareCpu);
    } catch (const cv::Exception& e) {
        std::fprintf(stderr, "perf_render: error: %s\n", e.err.c_str());
        return 2;
    }
    return 0;
}
