// Benchmark (not a test): findOmniEssential in a richer lens model (RefineOptions::lensModel) on two views through
// published real lens curves the division model cannot hold: TUM-VI's 195-degree double-sphere lens (at its 512 px and
// scaled to 1024 px) and WoodScape's 190-degree front camera (radial_poly, 1280 x 966), 600 correspondences spread over the view field,
// 20 % outliers, 0.5 px noise, a 25-degree rotation, over several seeds. Per model: the largest ray-angle error over
// the view field (median and worst over the seeds), the inliers' recall, and the thread CPU time of the division
// refinement (the final refinement of findOmniEssential, the same in every run) against that of the refinement in the
// model that follows it, per run, as their ratio.
//   usage: perf_refine_in_model [seeds=9] [n=600] [noise_px=0.5]
#include "../test/omni_synthetic.hpp"
#include "find_omni_essential.hpp"
#include "opencv2/omni/essential.hpp"
#include "opencv2/omni/lens.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

using namespace cv;
using namespace cv::omni;

namespace {

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v.empty() ? NAN : v[v.size() / 2];
}

struct Lens {
    const char* name;
    OmniCamera camera;
};

} // namespace

int main(int argc, char** argv)
{
    const int seeds = argc > 1 ? std::atoi(argv[1]) : 9;
    const int n = argc > 2 ? std::atoi(argv[2]) : 600;
    const double noise = argc > 3 ? std::atof(argv[3]) : 0.5;
    const std::vector<Lens> lenses = {
        {"TUM-VI (ds, 512 px)",
         OmniCamera::fromModel("ds", {158.286, 158.274, 254.961, 256.889, -0.17213, 0.59312}, 512, 512, -1, 195)},
        {"TUM-VI (ds, 1024 px)",
         OmniCamera::fromModel("ds", {316.572, 316.548, 510.422, 514.278, -0.17213, 0.59312}, 1024, 1024, -1, 195)},
        {"WoodScape (radial_poly, 1280 x 966)",
         OmniCamera::fromModel("radial_poly", {339.749, -31.988, 48.275, -7.201, 3.942, -3.093, 1.0}, 1280, 966, -1,
                               190)}};
    const std::vector<std::string> models = {"division", "kb", "eucm", "ds", "radial_poly", "auto"};
    std::printf("perf_refine_in_model: %d seeds, %d correspondences, 20 %% outliers, %.2f px noise\n", seeds, n, noise);
    std::printf("%-36s %-12s %10s %10s %8s %10s %10s %8s %s\n", "lens", "model", "ray med", "ray max", "recall",
                "div ms", "model ms", "ratio", "chosen");
    for (const Lens& l : lenses) {
        OmniCamera prior = OmniCamera::fromViewField(l.camera.principalPoint(), l.camera.radius, l.camera.fov);
        prior.width = l.camera.width;
        prior.height = l.camera.height;
        for (const std::string& model : models) {
            std::vector<double> err, recall, msDiv, msModel, ratio;
            std::string chosen;
            for (int s = 0; s < seeds; ++s) {
                const omni_test::TwoViews d = omni_test::makeTwoViews(l.camera, n, 0.2, noise, 100 + s, 25.0);
                OmniEssentialParams params;
                params.lensModel = model;
                params.seed = s;
                OmniCamera cam;
                Mat mask;
                cv::omni::detail::OmniEssentialStats stats;
                const Mat E = cv::omni::detail::findOmniEssentialImpl(d.x1, d.x2, prior, cam, OMNI_RANSAC, 0.999, THRESHOLD_AUTO,
                                                            10000, mask, params, &stats);
                if (E.empty())
                    continue;
                err.push_back(maxRayAngleBetween(l.camera, cam));
                int tp = 0, pos = 0;
                for (size_t i = 0; i < d.inlier.size(); ++i) {
                    tp += d.inlier[i] && mask.at<uchar>(int(i));
                    pos += d.inlier[i];
                }
                recall.push_back(double(tp) / pos);
                msDiv.push_back(stats.msRefine);
                msModel.push_back(stats.msLensModel);
                if (stats.msRefine > 0)
                    ratio.push_back(stats.msLensModel / stats.msRefine);
                if (chosen.find(cam.model) == std::string::npos)
                    chosen += (chosen.empty() ? "" : ",") + cam.model;
            }
            std::printf("%-36s %-12s %10.4f %10.4f %8.4f %10.2f %10.2f %8.2f %s\n", l.name, model.c_str(), median(err),
                        err.empty() ? NAN : *std::max_element(err.begin(), err.end()), median(recall), median(msDiv),
                        median(msModel), model == "division" ? NAN : median(ratio), chosen.c_str());
        }
    }
    return 0;
}
