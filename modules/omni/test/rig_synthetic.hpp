// Synthetic rigs for the rig calibration tests and benchmark: ring4 (four 220-degree cameras turned by 90 degrees about
// the vertical, 0.08 m from the centre, looking outwards) and dual (two 200-degree lenses back to back, 0.03 m apart),
// each camera with its own lens (division, ds or eucm of typical parameters, or another model converted from the
// division lens), moving through a room of points; the
// matches of every camera over consecutive frames and of every two cameras at one instant, with Gaussian pixel noise
// and outliers. Generated with the public OmniCamera, convertCamera and buildTracks-free geometry only.
#ifndef OMNI_TEST_RIG_SYNTHETIC_HPP
#define OMNI_TEST_RIG_SYNTHETIC_HPP

#include "opencv2/omni/camera.hpp"
#include "opencv2/omni/lens.hpp"
#include "opencv2/omni/rig.hpp"
#include "random_draws.hpp"

#include <opencv2/calib3d.hpp>

#include <cmath>
#include <map>
#include <string>
#include <vector>

namespace omni_test {

struct SyntheticRig {
    std::vector<cv::omni::RigCamera> cameras; // view fields only (the lens to be estimated)
    std::vector<cv::omni::OmniCamera> truth;  // the true lenses
    std::vector<cv::Matx33d> R_cr;            // true extrinsics, camera 0 the rig frame
    std::vector<cv::Vec3d> t_cr;
    std::vector<cv::Matx33d> R_rw;            // true rig poses
    std::vector<cv::Vec3d> t_rw;
    std::vector<cv::omni::RigPair> pairs;
    double baseline = 0;                      // true distance between cameras 0 and 1
};

struct RigSpec {
    std::string layout = "ring4"; // "ring4" or "dual"
    int frames = 1;
    std::vector<std::string> models;  // per camera: "division" (default) or a model to convert the division lens into
    double sigma = 0.5;               // pixel noise
    double outlierRatio = 0.05;
    int numPoints = 2000;
    uint64_t seed = 1;
    int size = 800;                   // square images
    /** "general": steps of about 0.25 m, turning and tilting by up to 15 degrees; "u-shape": steps of 0.1 m along the
    body's z axis (the dual's optical axes: a translation that leaves the lens undetermined), turning by 90 degrees
    about the vertical before every even frame. */
    std::string motion = "general";
};

/** The camera of the rig looking along `axis` (rig body frame, y down) from centre C: X_cam = R X_body + t. */
inline void bodyPose(const cv::Vec3d& axis, const cv::Vec3d& C, cv::Matx33d& R, cv::Vec3d& t)
{
    const cv::Vec3d z = cv::normalize(axis);
    cv::Vec3d y = cv::normalize(cv::Vec3d(0, 1, 0) - z * z[1]);
    const cv::Vec3d x = y.cross(z);
    R = cv::Matx33d(x[0], x[1], x[2], y[0], y[1], y[2], z[0], z[1], z[2]);
    t = -(R * C);
}

inline double rotationAngleDeg(const cv::Matx33d& A, const cv::Matx33d& B)
{
    cv::Vec3d w;
    cv::Rodrigues(cv::Matx33d(A * B.t()), w);
    return cv::norm(w) * 180.0 / CV_PI;
}

inline double angleDeg(const cv::Vec3d& a, const cv::Vec3d& b)
{
    return std::atan2(cv::norm(a.cross(b)), a.dot(b)) * 180.0 / CV_PI;
}

inline SyntheticRig makeRig(const RigSpec& spec)
{
    using namespace cv;
    RNG rng(spec.seed);
    SyntheticRig rig;
    const bool ring = spec.layout == "ring4";
    const int C = ring ? 4 : 2;
    const double fov = ring ? 220.0 : 200.0;
    // Body poses of the cameras.
    std::vector<Matx33d> Rb(C);
    std::vector<Vec3d> tb(C);
    for (int c = 0; c < C; ++c) {
        const double phi = ring ? c * CV_PI / 2 : c * CV_PI;
        const Vec3d d(std::sin(phi), 0, std::cos(phi));
        bodyPose(d, (ring ? 0.08 : 0.015) * d, Rb[c], tb[c]);
    }
    // Camera 0 is the rig frame.
    for (int c = 0; c < C; ++c) {
        rig.R_cr.push_back(Rb[c] * Rb[0].t());
        rig.t_cr.push_back(tb[c] - rig.R_cr.back() * tb[0]);
    }
    rig.baseline = norm(rig.R_cr[1].t() * rig.t_cr[1]);
    // Lenses: b R^2 = -0.12, centres a little off the image centre, converted into the asked model.
    const int S = spec.size;
    for (int c = 0; c < C; ++c) {
        const double radius = 0.46 * S, R = radius / 1000.0;
        const Point2d centre(0.5 * S + 1.5 * c - 2, 0.5 * S - 1.0 * c + 1);
        omni::OmniCamera div = omni::OmniCamera::fromFieldOfView(centre, radius, fov, -0.12 / (R * R));
        div.width = S;
        div.height = S;
        const std::string model = c < static_cast<int>(spec.models.size()) ? spec.models[c] : "division";
        omni::OmniCamera lens = div;
        if (model == "ds" || model == "eucm") {
            // A lens of the model's own kind (ds: xi -0.2, alpha 0.6; eucm: alpha 0.6, beta 1.1, as fitted to real
            // wide lenses), its focal length such that the view field's rim sees fov / 2.
            std::vector<double> p = model == "ds" ? std::vector<double>{1000, 1000, centre.x, centre.y, -0.2, 0.6}
                                                  : std::vector<double>{1000, 1000, centre.x, centre.y, 0.6, 1.1};
            const double th = 0.5 * fov * CV_PI / 180.0;
            Point2d u;
            omni::OmniCamera::fromModel(model, p, S, S, 50, -1).rayToPixel(Vec3d(std::sin(th), 0, std::cos(th)), u);
            p[0] = p[1] = 1000 * radius / (u.x - centre.x);
            lens = omni::OmniCamera::fromModel(model, p, S, S, radius, -1);
        } else if (model != "division") {
            omni::convertCamera(div, model, lens);
        }
        rig.truth.push_back(lens);
        omni::RigCamera rc;
        rc.name = format("cam%d", c);
        rc.camera = omni::OmniCamera::fromViewField(centre, radius, fov);
        rc.camera.width = S;
        rc.camera.height = S;
        rig.cameras.push_back(rc);
    }
    // A room around the rig: the box [-4, 4] x [-1.5, 1.5] x [-4, 4] m (y down), three in four points on its faces.
    std::vector<Vec3d> world;
    for (int k = 0; k < spec.numPoints; ++k) {
        Vec3d X = omni_test::uniformVec3(rng, {-4.0, -1.5, -4.0}, {4.0, 1.5, 4.0});
        if (k % 4 != 0) {
            const int face = rng.uniform(0, 6);
            const double lim[3] = {4.0, 1.5, 4.0};
            X[face / 2] = face % 2 ? lim[face / 2] : -lim[face / 2];
        }
        world.push_back(X);
    }
    // The motion of the body.
    Matx33d Rbw = Matx33d::eye();
    Vec3d Cb(0, 0, 0);
    for (int f = 0; f < spec.frames; ++f) {
        const double d2r = CV_PI / 180.0;
        if (spec.motion == "u-shape") {
            if (f > 0) {
                if (f % 2 == 0) { // a 90-degree turn about the vertical, then the step
                    Matx33d T;
                    Rodrigues(Vec3d(0, 90 * d2r, 0), T);
                    Rbw = T * Rbw;
                }
                Cb += Rbw.t() * Vec3d(0, 0, 0.1); // along the body's z axis
            }
        } else {
            const Vec3d w(8 * d2r * std::sin(0.9 * f + 0.3), 15 * d2r * std::sin(0.6 * f),
                          6 * d2r * std::sin(0.5 * f + 1));
            Rodrigues(w, Rbw);
            Cb = Vec3d(0.25 * f - 0.5, 0.1 * std::sin(1.3 * f), 0.15 * std::cos(0.8 * f));
        }
        const Vec3d tbw = -(Rbw * Cb);
        // X_rig = X_cam0 = Rb0 (Rbw X + tbw) + tb0
        rig.R_rw.push_back(Rb[0] * Rbw);
        rig.t_rw.push_back(Rb[0] * tbw + tb[0]);
    }
    // One noisy observation per (camera, frame, point) inside the view field.
    std::vector<std::vector<std::map<int, Point2d>>> seen(C, std::vector<std::map<int, Point2d>>(spec.frames));
    for (int f = 0; f < spec.frames; ++f)
        for (int c = 0; c < C; ++c) {
            const omni::OmniCamera& lens = rig.truth[c];
            const omni::OmniCamera& v = rig.cameras[c].camera;
            for (size_t i = 0; i < world.size(); ++i) {
                const Vec3d Xc = rig.R_cr[c] * (rig.R_rw[f] * world[i] + rig.t_rw[f]) + rig.t_cr[c];
                if (norm(Xc) < 0.3)
                    continue;
                Point2d u;
                if (!lens.rayToPixel(Xc, u) || norm(u - v.center) > v.radius - 1.0)
                    continue;
                seen[c][f][static_cast<int>(i)] = u + omni_test::gaussianPoint(rng, spec.sigma);
            }
        }
    auto addPair = [&](int c1, int f1, int c2, int f2) {
        omni::RigPair p;
        p.camera1 = c1;
        p.frame1 = f1;
        p.camera2 = c2;
        p.frame2 = f2;
        std::vector<Point2d> a, b;
        for (const auto& o : seen[c1][f1]) {
            auto it = seen[c2][f2].find(o.first);
            if (it == seen[c2][f2].end())
                continue;
            a.push_back(o.second);
            if (rng.uniform(0.0, 1.0) < spec.outlierRatio) {
                const omni::OmniCamera& v = rig.cameras[c2].camera;
                const double r = v.radius * std::sqrt(rng.uniform(0.0, 0.95)), phi = rng.uniform(0.0, 2 * CV_PI);
                b.push_back(v.center + Point2d(r * std::cos(phi), r * std::sin(phi)));
            } else {
                b.push_back(it->second);
            }
        }
        if (a.size() < 20)
            return;
        Mat(a).reshape(1).copyTo(p.points1);
        Mat(b).reshape(1).copyTo(p.points2);
        rig.pairs.push_back(p);
    };
    for (int f = 0; f < spec.frames; ++f)
        for (int c1 = 0; c1 < C; ++c1) {
            if (f + 1 < spec.frames)
                addPair(c1, f, c1, f + 1);
            for (int c2 = c1 + 1; c2 < C; ++c2)
                addPair(c1, f, c2, f);
        }
    return rig;
}

} // namespace omni_test

#endif
