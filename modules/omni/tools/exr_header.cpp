#include "exr_header.hpp"

#include <cstdint>
#include <cstring>
#include <vector>

namespace cv {
namespace omni {
namespace detail {

namespace {

int32_t readInt32(const unsigned char* p)
{
    const uint32_t u = uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
    int32_t v;
    std::memcpy(&v, &u, sizeof v);
    return v;
}

// Scan lines per chunk of each compression (the "compression" attribute, OpenEXR's Compression enum).
int linesPerChunk(int compression)
{
    switch (compression) {
    case 0: // NONE
    case 1: // RLE
    case 2: // ZIPS
        return 1;
    case 3: // ZIP
    case 5: // PXR24
        return 16;
    case 4: // PIZ
    case 6: // B44
    case 7: // B44A
    case 8: // DWAA
        return 32;
    case 9: // DWAB
        return 256;
    default:
        return 0;
    }
}

bool fail(std::string* why, const std::string& what)
{
    if (why)
        *why = what;
    return false;
}

/** The bytes of the file and the read position in them. */
struct ExrReader {
    const unsigned char* data;
    size_t size;
    size_t maxName;
    size_t pos;

    // A null-terminated name of 1..maxName bytes at pos (0 bytes: the end of a header); false when it does not end.
    bool name(size_t& len)
    {
        len = 0;
        while (pos + len < size && data[pos + len] != 0 && len <= maxName)
            ++len;
        if (pos + len >= size || len > maxName)
            return false;
        pos += len + 1;
        return true;
    }
};

// What each part's table of chunk offsets depends on.
struct ExrPart {
    bool haveWindow = false;
    int32_t window[4] = {0, 0, 0, 0};
    int compression = -1;
    bool tiled = false;
    uint32_t tileX = 0, tileY = 0;
};

/** Reads the attribute at r.pos into part (the ones the offset table depends on); end is set at the empty name
that ends a header. False (with why) when the attribute does not fit the file. */
bool readAttribute(ExrReader& r, ExrPart& part, bool& end, std::string* why)
{
    size_t len;
    if (!r.name(len))
        return fail(why, "an attribute name does not end within " + std::to_string(r.maxName) + " bytes");
    end = len == 0;
    if (end)
        return true;
    const std::string attr(reinterpret_cast<const char*>(r.data + r.pos - len - 1), len);
    size_t typeLen;
    if (!r.name(typeLen) || typeLen == 0)
        return fail(why, "the type of attribute '" + attr + "' does not end within " +
                             std::to_string(r.maxName) + " bytes");
    const std::string type(reinterpret_cast<const char*>(r.data + r.pos - typeLen - 1), typeLen);
    if (r.pos + 4 > r.size)
        return fail(why, "the size of attribute '" + attr + "' is cut off");
    const int32_t valueSize = readInt32(r.data + r.pos);
    r.pos += 4;
    if (valueSize < 0 || static_cast<size_t>(valueSize) > r.size - r.pos)
        return fail(why, "attribute '" + attr + "' claims " + std::to_string(valueSize) + " bytes but " +
                             std::to_string(r.size - r.pos) + " follow");
    const unsigned char* value = r.data + r.pos;
    if (attr == "dataWindow" && type == "box2i" && valueSize == 16) {
        for (int k = 0; k < 4; ++k)
            part.window[k] = readInt32(value + 4 * k);
        part.haveWindow = true;
    } else if (attr == "compression" && type == "compression" && valueSize == 1) {
        part.compression = value[0];
    } else if (attr == "tiles" && type == "tiledesc" && valueSize == 9) {
        part.tileX = static_cast<uint32_t>(readInt32(value));
        part.tileY = static_cast<uint32_t>(readInt32(value + 4));
    } else if (attr == "type" && type == "string") {
        const std::string kind(reinterpret_cast<const char*>(value), static_cast<size_t>(valueSize));
        part.tiled = kind == "tiledimage" || kind == "deeptile";
    }
    r.pos += static_cast<size_t>(valueSize);
    return true;
}

/** The headers: one, or in a multi-part file a list ended by an empty header (a lone null byte). */
bool readHeaders(ExrReader& r, bool singleTiled, bool multiPart, std::vector<ExrPart>& parts, std::string* why)
{
    for (;;) {
        ExrPart part;
        part.tiled = singleTiled && !multiPart;
        for (;;) { // the attributes of a header, ended by an empty name
            bool end = false;
            if (!readAttribute(r, part, end, why))
                return false;
            if (end)
                break;
        }
        parts.push_back(part);
        if (!multiPart)
            break;
        if (r.pos >= r.size)
            return fail(why, "the list of headers is cut off");
        if (r.data[r.pos] == 0) {
            ++r.pos;
            break;
        }
    }
    return true;
}

/** Every part's offset table (8 bytes a chunk; of a tiled part's full-resolution level at least) is in the file
after the headers (`rest` bytes). */
bool offsetTablesFit(const std::vector<ExrPart>& parts, size_t rest, std::string* why)
{
    uint64_t chunks = 0;
    for (const ExrPart& part : parts) {
        if (!part.haveWindow)
            return fail(why, "no dataWindow attribute");
        const int64_t w = int64_t(part.window[2]) - part.window[0] + 1;
        const int64_t h = int64_t(part.window[3]) - part.window[1] + 1;
        if (w < 1 || h < 1 || w > (int64_t(1) << 20) || h > (int64_t(1) << 20))
            return fail(why, "the data window is " + std::to_string(w) + " x " + std::to_string(h) +
                                 " pixels (1 to 2^20 on a side)");
        if (part.tiled) {
            if (part.tileX < 1 || part.tileY < 1)
                return fail(why, "a tiled part without a tile size");
            chunks += uint64_t((w + part.tileX - 1) / part.tileX) * uint64_t((h + part.tileY - 1) / part.tileY);
        } else {
            const int lines = linesPerChunk(part.compression);
            if (lines == 0)
                return fail(why, "unknown compression " + std::to_string(part.compression));
            chunks += uint64_t((h + lines - 1) / lines);
        }
        if (chunks > rest / 8)
            return fail(why, "the table of " + std::to_string(chunks) + " chunk offsets does not fit in the file");
    }
    return true;
}

} // namespace

bool isExr(const unsigned char* data, size_t size)
{
    return data && size >= 4 && data[0] == 0x76 && data[1] == 0x2f && data[2] == 0x31 && data[3] == 0x01;
}

bool exrHeaderFits(const unsigned char* data, size_t size, std::string* why)
{
    if (!isExr(data, size))
        return fail(why, "not an OpenEXR file");
    if (size < 8)
        return fail(why, "the version field is cut off");
    const uint32_t version = static_cast<uint32_t>(readInt32(data + 4));
    const bool singleTiled = version & 0x200, longNames = version & 0x400, multiPart = version & 0x1000;
    ExrReader r{data, size, size_t(longNames ? 255 : 31), 8};
    std::vector<ExrPart> parts;
    if (!readHeaders(r, singleTiled, multiPart, parts, why))
        return false;
    return offsetTablesFit(parts, size - r.pos, why);
}

} // namespace detail
} // namespace omni
} // namespace cv
