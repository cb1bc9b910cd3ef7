// Benchmark of calibrateRig on synthetic rigs (test/rig_synthetic.hpp): the largest ray-angle error of every lens over
// its view field, the extrinsic rotation and translation-direction errors, the time; and every camera calibrated alone
// from its own frames (calibrateSequence + bundleAdjustSequence, through a rig of that camera) for comparison.
//
//   perf_rig_calibration [--layout ring4|dual] [--frames N] [--models m0,m1,...] [--seeds K] [--sigma PX]
//                        [--outliers RATIO] [--points N] [--fov-sigma DEG] [--fov-error DEG] [--motion general|u-shape]
#include "opencv2/omni/lens.hpp"
#include "opencv2/omni/rig.hpp"

#include "../test/rig_synthetic.hpp"

#include <chrono>
#include <cstdio>
#include <cstring>
#include <sstream>

using namespace cv;

int main(int argc, char** argv)
{
    omni_test::RigSpec spec;
    int seeds = 1;
    double fovSigma = 0, fovError = 0;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!std::strcmp(argv[i], "--layout"))
            spec.layout = argv[i + 1];
        else if (!std::strcmp(argv[i], "--frames"))
            spec.frames = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--seeds"))
            seeds = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--sigma"))
            spec.sigma = std::atof(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--outliers"))
            spec.outlierRatio = std::atof(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--fov-error"))
            fovError = std::atof(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--fov-sigma"))
            fovSigma = std::atof(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--motion"))
            spec.motion = argv[i + 1];
        else if (!std::strcmp(argv[i], "--points"))
            spec.numPoints = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--models")) {
            std::stringstream ss(argv[i + 1]);
            std::string m;
            while (std::getline(ss, m, ','))
                spec.models.push_back(m);
        } else {
            std::fprintf(stderr, "unknown option %s\n", argv[i]);
            return 2;
        }
    }
    std::printf("layout %s, %s motion, %d frame(s), %d points, noise %.2f px, %.0f %% outliers, field-of-view prior %g deg, "
                "view angle given %+g deg off, models:",
                spec.layout.c_str(), spec.motion.c_str(), spec.frames, spec.numPoints, spec.sigma, 100 * spec.outlierRatio, fovSigma, fovError);
    for (const std::string& m : spec.models)
        std::printf(" %s", m.c_str());
    std::printf("\n");
    double worstLens = 0, worstRot = 0, worstDir = 0, worstAlone = 0;
    const int firstSeed = std::getenv("RIG_SEED") ? std::atoi(std::getenv("RIG_SEED")) : 1;
    for (int s = 0; s < seeds; ++s) {
        spec.seed = firstSeed + s;
        omni_test::SyntheticRig rig = omni_test::makeRig(spec);
        for (omni::RigCamera& rc : rig.cameras) // the view angle the user gives, off by fovError
            rc.camera.fov += fovError;
        omni::RigCalibrationParams params;
        params.baseline = rig.baseline;
        params.adjustment.fovPriorSigma = fovSigma;
        params.lensModels.clear();
        for (size_t c = 0; c < rig.cameras.size(); ++c)
            params.lensModels.push_back(c < spec.models.size() ? spec.models[c] : "division");
        const auto t0 = std::chrono::steady_clock::now();
        omni::RigCalibration r;
        try {
            r = omni::calibrateRig(rig.cameras, rig.pairs, params);
        } catch (const cv::Exception& e) {
            std::printf("seed %d: calibrateRig failed: %s\n", s + 1, e.what());
            worstLens = worstRot = worstDir = 180;
            continue;
        }
        const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::printf("seed %d: %zu pairs, RMS %.3f px over %d inliers, %.1f s\n", s + 1, rig.pairs.size(), r.finalRms,
                    r.numInliers, secs);
        for (size_t c = 0; c < rig.cameras.size(); ++c) {
            const omni::RigCameraCalibration& rc = r.cameras[c];
            const double lensErr = omni::maxRayAngleBetween(rig.truth[c], rc.camera);
            const double rotErr = omni_test::rotationAngleDeg(rc.R_cr, rig.R_cr[c]);
            const Vec3d Ct = -(rig.R_cr[c].t() * rig.t_cr[c]), Ce = -(rc.R_cr.t() * rc.t_cr);
            const double dirErr = c == 0 ? 0 : omni_test::angleDeg(Ct, Ce);
            // The camera alone: a rig of that camera with its own pairs over time.
            std::vector<omni::RigPair> own;
            for (omni::RigPair p : rig.pairs)
                if (p.camera1 == static_cast<int>(c) && p.camera2 == static_cast<int>(c)) {
                    p.camera1 = p.camera2 = 0;
                    own.push_back(p);
                }
            double alone = -1;
            if (!own.empty()) {
                try {
                    omni::RigCalibrationParams ap = params;
                    ap.lensModels = {params.lensModels[c]};
                    const omni::RigCalibration a = omni::calibrateRig({rig.cameras[c]}, own, ap);
                    alone = omni::maxRayAngleBetween(rig.truth[c], a.cameras[0].camera);
                } catch (const cv::Exception& e) {
                    alone = 180;
                }
            }
            std::printf("  %s (%s): lens %.4f deg (ray std %.4f), rotation %.4f deg (std %.4f), translation direction "
                        "%.3f deg (std %.3f); alone: %s\n",
                        rc.name.c_str(), rc.camera.model.c_str(), lensErr, rc.rayAngleStdDev, rotErr, rc.rotationStdDev,
                        dirErr, rc.translationDirectionStdDev,
                        alone < 0 ? "no frames of its own" : format("lens %.4f deg", alone).c_str());
            if (std::getenv("RIG_PROFILE")) {
                std::printf("    theta error (deg) at r/R 0.2..1.0:");
                for (double q : {0.2, 0.4, 0.6, 0.8, 0.9, 1.0}) {
                    const omni::OmniCamera& v = rig.cameras[c].camera;
                    Vec3d a, b;
                    const Point2d px = v.center + Point2d(q * v.radius, 0);
                    rig.truth[c].pixelToRay(px, a);
                    rc.camera.pixelToRay(px, b);
                    std::printf(" %.3f", (std::acos(b[2]) - std::acos(a[2])) * 180 / CV_PI);
                }
                std::printf("\n");
            }
            worstLens = std::max(worstLens, lensErr);
            worstRot = std::max(worstRot, rotErr);
            worstDir = std::max(worstDir, dirErr);
            worstAlone = std::max(worstAlone, alone);
        }
    }
    std::printf("worst over %d seed(s): lens %.4f deg, rotation %.4f deg, translation direction %.3f deg; alone: %s\n",
                seeds, worstLens, worstRot, worstDir,
                worstAlone < 0 ? "n/a" : format("lens %.4f deg", worstAlone).c_str());
    return 0;
}
