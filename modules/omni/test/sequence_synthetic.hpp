// Synthetic sequences of one omnidirectional camera for the sequence and bundle adjustment tests: points in a
// room-sized box seen from a camera on a turntable-like circle or on a forward path, consecutive-pair
// correspondences with Gaussian pixel noise (one noisy observation per frame and point, shared by the pairs,
// as a tracker gives) and outliers. Generated with the public OmniCamera only.
#ifndef OMNI_TEST_SEQUENCE_SYNTHETIC_HPP
#define OMNI_TEST_SEQUENCE_SYNTHETIC_HPP

#include "opencv2/omni/camera.hpp"
#include "random_draws.hpp"

#include <opencv2/calib3d.hpp>

#include <cmath>
#include <map>
#include <vector>

namespace omni_test {

enum class Motion { Turntable, Forward, General };

struct Sequence {
    cv::omni::OmniCamera camera;
    std::vector<cv::Matx33d> R_cw;       // X_cam = R_cw X_world + t_cw
    std::vector<cv::Vec3d> t_cw;
    std::vector<cv::Mat> points1, points2; // pair k: frame k -> frame k + 1, N_k x 2 CV_64F
    std::vector<std::vector<uchar>> inlier; // pair k: 1 for true correspondences
    std::vector<cv::Vec3d> world;
};

/** The 183-degree camera of the tests: radius 480 px, b R^2 = -0.15 (a lens that squeezes the periphery). */
inline cv::omni::OmniCamera sequenceCamera(double fov = 183.0)
{
    const double R = 0.48;
    return cv::omni::OmniCamera::fromFieldOfView(cv::Point2d(512, 512), 480, fov, -0.15 / (R * R));
}

/** Camera looking along `axis` (world), image y along world +y (down) as far as possible, at centre C. */
inline void lookAlong(const cv::Vec3d& axis, const cv::Vec3d& C, cv::Matx33d& R_cw, cv::Vec3d& t_cw)
{
    const cv::Vec3d z = cv::normalize(axis);
    cv::Vec3d y = cv::Vec3d(0, 1, 0) - z * z[1];
    y = cv::normalize(y);
    const cv::Vec3d x = y.cross(z);
    R_cw = cv::Matx33d(x[0], x[1], x[2], y[0], y[1], y[2], z[0], z[1], z[2]);
    t_cw = -(R_cw * C);
}

/** frames views; turntable: centre on a circle of radius circleRadius, the optical axis
horizontal and radial, turning with the table (stepDeg per frame); forward: along the optical axis (+z) with steps of 0.2, 0.3,
0.4 m in turn and a small yaw; general: on the circle like the turntable, with pan, tilt and roll of
up to 15 degrees about changing axes (rotations about one axis only leave the scale of theta weakly observed:
it trades against the rotation angle). Room: the box [-4, 4] x [-1.5, 1.5] x [-4, 4] m (y down), points on its walls
and inside. outlierRatio of every pair's matches get a random second point in the view field. */
inline Sequence makeSequence(Motion motion, int frames, double sigma, double outlierRatio, uint64_t seed,
                             int numPoints = 800, double fov = 183.0, double stepDeg = 10.0,
                             double circleRadius = 0.5)
{
    cv::RNG rng(seed);
    Sequence s;
    s.camera = sequenceCamera(fov);
    const cv::omni::OmniCamera& cam = s.camera;
    for (int k = 0; k < numPoints; ++k) {
        cv::Vec3d X = omni_test::uniformVec3(rng, {-4.0, -1.5, -4.0}, {4.0, 1.5, 4.0});
        if (k % 4 != 0) { // three in four on a wall, floor or ceiling
            const int face = rng.uniform(0, 6);
            const double lim[3] = {4.0, 1.5, 4.0};
            X[face / 2] = face % 2 ? lim[face / 2] : -lim[face / 2];
        }
        s.world.push_back(X);
    }
    double z = -1.2;
    for (int f = 0; f < frames; ++f) {
        cv::Matx33d R;
        cv::Vec3d t;
        if (motion == Motion::Turntable) {
            const double phi = f * stepDeg * CV_PI / 180.0;
            const cv::Vec3d dir(std::sin(phi), 0, std::cos(phi));
            lookAlong(dir, circleRadius * dir, R, t);
        } else if (motion == Motion::General) {
            // A hand-held-like path: on the circle, but also panning, tilting and rolling (up to 15 degrees).
            const double phi = f * stepDeg * CV_PI / 180.0;
            const cv::Vec3d dir(std::sin(phi), 0, std::cos(phi));
            lookAlong(dir, circleRadius * dir, R, t);
            const double d2r = CV_PI / 180.0;
            const cv::Vec3d w(15 * d2r * std::sin(0.7 * f), 12 * d2r * std::sin(0.5 * f + 0.5),
                              10 * d2r * std::sin(0.4 * f + 1));
            cv::Matx33d Rw;
            cv::Rodrigues(w, Rw);
            const cv::Vec3d C = -(R.t() * t);
            R = Rw * R;
            t = -(R * C);
        } else {
            const double yaw = 4.0 * std::sin(0.9 * f) * CV_PI / 180.0;
            lookAlong(cv::Vec3d(std::sin(yaw), 0.02 * std::cos(1.3 * f), std::cos(yaw)), cv::Vec3d(0.05 * std::sin(f), 0, z),
                      R, t);
            z += 0.2 + 0.1 * (f % 3);
        }
        s.R_cw.push_back(R);
        s.t_cw.push_back(t);
    }
    // One noisy observation per (frame, point) inside the view field.
    std::vector<std::map<int, cv::Point2d>> seen(frames);
    for (int f = 0; f < frames; ++f)
        for (int i = 0; i < numPoints; ++i) {
            const cv::Vec3d Xc = s.R_cw[f] * s.world[i] + s.t_cw[f];
            if (cv::norm(Xc) < 0.3)
                continue;
            cv::Point2d u;
            if (!cam.rayToPixel(Xc, u) || cv::norm(u - cam.center) > cam.radius - 1.0)
                continue;
            seen[f][i] = u + omni_test::gaussianPoint(rng, sigma);
        }
    for (int f = 0; f + 1 < frames; ++f) {
        std::vector<cv::Point2d> a, b;
        std::vector<uchar> in;
        for (const auto& o : seen[f]) {
            auto it = seen[f + 1].find(o.first);
            if (it == seen[f + 1].end())
                continue;
            a.push_back(o.second);
            if (rng.uniform(0.0, 1.0) < outlierRatio) {
                const double rr = (cam.radius - 1.0) * std::sqrt(rng.uniform(0.0, 1.0));
                const double ph = rng.uniform(0.0, 2 * CV_PI);
                b.push_back(cam.center + cv::Point2d(rr * std::cos(ph), rr * std::sin(ph)));
                in.push_back(0);
            } else {
                b.push_back(it->second);
                in.push_back(1);
            }
        }
        s.points1.push_back(cv::Mat(a, true).reshape(1));
        s.points2.push_back(cv::Mat(b, true).reshape(1));
        s.inlier.push_back(in);
    }
    return s;
}

/** The true relative motion of frames i -> j: X_j = R X_i + t (t not normalised). */
inline void relativeMotion(const Sequence& s, int i, int j, cv::Matx33d& R, cv::Vec3d& t)
{
    R = s.R_cw[j] * s.R_cw[i].t();
    t = s.t_cw[j] - R * s.t_cw[i];
}

} // namespace omni_test

#endif
