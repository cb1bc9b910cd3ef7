// convertCamera's fit errors: published and representative lenses in every target model, the largest ray-angle error
// over the view field (degrees) and the time of the fit. A program, not a test: docs/benchmarks.md quotes it.
#include <opencv2/omni.hpp>

#include <chrono>
#include <cstdio>

using cv::omni::OmniCamera;

int main()
{
    struct Source {
        const char* name;
        OmniCamera camera;
    };
    OmniCamera div24 = OmniCamera::fromFieldOfView(cv::Point2d(512, 512), 490, 183, -0.24 / (0.49 * 0.49));
    OmniCamera div14 = OmniCamera::fromFieldOfView(cv::Point2d(512, 512), 490, 183, -0.14 / (0.49 * 0.49));
    div24.width = div24.height = div14.width = div14.height = 1024;
    const Source sources[] = {
        // Basalt's TUM-VI 512 double-sphere file (cx, cy + 0.5: cvomni's pixel centres), its 195-degree field
        {"TUM-VI ds", OmniCamera::fromModel("ds", {158.286, 158.274, 255.461, 257.389, -0.17213, 0.59312}, 512, 512,
                                            -1, 195)},
        // WoodScape's front camera (scripts/calibration/front.json), its 190-degree field
        {"WoodScape radial_poly", OmniCamera::fromModel("radial_poly", {339.749, -31.988, 48.275, -7.201, 3.942,
                                                                        -3.093, 1.0}, 1280, 966, -1, 190)},
        {"division 183, b R^2 = -0.24", div24},
        {"division 183, b R^2 = -0.14", div14},
    };
    std::printf("| source lens | division | kb | ds | eucm | mei | ocam | radial_poly |\n|---|---|---|---|---|---|---|---|\n");
    double totalMs = 0;
    int fits = 0;
    for (const Source& s : sources) {
        std::printf("| %s |", s.name);
        for (const char* model : {"division", "kb", "ds", "eucm", "mei", "ocam", "radial_poly"}) {
            OmniCamera out;
            const auto t0 = std::chrono::steady_clock::now();
            try {
                const double e = cv::omni::convertCamera(s.camera, model, out);
                totalMs += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
                ++fits;
                std::printf(" %.4f |", e);
            } catch (const cv::Exception& e) {
                std::printf(" fails (%s) |", e.err.c_str());
            }
        }
        std::printf("\n");
    }
    std::printf("\n(degrees, the largest ray-angle error over the view field; mean time of a fit %.0f ms)\n",
                totalMs / std::max(1, fits));
    return 0;
}
