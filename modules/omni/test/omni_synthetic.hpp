// Synthetic two-view correspondences of an omnidirectional camera for the estimator tests and benchmarks:
// image points spread over the whole view field (theta up to theta_m, past 90 degrees), a random rigid
// motion, Gaussian pixel noise and uniform outliers. Generated with the public OmniCamera only.
#ifndef OMNI_TEST_OMNI_SYNTHETIC_HPP
#define OMNI_TEST_OMNI_SYNTHETIC_HPP

#include "opencv2/omni/camera.hpp"
#include "random_draws.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace omni_test {

struct TwoViews {
    cv::omni::OmniCamera camera;
    cv::Matx33d R;               // X2 = R X1 + t
    cv::Vec3d t;                 // unit
    std::vector<cv::Point2d> x1, x2;
    std::vector<uchar> inlier;   // 1 for true correspondences
};

inline cv::Matx33d rotationFromAxisAngle(const cv::Vec3d& w)
{
    const double th = cv::norm(w);
    const cv::Matx33d K(0, -w[2], w[1], w[2], 0, -w[0], -w[1], w[0], 0);
    if (th < 1e-15)
        return cv::Matx33d::eye();
    return cv::Matx33d::eye() + (std::sin(th) / th) * K + ((1 - std::cos(th)) / (th * th)) * (K * K);
}

inline double rotationAngleDeg(const cv::Matx33d& A, const cv::Matx33d& B)
{
    const cv::Matx33d D = A * B.t();
    const double c = std::max(-1.0, std::min(1.0, 0.5 * (cv::trace(D) - 1.0)));
    return std::acos(c) * 180.0 / CV_PI;
}

inline double angleDeg(const cv::Vec3d& u, const cv::Vec3d& v)
{
    return std::atan2(cv::norm(u.cross(v)), u.dot(v)) * 180.0 / CV_PI;
}

/** n correspondences, a fraction outlierRatio of them outliers, noise sigma pixels (both views).
rotationDeg: angle of the random rotation. Image points of view 1 are uniform over the view-field disk
(so half of them past theta_m / sqrt 2), points of view 2 must fall inside its view field too. */
inline TwoViews makeTwoViews(const cv::omni::OmniCamera& cam, int n, double outlierRatio, double sigma,
                             uint64_t seed, double rotationDeg = 20.0)
{
    cv::RNG rng(seed);
    TwoViews d;
    d.camera = cam;
    cv::Vec3d axis = omni_test::gaussianVec3(rng, 1);
    axis = cv::normalize(axis);
    d.R = rotationFromAxisAngle(axis * (rotationDeg * CV_PI / 180.0));
    d.t = cv::normalize(omni_test::gaussianVec3(rng, 1));
    const int nOut = static_cast<int>(std::lround(outlierRatio * n));
    auto inDisk = [&](double margin) {
        const double rr = (cam.radius - margin) * std::sqrt(rng.uniform(0.0, 1.0));
        const double ph = rng.uniform(0.0, 2 * CV_PI);
        return cam.center + cv::Point2d(rr * std::cos(ph), rr * std::sin(ph));
    };
    int tries = 0;
    while (static_cast<int>(d.x1.size()) < n - nOut && tries++ < 100 * n) {
        const cv::Point2d u1 = inDisk(1.0);
        cv::Vec3d p;
        if (!cam.pixelToRay(u1, p))
            continue;
        const double depth = rng.uniform(2.0, 8.0);
        const cv::Vec3d X2 = d.R * (depth * p) + d.t;
        cv::Point2d u2;
        if (!cam.rayToPixel(X2, u2) || cv::norm(u2 - cam.center) > cam.radius - 1.0)
            continue;
        d.x1.push_back(u1 + omni_test::gaussianPoint(rng, sigma));
        d.x2.push_back(u2 + omni_test::gaussianPoint(rng, sigma));
        d.inlier.push_back(1);
    }
    for (int k = 0; k < nOut; ++k) {
        d.x1.push_back(inDisk(1.0));
        d.x2.push_back(inDisk(1.0));
        d.inlier.push_back(0);
    }
    // Shuffle so that outliers are not at the end.
    for (int i = static_cast<int>(d.x1.size()) - 1; i > 0; --i) {
        const int j = rng.uniform(0, i + 1);
        std::swap(d.x1[i], d.x1[j]);
        std::swap(d.x2[i], d.x2[j]);
        std::swap(d.inlier[i], d.inlier[j]);
    }
    return d;
}

/** Largest and median angle (degrees) between the rays of two lenses over the view field (radii 0..radius). */
inline void rayAngleErrorDeg(const cv::omni::OmniCamera& est, const cv::omni::OmniCamera& truth, double& maxErr,
                             double& medianErr)
{
    std::vector<double> errs;
    for (int k = 1; k <= 100; ++k) {
        const double r = truth.radius * k / 100.0;
        errs.push_back(std::abs(est.theta(r) - truth.theta(r)) * 180.0 / CV_PI);
    }
    maxErr = *std::max_element(errs.begin(), errs.end());
    std::nth_element(errs.begin(), errs.begin() + errs.size() / 2, errs.end());
    medianErr = errs[errs.size() / 2];
}

} // namespace omni_test

#endif
