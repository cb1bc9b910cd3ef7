#include "textures.hpp"
#include "image_limits.hpp"
#include "output.hpp"

#include <OpenImageIO/imageio.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>

namespace fs = std::filesystem;

namespace cvomni {
namespace render {

std::string defaultTextureCache()
{
    if (const char* e = std::getenv("CVOMNI_TEXTURE_CACHE"); e && *e)
        return e;
    if (const char* e = std::getenv("XDG_CACHE_HOME"); e && *e)
        return (fs::path(e) / "cvomni" / "textures").string();
    if (const char* e = std::getenv("HOME"); e && *e)
        return (fs::path(e) / ".cache" / "cvomni" / "textures").string();
    return "/tmp/cvomni-textures";
}

namespace {

/** Periodic value noise: a random lattice of period `cells`, smoothly interpolated. */
cv::Mat periodicNoise(cv::RNG& rng, int size, int cells)
{
    cv::Mat lattice(cells, cells, CV_32F);
    rng.fill(lattice, cv::RNG::UNIFORM, 0.0f, 1.0f);
    cv::Mat out(size, size, CV_32F);
    for (int y = 0; y < size; ++y) {
        const float fy = float(y) * cells / size;
        const int y0 = int(fy) % cells, y1 = (y0 + 1) % cells;
        float ty = fy - std::floor(fy);
        ty = ty * ty * (3 - 2 * ty);
        for (int x = 0; x < size; ++x) {
            const float fx = float(x) * cells / size;
            const int x0 = int(fx) % cells, x1 = (x0 + 1) % cells;
            float tx = fx - std::floor(fx);
            tx = tx * tx * (3 - 2 * tx);
            const float a = lattice.at<float>(y0, x0) * (1 - tx) + lattice.at<float>(y0, x1) * tx;
            const float b = lattice.at<float>(y1, x0) * (1 - tx) + lattice.at<float>(y1, x1) * tx;
            out.at<float>(y, x) = a * (1 - ty) + b * ty;
        }
    }
    return out;
}

cv::Scalar randomColour(cv::RNG& rng)
{
    // One draw per statement, the last component first: a function's arguments are evaluated in an unspecified order
    // (GCC last to first, clang first to last), and the data must not depend on the compiler.
    const auto rz = rng.uniform(0, 256);
    const auto ry = rng.uniform(0, 256);
    const auto rx = rng.uniform(0, 256);
    return cv::Scalar(rx, ry, rz);
}

} // namespace

cv::Mat generateTexture(uint64_t seed, int index, int size)
{
    cv::RNG rng(seed * 0x9E3779B97F4A7C15ull + uint64_t(index) * 0xBF58476D1CE4E5B9ull + 1);
    // Background: fractal noise (4 octaves) between two colours.
    cv::Mat f = cv::Mat::zeros(size, size, CV_32F);
    float amp = 0.5f, total = 0;
    for (int o = 0, cells = 4; o < 4; ++o, cells *= 2, amp *= 0.5f) {
        f += amp * periodicNoise(rng, size, cells);
        total += amp;
    }
    f /= total;
    const cv::Scalar c0 = randomColour(rng), c1 = randomColour(rng);
    cv::Mat img(size, size, CV_8UC3);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            const float t = f.at<float>(y, x);
            cv::Vec3b& p = img.at<cv::Vec3b>(y, x);
            for (int c = 0; c < 3; ++c)
                p[c] = cv::saturate_cast<uchar>(c0[c] * (1 - t) + c1[c] * t);
        }
    // Shapes, each drawn at the 9 periodic offsets so the texture tiles without seams.
    const int shapes = 50 + rng.uniform(0, 40);
    for (int k = 0; k < shapes; ++k) {
        const int kind = rng.uniform(0, 6);
        const cv::Scalar col = randomColour(rng);
        const auto ry = rng.uniform(0, size);
        const auto rx = rng.uniform(0, size);
        const cv::Point c(rx, ry);
        const int s = rng.uniform(size / 40, size / 8);
        const int s2 = rng.uniform(size / 40, size / 8);
        const double angle = rng.uniform(0.0, 180.0);
        for (int oy = -1; oy <= 1; ++oy)
            for (int ox = -1; ox <= 1; ++ox) {
                const cv::Point o = c + cv::Point(ox * size, oy * size);
                switch (kind) {
                case 0: { // rotated rectangle
                    cv::Point2f pts[4];
                    cv::RotatedRect(o, cv::Size2f(float(s), float(s2)), float(angle)).points(pts);
                    std::vector<cv::Point> poly(pts, pts + 4);
                    cv::fillConvexPoly(img, poly, col, cv::LINE_AA);
                    break;
                }
                case 1: cv::circle(img, o, s / 2, col, cv::FILLED, cv::LINE_AA); break;
                case 2: cv::circle(img, o, s / 2, col, std::max(2, s / 8), cv::LINE_AA); break;
                case 3: cv::ellipse(img, o, cv::Size(s / 2, s2 / 3 + 1), angle, 0, 360, col, cv::FILLED,
                                    cv::LINE_AA); break;
                case 4: { // small checkerboard
                    const int n = 4, cell = std::max(3, s / n);
                    for (int i = 0; i < n; ++i)
                        for (int j = 0; j < n; ++j)
                            if ((i + j) % 2 == 0)
                                cv::rectangle(img, o + cv::Point(i * cell, j * cell),
                                              o + cv::Point((i + 1) * cell - 1, (j + 1) * cell - 1), col,
                                              cv::FILLED);
                    break;
                }
                default: { // triangle
                    std::vector<cv::Point> tri = {o, o + cv::Point(s, s2 / 3), o + cv::Point(s / 3, s2)};
                    cv::fillConvexPoly(img, tri, col, cv::LINE_AA);
                    break;
                }
                }
            }
    }
    return img; // channels in RNG order: call them RGB
}

std::vector<std::string> listTextureFiles(const std::string& dir)
{
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
        CV_Error(cv::Error::StsBadArg, "texture folder " + dir + " does not exist");
    std::vector<std::string> files;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
        std::string ext = e.path().extension().string();
        std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
        if (e.is_regular_file() && (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".tif" ||
                                    ext == ".tiff" || ext == ".exr" || ext == ".bmp"))
            files.push_back(e.path().string());
    }
    std::sort(files.begin(), files.end());
    if (files.empty())
        CV_Error(cv::Error::StsBadArg,
                 "texture folder " + dir + " holds no image files (png, jpg, jpeg, tif, tiff, exr, bmp)");
    return files;
}

