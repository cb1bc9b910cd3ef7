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

namespace {

/** The world rays of a frame: the rotation to the world and the optical centre of the pose computed once. */
struct FrameRays {
    const RenderCamera& cam;
    cv::Matx33d R_wc;
    cv::Vec3d origin;

    FrameRays(const RenderCamera& c, const Pose& pose) : cam(c), R_wc(pose.R_cw.t()), origin(pose.center()) {}

    /** The unit world direction of an image point; false where it has no ray. */
    bool dir(const cv::Point2d& pixel, cv::Vec3d& d) const
    {
        cv::Vec3d r;
        if (!cam.pixelToRay(pixel, r))
            return false;
        d = R_wc * r;
        d = d / cv::norm(d);
        return true;
    }
};

} // namespace

bool worldRay(const RenderCamera& cam, const Pose& pose, const cv::Point2d& pixel, cv::Vec3d& origin, cv::Vec3d& dir)
{
    const FrameRays rays(cam, pose);
    if (!rays.dir(pixel, dir))
        return false;
    origin = rays.origin;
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
            for (int i = 0; i < k; ++i) {
                // One draw per statement, the last component first: a function's arguments are evaluated in an unspecified order
                // (GCC last to first, clang first to last), and the data must not depend on the compiler.
                const auto ry = (j + rng.uniform()) / k;
                const auto rx = (i + rng.uniform()) / k;
                out.emplace_back(rx, ry);
            }
        return;
    }
    std::vector<int> perm(spp);
    for (int i = 0; i < spp; ++i) perm[i] = i;
    for (int i = spp - 1; i > 0; --i)
        std::swap(perm[i], perm[int(rng.uniform() * (i + 1)) % (i + 1)]);
    for (int i = 0; i < spp; ++i) {
        const auto ry2 = (perm[i] + rng.uniform()) / spp;
        const auto rx2 = (i + rng.uniform()) / spp;
        out.emplace_back(rx2, ry2);
    }
}

