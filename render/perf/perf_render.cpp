// Benchmark (not a test) of the renderer, in three parts:
//  1. a large OBJ scene, generated here into a temporary folder: a closed room like the default one whose six
//     faces are finely tessellated grids with a few millimetres of relief, textured with the photographs of
//     render/textures (CC0): reading the OBJ, the BVH build, Embree's memory and the process's peak memory,
//     then the full render against the bare trace;
//  2. the default scene (room, 183 degrees, seed 0): the full render (camera model, primary rays, ray
//     differentials, filtered texture lookups, shading, depth) against the bare trace (the same sample rays
//     generated and traced the same way, and nothing else);
//  3. thread efficiency of the full render: T(1 thread) / (N T(N threads)), N = every core.
// Usage: perf_render [width=1024] [spp=4] [repeats=2] [large_triangles=1000000]   (0 triangles: no part 1)
#include "renderer.hpp"
#include "sequence.hpp"

#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace cvomni::render;

namespace {

struct Timing {
    double wall = 1e30, cpu = 1e30; //!< best of the repeats, seconds (CPU: the process, every thread)
};

Timing best(int repeats, const std::function<void()>& f)
{
    Timing t;
    for (int r = 0; r < repeats; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        const std::clock_t c0 = std::clock();
        f();
        t.cpu = std::min(t.cpu, double(std::clock() - c0) / CLOCKS_PER_SEC);
        t.wall = std::min(t.wall, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    return t;
}

/** A line of /proc/self/status in MB (VmRSS, VmHWM). */
double statusMb(const char* key)
{
    std::ifstream f("/proc/self/status");
    std::string k;
    while (f >> k)
        if (k == key) {
            double kb = 0;
            f >> kb;
            return kb / 1024.0;
        }
    return -1;
}

void resetPeakMemory()
{
    std::ofstream("/proc/self/clear_refs") << "5"; // VmHWM := VmRSS (Linux)
}

/** Writes room.obj + room.mtl into dir: the default room's box (x, z in [-3, 3], y in [-1.5, 1.3]), each face an
n x n grid of quads (two triangles each) displaced inwards by up to 1 cm, uv metric / 1.6 m, one photograph a
face (copied next to the OBJ). Returns the OBJ's path. */
std::string writeLargeRoom(const fs::path& dir, int n)
{
    fs::create_directories(dir);
    const char* photos[6] = {"brick.jpg", "grass.jpg", "chelsea.jpg", "coffee.jpg", "gravel.jpg", "astronaut.jpg"};
    std::ofstream mtl(dir / "room.mtl");
    for (int f = 0; f < 6; ++f) {
        fs::copy_file(fs::path(roomPhotoTextureDir()) / photos[f], dir / photos[f],
                      fs::copy_options::overwrite_existing);
        mtl << "newmtl face" << f << "\nKd 1 1 1\nmap_Kd " << photos[f] << "\n";
    }
    mtl.close();
    const std::string path = (dir / "room.obj").string();
    FILE* o = std::fopen(path.c_str(), "w");
    if (!o)
        CV_Error(cv::Error::StsError, "cannot write " + path);
    std::fprintf(o, "mtllib room.mtl\n");
    // Each face: origin, two edge vectors spanning it, the inward normal.
    const cv::Vec3d lo(-3, -1.5, -3), hi(3, 1.3, 3), sz = hi - lo;
    const cv::Vec3d faces[6][4] = {
        {lo, {sz[0], 0, 0}, {0, sz[1], 0}, {0, 0, 1}},                         // z = -3
        {{hi[0], lo[1], lo[2]}, {0, 0, sz[2]}, {0, sz[1], 0}, {-1, 0, 0}},    // x = +3
        {{hi[0], lo[1], hi[2]}, {-sz[0], 0, 0}, {0, sz[1], 0}, {0, 0, -1}},   // z = +3
        {{lo[0], lo[1], hi[2]}, {0, 0, -sz[2]}, {0, sz[1], 0}, {1, 0, 0}},    // x = -3
        {{lo[0], hi[1], lo[2]}, {sz[0], 0, 0}, {0, 0, sz[2]}, {0, -1, 0}},    // floor
        {lo, {0, 0, sz[2]}, {sz[0], 0, 0}, {0, 1, 0}}};                        // ceiling
    const int m = n + 1;
    for (int f = 0; f < 6; ++f) {
        const cv::Vec3d &O = faces[f][0], &U = faces[f][1], &V = faces[f][2], &N = faces[f][3];
        const double lu = cv::norm(U), lv = cv::norm(V);
        for (int j = 0; j <= n; ++j)
            for (int i = 0; i <= n; ++i) {
                const double a = double(i) / n, b = double(j) / n;
                const double relief = 0.005 * (1 + std::sin(37 * a + 3 * f) * std::cos(41 * b));
                const cv::Vec3d p = O + a * U + b * V + relief * N;
                std::fprintf(o, "v %.5f %.5f %.5f\nvt %.5f %.5f\n", p[0], p[1], p[2], a * lu / 1.6, b * lv / 1.6);
            }
    }
    for (int f = 0; f < 6; ++f) {
        std::fprintf(o, "usemtl face%d\n", f);
        const int base = 1 + f * m * m;
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                const int a = base + j * m + i, b = a + 1, c = a + m + 1, d = a + m;
                std::fprintf(o, "f %d/%d %d/%d %d/%d\nf %d/%d %d/%d %d/%d\n", a, a, b, b, c, c, a, a, c, c, d, d);
            }
    }
    if (std::fclose(o) != 0)
        CV_Error(cv::Error::StsError, "cannot write " + path);
    return path;
}

/** The full render against the bare trace of the same rays, printed; returns full / bare (wall). */
double fullAgainstBare(const Scene& scene, const RenderCamera& cam, const Pose& pose, int spp, int repeats,
                       RayTracing tracing)
{
    const MotionBlur still;
    auto render = [&] { renderFrame(scene, cam, pose, spp, 0, 0, still, {}, tracing); };
    render(); // warm-up
    size_t hits = 0;
    const Timing full = best(repeats, render);
    const Timing bare = best(repeats, [&] { hits = tracePrimaryRays(scene, cam, pose, spp, 0, 0, tracing); });
    const double samples = double(cam.width()) * cam.height() * spp;
    std::printf("  %s: %.0f sample rays, %zu of them hit (the view field covers %.1f %% of the image)\n",
                tracing == RayTracing::Stream ? "rays traced as streams (rtcIntersect1M, a tile row at a time)"
                                              : "rays traced one at a time (rtcIntersect1)",
                samples, hits, 100.0 * hits / samples);
    std::printf("  full render : %.3f s wall, %.3f s CPU  %.2f M samples/s (%.2f M per CPU-s; + 1 depth ray a pixel)\n",
                full.wall, full.cpu, samples / full.wall * 1e-6, samples / full.cpu * 1e-6);
    std::printf("  bare trace  : %.3f s wall, %.3f s CPU  %.2f M samples/s (%.2f M per CPU-s)\n", bare.wall, bare.cpu,
                samples / bare.wall * 1e-6, samples / bare.cpu * 1e-6);
    std::printf("  full / bare : %.2f wall, %.2f CPU\n", full.wall / bare.wall, full.cpu / bare.cpu);
    return full.wall / bare.wall;
}

} // namespace

int main(int argc, char** argv)
{
    const int width = argc > 1 ? std::atoi(argv[1]) : 1024;
    const int spp = argc > 2 ? std::atoi(argv[2]) : 4;
    const int repeats = argc > 3 ? std::atoi(argv[3]) : 2;
    const long large = argc > 4 ? std::atol(argv[4]) : 1000000;
    try {
        RenderSettings s;
        s.width = s.height = width;
        s.spp = spp;
        s.motion.frames = 1;
        const RenderCamera cam = s.camera();
        const Pose pose = makeTrajectory(s.motion)[0];
        std::printf("perf_render: %dx%d, %d spp, %.0f deg %s, %u hardware threads\n", width, width, spp, s.fov,
                    s.model.c_str(), std::thread::hardware_concurrency());

        if (large > 0) {
            const int n = int(std::ceil(std::sqrt(large / 12.0)));
            const fs::path dir = fs::temp_directory_path() / ("cvomni_perf_render_" + std::to_string(getpid()));
            auto t0 = std::chrono::steady_clock::now();
            SceneSettings ls;
            ls.name = "file";
            ls.file = writeLargeRoom(dir, n);
            const double written = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            const double objMb = double(fs::file_size(ls.file)) / (1 << 20);
            resetPeakMemory();
            const double rss0 = statusMb("VmRSS:");
            t0 = std::chrono::steady_clock::now();
            {
                const Scene scene(ls);
                const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
                const SceneStats st = scene.stats();
                const double rss1 = statusMb("VmRSS:"), peak = statusMb("VmHWM:");
                std::printf("large scene: %zu triangles, 6 textures, OBJ %.0f MB (written in %.2f s)\n",
                            scene.triangleCount(), objMb, written);
                std::printf("  load %.2f s (OBJ parsed, mesh built), BVH build %.2f s, scene %.2f s in all\n",
                            st.loadSeconds, st.bvhSeconds, total);
                std::printf("  memory: Embree %.0f MB (peak %.0f MB during the build); process +%.0f MB resident "
                            "after the load, +%.0f MB at the peak\n", st.embreeBytes / 1048576.0,
                            st.embreePeakBytes / 1048576.0, rss1 - rss0, peak - rss0);
                fullAgainstBare(scene, cam, pose, spp, repeats, RayTracing::Stream);
            }
            fs::remove_all(dir);
        }

        auto t0 = std::chrono::steady_clock::now();
        const Scene scene(s.scene);
        const double build = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::printf("default scene: room, %zu triangles, built in %.3f s (BVH %.3f s)\n", scene.triangleCount(), build,
                    scene.stats().bvhSeconds);
        fullAgainstBare(scene, cam, pose, spp, repeats, RayTracing::Single);
        fullAgainstBare(scene, cam, pose, spp, repeats, RayTracing::Stream);

        const int cores = int(std::thread::hardware_concurrency());
        Timing one, all;
        {
            tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
            one = best(repeats, [&] { renderFrame(scene, cam, pose, spp, 0, 0); });
        }
        {
            tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(cores));
            all = best(repeats, [&] { renderFrame(scene, cam, pose, spp, 0, 0); });
        }
        std::printf("threads (full render, default scene): 1 thread %.3f s wall (%.3f s CPU), %d threads %.3f s wall "
                    "(%.3f s CPU): efficiency %.0f %% (CPU time %d threads / 1 thread: %.2f)\n", one.wall, one.cpu,
                    cores, all.wall, all.cpu, 100.0 * one.wall / (cores * all.wall), cores, all.cpu / one.cpu);
    } catch (const cv::Exception& e) {
        std::fprintf(stderr, "perf_render: error: %s\n", e.err.c_str());
        return 2;
    }
    return 0;
}
