#include "mip_texture.hpp"

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace cvomni {
namespace render {

namespace {

/** i modulo n in [0, n). */
inline int wrap(int i, int n)
{
    i %= n;
    return i < 0 ? i + n : i;
}

/** The fractional part of a coordinate (period 1), 0 for one that is not finite. */
inline float periodic(float s)
{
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

template <typename T> cv::Vec3f MipTexture::bilinear(int level, float s, float t) const
{
    const cv::Mat& m = levels_[level];
    const float x = s * m.cols - 0.5f, y = t * m.rows - 0.5f;
    const float fx0 = std::floor(x), fy0 = std::floor(y);
    const float fx = x - fx0, fy = y - fy0;
    const int x0 = wrap(int(fx0), m.cols), y0 = wrap(int(fy0), m.rows);
    const int x1 = x0 + 1 == m.cols ? 0 : x0 + 1, y1 = y0 + 1 == m.rows ? 0 : y0 + 1;
    const T *r0 = m.ptr<T>(y0), *r1 = m.ptr<T>(y1);
    const cv::v_float32x4 wx0 = cv::v_setall_f32(1 - fx), wx1 = cv::v_setall_f32(fx);
    const cv::v_float32x4 a = texel<T>(r0, x0) * wx0 + texel<T>(r0, x1) * wx1;
    const cv::v_float32x4 b = texel<T>(r1, x0) * wx0 + texel<T>(r1, x1) * wx1;
    return rgbOf(a * cv::v_setall_f32(1 - fy) + b * cv::v_setall_f32(fy));
}

template <typename T> cv::Vec3f MipTexture::bspline(float s, float t) const
{
    const cv::Mat& m = levels_[0];
    const float x = s * m.cols - 0.5f, y = t * m.rows - 0.5f;
    const float fx0 = std::floor(x), fy0 = std::floor(y);
    auto weights = [](float f, float w[4]) {
        const float f2 = f * f, f3 = f2 * f;
        w[0] = (1 - f) * (1 - f) * (1 - f) * (1.0f / 6);
        w[1] = (3 * f3 - 6 * f2 + 4) * (1.0f / 6);
        w[2] = (-3 * f3 + 3 * f2 + 3 * f + 1) * (1.0f / 6);
        w[3] = f3 * (1.0f / 6);
    };
    float wx[4], wy[4];
    weights(x - fx0, wx);
    weights(y - fy0, wy);
    int xs[4];
    for (int i = 0; i < 4; ++i)
        xs[i] = wrap(int(fx0) - 1 + i, m.cols);
    cv::v_float32x4 sum = cv::v_setzero_f32();
    for (int j = 0; j < 4; ++j) {
        const T* r = m.ptr<T>(wrap(int(fy0) - 1 + j, m.rows));
        cv::v_float32x4 row = texel<T>(r, xs[0]) * cv::v_setall_f32(wx[0]);
        for (int i = 1; i < 4; ++i)
            row = cv::v_muladd(texel<T>(r, xs[i]), cv::v_setall_f32(wx[i]), row);
        sum = cv::v_muladd(row, cv::v_setall_f32(wy[j]), sum);
    }
    return rgbOf(sum);
}

template <typename T> cv::Vec3f MipTexture::probe(float s, float t, float lod) const
{
    s = periodic(s);
    t = periodic(t);
    if (!(lod > 0))
        return bspline<T>(s, t);
    const int last = levels() - 1;
    const int l0 = int(lod);
    if (l0 >= last)
        return bilinear<T>(last, s, t);
    const float f = lod - float(l0);
    const cv::Vec3f a = l0 == 0 ? bspline<T>(s, t) : bilinear<T>(l0, s, t);
    return a * (1 - f) + bilinear<T>(l0 + 1, s, t) * f;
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
    const float lod = minor > 0 ? std::log2(minor) : -1.0f;
    const int n = minor > 0 ? std::min(maxAnisotropy, int(std::ceil(la / minor - 1e-3f))) : 1;
    cv::Vec3f sum(0, 0, 0);
    if (n <= 1) {
        sum = isFloat_ ? probe<float>(s, t, lod) : probe<uchar>(s, t, lod);
        return sum * scale_;
    }
    float wsum = 0;
    for (int i = 0; i < n; ++i) {
        const float x = (i + 0.5f) / n - 0.5f, w = std::exp(-8 * x * x);
        const float si = s + x * ax / W, ti = t + x * ay / H;
        sum += w * (isFloat_ ? probe<float>(si, ti, lod) : probe<uchar>(si, ti, lod));
        wsum += w;
    }
    return sum * (scale_ / wsum);
}

} // namespace render
} // namespace cvomni
