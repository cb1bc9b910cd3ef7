// Textures of the scenes: procedurally generated ones (deterministic for a seed, written once to a cache
// folder) or image files, all read back (OpenImageIO) into mip-mapped textures in memory (mip_texture.hpp).
#ifndef CVOMNI_RENDER_TEXTURES_HPP
#define CVOMNI_RENDER_TEXTURES_HPP

#include "mip_texture.hpp"

#include <opencv2/core.hpp>

#include <memory>
#include <string>
#include <vector>

namespace cvomni {
namespace render {

/** The folder where generated textures are cached: $CVOMNI_TEXTURE_CACHE, else
$XDG_CACHE_HOME/cvomni/textures, else ~/.cache/cvomni/textures, else /tmp/cvomni-textures. */
std::string defaultTextureCache();

/** A tileable texture rich in corners and blobs (so that feature matching works): periodic fractal
noise in two random colours, overlaid with anti-aliased random rectangles, discs, rings, stripes and
checkers, wrapped around the borders. Deterministic for (seed, index). Returns CV_8UC3 RGB. */
cv::Mat generateTexture(uint64_t seed, int index, int size = 512);

/** Image files usable as textures in a folder (png, jpg, jpeg, tif, tiff, exr, bmp), sorted by name.
Throws cv::Exception when the folder does not exist or holds none. */
std::vector<std::string> listTextureFiles(const std::string& dir);

/** The texture files of a scene, each read once into a MipTexture (8-bit files as 8-bit texels, others as float). */
class TextureLibrary {
public:
    /** maxPixels: a texture whose header claims more pixels is refused (image_limits.hpp). */
    explicit TextureLibrary(uint64_t maxPixels = uint64_t(1) << 28);
    TextureLibrary(const TextureLibrary&) = delete;
    TextureLibrary& operator=(const TextureLibrary&) = delete;

    /** Adds an image file, read as it is now; throws cv::Exception if it does not exist or cannot be read, if its
    header claims more pixels than the limit (checked before any pixel is decoded), if it is a truncated PNG or
    JPEG, or if it is a volume (depth > 1). Returns its id. */
    void setMaxPixels(uint64_t maxPixels) { maxPixels_ = maxPixels; }
    int add(const std::string& path);
    /** Generates (or finds in the cache) texture `index` of `seed` and adds it. */
    int addGenerated(const std::string& cacheDir, uint64_t seed, int index);

    int size() const { return static_cast<int>(files_.size()); }
    const std::string& file(int id) const { return files_[id]; }

    const MipTexture& texture(int id) const { return *textures_[id]; }
    /** Bytes held by all the textures' pyramids. */
    size_t bytes() const;

    /** Filtered RGB lookup at (s, t) with the footprint derivatives, periodic wrap (MipTexture::sample).
    Thread-safe. */
    cv::Vec3f lookup(int id, float s, float t, float dsdx, float dtdx, float dsdy, float dtdy) const
    {
        return textures_[id]->sample(s, t, dsdx, dtdx, dsdy, dtdy);
    }

private:
    std::vector<std::string> files_;
    std::vector<std::unique_ptr<MipTexture>> textures_;
    uint64_t maxPixels_;
};

} // namespace render
} // namespace cvomni

#endif