TextureLibrary::TextureLibrary(uint64_t maxPixels) : maxPixels_(maxPixels) {}

size_t TextureLibrary::bytes() const
{
    size_t n = 0;
    for (const auto& t : textures_)
        n += t->bytes();
    return n;
}

int TextureLibrary::add(const std::string& path)
{
    std::error_code ec;
    if (!fs::is_regular_file(path, ec))
        CV_Error(cv::Error::StsBadArg, "texture file " + path + " does not exist");
    // Before any pixel is decoded: the size its header claims (from the bytes, and as OpenImageIO reads the
    // header: ImageInput::open reads no pixels), a damaged OpenEXR header, a PNG or JPEG cut short.
    tools::checkImageBytes(path, tools::readFileBytes(path), maxPixels_, "--max-image-pixels");
    auto in = OIIO::ImageInput::open(path);
    if (!in)
        CV_Error(cv::Error::StsBadArg, "cannot read texture " + path + ": " + OIIO::geterror());
    const OIIO::ImageSpec& h = in->spec();
    const uint64_t w = uint64_t(std::max(h.width, 0)), hh = uint64_t(std::max(h.height, 0)),
                   d = uint64_t(std::max(h.depth, 1));
    if (w == 0 || hh == 0 || h.nchannels < 1)
        CV_Error(cv::Error::StsBadArg, "cannot read texture " + path + ": its header claims no pixels");
    if (double(w) * double(hh) * double(d) > double(maxPixels_))
        CV_Error(cv::Error::StsBadArg, tools::tooLargeMessage(path, w, hh * d, maxPixels_, "--max-image-pixels"));
    if (d > 1)
        CV_Error(cv::Error::StsBadArg, "cannot use texture " + path + ": it is a volume (depth " +
                                           std::to_string(d) + "), a texture is an image");
    // 8-bit files keep 8-bit texels (a quarter of the memory); any other format is read as float.
    const bool eightBit = h.format == OIIO::TypeDesc::UINT8;
    const int nc = std::min(h.nchannels, 4);
    cv::Mat pixels(int(hh), int(w), CV_MAKETYPE(eightBit ? CV_8U : CV_32F, nc));
    if (!in->read_image(0, 0, 0, nc, eightBit ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT, pixels.data))
        CV_Error(cv::Error::StsBadArg, "cannot read texture " + path + ": " + in->geterror());
    in->close();
    textures_.push_back(std::make_unique<MipTexture>(pixels));
    files_.push_back(path);
    return size() - 1;
}

int TextureLibrary::addGenerated(const std::string& cacheDir, uint64_t seed, int index)
{
    const std::string path =
        (fs::path(cacheDir) / cv::format("texture_v1_s%llu_%03d.png", (unsigned long long)seed, index)).string();
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) {
        ensureWritableFolder(cacheDir, "texture cache folder");
        writeImage8(path, generateTexture(seed, index)); // temp + rename: safe with concurrent renders
    }
    return add(path);
}

} // namespace render
} // namespace cvomni
