// The cost of bundleAdjustOmni against one plain Ceres solve of the same observations from the same start (the
// anchor), and its growth with the number of frames.
//
// The observations: a 512 px, 190-degree division lens (b R^2 = -0.15) on a turntable, 10 degrees a frame, in a room
// of 1000 points; each point is tracked over windows of up to 6 consecutive frames (the tracks of chained pairwise
// matches break), 0.5 px noise, 3 % of the observations moved anywhere in the view field (outliers). The start: the
// prior's equidistant lens, 3 degrees of view angle off (b = 0), the poses 1 degree and 3 cm off. The adjustment runs
// as omni_calibrate runs it (threshold 3 px, the 190-degree prior of 1 degree, one thread unless --threads).
//
//   perf_bundle_adjustment_scale                 the table: frames 8, 24, 96 (median of --runs, default 3)
//   perf_bundle_adjustment_scale --frames 24 --only ba|anchor [--threads N]   one run, for timing the process
//
// A program, not a test: docs/benchmarks.md quotes it.
#include <opencv2/omni.hpp>

#include "adjustment/reprojection_error.hpp"
#include "adjustment/robust_triangulation.hpp"
#include "ceres_logging.hpp"
#include "triangulation.hpp"
#include "../test/random_draws.hpp"

#include <opencv2/calib3d.hpp>

#include <ceres/ceres.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

using namespace cv;
using namespace cv::omni;
namespace od = cv::omni::detail;

