#include "correspondences.hpp"
#include "renderer.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace cvomni {
namespace render {

std::vector<Correspondence> findCorrespondences(const Scene& scene, const RenderCamera& cam, const Pose& pi,
                                                const Pose& pj, int count, uint64_t seed)
{
    CV_Assert(count >= 1);
    const int W = cam.width(), H = cam.height();
    // About 8 candidates per wanted point over the image (the view field covers ~ pi/4 of it).
    const double cell = std::max(1.0, std::sqrt(double(W) * H / (8.0 * count)));
    const int gx = std::max(1, int(W / cell)), gy = std::max(1, int(H / cell));
    cv::RNG rng(seed * 2654435761ull + 12345);
    const cv::Vec3d Ci = pi.center(), Cj = pj.center();
    std::vector<Correspondence> all;
    for (int y = 0; y < gy; ++y)
        for (int x = 0; x < gx; ++x) {
            const cv::Point2d p((x + rng.uniform(0.05, 0.95)) * W / gx, (y + rng.uniform(0.05, 0.95)) * H / gy);
            cv::Vec3d o, d;
            if (!worldRay(cam, pi, p, o, d))
                continue;
            unsigned prim = 0;
            const double t = traceRay(scene, o, d, &prim);
            if (t <= 0)
                continue;
            const cv::Vec3d X = o + t * d; // on the ray of p, in double precision
            const cv::Vec3d n(scene.normal(prim));
            const cv::Vec3d vi = Ci - X, vj = Cj - X;
            const double di = cv::norm(vi), dj = cv::norm(vj);
            if (!(dj > 1e-3))
                continue;
            // The surface must face both cameras (same side, not grazing).
            const double ci = n.dot(vi) / di, cj = n.dot(vj) / dj;
            if (ci * cj <= 0 || std::abs(ci) < 0.05 || std::abs(cj) < 0.05)
                continue;
            Correspondence c;
            c.X = X;
            if (!cam.rayToPixel(pi.R_cw * X + pi.t_cw, c.p1) || !cam.rayToPixel(pj.R_cw * X + pj.t_cw, c.p2))
                continue;
            const cv::Vec3d dirj = -vj / dj;
            if (!unoccluded(scene, Cj, dirj, dj - std::max(1e-4, 1e-4 * dj)))
                continue;
            all.push_back(c);
        }
    if (int(all.size()) > count) {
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
    cv::RNG rng(seed * 40503ull + 7);
    auto jitter = [&](cv::Point2d p) {
        if (sigma <= 0)
            return p;
        for (int tries = 0; tries < 100; ++tries) {
            const cv::Point2d q = p + cv::Point2d(rng.gaussian(sigma), rng.gaussian(sigma));
            if (cam.inViewField(q))
                return q;
        }
        return p;
    };
    auto randomPixel = [&]() {
        while (true) {
            const cv::Point2d q(rng.uniform(0.0, double(cam.width())), rng.uniform(0.0, double(cam.height())));
            if (cam.inViewField(q))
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
        const cv::Point2d p1 = jitter(c[i].p1);
        const cv::Point2d p2 = isOut[i] ? randomPixel() : jitter(c[i].p2);
        s += cv::format("%.12f %.12f %.12f %.12f %.17g %.17g %.17g %d\n", p1.x, p1.y, p2.x, p2.y, c[i].X[0], c[i].X[1],
                        c[i].X[2], isOut[i] ? 0 : 1);
    }
    return s;
}

} // namespace render
} // namespace cvomni
