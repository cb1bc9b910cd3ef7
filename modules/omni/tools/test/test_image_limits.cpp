// Tests of the checks before an image is decoded (image_limits.hpp): the size a header claims (PNG, JPEG, TIFF,
// BMP, PNM, WebP, EXR) against the limit, and a PNG or JPEG cut short.
#include "image_limits.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <vector>

using namespace cvomni::tools;

namespace {

std::vector<unsigned char> encode(const std::string& ext, const cv::Mat& img)
{
    std::vector<unsigned char> buf;
    EXPECT_TRUE(cv::imencode(ext, img, buf)) << ext;
    return buf;
}

cv::Mat noise(int w, int h, int type = CV_8UC3)
{
    cv::Mat m(h, w, type);
    cv::RNG rng(7);
    rng.fill(m, cv::RNG::UNIFORM, 0, 255);
    return m;
}

void putBe32(std::vector<unsigned char>& b, size_t at, uint32_t v)
{
    b[at] = v >> 24, b[at + 1] = (v >> 16) & 255, b[at + 2] = (v >> 8) & 255, b[at + 3] = v & 255;
}

std::string errorOf(const std::string& name, const std::vector<unsigned char>& b, uint64_t limit)
{
    try {
        checkImageBytes(name, b, limit);
    } catch (const cv::Exception& e) {
        return e.err;
    }
    return "";
}

} // namespace

TEST(ImageLimits, HeaderSizesOfTheCommonFormats)
{
    const cv::Mat img = noise(37, 23);
    for (const std::string ext : {".png", ".jpg", ".tiff", ".bmp", ".ppm", ".webp"}) {
        const std::vector<unsigned char> b = encode(ext, img);
        ImageHeader h;
        ASSERT_TRUE(readImageHeader(b.data(), b.size(), h)) << ext;
        EXPECT_EQ(h.width, 37u) << ext;
        EXPECT_EQ(h.height, 23u) << ext;
        EXPECT_EQ(errorOf("x" + ext, b, 37 * 23), "") << ext;          // at the limit: accepted
        EXPECT_NE(errorOf("x" + ext, b, 37 * 23 - 1), "") << ext;      // one pixel less: refused
    }
    setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 1);
    const std::vector<unsigned char> exr = encode(".exr", noise(37, 23, CV_32FC1));
    ImageHeader h;
    ASSERT_TRUE(readImageHeader(exr.data(), exr.size(), h));
    EXPECT_EQ(h.format, "exr");
    EXPECT_EQ(h.width, 37u);
    EXPECT_EQ(h.height, 23u);
}

TEST(ImageLimits, APngClaiming100000SquaredIsRefusedWithItsSizeAndTheFlag)
{
    // The 72-byte PNG of the report: a valid 1 x 1 image whose IHDR claims 100000 x 100000.
    std::vector<unsigned char> b = encode(".png", noise(1, 1));
    putBe32(b, 16, 100000);
    putBe32(b, 20, 100000);
    const std::string err = errorOf("tex/big.png", b, kDefaultMaxImagePixels);
    EXPECT_NE(err.find("'tex/big.png' claims 100000 x 100000 pixels (10000 million)"), std::string::npos) << err;
    EXPECT_NE(err.find("--max-image-pixels"), std::string::npos) << err;
    EXPECT_EQ(err.find("CV_IO_MAX_IMAGE_PIXELS"), std::string::npos) << err;
    EXPECT_EQ(errorOf("tex/big.png", b, uint64_t(100000) * 100000), "");  // a raised limit lets it through
}

TEST(ImageLimits, TruncatedPngAndJpegAreErrorsNamingTheFile)
{
    const cv::Mat img = noise(64, 48);
    for (const std::string ext : {".png", ".jpg"}) {
        const std::vector<unsigned char> full = encode(ext, img);
        EXPECT_TRUE(imageIsComplete(full.data(), full.size(), nullptr)) << ext;
        for (size_t keep : {full.size() - 1, full.size() / 2, size_t(200)}) {
            const std::vector<unsigned char> cut(full.begin(), full.begin() + long(keep));
            const std::string err = errorOf("frames/000001" + ext, cut, kDefaultMaxImagePixels);
            EXPECT_NE(err.find("frames/000001" + ext), std::string::npos) << ext << " " << keep << ": " << err;
            EXPECT_NE(err.find("cut short"), std::string::npos) << err;
        }
    }
}

TEST(ImageLimits, ZeroSizeAndUnknownFormats)
{
    std::vector<unsigned char> b = encode(".png", noise(2, 2));
    putBe32(b, 16, 0);
    EXPECT_NE(errorOf("z.png", b, kDefaultMaxImagePixels).find("0 x 2"), std::string::npos);
    const std::vector<unsigned char> text = {'h', 'e', 'l', 'l', 'o'};
    ImageHeader h;
    EXPECT_FALSE(readImageHeader(text.data(), text.size(), h));
    EXPECT_EQ(errorOf("t.png", text, 1), "");  // not an image this check knows: left to the decoder
}
