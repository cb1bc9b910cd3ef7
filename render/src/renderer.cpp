#include "renderer.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>

namespace cvomni {
namespace render {

namespace {

constexpr int kTile = 32;

uint64_t splitmix(uint64_t x)
{
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

/** A small counter-based generator: the same numbers whatever thread renders the pixel. */
struct PixelRng {
    uint64_t state;
    double uniform() { state = splitmix(state); return double(state >> 11) * (1.0 / 9007199254740992.0); }
};

void fillRay(RTCRay& r, const cv::Vec3d& o, const cv::Vec3d& d, float tfar)
{
    r.org_x = float(o[0]); r.org_y = float(o[1]); r.org_z = float(o[2]);
    r.dir_x = float(d[0]); r.dir_y = float(d[1]); r.dir_z = float(d[2]);
    r.tnear = 0.0f;
    r.tfar = tfar;
    r.time = 0.0f;
    r.mask = 0xFFFFFFFFu;
    r.id = 0;
    r.flags = 0;
}

} // namespace

bool worldRay(const RenderCamera& cam, const Pose& pose, const cv::Point2d& pixel, cv::Vec3d& origin, cv::Vec3d& dir)
{
    cv::Vec3d d;
    if (!cam.pixelToRay(pixel, d))
        return false;
    dir = pose.R_cw.t() * d;
    dir = dir / cv::norm(dir);
    origin = pose.center();
    return true;
}

double traceRay(const Scene& scene, const cv::Vec3d& origin, const cv::Vec3d& dir, unsigned* prim, float* b1, float* b2)
{
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh;
    fillRay(rh.ray, origin, dir, std::numeric_limits<float>::infinity());
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene.rtc(), &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID)
        return -1.0;
    if (prim) *prim = rh.hit.primID;
    if (b1) *b1 = rh.hit.u;
    if (b2) *b2 = rh.hit.v;
    return rh.ray.tfar;
}

bool unoccluded(const Scene& scene, const cv::Vec3d& origin, const cv::Vec3d& dir, double dist)
{
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRay r;
    fillRay(r, origin, dir, float(dist));
    r.tnear = 1e-4f;
    rtcOccluded1(scene.rtc(), &ctx, &r);
    return r.tfar != -std::numeric_limits<float>::infinity();
}

void pixelSamples(int spp, uint64_t seed, int frame, int x, int y, std::vector<cv::Point2d>& out)
{
    out.clear();
    if (spp == 1) {
        out.emplace_back(0.5, 0.5);
        return;
    }
    PixelRng rng{splitmix(seed ^ splitmix(uint64_t(frame) * 0x100000001B3ull ^ splitmix((uint64_t(y) << 32) | uint32_t(x))))};
    const int k = int(std::lround(std::sqrt(double(spp))));
    if (k * k == spp) {
        for (int j = 0; j < k; ++j)
            for (int i = 0; i < k; ++i)
                out.emplace_back((i + rng.uniform()) / k, (j + rng.uniform()) / k);
        return;
    }
    std::vector<int> perm(spp);
    for (int i = 0; i < spp; ++i) perm[i] = i;
    for (int i = spp - 1; i > 0; --i)
        std::swap(perm[i], perm[int(rng.uniform() * (i + 1)) % (i + 1)]);
    for (int i = 0; i < spp; ++i)
        out.emplace_back((i + rng.uniform()) / spp, (perm[i] + rng.uniform()) / spp);
}

namespace {

/** Texture coordinates where the ray (o, d) meets the plane of triangle prim through hit point p. */
cv::Vec2f uvOnPlane(const Scene& scene, unsigned prim, const cv::Vec3f& n, const cv::Vec3f& p, const cv::Vec3d& o,
                    const cv::Vec3d& d, bool& ok)
{
    const cv::Vec3f of(o), df(d);
    const float den = n.dot(df);
    ok = std::abs(den) > 1e-6f;
    if (!ok)
        return cv::Vec2f(0, 0);
    const float t = n.dot(p - of) / den;
    const cv::Vec2f bc = scene.barycentricOf(prim, of + t * df);
    return scene.uvAt(prim, bc[0], bc[1]);
}

/** World-space ray differentials of a pixel: how the ray direction changes over one sample footprint in
u and in v (one-sided, towards the inside of the view field near its rim). */
struct PixelFrame {
    cv::Vec3d origin, dir;     //!< ray of the pixel centre (valid = false when it has none)
    cv::Vec3d ddx, ddy;        //!< direction change over the footprint in u and v
    bool valid = false;
};

PixelFrame pixelFrame(const RenderCamera& cam, const Pose& pose, const cv::Point2d& centre, double footprint)
{
    PixelFrame f;
    f.valid = worldRay(cam, pose, centre, f.origin, f.dir);
    for (int axis = 0; axis < 2; ++axis) {
        cv::Vec3d& dd = axis == 0 ? f.ddx : f.ddy;
        dd = cv::Vec3d(0, 0, 0);
        for (double sgn : {1.0, -1.0}) {
            const cv::Point2d q = centre + (axis == 0 ? cv::Point2d(sgn * footprint, 0) : cv::Point2d(0, sgn * footprint));
            cv::Vec3d o2, d2, d0;
            if (worldRay(cam, pose, q, o2, d2)) {
                if (f.valid)
                    d0 = f.dir;
                else if (!worldRay(cam, pose, centre - (q - centre), o2, d0))
                    continue;
                dd = sgn * (d2 - d0);
                break;
            }
        }
    }
    return f;
}

cv::Vec3f shadeSample(const Scene& scene, const cv::Vec3d& o, const cv::Vec3d& d, const PixelFrame& pf)
{
    unsigned prim = 0;
    float b1 = 0, b2 = 0;
    const double t = traceRay(scene, o, d, &prim, &b1, &b2);
    if (t < 0)
        return cv::Vec3f(0, 0, 0);
    const Material& m = scene.material(prim);
    const cv::Vec3f P = cv::Vec3f(o + t * d);
    cv::Vec3f n = scene.normal(prim);
    if (n.dot(cv::Vec3f(d)) > 0)
        n = -n;
    cv::Vec3f albedo = m.color;
    if (m.texture >= 0) {
        const cv::Vec2f uv = scene.uvAt(prim, b1, b2);
        // Ray differentials: where the rays one sample footprint away meet the plane of the hit triangle.
        cv::Vec2f dx(0, 0), dy(0, 0);
        bool ok = false;
        if (pf.ddx != cv::Vec3d(0, 0, 0)) {
            const cv::Vec2f uv2 = uvOnPlane(scene, prim, n, P, o, d + pf.ddx, ok);
            if (ok) dx = uv2 - uv;
        }
        if (pf.ddy != cv::Vec3d(0, 0, 0)) {
            const cv::Vec2f uv2 = uvOnPlane(scene, prim, n, P, o, d + pf.ddy, ok);
            if (ok) dy = uv2 - uv;
        }
        albedo = albedo.mul(scene.textures().lookup(m.texture, uv[0], uv[1], dx[0], dx[1], dy[0], dy[1]));
    }
    if (m.emissive)
        return albedo;
    cv::Vec3f l = scene.lightPosition() - P;
    l = l / float(cv::norm(l) + 1e-12);
    return albedo * (0.35f + 0.65f * std::max(0.0f, n.dot(l)));
}

} // namespace

namespace {

/** exp of a rotation vector (Rodrigues). */
cv::Matx33d expRotation(const cv::Vec3d& w)
{
    const double th = cv::norm(w);
    if (th < 1e-15)
        return cv::Matx33d::eye();
    const cv::Vec3d k = w / th;
    const cv::Matx33d K(0, -k[2], k[1], k[2], 0, -k[0], -k[1], k[0], 0);
    return cv::Matx33d::eye() + std::sin(th) * K + (1 - std::cos(th)) * (K * K);
}

/** log of a rotation: the rotation vector. */
cv::Vec3d logRotation(const cv::Matx33d& R)
{
    const double c = std::max(-1.0, std::min(1.0, 0.5 * (R(0, 0) + R(1, 1) + R(2, 2) - 1)));
    const double th = std::acos(c);
    const cv::Vec3d v(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
    if (th < 1e-12)
        return 0.5 * v;
    if (CV_PI - th < 1e-6) { // half a turn: the axis from R + I
        const cv::Matx33d B = 0.5 * (R + cv::Matx33d::eye());
        int i = 0;
        for (int k = 1; k < 3; ++k)
            if (B(k, k) > B(i, i)) i = k;
        cv::Vec3d axis(B(0, i), B(1, i), B(2, i));
        return th * axis / cv::norm(axis);
    }
    return th / (2 * std::sin(th)) * v;
}

} // namespace

Pose MotionBlur::at(const Pose& pose, double tau) const
{
    const Pose* n = tau >= 0 ? (next ? next : previous) : (previous ? previous : next);
    if (!n || tau == 0)
        return pose;
    // |tau| towards the neighbour on its side, or -|tau| towards the other one (mirrored).
    const double s = (tau >= 0) == (n == next) ? std::abs(tau) : -std::abs(tau);
    // World-to-camera rotations; the relative rotation R_n R^T is applied on the camera side.
    const cv::Vec3d w = logRotation(n->R_cw * pose.R_cw.t());
    Pose p;
    p.R_cw = expRotation(s * w) * pose.R_cw;
    const cv::Vec3d C = pose.center() + s * (n->center() - pose.center());
    p.t_cw = -(p.R_cw * C);
    return p;
}

RenderedFrame renderFrame(const Scene& scene, const RenderCamera& cam, const Pose& pose, int spp, uint64_t seed,
                          int frame, const std::function<void(int, int)>& progress)
{
    return renderFrame(scene, cam, pose, spp, seed, frame, MotionBlur{}, progress);
}

RenderedFrame renderFrame(const Scene& scene, const RenderCamera& cam, const Pose& pose, int spp, uint64_t seed,
                          int frame, const MotionBlur& blur, const std::function<void(int, int)>& progress)
{
    CV_Assert(spp >= 1);
    const bool blurred = blur.fraction > 0 && (blur.previous || blur.next);
    const int W = cam.width(), H = cam.height();
    RenderedFrame out;
    out.color.create(H, W, CV_8UC3);
    out.depth.create(H, W, CV_32FC1);
    out.radiance.create(H, W, CV_32FC3);
    const int tx = (W + kTile - 1) / kTile, ty = (H + kTile - 1) / kTile, nt = tx * ty;
    const double footprint = 1.0 / std::sqrt(double(spp));
    std::atomic<int> done{0};
    std::mutex m;
    tbb::parallel_for(tbb::blocked_range<int>(0, nt, 1), [&](const tbb::blocked_range<int>& r) {
        std::vector<cv::Point2d> samples;
        std::vector<int> slots;
        for (int tile = r.begin(); tile < r.end(); ++tile) {
            const int x0 = (tile % tx) * kTile, y0 = (tile / tx) * kTile;
            for (int y = y0; y < std::min(H, y0 + kTile); ++y)
                for (int x = x0; x < std::min(W, x0 + kTile); ++x) {
                    PixelRng trng{splitmix(~seed ^ splitmix(uint64_t(frame) * 0x9E3779B97F4A7C15ull ^
                                                            splitmix((uint64_t(x) << 32) | uint32_t(y))))};
                    if (blurred) { // a random permutation of the time strata over the samples
                        slots.resize(spp);
                        for (int i = 0; i < spp; ++i) slots[i] = i;
                        for (int i = spp - 1; i > 0; --i)
                            std::swap(slots[i], slots[int(trng.uniform() * (i + 1)) % (i + 1)]);
                    }
                    // Depth: the ray of the pixel centre (u + 0.5, v + 0.5), so that it is exact geometry.
                    const PixelFrame pf = pixelFrame(cam, pose, cv::Point2d(x + 0.5, y + 0.5), footprint);
                    float depth = 0;
                    if (pf.valid) {
                        const double t = traceRay(scene, pf.origin, pf.dir);
                        depth = t > 0 ? float(t) : 0.0f;
                    }
                    out.depth.at<float>(y, x) = depth;
                    pixelSamples(spp, seed, frame, x, y, samples);
                    cv::Vec3f sum(0, 0, 0);
                    for (size_t i = 0; i < samples.size(); ++i) {
                        const cv::Point2d& s = samples[i];
                        cv::Vec3d o, d;
                        if (blurred) {
                            const double tau = blur.fraction * ((slots[i] + trng.uniform()) / spp - 0.5);
                            if (!worldRay(cam, blur.at(pose, tau), cv::Point2d(x + s.x, y + s.y), o, d))
                                continue;
                        } else if (spp == 1 && pf.valid) {
                            o = pf.origin;
                            d = pf.dir;
                        } else if (!worldRay(cam, pose, cv::Point2d(x + s.x, y + s.y), o, d)) {
                            continue; // outside the view field: black
                        }
                        sum += shadeSample(scene, o, d, pf);
                    }
                    sum *= 1.0f / float(spp);
                    out.radiance.at<cv::Vec3f>(y, x) = sum;
                    cv::Vec3b& px = out.color.at<cv::Vec3b>(y, x);
                    for (int c = 0; c < 3; ++c)
                        px[c] = cv::saturate_cast<uchar>(sum[c] * 255.0f + 0.5f);
                }
            const int n = ++done;
            if (progress) {
                std::lock_guard<std::mutex> lock(m);
                progress(n, nt);
            }
        }
    });
    return out;
}

size_t tracePrimaryRays(const Scene& scene, const RenderCamera& cam, const Pose& pose, int spp, uint64_t seed, int frame)
{
    const int W = cam.width(), H = cam.height();
    const int tx = (W + kTile - 1) / kTile, ty = (H + kTile - 1) / kTile, nt = tx * ty;
    std::atomic<size_t> hits{0};
    tbb::parallel_for(tbb::blocked_range<int>(0, nt, 1), [&](const tbb::blocked_range<int>& r) {
        std::vector<cv::Point2d> samples;
        size_t local = 0;
        for (int tile = r.begin(); tile < r.end(); ++tile) {
            const int x0 = (tile % tx) * kTile, y0 = (tile / tx) * kTile;
            for (int y = y0; y < std::min(H, y0 + kTile); ++y)
                for (int x = x0; x < std::min(W, x0 + kTile); ++x) {
                    pixelSamples(spp, seed, frame, x, y, samples);
                    for (const auto& s : samples) {
                        cv::Vec3d o, d;
                        if (worldRay(cam, pose, cv::Point2d(x + s.x, y + s.y), o, d) && traceRay(scene, o, d) > 0)
                            ++local;
                    }
                }
        }
        hits += local;
    });
    return hits;
}

} // namespace render
} // namespace cvomni
