#include "mip_texture.hpp"

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace cvomni {
namespace render {

namespace {

/** i modulo n in [0, n); the taps of a coordinate in [0, 1) are at most two texels outside [0, n). */
inline int wrap(int i, int n)
{
    if (i < 0)
        i += n;
    else if (i >= n)
        i -= n;
    if (unsigned(i) < unsigned(n))
        return i;
    i %= n;
    return i < 0 ? i + n : i;
}

/** floor(x) as an int for |x| < 2^23: truncation corrected for the negatives. Exactly std::floor (the build
targets plain SSE2, where std::floor is a long sequence of instructions and showed in the profile). */
inline int floorInt(float x)
{
    const int i = int(x);
    return float(i) > x ? i - 1 : i;
}

/** The positions x = (i + 0.5) / n - 1/2 of n probes (0 for a single one) and their weights exp(-8 x^2),
normalised to a sum of 1: row n, column i. */
struct ProbeWeights {
    float w[MipTexture::maxAnisotropy + 1][MipTexture::maxAnisotropy];
    float x[MipTexture::maxAnisotropy + 1][MipTexture::maxAnisotropy];
    ProbeWeights()
    {
        for (int n = 1; n <= MipTexture::maxAnisotropy; ++n) {
            float sum = 0;
            for (int i = 0; i < n; ++i) {
                const float xi = (i + 0.5f) / n - 0.5f;
                x[n][i] = n == 1 ? 0.0f : xi;
                sum += (w[n][i] = std::exp(-8 * xi * xi));
            }
            for (int i = 0; i < n; ++i)
                w[n][i] /= sum;
        }
    }
};

const ProbeWeights probeWeights;

/** max(1, min(maxAnisotropy, ceil(q))) for q = L / l - 1e-3 >= 0 (1 for a NaN, as the int conversion of one
gives INT_MIN on x86); the ceiling through floorInt, exact in this range. */
inline int probeCount(float q)
{
    if (q > float(MipTexture::maxAnisotropy))
        return MipTexture::maxAnisotropy;
    if (!(q >= 0))
        return 1;
    const int f = floorInt(q);
    return std::max(1, float(f) < q ? f + 1 : f);
}

/** The fractional part of a coordinate (period 1), 0 for one that is not finite. */
inline float periodic(float s)
{
    if (std::abs(s) < 8388608.0f) // 2^23: below it the int path is exact; above, s is an integer or not finite
        return s - float(floorInt(s));
    return std::isfinite(s) ? s - std::floor(s) : 0.0f;
}

inline float finiteOrZero(float x)
{
    return std::isfinite(x) ? x : 0.0f;
}

/** The four channels of a texel, as floats in one SIMD register. */
template <typename T> inline cv::v_float32x4 texel(const T* row, int x);

template <> inline cv::v_float32x4 texel<uchar>(const uchar* row, int x)
{
    return cv::v_cvt_f32(cv::v_reinterpret_as_s32(cv::v_load_expand_q(row + 4 * x)));
}

template <> inline cv::v_float32x4 texel<float>(const float* row, int x)
{
    return cv::v_load(row + 4 * x);
}

inline cv::Vec3f rgbOf(const cv::v_float32x4& v)
{
    float f[4];
    cv::v_store(f, v);
    return cv::Vec3f(f[0], f[1], f[2]);
}

} // namespace

MipTexture::MipTexture(const cv::Mat& image)
{
    if (image.empty())
        CV_Error(cv::Error::StsBadArg, "a texture needs at least one pixel");
    const int depth = image.depth(), cn = image.channels();
    if ((depth != CV_8U && depth != CV_32F) || cn < 1 || cn > 4)
        CV_Error(cv::Error::StsBadArg, "a texture is 8-bit or float with 1 to 4 channels");
    isFloat_ = depth == CV_32F;
    scale_ = isFloat_ ? 1.0f : 1.0f / 255.0f;
    // RGB + a fourth channel, so that a texel is one aligned fetch. Grey is replicated; two channels are R, G.
    cv::Mat rgba;
    if (cn == 1) {
        cv::cvtColor(image, rgba, cv::COLOR_GRAY2RGBA);
    } else if (cn == 2) {
        std::vector<cv::Mat> ch;
        cv::split(image, ch);
        ch.push_back(cv::Mat::zeros(image.size(), ch[0].type()));
        ch.push_back(cv::Mat::zeros(image.size(), ch[0].type()));
        cv::merge(ch, rgba);
    } else if (cn == 3) {
        cv::cvtColor(image, rgba, cv::COLOR_RGB2RGBA);
    } else {
        rgba = image.clone();
    }
    levels_.push_back(rgba);
    while (levels_.back().cols > 1 || levels_.back().rows > 1) {
        const cv::Mat& prev = levels_.back();
        cv::Mat next;
        cv::resize(prev, next, cv::Size(std::max(1, prev.cols / 2), std::max(1, prev.rows / 2)), 0, 0, cv::INTER_AREA);
        levels_.push_back(next);
    }
}

size_t MipTexture::bytes() const
{
    size_t n = 0;
    for (const cv::Mat& m : levels_)
        n += m.total() * m.elemSize();
    return n;
}

namespace {

/** Bilinear interpolation of a level at (s, t) in [0, 1) (periodic). */
template <typename T> inline cv::v_float32x4 bilinear(const cv::Mat& m, float s, float t)
{
    const float x = s * m.cols - 0.5f, y = t * m.rows - 0.5f; // in [-0.5, size - 0.5): floorInt is exact
    const int ix = floorInt(x), iy = floorInt(y);
    const float fx = x - float(ix), fy = y - float(iy);
    const int x0 = wrap(ix, m.cols), y0 = wrap(iy, m.rows);
    const int x1 = x0 + 1 == m.cols ? 0 : x0 + 1, y1 = y0 + 1 == m.rows ? 0 : y0 + 1;
    const T *r0 = m.ptr<T>(y0), *r1 = m.ptr<T>(y1);
    const cv::v_float32x4 wx0 = cv::v_setall_f32(1 - fx), wx1 = cv::v_setall_f32(fx);
    const cv::v_float32x4 a = texel<T>(r0, x0) * wx0 + texel<T>(r0, x1) * wx1;
    const cv::v_float32x4 b = texel<T>(r1, x0) * wx0 + texel<T>(r1, x1) * wx1;
    return a * cv::v_setall_f32(1 - fy) + b * cv::v_setall_f32(fy);
}

} // namespace

template <typename T>
cv::Vec3f MipTexture::filter(float s, float t, float ax, float ay, int n, int level, float blend) const
{
    // ax, ay: the longer footprint vector in texture coordinates; blend: the weight of level + 1.
    const cv::Mat& m0 = levels_[level];
    const cv::Mat& m1 = levels_[std::min(level + 1, levels() - 1)];
    const cv::v_float32x4 w0 = cv::v_setall_f32(1 - blend), w1 = cv::v_setall_f32(blend);
    const float* w = probeWeights.w[n];
    const float* xs = probeWeights.x[n];
    cv::v_float32x4 sum = cv::v_setzero_f32();
    for (int i = 0; i < n; ++i) {
        const float si = periodic(s + xs[i] * ax), ti = periodic(t + xs[i] * ay);
        cv::v_float32x4 v = bilinear<T>(m0, si, ti);
        if (blend > 0)
            v = v * w0 + bilinear<T>(m1, si, ti) * w1;
        sum = cv::v_muladd(v, cv::v_setall_f32(w[i] * scale_), sum);
    }
    return rgbOf(sum);
}

cv::Vec3f MipTexture::sample(float s, float t, float dsdx, float dtdx, float dsdy, float dtdy) const
{
    const float W = float(width()), H = float(height());
    // The footprint's two vectors in texels of level 0.
    float ax = finiteOrZero(dsdx) * W, ay = finiteOrZero(dtdx) * H;
    float bx = finiteOrZero(dsdy) * W, by = finiteOrZero(dtdy) * H;
    float la = std::sqrt(ax * ax + ay * ay), lb = std::sqrt(bx * bx + by * by);
    if (la < lb) {
        std::swap(ax, bx);
        std::swap(ay, by);
        std::swap(la, lb);
    }
    const float minor = std::max(lb, la / maxAnisotropy);
    const int n = minor > 0 ? probeCount(la / minor - 1e-3f) : 1;
    // The levels: floor(lod) and the next one, lod = log2(minor); level 0 alone when magnified, the last past it.
    const float lod = minor > 1 ? std::log2(minor) : 0.0f;
    // Compared as a float first: a footprint whose squared length overflows has lod = inf, which int() cannot hold.
    int level = lod < float(levels() - 1) ? int(lod) : levels() - 1;
    float blend = lod - float(level);
    if (level >= levels() - 1) {
        level = levels() - 1;
        blend = 0;
    }
    return isFloat_ ? filter<float>(s, t, ax / W, ay / H, n, level, blend)
                    : filter<uchar>(s, t, ax / W, ay / H, n, level, blend);
}

} // namespace render
} // namespace cvomni
