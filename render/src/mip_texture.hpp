// A texture held in memory as a mip-map pyramid, sampled with the footprint of a ray's differentials:
// periodic in both directions, trilinear, anisotropic.
#ifndef CVOMNI_RENDER_MIP_TEXTURE_HPP
#define CVOMNI_RENDER_MIP_TEXTURE_HPP

#include <opencv2/core.hpp>

#include <vector>

namespace cvomni {
namespace render {

/** @brief A mip-mapped RGB texture, periodic in s and t.

Texture coordinates: s along the columns, t along the rows, (0, 0) the top-left corner of the image and (1, 1) its
bottom-right corner (texel (i, j) centred at ((i + 0.5) / width, (j + 0.5) / height)); the texture repeats with
period 1. Level 0 is the image; level k + 1 halves level k (INTER_AREA, sizes rounded down, at least 1).

sample() filters over the footprint spanned by the two derivative vectors (ds/dx, dt/dx) and (ds/dy, dt/dy): with
L and l the longer and shorter vector's lengths in texels of level 0 (l raised to L / maxAnisotropy), it takes
n = ceil(L / l) (at most maxAnisotropy) probes spread along the longer vector over [-L/2, L/2], weighted by
exp(-8 x^2) at the relative positions x in (-1/2, 1/2), each probe interpolated between the levels floor(lod)
and floor(lod) + 1, lod = log2(l) (lod <= 0: level 0 alone; past the last level, the last), bilinear in each. */
class MipTexture {
public:
    static constexpr int maxAnisotropy = 16;

    /** @param image CV_8UC1/3/4 (values / 255) or CV_32FC1/3/4 (as they are), non-empty. One channel is grey;
    of more, the first three are RGB. Throws cv::Exception on another type or an empty image. */
    explicit MipTexture(const cv::Mat& image);

    int width() const { return levels_[0].cols; }
    int height() const { return levels_[0].rows; }
    int levels() const { return int(levels_.size()); }
    /** Bytes held by the pyramid. */
    size_t bytes() const;

    /** The filtered RGB value at (s, t) for the footprint (dsdx, dtdx), (dsdy, dtdy). Thread-safe. */
    cv::Vec3f sample(float s, float t, float dsdx, float dtdx, float dsdy, float dtdy) const;

private:
    template <typename T> cv::Vec3f filter(float s, float t, float ax, float ay, int n, int level, float blend) const;

    std::vector<cv::Mat> levels_; //!< CV_8UC4 or CV_32FC4, RGB + unused
    bool isFloat_ = false;
    float scale_ = 1;             //!< 1 / 255 for 8-bit texels, 1 for float
};

} // namespace render
} // namespace cvomni

#endif