namespace {

/** The closest hit of a ray: distance t (< 0: none), triangle and barycentrics. */
struct Hit {
    float t = -1;
    unsigned prim = 0;
    float b1 = 0, b2 = 0;
};

/** Where the ray (of, d + dd) meets the plane through p of normal n, less p; false when it runs along the plane.
np = n . (p - of), the same for both differentials of a sample. */
bool shiftOnPlane(const cv::Vec3f& n, const cv::Vec3f& p, const cv::Vec3f& of, float np, const cv::Vec3d& d,
                  const cv::Vec3d& dd, cv::Vec3f& shift)
{
    const cv::Vec3f df(d + dd);
    const float den = n.dot(df);
    if (!(std::abs(den) > 1e-6f))
        return false;
    shift = of + (np / den) * df - p;
    return true;
}

/** The uv gradient of the last triangle shaded (the samples of a pixel mostly hit the same one). */
struct GradientCache {
    unsigned prim = ~0u;
    cv::Matx23f J;
    const cv::Matx23f& of(const Scene& scene, unsigned p)
    {
        if (p != prim) {
            J = scene.uvGradient(p);
            prim = p;
        }
        return J;
    }
};

/** The radiance of a sample ray (o, d) that hit h; ddx, ddy: how the ray direction changes over one sample
footprint in u and in v (zero where unknown). */
cv::Vec3f shade(const Scene& scene, const cv::Vec3d& o, const cv::Vec3d& d, const Hit& h, const cv::Vec3d& ddx,
                const cv::Vec3d& ddy, GradientCache& gradients)
{
    if (h.t < 0)
        return cv::Vec3f(0, 0, 0);
    const unsigned prim = h.prim;
    const Material& m = scene.material(prim);
    const cv::Vec3f P = cv::Vec3f(o + double(h.t) * d);
    cv::Vec3f n = scene.normal(prim);
    if (n.dot(cv::Vec3f(d)) > 0)
        n = -n;
    cv::Vec3f albedo = m.color;
    if (m.texture >= 0) {
        const cv::Vec2f uv = scene.uvAt(prim, h.b1, h.b2);
        // Ray differentials: where the rays one sample footprint away meet the plane of the hit triangle, carried
        // into texture coordinates by the triangle's uv gradient.
        cv::Vec2f dx(0, 0), dy(0, 0);
        cv::Vec3f shift;
        const bool hasX = ddx != cv::Vec3d(0, 0, 0), hasY = ddy != cv::Vec3d(0, 0, 0);
        if (hasX || hasY) {
            const cv::Matx23f& J = gradients.of(scene, prim);
            const cv::Vec3f of(o);
            const float np = n.dot(P - of);
            if (hasX && shiftOnPlane(n, P, of, np, d, ddx, shift))
                dx = J * shift;
            if (hasY && shiftOnPlane(n, P, of, np, d, ddy, shift))
                dy = J * shift;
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

namespace {

/** A rectangle of the image, [x0, x1) x [y0, y1). */
struct Tile {
    int x0, y0, x1, y1;
};

Tile tileOf(int index, int W, int H)
{
    const int tx = (W + kTile - 1) / kTile;
    const int x0 = (index % tx) * kTile, y0 = (index / tx) * kTile;
    return Tile{x0, y0, std::min(W, x0 + kTile), std::min(H, y0 + kTile)};
}

/** The centre rays (u + 0.5, v + 0.5) of a tile's pixels and of the ring of pixels around it, and from them the
ray differentials of each pixel: the change of the centre ray to the next pixel (to the previous one where the
next has no ray, across the pixel where the pixel itself has none) times the sample footprint. */
class CentreRays {
public:
    void compute(const FrameRays& rays, const Tile& t)
    {
        x0_ = t.x0 - 1;
        y0_ = t.y0 - 1;
        w_ = t.x1 - t.x0 + 2;
        const int h = t.y1 - t.y0 + 2;
        dir_.resize(size_t(w_) * h);
        valid_.resize(size_t(w_) * h);
        for (int j = 0; j < h; ++j)
            for (int i = 0; i < w_; ++i) {
                const size_t k = size_t(j) * w_ + i;
                valid_[k] = rays.dir(cv::Point2d(x0_ + i + 0.5, y0_ + j + 0.5), dir_[k]);
            }
    }
    bool valid(int x, int y) const { return valid_[index(x, y)]; }
    const cv::Vec3d& dir(int x, int y) const { return dir_[index(x, y)]; }
    /** The differential along x (step 1) or y (step the row length) of pixel (x, y). */
    cv::Vec3d differential(int x, int y, bool alongY, double footprint) const
    {
        const size_t k = index(x, y), step = alongY ? size_t(w_) : 1;
        const bool c = valid_[k], next = valid_[k + step], prev = valid_[k - step];
        if (c && next)
            return footprint * (dir_[k + step] - dir_[k]);
        if (c && prev)
            return footprint * (dir_[k] - dir_[k - step]);
        if (next && prev)
            return 0.5 * footprint * (dir_[k + step] - dir_[k - step]);
        return cv::Vec3d(0, 0, 0);
    }

private:
    size_t index(int x, int y) const { return size_t(y - y0_) * w_ + (x - x0_); }
    int x0_ = 0, y0_ = 0, w_ = 0;
    std::vector<cv::Vec3d> dir_;
    std::vector<uchar> valid_;
};

/** The time-strata permutation of a pixel's samples under motion blur, and its random stream. */
PixelRng timeRng(uint64_t seed, int frame, int x, int y)
{
    return PixelRng{splitmix(~seed ^ splitmix(uint64_t(frame) * 0x9E3779B97F4A7C15ull ^
                                              splitmix((uint64_t(x) << 32) | uint32_t(y))))};
}

struct FrameJob {
    const Scene& scene;
    const RenderCamera& cam;
    const Pose& pose;
    const MotionBlur& blur;
    bool blurred;
    int spp;
    uint64_t seed;
    int frame;
    RayTracing tracing;
};

/** Rays traced together (a row of a tile): Embree's ray layout, and the rays in double precision for the shading. */
class RayBatch {
public:
    /** Empties the batch, with room for `capacity` rays (the storage stays from row to row). */
    void clear(size_t capacity)
    {
        n_ = 0;
        if (hits_.size() < capacity) {
            hits_.resize(capacity);
            org_.resize(capacity);
            dir_.resize(capacity);
        }
    }
    void add(const cv::Vec3d& o, const cv::Vec3d& d)
    {
        RTCRayHit& rh = hits_[n_];
        fillRay(rh.ray, o, d, std::numeric_limits<float>::infinity());
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        org_[n_] = o;
        dir_[n_] = d;
        ++n_;
    }
    size_t size() const { return n_; }
    const cv::Vec3d& origin(size_t i) const { return org_[i]; }
    const cv::Vec3d& dir(size_t i) const { return dir_[i]; }
    Hit hit(size_t i) const
    {
        const RTCRayHit& rh = hits_[i];
        Hit h;
        if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
            h.t = rh.ray.tfar;
            h.prim = rh.hit.primID;
            h.b1 = rh.hit.u;
            h.b2 = rh.hit.v;
        }
        return h;
    }
    /** Traces every ray of the batch to its closest hit. */
    void trace(const Scene& scene, RayTracing mode)
    {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        if (mode == RayTracing::Stream) {
            ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
            rtcIntersect1M(scene.rtc(), &ctx, hits_.data(), unsigned(n_), sizeof(RTCRayHit));
        } else {
            for (size_t i = 0; i < n_; ++i)
                rtcIntersect1(scene.rtc(), &ctx, &hits_[i]);
        }
    }

private:
    size_t n_ = 0;
    std::vector<RTCRayHit> hits_;
    std::vector<cv::Vec3d> org_, dir_;
};

/** A tile's scratch space: its centre rays, a row's rays, the samples of a pixel. */
struct TileScratch {
    CentreRays centres;
    RayBatch batch;
    std::vector<int> first;  //!< per pixel of the row: its first ray in the batch (its centre ray, if any, first)
    std::vector<cv::Point2d> samples;
    std::vector<int> slots;
    GradientCache gradients;
};

/** The rays of row y of tile t into the batch: per pixel its centre ray (if it has one) then its sample rays. */
void rowRays(const FrameJob& job, const FrameRays& rays, const Tile& t, int y, TileScratch& w)
{
    const int spp = job.spp;
    w.batch.clear(size_t(t.x1 - t.x0) * (spp + 1));
    w.first.assign(size_t(t.x1 - t.x0 + 1), 0);
    w.slots.resize(spp);
    for (int x = t.x0; x < t.x1; ++x) {
        w.first[x - t.x0] = int(w.batch.size());
        const bool centreValid = w.centres.valid(x, y);
        if (centreValid)
            w.batch.add(rays.origin, w.centres.dir(x, y));
        PixelRng trng{0};
        if (job.blurred) { // a random permutation of the time strata over the samples
            trng = timeRng(job.seed, job.frame, x, y);
            for (int i = 0; i < spp; ++i) w.slots[i] = i;
            for (int i = spp - 1; i > 0; --i)
                std::swap(w.slots[i], w.slots[int(trng.uniform() * (i + 1)) % (i + 1)]);
        }
        pixelSamples(spp, job.seed, job.frame, x, y, w.samples);
        for (int i = 0; i < spp; ++i) {
            const cv::Point2d p(x + w.samples[i].x, y + w.samples[i].y);
            cv::Vec3d o = rays.origin, d;
            if (job.blurred) {
                const double tau = job.blur.fraction * ((w.slots[i] + trng.uniform()) / spp - 0.5);
                if (!worldRay(job.cam, job.blur.at(job.pose, tau), p, o, d))
                    continue;
            } else if (spp == 1 && centreValid) {
                d = w.centres.dir(x, y);
            } else if (!rays.dir(p, d)) {
                continue; // outside the view field: black
            }
            w.batch.add(o, d);
        }
    }
    w.first[t.x1 - t.x0] = int(w.batch.size());
}

void renderTile(const FrameJob& job, const FrameRays& rays, const Tile& t, TileScratch& w, RenderedFrame& out)
{
    const double footprint = 1.0 / std::sqrt(double(job.spp));
    w.centres.compute(rays, t);
    for (int y = t.y0; y < t.y1; ++y) {
        rowRays(job, rays, t, y, w);
        w.batch.trace(job.scene, job.tracing);
        for (int x = t.x0; x < t.x1; ++x) {
            int k = w.first[x - t.x0];
            const int end = w.first[x - t.x0 + 1];
            // Depth: the ray of the pixel centre (u + 0.5, v + 0.5), so that it is exact geometry.
            float depth = 0;
            if (w.centres.valid(x, y)) {
                const Hit h = w.batch.hit(size_t(k++));
                depth = h.t > 0 ? h.t : 0.0f;
            }
            out.depth.at<float>(y, x) = depth;
            const cv::Vec3d ddx = w.centres.differential(x, y, false, footprint);
            const cv::Vec3d ddy = w.centres.differential(x, y, true, footprint);
            cv::Vec3f sum(0, 0, 0);
            for (; k < end; ++k)
                sum += shade(job.scene, w.batch.origin(size_t(k)), w.batch.dir(size_t(k)), w.batch.hit(size_t(k)), ddx, ddy,
                             w.gradients);
            sum *= 1.0f / float(job.spp);
            out.radiance.at<cv::Vec3f>(y, x) = sum;
            cv::Vec3b& px = out.color.at<cv::Vec3b>(y, x);
            for (int c = 0; c < 3; ++c)
                px[c] = cv::saturate_cast<uchar>(sum[c] * 255.0f + 0.5f);
        }
    }
}

} // namespace

RenderedFrame renderFrame(const Scene& scene, const RenderCamera& cam, const Pose& pose, int spp, uint64_t seed,
                          int frame, const MotionBlur& blur, const std::function<void(int, int)>& progress,
                          RayTracing tracing)
{
    CV_Assert(spp >= 1);
    const FrameJob job{scene, cam,  pose,  blur, blur.fraction > 0 && (blur.previous || blur.next),
                       spp,   seed, frame, tracing};
    const FrameRays rays(cam, pose);
    const int W = cam.width(), H = cam.height();
    RenderedFrame out;
    out.color.create(H, W, CV_8UC3);
    out.depth.create(H, W, CV_32FC1);
    out.radiance.create(H, W, CV_32FC3);
    const int nt = ((W + kTile - 1) / kTile) * ((H + kTile - 1) / kTile);
    std::atomic<int> done{0};
    std::mutex m;
    tbb::parallel_for(tbb::blocked_range<int>(0, nt, 1), [&](const tbb::blocked_range<int>& r) {
        TileScratch scratch;
        for (int tile = r.begin(); tile < r.end(); ++tile) {
            renderTile(job, rays, tileOf(tile, W, H), scratch, out);
            const int n = ++done;
            if (progress) {
                std::lock_guard<std::mutex> lock(m);
                progress(n, nt);
            }
        }
    });
    return out;
}

size_t tracePrimaryRays(const Scene& scene, const RenderCamera& cam, const Pose& pose, int spp, uint64_t seed,
                        int frame, RayTracing tracing)
{
    const FrameRays rays(cam, pose);
    const int W = cam.width(), H = cam.height();
    const int nt = ((W + kTile - 1) / kTile) * ((H + kTile - 1) / kTile);
    std::atomic<size_t> hits{0};
    tbb::parallel_for(tbb::blocked_range<int>(0, nt, 1), [&](const tbb::blocked_range<int>& r) {
        std::vector<cv::Point2d> samples;
        RayBatch batch;
        size_t local = 0;
        for (int tile = r.begin(); tile < r.end(); ++tile) {
            const Tile t = tileOf(tile, W, H);
            for (int y = t.y0; y < t.y1; ++y) {
                batch.clear(size_t(t.x1 - t.x0) * spp);
                for (int x = t.x0; x < t.x1; ++x) {
                    pixelSamples(spp, seed, frame, x, y, samples);
                    for (const auto& s : samples) {
                        cv::Vec3d d;
                        if (rays.dir(cv::Point2d(x + s.x, y + s.y), d))
                            batch.add(rays.origin, d);
                    }
                }
                batch.trace(scene, tracing);
                for (size_t i = 0; i < batch.size(); ++i)
                    local += batch.hit(i).t > 0;
            }
        }
        hits += local;
    });
    return hits;
}

} // namespace render
} // namespace cvomni
