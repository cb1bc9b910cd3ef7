// Benchmark of the image functions on synthetic fisheye images (test/synthetic_images.hpp): undistortion maps of
// 4096-pixel views (PERSPECTIVE, EQUIRECTANGULAR, CUBEMAP), one undistortImage, detectViewField on a 2048 x 2048
// fisheye, matchFeatures on a 1024 x 1024 pair. Not a test: prints wall time (best of 3) and the accuracy seen.
#include "../test/synthetic_images.hpp"
#include "opencv2/omni/features.hpp"
#include "opencv2/omni/undistort.hpp"
#include "opencv2/omni/view_field.hpp"

#include <chrono>
#include <cstdio>
#include <functional>

using namespace cv;
using namespace cv::omni;
using namespace omni_test;

namespace {

double bestOf3(const std::function<void()>& f)
{
    double best = 1e30;
    for (int i = 0; i < 3; ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        f();
        best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    return best;
}

} // namespace

int main()
{
    std::printf("threads: %d\n", getNumThreads());
    const TestLens big = TestLens::make(Point2d(1024.3, 1023.6), 1000.0, 183.0, -0.3);
    const OmniCamera cam(big.a, big.b, big.c, big.radius, 183.0);
    Mat m1, m2;
    std::printf("%-44s %8.3f s\n", "initUndistortMap PERSPECTIVE 4096 x 4096",
                bestOf3([&] { initUndistortMap(cam, UNDISTORT_PERSPECTIVE, Size(4096, 4096), m1, m2, noArray(), 120.0); }));
    std::printf("%-44s %8.3f s\n", "initUndistortMap EQUIRECTANGULAR 4096 x 2048",
                bestOf3([&] { initUndistortMap(cam, UNDISTORT_EQUIRECTANGULAR, Size(4096, 2048), m1, m2); }));
    std::printf("%-44s %8.3f s\n", "initUndistortMap CUBEMAP 4096 x 3072",
                bestOf3([&] { initUndistortMap(cam, UNDISTORT_CUBEMAP, Size(4096, 3072), m1, m2); }));

    Mat fish;
    renderFisheye(Size(2048, 2048), big, checkerTexture(6.0), Matx33d::eye(), 1).convertTo(fish, CV_8UC3, 255.0);
    Mat out;
    std::printf("%-44s %8.3f s\n", "undistortImage 8UC3 2048 x 2048 PERSPECTIVE",
                bestOf3([&] { undistortImage(fish, out, cam, UNDISTORT_PERSPECTIVE, Size(2048, 2048), noArray(), 100.0); }));
    ViewField vf;
    const double tv = bestOf3([&] { vf = detectViewField(fish); });
    std::printf("%-44s %8.3f s   centre error %.3f px, radius error %.4f %%\n", "detectViewField 2048 x 2048", tv,
                norm(vf.center - big.c), 100 * std::abs(vf.radius - big.radius) / big.radius);

    const TestLens small = TestLens::make(Point2d(512.0, 512.0), 490.0, 183.0);
    const Texture tex = equirectTexture(randomPanorama(Size(3000, 1500), 7, 4000));
    Mat a, b;
    renderFisheye(Size(1024, 1024), small, tex, Matx33d::eye(), 2).convertTo(a, CV_8UC3, 255.0);
    renderFisheye(Size(1024, 1024), small, tex, rotY(12.0), 2).convertTo(b, CV_8UC3, 255.0);
    Mat p1, p2;
    int n = 0;
    const double tm = bestOf3([&] { n = matchFeatures(a, b, p1, p2); });
    std::printf("%-44s %8.3f s   %d matches\n", "matchFeatures 1024 x 1024 pair", tm, n);
    return 0;
}