namespace {

const int kWindow = 6;        // frames a track spans at most
const double kStepDeg = 10.0; // turntable step
const double kFov = 190.0;

struct Data {
    OmniCamera truth, start;
    Mat frames, tracks, pixels;
    std::vector<Matx33d> R, R0;
    std::vector<Vec3d> t, t0;
};

void lookAlong(const Vec3d& dir, const Vec3d& C, Matx33d& R, Vec3d& t)
{
    const Vec3d z = normalize(dir), x = normalize(Vec3d(0, 1, 0).cross(z)), y = z.cross(x);
    R = Matx33d(x[0], x[1], x[2], y[0], y[1], y[2], z[0], z[1], z[2]);
    t = -(R * C);
}

Data makeData(int frames, uint64_t seed)
{
    Data d;
    const double R = 245.0 / 1000.0;
    d.truth = OmniCamera::fromFieldOfView(Point2d(256, 256), 245.0, kFov, -0.15 / (R * R));
    d.truth.width = d.truth.height = 512;
    d.start = OmniCamera::fromViewField(d.truth.center, d.truth.radius, kFov + 3.0);
    d.start.width = d.start.height = 512;
    RNG rng(seed);
    std::vector<Vec3d> world;
    for (int k = 0; k < 1000; ++k) {
        Vec3d X = omni_test::uniformVec3(rng, {-4.0, -1.5, -4.0}, {4.0, 1.5, 4.0});
        const int face = rng.uniform(0, 6);
        const double lim[3] = {4.0, 1.5, 4.0};
        X[face / 2] = face % 2 ? lim[face / 2] : -lim[face / 2];
        world.push_back(X);
    }
    std::vector<int> offset(world.size());
    for (int& o : offset)
        o = rng.uniform(0, kWindow);
    for (int f = 0; f < frames; ++f) {
        const double phi = f * kStepDeg * CV_PI / 180.0;
        const Vec3d dir(std::sin(phi), 0, std::cos(phi));
        Matx33d Rf;
        Vec3d tf;
        lookAlong(dir, 0.5 * dir, Rf, tf);
        d.R.push_back(Rf);
        d.t.push_back(tf);
    }
    std::vector<int> fr, tr;
    std::vector<Point2d> px;
    for (int f = 0; f < frames; ++f)
        for (size_t i = 0; i < world.size(); ++i) {
            const Vec3d Xc = d.R[f] * world[i] + d.t[f];
            Point2d u;
            if (norm(Xc) < 0.3 || !d.truth.rayToPixel(Xc, u) || norm(u - d.truth.center) > d.truth.radius - 1.0)
                continue;
            if (rng.uniform(0.0, 1.0) < 0.03) {
                const double rr = (d.truth.radius - 1.0) * std::sqrt(rng.uniform(0.0, 1.0)), ph = rng.uniform(0.0, 6.3);
                u = d.truth.center + Point2d(rr * std::cos(ph), rr * std::sin(ph));
            } else {
                u += omni_test::gaussianPoint(rng, 0.5);
            }
            fr.push_back(f);
            tr.push_back(static_cast<int>(i) + static_cast<int>(world.size()) * ((f + offset[i]) / kWindow));
            px.push_back(u);
        }
    // Track ids 0 .. n-1.
    std::map<int, int> ids;
    for (int& t : tr)
        t = ids.emplace(t, static_cast<int>(ids.size())).first->second;
    Mat(fr, true).copyTo(d.frames);
    Mat(tr, true).copyTo(d.tracks);
    Mat(px, true).reshape(1).copyTo(d.pixels);
    d.R0 = d.R;
    d.t0 = d.t;
    for (int k = 1; k < frames; ++k) {
        const Vec3d w = normalize(omni_test::gaussianVec3(rng, 1)) * (CV_PI / 180);
        const Vec3d C = -(d.R[k].t() * d.t[k]) + omni_test::gaussianVec3(rng, 0.03);
        Matx33d Rw;
        Rodrigues(w, Rw);
        d.R0[k] = Rw * d.R[k];
        d.t0[k] = -(d.R0[k] * C);
    }
    return d;
}

BundleOptions adjustmentParams(int threads)
{
    BundleOptions p;
    p.threshold = 3.0;
    p.fovPrior = kFov;
    p.fovPriorSigma = 1.0;
    p.numThreads = threads;
    return p;
}

/** The anchor: the tracks triangulated from the start as the adjustment's first step does, then one Ceres solve of
their observations (lens, poses, points; the Huber loss; the view-angle prior; the adjustment's gauge), with Ceres'
default options (at most 50 iterations, relative function tolerance 1e-6) and its sparse Schur solver. Returns the solve's
iterations; rms: the final RMS error of the observations within 3 px. */
int anchorSolve(const Data& d, int threads, double& rms)
{
    const int K = d.frames.rows, F = static_cast<int>(d.R0.size());
    int numTracks = 0;
    for (int k = 0; k < K; ++k)
        numTracks = std::max(numTracks, d.tracks.at<int>(k) + 1);
    std::vector<std::vector<int>> obsOf(numTracks);
    for (int k = 0; k < K; ++k)
        obsOf[d.tracks.at<int>(k)].push_back(k);
    // The gauge of the adjustment: frame 0 is the world, rotations as angle-axis, centres C.
    std::vector<Vec3d> rot(F), C(F);
    for (int f = 0; f < F; ++f) {
        const Matx33d Rf = d.R0[f] * d.R0[0].t();
        const Vec3d tf = d.t0[f] - Rf * d.t0[0];
        Rodrigues(Rf, rot[f]);
        C[f] = -(Rf.t() * tf);
    }
    std::vector<Matx33d> Rm(F);
    std::vector<Vec3d> tm(F);
    for (int f = 0; f < F; ++f) {
        Rodrigues(rot[f], Rm[f]);
        tm[f] = -(Rm[f] * C[f]);
    }
    // The adjustment's first step: each track triangulated robustly (its worst observations dropped while beyond 8 x
    // the threshold, 24 px), kept with 3 or more observations and 0.5 degrees of parallax.
    double lens[2] = {d.start.a, d.start.b}, centre[2] = {d.start.center.x, d.start.center.y};
    const Matx22d Ainv = d.start.affine.inv();
    auto pixelOf = [&](int k) { return Point2d(d.pixels.at<double>(k, 0), d.pixels.at<double>(k, 1)); };
    std::vector<Vec4d> X(numTracks);
    std::vector<uchar> has(numTracks, 0);
    std::vector<std::vector<int>> kept(numTracks);
    for (int t = 0; t < numTracks; ++t) {
        auto rayOf = [&](int k, Vec3d& m) { return d.start.pixelToRay(pixelOf(k), m); };
        auto poseOf = [&](int k, Matx33d& Rk, Vec3d& tk) {
            Rk = Rm[d.frames.at<int>(k)];
            tk = tm[d.frames.at<int>(k)];
        };
        auto errorOf = [&](int k, const Vec4d& Xk) {
            const int f = d.frames.at<int>(k);
            double res[2];
            od::ReprojectionError e(pixelOf(k), Ainv, d.start.scale);
            return e(rot[f].val, C[f].val, Xk.val, lens, centre, res) ? std::hypot(res[0], res[1]) : -1.0;
        };
        has[t] = od::triangulateTrack(obsOf[t], rayOf, poseOf, errorOf, 24.0, 0.5 * CV_PI / 180, X[t], kept[t]) &&
                 kept[t].size() >= 3;
    }
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    ceres::HuberLoss loss(1.0);
    ceres::SphereManifold<4> sphere4;
    ceres::SphereManifold<3> sphere3;
    std::vector<int> used;
    for (int t = 0; t < numTracks; ++t)
        for (int k : has[t] ? kept[t] : std::vector<int>()) {
            const int f = d.frames.at<int>(k);
            problem.AddResidualBlock(new ceres::AutoDiffCostFunction<od::ReprojectionError, 2, 3, 3, 4, 2, 2>(
                                         new od::ReprojectionError(pixelOf(k), Ainv, d.start.scale)),
                                     &loss, rot[f].val, C[f].val, X[t].val, lens, centre);
            used.push_back(k);
        }
    for (int t = 0; t < numTracks; ++t)
        if (has[t] && problem.HasParameterBlock(X[t].val))
            problem.SetManifold(X[t].val, &sphere4);
    problem.SetParameterBlockConstant(rot[0].val);
    problem.SetParameterBlockConstant(C[0].val);
    problem.SetManifold(C[1].val, &sphere3);
    problem.SetParameterBlockConstant(centre);
    const double Rrim = d.start.radius / d.start.scale;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<od::FovPriorError, 1, 2>(new od::FovPriorError(Rrim, kFov, 1.0)),
                             nullptr, lens);
    ceres::Solver::Options so; // Ceres' defaults, with the sparse Schur solver
    so.linear_solver_type = ceres::SPARSE_SCHUR;
    so.num_threads = threads;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary sum;
    od::quietUninitialisedGlog();
    ceres::Solve(so, &problem, &sum);
    double ss = 0;
    int n = 0;
    for (int k : used) {
        const int t = d.tracks.at<int>(k), f = d.frames.at<int>(k);
        double res[2];
        od::ReprojectionError e(Point2d(d.pixels.at<double>(k, 0), d.pixels.at<double>(k, 1)), Ainv, d.start.scale);
        if (e(rot[f].val, C[f].val, X[t].val, lens, centre, res) && std::hypot(res[0], res[1]) < 3.0) {
            ss += res[0] * res[0] + res[1] * res[1];
            ++n;
        }
    }
    rms = n ? std::sqrt(ss / n) : 0;
    return static_cast<int>(sum.iterations.size());
}

