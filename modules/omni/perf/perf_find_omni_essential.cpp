// Benchmark (not a test): findOmniEssential on 1000 correspondences of a 183-degree camera with 30 % outliers,
// refinement on and off, next to the robust essential matrix of the known lens (the oracle) and OpenCV's
// calibrated 5-point estimator cv::findEssentialMat (RANSAC and USAC_DEFAULT) told the true camera, on the same
// data in the same run, single-threaded. OpenCV needs perspective points: it gets the correspondences whose
// rays both have z > 0, as x/z, y/z with K = I, and the threshold converted with the lens's angle per pixel at
// the centre.
// Ends with the runs in the order of USAC_DEFAULT's time (it has two modes on these data: about 1-2 ms, or about 7).
//   usage: perf_find_omni_essential [runs=7] [noise_px=0.5] [threshold_px=1.5] [n=1000] [opencv_threshold_factor=3]
// threshold_px 0 (THRESHOLD_AUTO): findOmniEssential estimates its threshold; the oracle and OpenCV then get 1.5 px.
#include "../test/omni_synthetic.hpp"
#include "find_omni_essential.hpp"
#include "opencv2/omni/essential.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <time.h>
#include <vector>

using namespace cv;
using cv::omni::OmniCamera;
using cv::omni::OmniEssentialParams;
namespace od = cv::omni::detail;

