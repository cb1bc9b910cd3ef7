// calibrateRig's stages on a rendered rig (omni_render --rig), from the renderer's exact correspondences, against its
// ground truth: every pair's initial estimate, the initial lenses, the motions again, the initial poses, the
// adjustment from that start and from the true start, and calibrateRig itself.
//
//   perf_rig_stages RENDER_DIR [--per-pair N] [--noise PX] [--seed S] [--fov-sigma DEG] [--models m0,m1]
//                   [--true-lens-motions]   (also the pairs' motions through the true lenses)
#include "opencv2/omni/io.hpp"
#include "opencv2/omni/lens.hpp"
#include "opencv2/omni/rig.hpp"

#include "rig/rig_adjustment.hpp"
#include "rig/rig_initialisation.hpp"

#include "../test/rig_synthetic.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

using namespace cv;
using omni_test::angleDeg;
using omni_test::rotationAngleDeg;

namespace {

Matx33d mat33(const nlohmann::json& j)
{
    Matx33d R;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
            R(r, c) = j[r][c].get<double>();
    return R;
}

Vec3d vec3(const nlohmann::json& j) { return Vec3d(j[0].get<double>(), j[1].get<double>(), j[2].get<double>()); }

struct Truth {
    std::vector<omni::OmniCamera> lens;
    std::vector<Matx33d> R_cr, R_rw;
    std::vector<Vec3d> t_cr, t_rw;
};

void printPoses(const char* what, const Truth& gt, const omni::detail::RigPoses& p, const std::vector<omni::OmniCamera>* lenses)
{
    std::printf("%s:\n", what);
    const int C = static_cast<int>(gt.R_cr.size()), F = static_cast<int>(gt.R_rw.size());
    for (int c = 0; c < C; ++c) {
        const Vec3d Ct = -(gt.R_cr[c].t() * gt.t_cr[c]), Ce = -(p.R_cr[c].t() * p.t_cr[c]);
        std::printf("  cam%d: rotation %.4f deg, centre direction %.3f deg, |centre| %.4f (true %.4f)", c,
                    rotationAngleDeg(p.R_cr[c], gt.R_cr[c]), c ? angleDeg(Ct, Ce) : 0.0, norm(Ce), norm(Ct));
        if (lenses)
            std::printf(", lens %.4f deg (fov %.2f)", omni::maxRayAngleBetween(gt.lens[c], (*lenses)[c]),
                        (*lenses)[c].fov);
        std::printf("\n");
    }
    int f0 = 0;
    for (int f = 0; f < F; ++f) {
        const Matx33d Re = p.R_rw[f] * p.R_rw[f0].t(), Rt = gt.R_rw[f] * gt.R_rw[f0].t();
        // centres relative to frame f0 in the rig at f0
        const Vec3d Ce = p.R_rw[f0] * (-(p.R_rw[f].t() * p.t_rw[f]) + p.R_rw[f0].t() * p.t_rw[f0]);
        const Vec3d Ct = gt.R_rw[f0] * (-(gt.R_rw[f].t() * gt.t_rw[f]) + gt.R_rw[f0].t() * gt.t_rw[f0]);
        std::printf("  frame %d: rotation %.4f deg, centre %.4f m off (|step| %.4f true %.4f)\n", f,
                    rotationAngleDeg(Re, Rt), norm(Ce - Ct), norm(Ce), norm(Ct));
    }
}

} // namespace

