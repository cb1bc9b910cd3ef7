#include "photometry.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>

namespace cvomni {
namespace render {

namespace {

uint64_t mix(uint64_t x)
{
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

/** A standard normal number from a hash (Box-Muller on two 53-bit uniforms). */
double gaussianOf(uint64_t key)
{
    const uint64_t h1 = mix(key), h2 = mix(h1 ^ 0xD1B54A32D192ED03ull);
    const double u1 = (double(h1 >> 11) + 0.5) * (1.0 / 9007199254740992.0);
    const double u2 = double(h2 >> 11) * (1.0 / 9007199254740992.0);
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * CV_PI * u2);
}

} // namespace

void PhotometrySettings::validate() const
{
    if (!(std::isfinite(vignette) && vignette >= 0 && vignette <= 1))
        CV_Error(cv::Error::StsOutOfRange,
                 cv::format("--vignette must be in [0, 1] (0 none, 1 black at the rim; got %g)", vignette));
    if (!(std::isfinite(glare) && glare >= 0 && glare <= 100))
        CV_Error(cv::Error::StsOutOfRange, cv::format("--glare must be in [0, 100] (got %g)", glare));
    if (!(std::isfinite(noise) && noise >= 0 && noise <= 255))
        CV_Error(cv::Error::StsOutOfRange,
                 cv::format("--noise must be a sensor-noise sigma in [0, 255] 8-bit levels (got %g)", noise));
    if (jpeg < 0 || jpeg > 100)
        CV_Error(cv::Error::StsOutOfRange,
                 cv::format("--jpeg must be a JPEG quality in 1..100 (got %d; leave it out for PNG)", jpeg));
}

nlohmann::json PhotometrySettings::toJson() const
{
    return {{"vignette", vignette},
            {"vignette_profile", "L *= 1 - S (1 - cos^4(pi/2 min(rho, 1))), rho = |affine (u - center)| / radius"},
            {"glare", glare},
            {"glare_model", "L += G * Gaussian(max(L - 1, 0), sigma = 0.02 min(width, height))"},
            {"sensor_noise_levels", noise},
            {"format", extension()},
            {"jpeg_quality", jpeg > 0 ? nlohmann::json(jpeg) : nlohmann::json(nullptr)}};
}

bool PhotometrySettings::changes(const cv::Mat& radiance) const
{
    if (vignette > 0 || noise > 0)
        return true;
    double lo = 0, hi = 0;
    cv::minMaxLoc(radiance.reshape(1), &lo, &hi);
    return glare > 0 && hi > 1.0;
}

double vignetteGain(double rho, double strength)
{
    const double c = std::cos(0.5 * CV_PI * std::min(std::max(rho, 0.0), 1.0));
    return 1.0 - strength * (1.0 - c * c * c * c);
}

double relativeRadius(const RenderCamera& cam, const cv::Point2d& p)
{
    if (cam.isFisheye()) {
        const cv::omni::OmniCamera& L = cam.lens();
        const cv::Point2d d = p - L.center;
        const cv::Matx22d& A = L.affine;
        return std::hypot(A(0, 0) * d.x + A(0, 1) * d.y, A(1, 0) * d.x + A(1, 1) * d.y) / L.radius;
    }
    const double cx = 0.5 * cam.width(), cy = 0.5 * cam.height();
    return std::hypot(p.x - cx, p.y - cy) / std::hypot(cx, cy);
}

cv::Mat developImage(const cv::Mat& radiance, const RenderCamera& cam, const PhotometrySettings& p, uint64_t seed,
                     int frame)
{
    CV_Assert(radiance.type() == CV_32FC3 && radiance.rows == cam.height() && radiance.cols == cam.width());
    p.validate();
    cv::Mat L = radiance.clone();
    const int W = L.cols, H = L.rows;
    if (p.vignette > 0)
        tbb::parallel_for(tbb::blocked_range<int>(0, H), [&](const tbb::blocked_range<int>& r) {
            for (int y = r.begin(); y < r.end(); ++y)
                for (int x = 0; x < W; ++x) {
                    const float g = float(vignetteGain(relativeRadius(cam, cv::Point2d(x + 0.5, y + 0.5)), p.vignette));
                    L.at<cv::Vec3f>(y, x) *= g;
                }
        });
    if (p.glare > 0) {
        cv::Mat excess;
        cv::max(L - cv::Scalar(1, 1, 1), cv::Scalar(0, 0, 0), excess);
        if (cv::countNonZero(excess.reshape(1)) > 0) {
            const double sigma = 0.02 * std::min(W, H);
            cv::Mat halo;
            cv::GaussianBlur(excess, halo, cv::Size(0, 0), sigma, sigma, cv::BORDER_REFLECT);
            L += p.glare * halo;
        }
    }
    cv::Mat out(H, W, CV_8UC3);
    const uint64_t base = mix(seed ^ 0x5E4502ull) ^ mix(uint64_t(frame) * 0x100000001B3ull + 0x7F4A7C15ull);
    tbb::parallel_for(tbb::blocked_range<int>(0, H), [&](const tbb::blocked_range<int>& r) {
        for (int y = r.begin(); y < r.end(); ++y)
            for (int x = 0; x < W; ++x) {
                const cv::Vec3f& v = L.at<cv::Vec3f>(y, x);
                cv::Vec3b& o = out.at<cv::Vec3b>(y, x);
                for (int c = 0; c < 3; ++c) {
                    float level = v[c] * 255.0f;
                    if (p.noise > 0)
                        level += float(p.noise * gaussianOf(base ^ mix((uint64_t(y) << 34) ^ (uint64_t(x) << 2) ^ uint64_t(c))));
                    o[c] = cv::saturate_cast<uchar>(level); // cvRound, then clipped to [0, 255]
                }
            }
    });
    return out;
}

std::vector<unsigned char> encodeJpeg(const cv::Mat& rgb, int quality)
{
    CV_Assert(rgb.type() == CV_8UC3);
    if (quality < 1 || quality > 100)
        CV_Error(cv::Error::StsOutOfRange, cv::format("--jpeg must be a JPEG quality in 1..100 (got %d)", quality));
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    std::vector<unsigned char> buf;
    if (!cv::imencode(".jpg", bgr, buf, {cv::IMWRITE_JPEG_QUALITY, quality}) || buf.empty())
        CV_Error(cv::Error::StsError, "cannot encode a JPEG image");
    return buf;
}

} // namespace render
} // namespace cvomni
