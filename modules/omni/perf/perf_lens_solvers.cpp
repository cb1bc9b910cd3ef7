// Benchmark of the 9-point and 15-point lens solvers (Micusik and Pajdla, CVPR 2003, eq. 8) on noise-free synthetic
// minimal samples of a 183-degree lens (radius 480 px): time per solve, candidates per solve, and how often the true
// lens is among the candidates (directly to 1 % in a and 0.02 in b R^2, and to 1e-6 after re-linearising each
// candidate on the same sample). Also the general companion solve (polyeig, 30 x 30) for the same square QEP, and
// the least-squares solve on 300 points. Not a test: prints a table.
#include "lens_solvers.hpp"
#include "linearization.hpp"
#include "opencv2/omni/camera.hpp"
#include "opencv2/omni/polyeig.hpp"
#include "../test/random_draws.hpp"

#include <opencv2/calib3d.hpp>

#include <ctime>
#include <cmath>
#include <cstdio>
#include <vector>

namespace d = cv::omni::detail;
using d::LensCandidate;

namespace {

const double kRadiusPx = 480, kScale = 1000, kR = kRadiusPx / kScale, kFov = 183;
const double kThetaM = 0.5 * kFov * CV_PI / 180;
const cv::Point2d kCenter(512, 512);

struct Sample {
    std::vector<cv::Vec2d> x1, x2;
};

Sample makeSample(cv::RNG& rng, const cv::omni::OmniCamera& cam, int n)
{
    cv::Vec3d axis = omni_test::gaussianVec3(rng, 1);
    axis = cv::normalize(axis) * rng.uniform(0.0, 0.35);
    cv::Matx33d R;
    cv::Rodrigues(axis, R);
    const cv::Vec3d t = cv::normalize(omni_test::gaussianVec3(rng, 1)) * 0.5;
    Sample s;
    while (static_cast<int>(s.x1.size()) < n) {
        const double rho = kRadiusPx * std::sqrt(rng.uniform(0.0, 1.0)) * 0.999, phi = rng.uniform(0.0, 2 * CV_PI);
        const cv::Point2d u1 = kCenter + cv::Point2d(rho * std::cos(phi), rho * std::sin(phi));
        cv::Vec3d p;
        if (!cam.pixelToRay(u1, p))
            continue;
        cv::Point2d u2;
        if (!cam.rayToPixel(R * (p * rng.uniform(2.0, 10.0)) + t, u2) || cv::norm(u2 - kCenter) > kRadiusPx)
            continue;
        s.x1.emplace_back((u1.x - kCenter.x) / kScale, (u1.y - kCenter.y) / kScale);
        s.x2.emplace_back((u2.x - kCenter.x) / kScale, (u2.y - kCenter.y) / kScale);
    }
    return s;
}

// CPU time of this thread: the machine is shared, and wall time would count other processes' turns.
double seconds()
{
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

bool near(const LensCandidate& c, double a, double b, double ta, double tb)
{
    return std::abs(c.a - a) <= ta * a && std::abs(c.b - b) * kR * kR <= tb;
}

struct Row {
    double us = 0, cands = 0, direct = 0, relin = 0;
};

// solve(sample, a0, b0, out) for each sample; expansion at (a0, b0).
template <typename Solve, typename Relin>
Row run(const std::vector<Sample>& samples, double a, double b, double a0, double b0, int reps, Solve solve,
        Relin relin)
{
    Row row;
    std::vector<LensCandidate> out;
    out.reserve(16);
    long total = 0;
    const double t0 = seconds();
    for (int r = 0; r < reps; ++r)
        for (const Sample& s : samples) {
            out.clear();
            total += solve(s, a0, b0, out);
        }
    row.us = (seconds() - t0) * 1e6 / (static_cast<double>(reps) * samples.size());
    row.cands = static_cast<double>(total) / (static_cast<double>(reps) * samples.size());
    int direct = 0, relinOk = 0;
    for (const Sample& s : samples) {
        out.clear();
        solve(s, a0, b0, out);
        bool dOk = false, rOk = false;
        for (LensCandidate c : out) {
            dOk = dOk || near(c, a, b, 0.01, 0.02);
            if (relin(s, c) > 0 && near(c, a, b, 1e-6, 1e-6))
                rOk = true;
        }
        direct += dOk;
        relinOk += rOk;
    }
    row.direct = static_cast<double>(direct) / samples.size();
    row.relin = static_cast<double>(relinOk) / samples.size();
    return row;
}

} // namespace

int main()
{
    const int nSamples = 500, reps = 20;
    std::printf("Times are CPU time of the calling thread (single thread).\n");
    std::printf("Lens solvers, noise-free minimal samples, %g-degree lens, radius %g px, %d samples x %d reps per row\n",
                kFov, kRadiusPx, nSamples, reps);
    std::printf("'truth direct': a within 1 %% and b R^2 within 0.02 among the raw candidates; 'after relin': some\n"
                "candidate re-linearised on the same sample converges to the truth within 1e-6.\n\n");
    std::printf("%-28s %7s | %10s %10s %12s %12s\n", "solver / expansion point", "b R^2", "us/solve", "cand/solve",
                "truth direct", "after relin");

    auto solve15 = [](const Sample& s, double a0, double b0, std::vector<LensCandidate>& out) {
        return d::solveLensTwoParameter(s.x1.data(), s.x2.data(), nullptr, 15, kR, a0, b0, out);
    };
    auto relin15 = [](const Sample& s, LensCandidate& c) {
        return d::relinearizeLensTwoParameter(s.x1.data(), s.x2.data(), nullptr, 15, kR, c);
    };
    auto solve9 = [](const Sample& s, double, double b0, std::vector<LensCandidate>& out) {
        return d::solveLensOneParameter(s.x1.data(), s.x2.data(), nullptr, 9, kR, kThetaM, b0, out);
    };
    auto relin9 = [](const Sample& s, LensCandidate& c) {
        return d::relinearizeLensOneParameter(s.x1.data(), s.x2.data(), nullptr, 9, kR, kThetaM, c);
    };
    // The general path for comparison: D matrices + polyeig on the 30 x 30 companion pencil, real a in (0, 10).
    auto solvePolyeig = [](const Sample& s, double a0, double b0, std::vector<LensCandidate>& out) {
        cv::Mat D1, D2, D3, ev;
        if (!d::buildQepTwoParameter(s.x1.data(), s.x2.data(), nullptr, 15, a0, b0, D1, D2, D3))
            return 0;
        cv::omni::polyeig(D1, D2, D3, ev);
        int n = 0;
        for (int k = 0; k < ev.rows; ++k) {
            const cv::Vec2d l = ev.at<cv::Vec2d>(k);
            if (std::isfinite(l[0]) && l[0] > 0 && l[0] < 10 && std::abs(l[1]) <= 0.1 * std::max(1.0, l[0])) {
                out.push_back(LensCandidate{l[0], 0.0});
                ++n;
            }
        }
        return n;
    };
    auto noRelin = [](const Sample&, LensCandidate&) { return 0; };

    cv::RNG rng(424242);
    double sum15 = 0, sum9 = 0;
    int rows = 0;
    for (double bR2 : {-0.3, -0.15, 0.0, 0.1, 0.2}) {
        const double b = bR2 / (kR * kR);
        const cv::omni::OmniCamera cam = cv::omni::OmniCamera::fromFieldOfView(kCenter, kRadiusPx, kFov, b, kScale);
        std::vector<Sample> samples;
        for (int i = 0; i < nSamples; ++i)
            samples.push_back(makeSample(rng, cam, 15));
        // The paper's start (theta_m / R, 0), and a start near the truth as the 9-point pre-test gives (b R^2 off
        // by 0.05 on the prior).
        const double bNear = (bR2 + 0.05) / (kR * kR), aNear = (1 + bNear * kR * kR) * kThetaM / kR;
        const Row r15 = run(samples, cam.a, b, kThetaM / kR, 0.0, reps, solve15, relin15);
        const Row r15n = run(samples, cam.a, b, aNear, bNear, reps, solve15, relin15);
        const Row r9 = run(samples, cam.a, b, 0.0, 0.0, reps, solve9, relin9);
        const Row r9n = run(samples, cam.a, b, 0.0, bNear, reps, solve9, relin9);
        std::printf("%-28s %7.2f | %10.2f %10.2f %11.1f%% %11.1f%%\n", "15-pt at (theta_m/R, 0)", bR2, r15.us,
                    r15.cands, 100 * r15.direct, 100 * r15.relin);
        std::printf("%-28s %7.2f | %10.2f %10.2f %11.1f%% %11.1f%%\n", "15-pt at prior, bR^2+0.05", bR2, r15n.us,
                    r15n.cands, 100 * r15n.direct, 100 * r15n.relin);
        std::printf("%-28s %7.2f | %10.2f %10.2f %11.1f%% %11.1f%%\n", "9-pt at b0 = 0", bR2, r9.us, r9.cands,
                    100 * r9.direct, 100 * r9.relin);
        std::printf("%-28s %7.2f | %10.2f %10.2f %11.1f%% %11.1f%%\n", "9-pt at bR^2+0.05", bR2, r9n.us, r9n.cands,
                    100 * r9n.direct, 100 * r9n.relin);
        sum15 += r15.us;
        sum9 += r9.us;
        ++rows;
        if (bR2 == 0.0) {
            const std::vector<Sample> few(samples.begin(), samples.begin() + 100);
            const Row rp = run(few, cam.a, b, kThetaM / kR, 0.0, 1, solvePolyeig, noRelin);
            std::printf("%-28s %7.2f | %10.2f %10.2f %12s %12s\n", "(polyeig 30x30, same QEP)", bR2, rp.us, rp.cands,
                        "-", "-");
        }
    }
    std::printf("\nmean over lenses: 15-point minimal solve %.2f us (target < 20), 9-point %.2f us (target < 10)\n",
                sum15 / rows, sum9 / rows);

    // Least squares on 300 points + re-linearisation to convergence.
    const double b = -0.15 / (kR * kR);
    const cv::omni::OmniCamera cam = cv::omni::OmniCamera::fromFieldOfView(kCenter, kRadiusPx, kFov, b, kScale);
    const Sample big = makeSample(rng, cam, 300);
    std::vector<LensCandidate> out;
    const int lsReps = 200;
    double t0 = seconds();
    for (int r = 0; r < lsReps; ++r) {
        out.clear();
        d::solveLensTwoParameter(big.x1.data(), big.x2.data(), nullptr, 300, kR, kThetaM / kR, 0.0, out);
    }
    const double usLs15 = (seconds() - t0) * 1e6 / lsReps;
    t0 = seconds();
    for (int r = 0; r < lsReps; ++r) {
        out.clear();
        d::solveLensOneParameter(big.x1.data(), big.x2.data(), nullptr, 300, kR, kThetaM, 0.0, out);
    }
    const double usLs9 = (seconds() - t0) * 1e6 / lsReps;
    LensCandidate lens{kThetaM / kR, 0.0};
    t0 = seconds();
    const int rounds = d::relinearizeLensTwoParameter(big.x1.data(), big.x2.data(), nullptr, 300, kR, lens);
    const double usRelin = (seconds() - t0) * 1e6;
    std::printf("least squares, 300 points (b R^2 = -0.15): two-parameter %.1f us/solve, one-parameter %.1f us/solve;\n"
                "re-linearisation from (theta_m/R, 0): %d rounds, %.0f us, |a - a_true| / a_true = %.1e, "
                "|b - b_true| R^2 = %.1e\n",
                usLs15, usLs9, rounds, usRelin, std::abs(lens.a - cam.a) / cam.a, std::abs(lens.b - b) * kR * kR);
    return 0;
}
