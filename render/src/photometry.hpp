// The photometric side of a realistic render: what a lens and a sensor do to the scene radiance that the ray
// tracer computes, after the geometry (which they never touch): vignetting, glare of brighter-than-white light,
// Gaussian sensor noise, 8-bit quantisation, and JPEG coding of the written image.
#ifndef CVOMNI_RENDER_PHOTOMETRY_HPP
#define CVOMNI_RENDER_PHOTOMETRY_HPP

#include "render_camera.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace cvomni {
namespace render {

/** @brief How the radiance of a frame becomes the 8-bit image that is written.

In this order, per pixel (u, v) = (x + 0.5, y + 0.5) and per channel, with L the radiance (1 = white; the sky
of room-photo is brighter):
1. vignetting: L *= V(rho), V(rho) = 1 - S (1 - cos^4(pi/2 min(rho, 1))), rho = |affine (u - center)| / radius
   the distance from the view-field centre relative to the view-field radius (1 on the rim). S = 0 leaves L,
   S = 1 falls to black at the rim; beyond the rim V = 1 - S. Fisheye models only (no view field otherwise:
   rho is the distance to the image centre over half the image diagonal).
2. glare: L += G * Gaussian(max(L - 1, 0), sigma = 0.02 min(width, height)): light brighter than white spreads
   around it, across the rim of the view field too. Nothing changes where L <= 1 everywhere.
3. noise and quantisation: value = round(255 L + n), n ~ N(0, sigma^2) (8-bit levels), clipped to [0, 255];
   n is a hash of (seed, frame, pixel, channel), so the image does not depend on the thread count.
4. the file: PNG (lossless), or JPEG of quality jpeg (1..100, 4:2:0 as libjpeg's default) when jpeg > 0. */
struct PhotometrySettings {
    double vignette = 0; //!< S in [0, 1]
    double glare = 0.25; //!< G >= 0
    double noise = 0;    //!< sigma in 8-bit levels, >= 0
    int jpeg = 0;        //!< 0: PNG; 1..100: JPEG quality

    /** Throws cv::Exception naming the flag (--vignette, --glare, --noise, --jpeg) on a bad value. */
    void validate() const;
    /** The image file extension: "png" or "jpg". */
    std::string extension() const { return jpeg > 0 ? "jpg" : "png"; }
    nlohmann::json toJson() const;
    /** False when no step 1-3 applies to this radiance (S = 0, sigma = 0, and G = 0 or no value above 1):
    the renderer's own 8-bit image is then written as it is. */
    bool changes(const cv::Mat& radiance) const;
};

/** The vignetting gain V(rho) of PhotometrySettings (rho relative to the view-field radius). */
double vignetteGain(double rho, double strength);

/** rho of a pixel centre for the camera: |affine (u - center)| / radius for the fisheye models, the distance to
the image centre over half the image diagonal for the others. */
double relativeRadius(const RenderCamera& cam, const cv::Point2d& pixel);

/** Steps 1 to 3 of PhotometrySettings: radiance (CV_32FC3, RGB) to the 8-bit image (CV_8UC3, RGB),
round(255 L' + n) clipped to [0, 255] with L' the radiance after vignetting and glare. */
cv::Mat developImage(const cv::Mat& radiance, const RenderCamera& cam, const PhotometrySettings& p, uint64_t seed,
                     int frame);

/** The bytes of a JPEG of quality 1..100 of an RGB (CV_8UC3) image. Throws cv::Exception when it cannot encode. */
std::vector<unsigned char> encodeJpeg(const cv::Mat& rgb, int quality);

} // namespace render
} // namespace cvomni

#endif