namespace {

struct Row {
    explicit Row(const char* n) : name(n) {}
    std::string name;
    std::vector<double> ms, cpu, rot, tra;
    std::vector<double> extra; // inliers found
};

double median(std::vector<double> v)
{
    if (v.empty())
        return NAN;
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

double threadCpuMs()
{
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return 1e3 * ts.tv_sec + 1e-6 * ts.tv_nsec;
}

// Wall time of f in ms; its thread CPU time is appended to cpu (more stable on a loaded machine).
double timeMs(const std::function<void()>& f, std::vector<double>& cpu)
{
    const double c0 = threadCpuMs();
    const auto t0 = std::chrono::steady_clock::now();
    f();
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    cpu.push_back(threadCpuMs() - c0);
    return ms;
}

} // namespace

int main(int argc, char** argv)
{
    const int runs = argc > 1 ? std::atoi(argv[1]) : 7;
    const double noise = argc > 2 ? std::atof(argv[2]) : 0.5;
    const double thr = argc > 3 ? std::atof(argv[3]) : 1.5;
    const double thrRef = thr > 0 ? thr : 1.5; // the oracle's and OpenCV's (they take no THRESHOLD_AUTO)
    const int n = argc > 4 ? std::atoi(argv[4]) : 1000;
    // OpenCV's threshold is a Sampson distance on the normalised plane z = 1, where one pixel of this lens is
    // a / scale at the centre and grows as 1 / cos^2(theta) off-axis: the factor widens it so that OpenCV finds
    // about as many of the true inliers as the omni estimators do (a fair comparison of speed).
    const double cvFactor = argc > 5 ? std::atof(argv[5]) : 3.0;
    cv::setNumThreads(1);
    const OmniCamera truth = OmniCamera::fromFieldOfView(Point2d(640, 480), 480, 183, -0.15 / (0.48 * 0.48));
    const OmniCamera prior = OmniCamera::fromViewField(truth.center, truth.radius, truth.fov);

    Row omniRefine("findOmniEssential (refine)"), omniPaper("findOmniEssential (paper, refine=false)"),
        oracle("known lens, 8-pt MSAC + LO (oracle)"), cvRansac("cv::findEssentialMat RANSAC"),
        cvUsac("cv::findEssentialMat USAC_DEFAULT");
    int perspectiveCount = 0;
    // Per-stage wall times of findOmniEssential (refine on), and the loop statistics.
    std::vector<double> stLo9, st9, st15, stLs, stRef, it9, mod9, pre9, chk9, bail9, lo9, it15, mod15, lo15;
    for (int run = 0; run < runs; ++run) {
        const omni_test::TwoViews v = omni_test::makeTwoViews(truth, n, 0.3, noise, 1000 + run);
        auto poseError = [&](const Mat& E, const OmniCamera& cam, const Mat& mask, Row& row) {
            if (E.empty()) {
                row.rot.push_back(180);
                row.tra.push_back(180);
                return;
            }
            Mat R, t, m = mask.clone();
            cv::omni::recoverOmniPose(E, v.x1, v.x2, cam, R, t, m);
            row.rot.push_back(omni_test::rotationAngleDeg(Matx33d(R), v.R));
            row.tra.push_back(omni_test::angleDeg(Vec3d(t), v.t));
            row.extra.push_back(countNonZero(mask));
        };
        for (int refine = 1; refine >= 0; --refine) {
            OmniEssentialParams params;
            params.seed = run;
            params.refine = refine != 0;
            OmniCamera est;
            Mat E, mask;
            od::OmniEssentialStats st;
            Row& row = refine ? omniRefine : omniPaper;
            const double ms = timeMs([&] { E = od::findOmniEssentialImpl(v.x1, v.x2, prior, est, cv::omni::OMNI_RANSAC, 0.999, thr, 10000, mask, params, &st); }, row.cpu);
            row.ms.push_back(ms);
            if (refine) {
                st9.push_back(st.ms9), stLo9.push_back(st.stage9.msLocalOptimization), st15.push_back(st.ms15), stLs.push_back(st.msLeastSquares);
                stRef.push_back(st.msRefine);
                it9.push_back(st.stage9.iterations), mod9.push_back(st.stage9.models);
                pre9.push_back(st.stage9.sprtRejected), bail9.push_back(st.stage9.bailedOut);
                chk9.push_back(st.stage9.models > 0 ? double(st.stage9.sprtChecked) / st.stage9.models : 0.0);
                lo9.push_back(st.stage9.localOptimizations), it15.push_back(st.stage15.iterations);
                mod15.push_back(st.stage15.models), lo15.push_back(st.stage15.localOptimizations);
            }
            poseError(E, est, mask, row);
        }
        {
            Mat E, mask;
            od::LoopSettings ro;
            ro.threshold = thrRef;
            ro.seed = run;
            const double ms = timeMs([&] {
                E = od::findEssentialKnownLens(v.x1, v.x2, truth, cv::omni::OMNI_RANSAC, ro, false, mask, nullptr);
            }, oracle.cpu);
            oracle.ms.push_back(ms);
            poseError(E, truth, mask, oracle);
        }
        // Perspective points for OpenCV: both rays in front (z > 0), normalised x/z, y/z.
        std::vector<Point2d> n1, n2;
        for (size_t i = 0; i < v.x1.size(); ++i) {
            Vec3d p, q;
            if (!truth.pixelToRay(v.x1[i], p) || !truth.pixelToRay(v.x2[i], q) || p[2] <= 0.05 || q[2] <= 0.05)
                continue;
            n1.emplace_back(p[0] / p[2], p[1] / p[2]);
            n2.emplace_back(q[0] / q[2], q[1] / q[2]);
        }
        perspectiveCount = static_cast<int>(n1.size());
        const double thrNorm = cvFactor * thrRef * truth.a / truth.scale; // radians per pixel at the centre
        for (int method : {int(cv::RANSAC), int(cv::USAC_DEFAULT)}) {
            Mat E, mask;
            Row& row = method == cv::RANSAC ? cvRansac : cvUsac;
            const double ms = timeMs([&] {
                E = cv::findEssentialMat(n1, n2, Mat::eye(3, 3, CV_64F), method, 0.999, thrNorm, 10000, mask);
            }, row.cpu);
            row.ms.push_back(ms);
            if (E.rows != 3) {
                row.rot.push_back(180);
                row.tra.push_back(180);
                continue;
            }
            Mat R, t;
            cv::recoverPose(E.rowRange(0, 3), n1, n2, Mat::eye(3, 3, CV_64F), R, t, mask);
            row.rot.push_back(omni_test::rotationAngleDeg(Matx33d(R), v.R));
            row.tra.push_back(omni_test::angleDeg(Vec3d(t), v.t));
            row.extra.push_back(countNonZero(mask));
        }
    }
    const std::string thrText = thr > 0 ? cv::format("%.2f px", thr) : std::string("estimated (THRESHOLD_AUTO)");
    std::printf("findOmniEssential benchmark: %d correspondences (30 %% outliers), 183 deg, %.2f px noise, threshold "
                "%s, %d runs, 1 thread\n",
                n, noise, thrText.c_str(), runs);
    std::printf("OpenCV gets the %d correspondences (last run) with both rays at z > 0, as perspective points, threshold "
                "%.1f x %.2f px x (a / scale)\n\n",
                perspectiveCount, cvFactor, thrRef);
    std::printf("%-42s %10s %10s %10s %10s %10s %10s %12s\n", "estimator", "median ms", "x USAC", "cpu ms", "x USAC",
                "rot deg", "t deg", "inliers");
    const double usac = median(cvUsac.ms), usacCpu = median(cvUsac.cpu);
    for (const Row* r : {&omniRefine, &omniPaper, &oracle, &cvRansac, &cvUsac})
        std::printf("%-42s %10.2f %10.2f %10.2f %10.2f %10.3f %10.3f %12.0f\n", r->name.c_str(), median(r->ms),
                    median(r->ms) / usac, median(r->cpu), median(r->cpu) / usacCpu, median(r->rot), median(r->tra),
                    median(r->extra));
    std::printf("\nfindOmniEssential (refine), median CPU ms per stage: 9-point loop %.2f (LO %.2f), 15-point loop "
                "%.2f, least squares %.2f, refinement %.2f\n",
                median(st9), median(stLo9), median(st15), median(stLs), median(stRef));
    std::printf("9-point loop: %.0f samples, %.0f models, %.0f rejected by the SPRT (%.1f points checked per model), %.0f bailed out, %.0f LO; "
                "15-point loop: %.0f samples, %.0f models, %.0f LO (medians)\n",
                median(it9), median(mod9), median(pre9), median(chk9), median(bail9), median(lo9), median(it15), median(mod15),
                median(lo15));
    // Per run: OpenCV's USAC time depends much on the data (on this generator some runs take 1-2 ms, others 6-8
    // ms), so the median ratio alone hides how often each is faster.
    std::vector<double> ratio;
    int faster = 0;
    for (size_t k = 0; k < omniRefine.cpu.size() && k < cvUsac.cpu.size(); ++k) {
        ratio.push_back(omniRefine.cpu[k] / cvUsac.cpu[k]);
        faster += omniRefine.cpu[k] <= cvUsac.cpu[k] ? 1 : 0;
    }
    std::sort(ratio.begin(), ratio.end());
    auto mean = [](const std::vector<double>& v) {
        double s = 0;
        for (double x : v)
            s += x;
        return v.empty() ? NAN : s / v.size();
    };
    std::printf("per run, findOmniEssential (refine) / USAC_DEFAULT CPU time: min %.2f, median %.2f, max %.2f; "
                "findOmniEssential no slower in %d of %d runs; USAC_DEFAULT CPU ms min %.2f, max %.2f; mean CPU ms "
                "findOmniEssential %.2f, USAC_DEFAULT %.2f\n",
                ratio.front(), ratio[ratio.size() / 2], ratio.back(), faster, static_cast<int>(ratio.size()),
                *std::min_element(cvUsac.cpu.begin(), cvUsac.cpu.end()),
                *std::max_element(cvUsac.cpu.begin(), cvUsac.cpu.end()), mean(omniRefine.cpu), mean(cvUsac.cpu));
    // The runs in the order of USAC_DEFAULT's time: its two modes next to findOmniEssential's steady time.
    std::vector<int> byUsac(omniRefine.cpu.size());
    for (size_t k = 0; k < byUsac.size(); ++k)
        byUsac[k] = static_cast<int>(k);
    std::sort(byUsac.begin(), byUsac.end(), [&](int i, int j) { return cvUsac.cpu[i] < cvUsac.cpu[j]; });
    std::printf("\nper run, in the order of USAC_DEFAULT's CPU time:\n%5s %28s %34s\n", "run",
                "findOmniEssential (refine)", "USAC_DEFAULT");
    std::printf("%5s %8s %9s %9s %8s %9s %9s %8s\n", "", "cpu ms", "rot deg", "t deg", "cpu ms", "rot deg", "t deg",
                "ratio");
    for (int k : byUsac)
        std::printf("%5d %8.2f %9.3f %9.3f %8.2f %9.3f %9.3f %8.2f\n", k, omniRefine.cpu[k], omniRefine.rot[k],
                    omniRefine.tra[k], cvUsac.cpu[k], cvUsac.rot[k], cvUsac.tra[k], omniRefine.cpu[k] / cvUsac.cpu[k]);
    std::printf("\n(x USAC: time relative to cv::findEssentialMat USAC_DEFAULT; the speed target is <= 1 for "
                "findOmniEssential)\n");
    return 0;
}
