// The check of an OpenEXR file's header before OpenEXR reads it (image_limits.hpp: the images and textures of the
// tools; the image fuzz harness).
// OpenEXR allocates what a header announces before it reads it: a 4 KB file whose string attribute claims 2 GB
// made the decoder take 2.2 GB (fuzz_image_load, regressions/image_load/oom-0e37...). The layout checked is that of
// the OpenEXR file format (openexr.com, "OpenEXR File Layout"): the magic number, a version field with flags, then
// per part a header of attributes (name, type name, both null-terminated; a 4-byte little-endian size; the value),
// ended by an empty name; a multi-part file ends its list of headers with an empty header.
#ifndef CVOMNI_TOOLS_EXR_HEADER_HPP
#define CVOMNI_TOOLS_EXR_HEADER_HPP

#include <cstddef>
#include <string>

namespace cv {
namespace omni {
namespace detail {

/** True when data starts with the OpenEXR magic number (0x76 0x2f 0x31 0x01). */
bool isExr(const unsigned char* data, size_t size);

/** Whether the OpenEXR file in data[0, size) (the whole file) has headers that fit it: every attribute's name and
type name end within their length limit (31 bytes, 255 with the long-names flag), every value fits in the bytes
that follow it, every part's data window is at most 2^20 pixels on a side (OpenCV's own limit), and the parts'
tables of chunk offsets (8 bytes a chunk: of the compression's scan lines, or of a tiled part's tiles at full
resolution) fit in what follows the headers. On false, why (when not null) says what does not fit. Files that are
not OpenEXR: false, "not an OpenEXR file". */
bool exrHeaderFits(const unsigned char* data, size_t size, std::string* why);

} // namespace detail
} // namespace omni
} // namespace cv

#endif