int main(int argc, char** argv)
{
    if (argc < 2) {
        std::fprintf(stderr, "usage: perf_rig_stages RENDER_DIR [--per-pair N] [--noise PX] [--seed S] "
                             "[--fov-sigma DEG] [--models m0,m1] [--true-lens-motions]\n");
        return 2;
    }
    const std::string dir = argv[1];
    int perPair = 400;
    double noise = 0.3, fovSigma = 1.0;
    uint64_t seed = 0;
    std::vector<std::string> models;
    bool trueLensMotions = false;
    for (int i = 2; i < argc; i += 2) {
        if (!std::strcmp(argv[i], "--true-lens-motions")) {
            trueLensMotions = true;
            --i;
            continue;
        }
        if (i + 1 >= argc)
            break;
        if (!std::strcmp(argv[i], "--per-pair"))
            perPair = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--noise"))
            noise = std::atof(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--seed"))
            seed = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--fov-sigma"))
            fovSigma = std::atof(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--models")) {
            std::stringstream ss(argv[i + 1]);
            std::string m;
            while (std::getline(ss, m, ','))
                models.push_back(m);
        }
    }
    std::ifstream gf(dir + "/ground_truth.json");
    const nlohmann::json g = nlohmann::json::parse(gf);
    Truth gt;
    std::vector<omni::RigCamera> cams;
    std::vector<std::string> names;
    for (size_t c = 0; c < g["rig"].size(); ++c) {
        const nlohmann::json& r = g["rig"][c];
        names.push_back(r["name"].get<std::string>());
        gt.lens.push_back(omni::readCamera(dir + "/ground_truth.json", "", static_cast<int>(c)));
        gt.R_cr.push_back(mat33(r["R_cr"]));
        gt.t_cr.push_back(vec3(r["t_cr"]));
        omni::RigCamera rc;
        rc.name = names.back();
        const omni::OmniCamera& t = gt.lens.back();
        rc.camera = omni::OmniCamera::fromViewField(t.center, t.radius, t.fov);
        rc.camera.width = t.width;
        rc.camera.height = t.height;
        cams.push_back(rc);
    }
    for (const nlohmann::json& f : g["frames"]) {
        gt.R_rw.push_back(mat33(f["R_rw"]));
        gt.t_rw.push_back(vec3(f["t_rw"]));
    }
    RNG rng(seed);
    std::vector<omni::RigPair> pairs;
    for (const nlohmann::json& p : g["pairs"]) {
        std::ifstream pf(dir + "/" + p["file"].get<std::string>());
        std::vector<Vec4d> rows;
        std::string line;
        while (std::getline(pf, line)) {
            std::istringstream ls(line);
            Vec4d v;
            if (ls >> v[0] >> v[1] >> v[2] >> v[3])
                rows.push_back(v);
        }
        // a random subset of perPair rows
        for (int i = static_cast<int>(rows.size()) - 1; i > 0; --i)
            std::swap(rows[i], rows[rng.uniform(0, i + 1)]);
        if (static_cast<int>(rows.size()) > perPair)
            rows.resize(perPair);
        omni::RigPair rp;
        rp.camera1 = static_cast<int>(std::find(names.begin(), names.end(), p["camera_i"].get<std::string>()) - names.begin());
        rp.camera2 = static_cast<int>(std::find(names.begin(), names.end(), p["camera_j"].get<std::string>()) - names.begin());
        rp.frame1 = p["frame_i"].get<int>();
        rp.frame2 = p["frame_j"].get<int>();
        rp.points1 = Mat(static_cast<int>(rows.size()), 2, CV_64F);
        rp.points2 = Mat(static_cast<int>(rows.size()), 2, CV_64F);
        for (size_t n = 0; n < rows.size(); ++n)
            for (int j = 0; j < 4; ++j)
                (j < 2 ? rp.points1 : rp.points2).at<double>(static_cast<int>(n), j % 2) =
                    std::min(std::max(rows[n][j] + rng.gaussian(noise), 0.0), 1.0 * cams[0].camera.width);
        pairs.push_back(rp);
    }
    omni::RigCalibrationParams params;
    params.adjustment.fovPriorSigma = fovSigma;
    params.lensModels = models;
    params.baseline = norm(gt.R_cr[1].t() * gt.t_cr[1]);
    const int C = static_cast<int>(cams.size()), F = static_cast<int>(gt.R_rw.size());

    const omni::detail::RigInput in = omni::detail::checkRigInput(cams, pairs, params);
    std::vector<omni::detail::RigPairEstimate> est = omni::detail::estimateRigPairs(in, params);
    auto relTruth = [&](const omni::RigPair& p, Matx33d& R, Vec3d& t) {
        const Matx33d R1 = gt.R_cr[p.camera1] * gt.R_rw[p.frame1], R2 = gt.R_cr[p.camera2] * gt.R_rw[p.frame2];
        const Vec3d t1 = gt.R_cr[p.camera1] * gt.t_rw[p.frame1] + gt.t_cr[p.camera1];
        const Vec3d t2 = gt.R_cr[p.camera2] * gt.t_rw[p.frame2] + gt.t_cr[p.camera2];
        R = R2 * R1.t();
        t = t2 - R * t1;
    };
    auto printPairs = [&](const char* what) {
        std::printf("%s:\n", what);
        for (size_t k = 0; k < est.size(); ++k) {
            const omni::RigPair& p = in.pairs[k];
            Matx33d R;
            Vec3d t;
            relTruth(p, R, t);
            const omni::detail::RigPairEstimate& e = est[k];
            if (!e.valid) {
                std::printf("  pair %zu (cam%d f%d, cam%d f%d): invalid\n", k, p.camera1, p.frame1, p.camera2, p.frame2);
                continue;
            }
            const omni::OmniCamera l = omni::detail::lensOfCamera(in.cameras[p.camera1], e.alpha, e.beta);
            std::printf("  pair %zu (cam%d f%d, cam%d f%d): %d inliers, lens %.3f deg (fov %.2f), R %.4f deg, t dir "
                        "%.3f deg (|t| %.4f m), thr %.2f%s\n",
                        k, p.camera1, p.frame1, p.camera2, p.frame2, e.numInliers,
                        omni::maxRayAngleBetween(gt.lens[p.camera1], l), l.fov, rotationAngleDeg(e.R, R),
                        angleDeg(e.t, t), norm(t), e.threshold, e.translation ? "" : " (rotation only)");
        }
    };
    printPairs("findOmniEssential per pair");
    const std::vector<omni::OmniCamera> lenses = omni::detail::initialLenses(in, est, false);
    for (int c = 0; c < C; ++c)
        std::printf("initial lens cam%d: %.4f deg (fov %.2f, b %.4f)\n", c, omni::maxRayAngleBetween(gt.lens[c], lenses[c]),
                    lenses[c].fov, lenses[c].b);
    if (trueLensMotions) {
        std::vector<omni::detail::RigPairEstimate> t = est;
        omni::detail::reestimateMotions(in, gt.lens, t, params.robust);
        std::swap(t, est);
        printPairs("motions through the true lenses");
        std::swap(t, est);
    }
    omni::detail::reestimateMotions(in, lenses, est, params.robust);
    printPairs("motions again through the initial lenses");
    const std::vector<uchar> linked = omni::detail::camerasLinkedToFirst(in, est);
    const omni::detail::RigPoses poses = omni::detail::initialRigPoses(in, est, linked, params.baseline);
    printPoses("initial poses", gt, poses, &lenses);

    const auto t0 = std::chrono::steady_clock::now();
    const omni::RigCalibration r = omni::calibrateRig(cams, pairs, params);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    omni::detail::RigPoses fin = poses;
    std::vector<omni::OmniCamera> finLens;
    for (int c = 0; c < C; ++c) {
        fin.R_cr[c] = r.cameras[c].R_cr;
        fin.t_cr[c] = r.cameras[c].t_cr;
        finLens.push_back(r.cameras[c].camera);
    }
    for (int f = 0; f < F; ++f) {
        fin.R_rw[f] = r.R_rw[f];
        fin.t_rw[f] = r.t_rw[f];
    }
    std::printf("calibrateRig: RMS %.3f px over %d inliers, %.1f s\n", r.finalRms, r.numInliers, secs);
    printPoses("calibrateRig", gt, fin, &finLens);
    for (int c = 0; c < C; ++c) {
        std::printf("  cam%d %s params:", c, r.cameras[c].camera.model.c_str());
        for (double v : r.cameras[c].camera.params)
            std::printf(" %.6g", v);
        std::printf("\n");
    }
    for (int c = 0; c < C; ++c)
        std::printf("  cam%d: ray std %.4f deg, rotation std %.4f, %d inliers, RMS %.3f\n", c,
                    r.cameras[c].rayAngleStdDev, r.cameras[c].rotationStdDev, r.cameras[c].numInliers,
                    r.cameras[c].finalRms);
    return 0;
}