double seconds(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/** The largest ray-angle error (degrees) of camera c over the true lens's view field. */
double lensError(const Data& d, const OmniCamera& c) { return maxRayAngleBetween(d.truth, c); }

} // namespace

int main(int argc, char** argv)
{
    int onlyFrames = 0, threads = 1, runs = 3;
    std::string only;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!std::strcmp(argv[i], "--frames"))
            onlyFrames = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--only"))
            only = argv[i + 1];
        else if (!std::strcmp(argv[i], "--threads"))
            threads = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--runs"))
            runs = std::atoi(argv[i + 1]);
        else {
            std::fprintf(stderr, "usage: %s [--frames N --only ba|anchor] [--threads N] [--runs N]\n", argv[0]);
            return 2;
        }
    }
    if (!only.empty()) {
        if (onlyFrames < 3 || (only != "ba" && only != "anchor")) {
            std::fprintf(stderr, "--only ba|anchor needs --frames N (N >= 3)\n");
            return 2;
        }
        const Data d = makeData(onlyFrames, 7);
        const auto t0 = std::chrono::steady_clock::now();
        if (only == "ba") {
            const BundleAdjustmentResult r =
                bundleAdjustOmni(d.frames, d.tracks, d.pixels, d.start, d.R0, d.t0, adjustmentParams(threads));
            std::printf("ba %d frames, %d observations: %.3f s, %d iterations, RMS %.3f px, lens error %.4f deg, "
                        "fov std %.4f deg\n", onlyFrames, d.frames.rows, seconds(t0), r.iterations, r.finalRms,
                        lensError(d, r.camera), r.fovStdDev);
        } else {
            double rms = 0;
            const int it = anchorSolve(d, threads, rms);
            std::printf("anchor %d frames, %d observations: %.3f s, %d iterations, RMS %.3f px\n", onlyFrames,
                        d.frames.rows, seconds(t0), it, rms);
        }
        return 0;
    }
    std::printf("| frames | observations | adjustment (s) | anchor (s) | adjustment / anchor | adjustment s per 10^4 "
                "observations | iterations (adjustment, anchor) | lens error (deg) | final RMS (px) |\n"
                "|---|---|---|---|---|---|---|---|---|\n");
    for (int frames : {8, 24, 96}) {
        const Data d = makeData(frames, 7);
        std::vector<double> tb, ta;
        BundleAdjustmentResult r;
        int itA = 0;
        double rmsA = 0;
        for (int k = 0; k < runs; ++k) {
            auto t0 = std::chrono::steady_clock::now();
            r = bundleAdjustOmni(d.frames, d.tracks, d.pixels, d.start, d.R0, d.t0, adjustmentParams(threads));
            tb.push_back(seconds(t0));
            t0 = std::chrono::steady_clock::now();
            itA = anchorSolve(d, threads, rmsA);
            ta.push_back(seconds(t0));
        }
        std::sort(tb.begin(), tb.end());
        std::sort(ta.begin(), ta.end());
        const double b = tb[runs / 2], a = ta[runs / 2];
        std::printf("| %d | %d | %.2f | %.2f | %.2f | %.2f | %d, %d | %.4f | %.3f |\n", frames, d.frames.rows, b, a,
                    b / a, b / (d.frames.rows / 1e4), r.iterations, itA, lensError(d, r.camera), r.finalRms);
        std::fflush(stdout);
    }
    return 0;
}
