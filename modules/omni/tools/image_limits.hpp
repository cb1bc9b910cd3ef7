// Checks of an image file before it is decoded (omni_calibrate's images, omni_render's textures, the samples):
// the size its header claims against a limit the user can raise (--max-image-pixels), the structure of an
// OpenEXR header (exr_header.hpp), and a PNG or JPEG cut short. A decoder allocates what a header claims: a
// 72-byte PNG claiming 100000 x 100000 pixels would take 30 GB.
#ifndef CVOMNI_TOOLS_IMAGE_LIMITS_HPP
#define CVOMNI_TOOLS_IMAGE_LIMITS_HPP

#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace cvomni {
namespace tools {

/** The default of --max-image-pixels: 2^28 pixels (16384 x 16384). */
constexpr uint64_t kDefaultMaxImagePixels = uint64_t(1) << 28;

/** The size an image file's header claims. */
struct ImageHeader {
    std::string format;  //!< "png", "jpeg", "tiff", "bmp", "pnm", "pfm", "webp", "exr", "hdr"; empty if unknown
    uint64_t width = 0, height = 0;
};

/** Reads the size from the header of data[0, size) (PNG, JPEG, TIFF, BMP, PNM/PAM, PFM, WebP, OpenEXR, Radiance
HDR); false when the format is not one of those or the header is cut off before the size. */
bool readImageHeader(const unsigned char* data, size_t size, ImageHeader& header);

/** Whether a PNG (all chunks up to IEND present) or a JPEG (an end-of-image marker after the last start of scan)
is complete; true for other formats. On false, why says what is missing. */
bool imageIsComplete(const unsigned char* data, size_t size, std::string* why);

/** The whole file (a regular file, at most maxBytes), or cv::Exception naming it. */
std::vector<unsigned char> readFileBytes(const std::string& path, uint64_t maxBytes = uint64_t(1) << 32);

/** Throws cv::Exception naming `path` when the image in bytes claims more than maxPixels pixels (the message names
the claimed size and `flag`, the option that raises the limit), when it is a damaged OpenEXR file, or when it is
a truncated PNG or JPEG. */
void checkImageBytes(const std::string& path, const std::vector<unsigned char>& bytes, uint64_t maxPixels,
                     const std::string& flag = "--max-image-pixels");

/** The image in the file `path`, read once and decoded from memory (cv::imdecode with `flags`) after the checks of
checkImageBytes, with the limit raised by `flag`. Throws cv::Exception "cannot read WHAT: ..." (what: the quoted path
when empty) when the file cannot be read, is not a regular file, claims more pixels than maxPixels or than OpenCV
decodes, is damaged or cut short, or is not an image this OpenCV decodes. */
cv::Mat decodeImageFile(const std::string& path, uint64_t maxPixels, int flags, const std::string& what = std::string(),
                        const std::string& flag = "--max-image-pixels");

/** The message of an image too large for the limit (shared by the checks of the tools). */
std::string tooLargeMessage(const std::string& path, uint64_t width, uint64_t height, uint64_t maxPixels,
                            const std::string& flag);

} // namespace tools
} // namespace cvomni

#endif
