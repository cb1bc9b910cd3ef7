// The cost of the bundle adjustment in a richer lens model against the division model's, on the same observations:
// a TUM-VI-like double-sphere lens and a Kannala-Brandt lens, 10 frames of a general motion (makeSequence's), 1200
// points, 0.3 px noise, from the division lens convertCamera fits and poses perturbed by about 1 degree and 5 cm.
// Prints the median time of bundleAdjustOmni per lensModel, its ratio to division's, and the largest ray-angle error
// over the view field. A program, not a test: docs/benchmarks.md quotes it.
#include <opencv2/omni.hpp>

#include "../test/omni_synthetic.hpp"
#include "../test/sequence_synthetic.hpp"
#include "../test/random_draws.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

using namespace cv;
using namespace cv::omni;
using namespace omni_test;

namespace {

struct Data {
    Mat frames, tracks, pixels;
    std::vector<Matx33d> R, R0;
    std::vector<Vec3d> t, t0;
};

Data makeData(const OmniCamera& cam, uint64_t seed)
{
    const Sequence seq = makeSequence(Motion::General, 10, 0.0, 0.0, seed, 1200);
    Data d;
    d.R = seq.R_cw;
    d.t = seq.t_cw;
    RNG rng(seed + 1000);
    std::vector<int> f, tr;
    std::vector<Point2d> u;
    for (int fr = 0; fr < 10; ++fr)
        for (size_t i = 0; i < seq.world.size(); ++i) {
            const Vec3d Xc = d.R[fr] * seq.world[i] + d.t[fr];
            Point2d q;
            if (norm(Xc) < 0.3 || !cam.rayToPixel(Xc, q) || norm(q - cam.center) > cam.radius - 1.0 ||
                !(q.x >= 1 && q.y >= 1 && q.x <= cam.width - 1 && q.y <= cam.height - 1))
                continue;
            f.push_back(fr);
            tr.push_back(static_cast<int>(i));
            u.push_back(q + omni_test::gaussianPoint(rng, 0.3));
        }
    Mat(f, true).copyTo(d.frames);
    Mat(tr, true).copyTo(d.tracks);
    Mat(u, true).reshape(1).copyTo(d.pixels);
    d.R0 = d.R;
    d.t0 = d.t;
    for (size_t k = 2; k < d.R0.size(); ++k) {
        const Vec3d w = normalize(omni_test::gaussianVec3(rng, 1)) * (CV_PI / 180);
        const Vec3d C = -(d.R[k].t() * d.t[k]) + omni_test::gaussianVec3(rng, 0.05);
        d.R0[k] = rotationFromAxisAngle(w) * d.R[k];
        d.t0[k] = -(d.R0[k] * C);
    }
    return d;
}

} // namespace

int main()
{
    struct Lens {
        const char* name;
        OmniCamera camera;
    };
    const Lens lenses[] = {
        {"TUM-VI ds 512x512 195 deg",
         OmniCamera::fromModel("ds", {158.286, 158.274, 255.461, 257.389, -0.17213, 0.59312}, 512, 512, -1, 195)},
        {"kb 800x800 190 deg",
         OmniCamera::fromModel("kb", {250.0, 250.0, 400.5, 399.5, -0.05, 0.01, 0.0, 0.0}, 800, 800, -1, 190)},
    };
    const int runs = 3;
    std::printf("| data | lensModel | observations | median time (s) | / division | max ray-angle error (deg) |\n"
                "|---|---|---|---|---|---|\n");
    for (const Lens& l : lenses) {
        const Data d = makeData(l.camera, 21);
        OmniCamera division;
        convertCamera(l.camera, "division", division);
        double divisionTime = 0;
        for (const char* model : {"division", "kb", "eucm", "ds", "auto"}) {
            BundleOptions p;
            p.lensModel = model;
            std::vector<double> times;
            BundleAdjustmentResult r;
            for (int k = 0; k < runs; ++k) {
                const auto t0 = std::chrono::steady_clock::now();
                r = bundleAdjustOmni(d.frames, d.tracks, d.pixels, division, d.R0, d.t0, p);
                times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
            }
            std::sort(times.begin(), times.end());
            const double t = times[runs / 2];
            if (std::string(model) == "division")
                divisionTime = t;
            std::printf("| %s | %s%s | %d | %.2f | %.2f | %.3f |\n", l.name, model,
                        std::string(model) == "auto" ? (" (" + r.camera.model + ")").c_str() : "", d.frames.rows, t,
                        t / divisionTime, maxRayAngleBetween(l.camera, r.camera));
        }
    }
    return 0;
}
