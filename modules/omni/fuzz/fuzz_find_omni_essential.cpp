// libFuzzer harness of findOmniEssential, recoverOmniPose and selectOmniMotion: raw bytes -> camera prior, options
// and points.
//
// The first byte chooses how the points are made:
//   even: raw doubles (any value, NaN, inf, huge, tiny, duplicated), to exercise the input checks;
//   odd:  a synthetic two-view scene of a camera whose parameters come from the bytes, perturbed by bytes, so
//         that the estimator's deep paths (QEP solvers, candidate selection, refinement, pose) are reached.
// Contract: either a cv::Exception, or E empty / 3x3 finite with an N x 1 0/1 mask and a valid camera; then
// recoverOmniPose either throws or returns a rotation and a unit translation; selectOmniMotion on the estimate throws
// or returns one of the three motions, finite scores and models, and valid cameras of its H and R.
#include "fuzz_common.hpp"

#include "opencv2/omni/camera.hpp"
#include "opencv2/omni/essential.hpp"
#include "opencv2/omni/motion_selection.hpp"

#include <fuzzer/FuzzedDataProvider.h>
#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace {

using cvomni_fuzz::anyDouble;

cv::Matx33d rotation(const cv::Vec3d& w)
{
    cv::Matx33d R;
    cv::Rodrigues(w, R);
    return R;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    FuzzedDataProvider fdp(data, size);
    const int mode = fdp.ConsumeIntegral<uint8_t>();
    const bool synthetic = mode & 1;
    using cv::omni::OmniEstimationMethod;
    const OmniEstimationMethod methods[] = {cv::omni::OMNI_RANSAC, cv::omni::OMNI_LMEDS, cv::omni::OMNI_LEAST_SQUARES,
                                            OmniEstimationMethod(1), OmniEstimationMethod(-3)};
    const OmniEstimationMethod method = methods[(mode >> 1) % 5];

    cv::omni::OmniCamera cam0, truth;
    std::vector<cv::Point2d> p1, p2;
    if (synthetic) {
        const double radius = fdp.ConsumeFloatingPointInRange<double>(20.0, 2000.0);
        const double fov = fdp.ConsumeFloatingPointInRange<double>(40.0, 340.0);
        const double bRel = fdp.ConsumeFloatingPointInRange<double>(-0.5, 0.5);  // b R^2 (model units)
        const double R0 = radius / 1000.0;
        try {
            truth = cv::omni::OmniCamera::fromFieldOfView(cv::Point2d(radius + 3, radius + 7), radius, fov,
                                                          bRel / (R0 * R0));
        } catch (const cv::Exception&) {
            return 0;  // an impossible lens: nothing to estimate
        }
        cam0 = cv::omni::OmniCamera::fromViewField(truth.center, truth.radius, fdp.ConsumeBool() ? fov : fov * 0.9);
        const cv::Vec3d w(fdp.ConsumeFloatingPointInRange<double>(-1, 1), fdp.ConsumeFloatingPointInRange<double>(-1, 1),
                          fdp.ConsumeFloatingPointInRange<double>(-1, 1));
        const cv::Vec3d t(fdp.ConsumeFloatingPointInRange<double>(-1, 1), fdp.ConsumeFloatingPointInRange<double>(-1, 1),
                          fdp.ConsumeFloatingPointInRange<double>(-1, 1));
        const cv::Matx33d R = rotation(w);
        const int n = fdp.ConsumeIntegralInRange<int>(0, 80);
        cv::RNG rng(fdp.ConsumeIntegral<uint32_t>());
        for (int k = 0; k < n && fdp.remaining_bytes() > 0; ++k) {
            const double rr = truth.radius * std::sqrt(rng.uniform(0.0, 1.0));
            const double ph = rng.uniform(0.0, 2 * CV_PI);
            const cv::Point2d u1 = truth.center + cv::Point2d(rr * std::cos(ph), rr * std::sin(ph));
            cv::Vec3d ray;
            if (!truth.pixelToRay(u1, ray))
                continue;
            cv::Point2d u2;
            if (!truth.rayToPixel(R * (rng.uniform(1.0, 10.0) * ray) + t, u2))
                continue;
            // Perturbations: none, small noise, an outlier, or an exact duplicate of the previous match.
            switch (fdp.ConsumeIntegralInRange<int>(0, 7)) {
            case 0: u2 += cv::Point2d(rng.gaussian(1.0), rng.gaussian(1.0)); break;
            case 1: u2 = truth.center + cv::Point2d(rng.uniform(-rr, rr), rng.uniform(-rr, rr)); break;
            case 2:
                if (!p1.empty()) {
                    p1.push_back(p1.back());
                    p2.push_back(p2.back());
                    continue;
                }
                break;
            default: break;
            }
            p1.push_back(u1);
            p2.push_back(u2);
        }
    } else {
        const cv::Point2d c(anyDouble(fdp), anyDouble(fdp));
        const double radius = anyDouble(fdp), fov = anyDouble(fdp);
        try {
            cam0 = cv::omni::OmniCamera::fromViewField(c, radius, fov);
        } catch (const cv::Exception&) {
            // an invalid prior: still call the estimator with it (it must refuse it with an exception)
            cam0.center = c;
            cam0.radius = radius;
            cam0.fov = fov;
        }
        const int n = fdp.ConsumeIntegralInRange<int>(0, 64);
        for (int k = 0; k < n; ++k) {
            p1.emplace_back(anyDouble(fdp), anyDouble(fdp));
            p2.emplace_back(anyDouble(fdp), anyDouble(fdp));
        }
    }

    const double threshold = fdp.ConsumeBool() ? 1.0 : anyDouble(fdp);
    const double prob = fdp.ConsumeBool() ? 0.99 : anyDouble(fdp);
    const int maxIters = fdp.ConsumeIntegralInRange<int>(-1, 60);  // bounded: each input must stay fast
    cv::omni::OmniEssentialParams params;
    params.seed = fdp.ConsumeIntegral<uint8_t>();
    params.pretest9 = fdp.ConsumeBool();
    params.refine = fdp.ConsumeBool();
    params.localOptimization = fdp.ConsumeBool();
    params.relinearizeIters = fdp.ConsumeIntegralInRange<int>(-1, 6);
    if (fdp.ConsumeBool()) {  // PROSAC scores, sometimes of the wrong count
        const long count = std::max(0L, static_cast<long>(p1.size()) + fdp.ConsumeIntegralInRange<int>(-1, 1));
        for (long k = 0; k < count; ++k)
            params.matchScores.push_back(fdp.remaining_bytes() ? anyDouble(fdp) : 1.0);
    }
    // Last, so that the inputs of the corpus keep their meaning: the field-of-view prior (any value, NaN included).
    if (fdp.remaining_bytes() && fdp.ConsumeBool())
        params.fovPriorSigma = fdp.ConsumeBool() ? -1.0 : anyDouble(fdp);
    if (fdp.remaining_bytes() && fdp.ConsumeBool()) // and its test against the correspondences
        params.fovPriorCheck = fdp.ConsumeBool() ? 0.0 : anyDouble(fdp);

    cv::omni::OmniCamera cam;
    cv::Mat E, mask;
    try {
        // float32 input too, as users pass it
        if (mode & 0x40) {
            cv::Mat f1, f2;
            cv::Mat(p1).convertTo(f1, CV_32F);
            cv::Mat(p2).convertTo(f2, CV_32F);
            E = cv::omni::findOmniEssential(f1, f2, cam0, cam, method, prob, threshold, maxIters, mask, params);
        } else {
            E = cv::omni::findOmniEssential(p1, p2, cam0, cam, method, prob, threshold, maxIters, mask, params);
        }
    } catch (const cv::Exception&) {
        return 0;
    }
    const int n = static_cast<int>(p1.size());
    FUZZ_CHECK(mask.total() == size_t(n) && mask.type() == CV_8U, "mask is N x 1 CV_8U");
    for (int k = 0; k < n; ++k)
        FUZZ_CHECK(mask.at<uchar>(k) <= 1, "mask values are 0/1");
    if (E.empty()) {
        FUZZ_CHECK(cv::countNonZero(mask) == 0, "no model: empty mask");
        return 0;
    }
    FUZZ_CHECK(E.rows == 3 && E.cols == 3 && E.type() == CV_64F, "E is 3x3 CV_64F");
    FUZZ_CHECK(cvomni_fuzz::allFinite(E), "E is finite");
    FUZZ_CHECK(std::isfinite(cam.a) && std::isfinite(cam.b) && std::isfinite(cam.fov), "camera is finite");
    try {
        cam.validate();
    } catch (const cv::Exception& e) {
        std::fprintf(stderr, "%s\n", e.what());
        FUZZ_CHECK(false, "the returned camera is valid");
    }

    cv::Mat R, t, poseMask = mask.clone();
    int good = -1;
    try {
        good = cv::omni::recoverOmniPose(E, p1, p2, cam, R, t, poseMask);
    } catch (const cv::Exception&) {
        return 0;
    }
    FUZZ_CHECK(good >= 0 && good <= n, "inlier count in [0, N]");
    FUZZ_CHECK(R.rows == 3 && R.cols == 3 && t.total() == 3, "R 3x3, t 3x1");
    FUZZ_CHECK(cvomni_fuzz::allFinite(R) && cvomni_fuzz::allFinite(t), "R, t finite");
    FUZZ_CHECK(cv::norm(R.t() * R, cv::Mat::eye(3, 3, CV_64F), cv::NORM_INF) < 1e-6, "R orthonormal");
    FUZZ_CHECK(cv::determinant(R) > 0, "R is a rotation");
    FUZZ_CHECK(std::fabs(cv::norm(t) - 1.0) < 1e-6, "|t| = 1");

    // The motion model of the estimate, as calibrateSequence asks for it.
    cv::omni::OmniMotionSelection sel;
    try {
        sel = cv::omni::selectOmniMotion(E, p1, p2, cam, threshold, mask);
    } catch (const cv::Exception&) {
        return 0;
    }
    FUZZ_CHECK(sel.motion == cv::omni::OMNI_MOTION_GENERAL || sel.motion == cv::omni::OMNI_MOTION_ROTATION ||
                   sel.motion == cv::omni::OMNI_MOTION_PLANAR,
               "motion is one of the three");
    if (!(std::isfinite(sel.gricE) && std::isfinite(sel.gricH) && std::isfinite(sel.gricR)))
        std::fprintf(stderr, "GRIC E %g H %g R %g, sigma %g, threshold %g, %d points, inliers %d %d %d; camera a %.17g "
                     "b %.17g radius %g scale %g\n", sel.gricE, sel.gricH, sel.gricR, sel.sigma, threshold,
                     sel.numPoints, sel.inliersE, sel.inliersH, sel.inliersR, cam.a, cam.b, cam.radius, cam.scale);
    FUZZ_CHECK(std::isfinite(sel.gricE) && std::isfinite(sel.gricH) && std::isfinite(sel.gricR), "GRICs finite");
    FUZZ_CHECK(sel.sigma >= threshold / 10 * (1 - 1e-12) && sel.sigma <= threshold * (1 + 1e-12),
               "sigma in [threshold / 10, threshold]");
    FUZZ_CHECK(sel.numPoints >= 8 && sel.numPoints <= n, "8 <= numPoints <= N");
    FUZZ_CHECK(sel.inliersE <= sel.numPoints && sel.inliersH <= sel.numPoints && sel.inliersR <= sel.numPoints,
               "inliers <= numPoints");
    FUZZ_CHECK(cvomni_fuzz::allFinite(cv::Mat(sel.H)) && cvomni_fuzz::allFinite(cv::Mat(sel.R)), "H, R finite");
    FUZZ_CHECK(cv::norm(sel.R.t() * sel.R - cv::Matx33d::eye(), cv::NORM_INF) < 1e-6 && cv::determinant(sel.R) > 0,
               "R is a rotation");
    for (const cv::omni::OmniCamera* c : {&sel.cameraH, &sel.cameraR}) {
        try {
            c->validate();
        } catch (const cv::Exception& e) {
            std::fprintf(stderr, "%s\n", e.what());
            FUZZ_CHECK(false, "the lenses of H and R are valid cameras");
        }
    }
    return 0;
}
