#include "correspondences.hpp"
#include "renderer.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace cvomni {
namespace render {

namespace {

/** A scene point hit by the ray of a pixel of view i. */
struct Candidate {
    Correspondence c; //!< p1 and X set
    cv::Vec3d normal;
};

/** Step 1: a jittered grid of pixels of view i, each traced to its first hit (points on the rig body left out). */
std::vector<Candidate> traceCandidates(const Scene& scene, const RenderCamera& cam, const Pose& pi, int count,
                                       cv::RNG& rng)
{
    const int W = cam.width(), H = cam.height();
    // About 8 candidates per wanted point over the image (the view field covers ~ pi/4 of it).
    const double cell = std::max(1.0, std::sqrt(double(W) * H / (8.0 * count)));
    const int gx = std::max(1, int(W / cell)), gy = std::max(1, int(H / cell));
    std::vector<Candidate> out;
    for (int y = 0; y < gy; ++y)
        for (int x = 0; x < gx; ++x) {
            // One draw per statement, the last component first: a function's arguments are evaluated in an unspecified order
            // (GCC last to first, clang first to last), and the data must not depend on the compiler.
            const auto ry = (y + rng.uniform(0.05, 0.95)) * H / gy;
            const auto rx = (x + rng.uniform(0.05, 0.95)) * W / gx;
            const cv::Point2d p(rx, ry);
            cv::Vec3d o, d;
            if (!worldRay(cam, pi, p, o, d))
                continue;
            unsigned prim = 0;
            const double t = traceRay(scene, o, d, &prim);
            if (t <= 0 || scene.isRigBody(prim))
                continue;
            Candidate k;
            k.c.X = o + t * d; // on the ray of p, in double precision
            k.normal = cv::Vec3d(scene.normal(prim));
            if (!cam.rayToPixel(pi.R_cw * k.c.X + pi.t_cw, k.c.p1))
                continue;
            out.push_back(k);
        }
    return out;
}

/** Step 2: the candidates that view j sees: facing both cameras, inside j's view field, unoccluded from j. */
std::vector<Correspondence> keepVisible(const Scene& scene, const std::vector<Candidate>& candidates,
                                        const Pose& pi, const RenderCamera& cam, const Pose& pj)
{
    const cv::Vec3d Ci = pi.center(), Cj = pj.center();
    std::vector<Correspondence> out;
    for (const Candidate& k : candidates) {
        const cv::Vec3d& X = k.c.X;
        const cv::Vec3d vi = Ci - X, vj = Cj - X;
        const double di = cv::norm(vi), dj = cv::norm(vj);
        if (!(dj > 1e-3))
            continue;
        // The surface must face both cameras (same side, not grazing).
        const double ci = k.normal.dot(vi) / di, cj = k.normal.dot(vj) / dj;
        if (ci * cj <= 0 || std::abs(ci) < 0.05 || std::abs(cj) < 0.05)
            continue;
        Correspondence c = k.c;
        if (!cam.rayToPixel(pj.R_cw * X + pj.t_cw, c.p2))
            continue;
        const cv::Vec3d dirj = -vj / dj;
        if (!unoccluded(scene, Cj, dirj, dj - std::max(1e-4, 1e-4 * dj)))
            continue;
        out.push_back(c);
    }
    return out;
}

/** Step 3: at most count points, a random subset spread over the image, in row order of view i. */
void keepAtMost(std::vector<Correspondence>& all, int count, cv::RNG& rng)
{
    if (int(all.size()) <= count)
        return;
    std::vector<int> idx(all.size());
    for (size_t i = 0; i < idx.size(); ++i) idx[i] = int(i);
    for (int i = int(idx.size()) - 1; i > 0; --i)
        std::swap(idx[i], idx[rng.uniform(0, i + 1)]);
    idx.resize(count);
    std::sort(idx.begin(), idx.end());
    std::vector<Correspondence> sub;
    for (int i : idx) sub.push_back(all[i]);
    all.swap(sub);
}

} // namespace

std::vector<Correspondence> findCorrespondences(const Scene& scene, const RenderCamera& cam, const Pose& pi,
                                                const Pose& pj, int count, uint64_t seed)
{
    CV_Assert(count >= 1);
    cv::RNG rng(seed * 2654435761ull + 12345);
    std::vector<Correspondence> all = keepVisible(scene, traceCandidates(scene, cam, pi, count, rng), pi, cam, pj);
    keepAtMost(all, count, rng);
    return all;
}

std::vector<Correspondence> findCorrespondences(Scene& scene, const RenderCamera& camI, const Pose& pi,
                                                const RenderCamera& camJ, const Pose& pj, int count, uint64_t seed,
                                                const std::function<void()>& beforeJ)
{
    CV_Assert(count >= 1);
    cv::RNG rng(seed * 2654435761ull + 12345);
    const std::vector<Candidate> candidates = traceCandidates(scene, camI, pi, count, rng);
    if (beforeJ)
        beforeJ();
    std::vector<Correspondence> all = keepVisible(scene, candidates, pi, camJ, pj);
    keepAtMost(all, count, rng);
    return all;
}

std::string formatCorrespondences(const std::vector<Correspondence>& c)
{
    std::string s;
    s.reserve(c.size() * 120);
    for (const auto& k : c)
        s += cv::format("%.12f %.12f %.12f %.12f %.17g %.17g %.17g\n", k.p1.x, k.p1.y, k.p2.x, k.p2.y, k.X[0], k.X[1],
                        k.X[2]);
    return s;
}

std::string formatNoisyCorrespondences(const std::vector<Correspondence>& c, const RenderCamera& cam, double sigma,
                                       double outliers, uint64_t seed)
{
    return formatNoisyCorrespondences(c, cam, cam, sigma, outliers, seed);
}

std::string formatNoisyCorrespondences(const std::vector<Correspondence>& c, const RenderCamera& camI,
                                       const RenderCamera& camJ, double sigma, double outliers, uint64_t seed)
{
    cv::RNG rng(seed * 40503ull + 7);
    auto jitter = [&](cv::Point2d p, const RenderCamera& cam) {
        if (sigma <= 0)
            return p;
        for (int tries = 0; tries < 100; ++tries) {
            const auto ry = rng.gaussian(sigma);
            const auto rx = rng.gaussian(sigma);
            const cv::Point2d q = p + cv::Point2d(rx, ry);
            if (cam.inViewField(q))
                return q;
        }
        return p;
    };
    auto randomPixel = [&]() {
        while (true) {
            const auto ry2 = rng.uniform(0.0, double(camJ.height()));
            const auto rx2 = rng.uniform(0.0, double(camJ.width()));
            const cv::Point2d q(rx2, ry2);
            if (camJ.inViewField(q))
                return q;
        }
    };
    const int nOut = int(std::lround(outliers * c.size()));
    std::vector<int> idx(c.size());
    for (size_t i = 0; i < idx.size(); ++i) idx[i] = int(i);
    for (int i = int(idx.size()) - 1; i > 0; --i)
        std::swap(idx[i], idx[rng.uniform(0, i + 1)]);
    std::vector<char> isOut(c.size(), 0);
    for (int i = 0; i < nOut; ++i) isOut[idx[i]] = 1;
    std::string s;
    for (size_t i = 0; i < c.size(); ++i) {
        const cv::Point2d p1 = jitter(c[i].p1, camI);
        const cv::Point2d p2 = isOut[i] ? randomPixel() : jitter(c[i].p2, camJ);
        s += cv::format("%.12f %.12f %.12f %.12f %.17g %.17g %.17g %d\n", p1.x, p1.y, p2.x, p2.y, c[i].X[0], c[i].X[1],
                        c[i].X[2], isOut[i] ? 0 : 1);
    }
    return s;
}

} // namespace render
} // namespace cvomni
