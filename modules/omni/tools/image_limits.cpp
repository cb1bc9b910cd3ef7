#include "image_limits.hpp"

#include "exr_header.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace cvomni {
namespace tools {

namespace {

uint32_t be32(const unsigned char* p) { return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3]; }
uint32_t be16(const unsigned char* p) { return uint32_t(p[0]) << 8 | p[1]; }
uint32_t le32(const unsigned char* p) { return uint32_t(p[3]) << 24 | uint32_t(p[2]) << 16 | uint32_t(p[1]) << 8 | p[0]; }
uint32_t le16(const unsigned char* p) { return uint32_t(p[1]) << 8 | p[0]; }
uint32_t le24(const unsigned char* p) { return uint32_t(p[2]) << 16 | uint32_t(p[1]) << 8 | p[0]; }

const unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

bool jpegSize(const unsigned char* d, size_t n, ImageHeader& h)
{
    size_t pos = 2;
    while (pos + 4 <= n) {
        if (d[pos] != 0xFF)
            return false;
        const unsigned char m = d[pos + 1];
        if (m == 0xFF) { ++pos; continue; }  // fill bytes
        if (m == 0xD8 || m == 0x01 || (m >= 0xD0 && m <= 0xD7)) { pos += 2; continue; }
        if (m == 0xD9 || m == 0xDA)
            return false;  // the end, or the scan, before any frame header
        const size_t len = be16(d + pos + 2);
        if (len < 2)
            return false;
        if (m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC) {
            if (pos + 9 > n)
                return false;
            h.height = be16(d + pos + 5);
            h.width = be16(d + pos + 7);
            h.format = "jpeg";
            return true;
        }
        pos += 2 + len;
    }
    return false;
}

bool tiffSize(const unsigned char* d, size_t n, ImageHeader& h)
{
    const bool le = d[0] == 'I';
    auto u16 = [&](size_t p) { return le ? le16(d + p) : be16(d + p); };
    auto u32 = [&](size_t p) { return le ? le32(d + p) : be32(d + p); };
    const size_t ifd = u32(4);
    if (ifd + 2 > n)
        return false;
    const size_t count = u16(ifd);
    bool haveW = false, haveH = false;
    for (size_t i = 0; i < count; ++i) {
        const size_t e = ifd + 2 + 12 * i;
        if (e + 12 > n)
            break;
        const uint32_t tag = u16(e), type = u16(e + 2);
        const uint32_t value = type == 3 ? u16(e + 8) : type == 4 ? u32(e + 8) : 0;
        if (tag == 256) { h.width = value; haveW = true; }
        if (tag == 257) { h.height = value; haveH = true; }
    }
    if (!haveW || !haveH)
        return false;
    h.format = "tiff";
    return true;
}

/** PNM (P1-P7) and PFM (PF, Pf): text numbers after the magic, comments from '#' to the end of the line. */
bool textSize(const unsigned char* d, size_t n, ImageHeader& h, const char* format)
{
    size_t pos = 2;
    uint64_t v[2];
    if (d[1] == '7') {  // PAM: WIDTH w, HEIGHT h lines
        const std::string text(reinterpret_cast<const char*>(d), std::min<size_t>(n, 4096));
        const size_t w = text.find("WIDTH"), hh = text.find("HEIGHT");
        if (w == std::string::npos || hh == std::string::npos)
            return false;
        h.width = std::strtoull(text.c_str() + w + 5, nullptr, 10);
        h.height = std::strtoull(text.c_str() + hh + 6, nullptr, 10);
        h.format = format;
        return true;
    }
    for (int k = 0; k < 2; ++k) {
        for (;;) {
            while (pos < n && std::isspace(d[pos]))
                ++pos;
            if (pos < n && d[pos] == '#') {
                while (pos < n && d[pos] != '\n')
                    ++pos;
                continue;
            }
            break;
        }
        if (pos >= n || !std::isdigit(d[pos]))
            return false;
        v[k] = 0;
        while (pos < n && std::isdigit(d[pos])) {
            if (v[k] > (uint64_t(1) << 40))
                return false;
            v[k] = v[k] * 10 + (d[pos++] - '0');
        }
    }
    h.width = v[0];
    h.height = v[1];
    h.format = format;
    return true;
}

bool exrSize(const unsigned char* d, size_t n, ImageHeader& h)
{
    static const char key[] = "dataWindow\0box2i";
    const size_t klen = sizeof key;  // with the final null
    for (size_t pos = 8; pos + klen + 4 + 16 <= n && pos < (size_t(1) << 20); ++pos) {
        if (std::memcmp(d + pos, key, klen) != 0)
            continue;
        const unsigned char* v = d + pos + klen + 4;
        const int64_t x0 = int32_t(le32(v)), y0 = int32_t(le32(v + 4)), x1 = int32_t(le32(v + 8)),
                      y1 = int32_t(le32(v + 12));
        h.width = x1 >= x0 ? uint64_t(x1 - x0 + 1) : 0;
        h.height = y1 >= y0 ? uint64_t(y1 - y0 + 1) : 0;
        h.format = "exr";
        return true;
    }
    return false;
}

bool hdrSize(const unsigned char* d, size_t n, ImageHeader& h)
{
    const std::string text(reinterpret_cast<const char*>(d), std::min<size_t>(n, 65536));
    const size_t end = text.find("\n\n");
    if (end == std::string::npos)
        return false;
    const size_t line = end + 2;
    char a[3], b[3];
    unsigned long long s1 = 0, s2 = 0;
    if (std::sscanf(text.c_str() + line, "%2s %llu %2s %llu", a, &s1, b, &s2) != 4)
        return false;
    const bool yFirst = a[1] == 'Y';
    h.height = yFirst ? s1 : s2;
    h.width = yFirst ? s2 : s1;
    h.format = "hdr";
    return true;
}

} // namespace

bool readImageHeader(const unsigned char* d, size_t n, ImageHeader& h)
{
    h = ImageHeader();
    if (n >= 24 && std::memcmp(d, kPng, 8) == 0 && std::memcmp(d + 12, "IHDR", 4) == 0) {
        h.width = be32(d + 16);
        h.height = be32(d + 20);
        h.format = "png";
        return true;
    }
    if (n >= 4 && d[0] == 0xFF && d[1] == 0xD8)
        return jpegSize(d, n, h);
    if (n >= 8 && ((d[0] == 'I' && d[1] == 'I' && d[2] == 42 && d[3] == 0) ||
                   (d[0] == 'M' && d[1] == 'M' && d[2] == 0 && d[3] == 42)))
        return tiffSize(d, n, h);
    if (n >= 26 && d[0] == 'B' && d[1] == 'M') {
        h.width = uint64_t(std::abs(int64_t(int32_t(le32(d + 18)))));
        h.height = uint64_t(std::abs(int64_t(int32_t(le32(d + 22)))));
        h.format = "bmp";
        return true;
    }
    if (n >= 3 && d[0] == 'P' && d[1] >= '1' && d[1] <= '7')
        return textSize(d, n, h, "pnm");
    if (n >= 3 && d[0] == 'P' && (d[1] == 'F' || d[1] == 'f'))
        return textSize(d, n, h, "pfm");
    if (n >= 30 && std::memcmp(d, "RIFF", 4) == 0 && std::memcmp(d + 8, "WEBP", 4) == 0) {
        h.format = "webp";
        if (std::memcmp(d + 12, "VP8X", 4) == 0) {
            h.width = le24(d + 24) + 1;
            h.height = le24(d + 27) + 1;
        } else if (std::memcmp(d + 12, "VP8L", 4) == 0) {
            const uint32_t bits = le32(d + 21);
            h.width = (bits & 0x3FFF) + 1;
            h.height = ((bits >> 14) & 0x3FFF) + 1;
        } else if (std::memcmp(d + 12, "VP8 ", 4) == 0) {
            h.width = le16(d + 26) & 0x3FFF;
            h.height = le16(d + 28) & 0x3FFF;
        } else {
            return false;
        }
        return true;
    }
    if (cv::omni::detail::isExr(d, n))
        return exrSize(d, n, h);
    if (n >= 2 && d[0] == '#' && d[1] == '?')
        return hdrSize(d, n, h);
    return false;
}

bool imageIsComplete(const unsigned char* d, size_t n, std::string* why)
{
    auto fail = [&](const std::string& w) {
        if (why)
            *why = w;
        return false;
    };
    if (n >= 8 && std::memcmp(d, kPng, 8) == 0) {
        size_t pos = 8;
        while (pos + 12 <= n) {
            const uint64_t len = be32(d + pos);
            const bool end = std::memcmp(d + pos + 4, "IEND", 4) == 0;
            if (pos + 12 + len > n)
                return fail("a PNG cut short: its chunk '" +
                            std::string(reinterpret_cast<const char*>(d + pos + 4), 4) + "' claims " +
                            std::to_string(len) + " bytes but " + std::to_string(n - pos - 12) + " follow");
            if (end)
                return true;
            pos += 12 + len;
        }
        return fail("a PNG cut short: it ends before its IEND chunk");
    }
    if (n >= 2 && d[0] == 0xFF && d[1] == 0xD8) {
        // The entropy-coded data of a scan holds no 0xFF 0xD9 (a 0xFF there is followed by 0x00 or a restart
        // marker): an end-of-image marker after the last start-of-scan marker means the image is all there.
        size_t lastScan = std::string::npos;
        for (size_t i = 2; i + 1 < n; ++i)
            if (d[i] == 0xFF && d[i + 1] == 0xDA)
                lastScan = i;
        if (lastScan == std::string::npos)
            return fail("a JPEG cut short: it ends before its image data (no start-of-scan marker)");
        for (size_t i = lastScan + 2; i + 1 < n; ++i)
            if (d[i] == 0xFF && d[i + 1] == 0xD9)
                return true;
        return fail("a JPEG cut short: no end-of-image marker after its image data");
    }
    return true;
}

std::vector<unsigned char> readFileBytes(const std::string& path, uint64_t maxBytes)
{
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        CV_Error(cv::Error::StsError, "cannot read '" + path + "': " + std::strerror(errno));
    struct stat st;
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        ::close(fd);
        CV_Error(cv::Error::StsBadArg, "cannot read '" + path + "': not a regular file");
    }
    if (uint64_t(st.st_size) > maxBytes) {
        ::close(fd);
        CV_Error(cv::Error::StsBadArg, cv::format("cannot read '%s': %.4g GB, more than an image file may be",
                                                  path.c_str(), double(st.st_size) / 1e9));
    }
    std::vector<unsigned char> bytes(size_t(st.st_size));
    size_t got = 0;
    while (got < bytes.size()) {
        const ssize_t r = ::read(fd, bytes.data() + got, bytes.size() - got);
        if (r < 0 && errno == EINTR)
            continue;
        if (r <= 0)
            break;
        got += size_t(r);
    }
    ::close(fd);
    bytes.resize(got);
    return bytes;
}

namespace {

/** Millions of pixels as a person writes them: 4 significant digits, never an exponent ("10000", "0.0655"). */
std::string millions(double pixels)
{
    const double m = pixels / 1e6;
    return m >= 1000 ? cv::format("%.0f", m) : cv::format("%.4g", m);
}

} // namespace

std::string tooLargeMessage(const std::string& path, uint64_t width, uint64_t height, uint64_t maxPixels,
                            const std::string& flag)
{
    return cv::format("'%s' claims %llu x %llu pixels (%s million), more than %s %llu (%s million); raise %s if "
                      "the image is really that large",
                      path.c_str(), (unsigned long long)width, (unsigned long long)height,
                      millions(double(width) * double(height)).c_str(), flag.c_str(), (unsigned long long)maxPixels,
                      millions(double(maxPixels)).c_str(), flag.c_str());
}

void checkImageBytes(const std::string& path, const std::vector<unsigned char>& bytes, uint64_t maxPixels,
                     const std::string& flag)
{
    if (cv::omni::detail::isExr(bytes.data(), bytes.size())) {
        std::string why;
        if (!cv::omni::detail::exrHeaderFits(bytes.data(), bytes.size(), &why))
            CV_Error(cv::Error::StsBadArg, "cannot read '" + path + "': a damaged OpenEXR header (" + why + ")");
    }
    ImageHeader h;
    if (readImageHeader(bytes.data(), bytes.size(), h)) {
        if (h.width == 0 || h.height == 0)
            CV_Error(cv::Error::StsBadArg, cv::format("cannot read '%s': its %s header claims %llu x %llu pixels",
                                                      path.c_str(), h.format.c_str(), (unsigned long long)h.width,
                                                      (unsigned long long)h.height));
        if (double(h.width) * double(h.height) > double(maxPixels))
            CV_Error(cv::Error::StsBadArg, tooLargeMessage(path, h.width, h.height, maxPixels, flag));
    }
    std::string why;
    if (!imageIsComplete(bytes.data(), bytes.size(), &why))
        CV_Error(cv::Error::StsBadArg, "cannot read '" + path + "': " + why);
}

cv::Mat decodeImageFile(const std::string& path, uint64_t maxPixels, int flags, const std::string& what,
                        const std::string& flag)
{
    const std::string name = what.empty() ? "'" + path + "'" : what;
    cv::Mat img;
    try {
        const std::vector<unsigned char> bytes = readFileBytes(path);
        checkImageBytes(path, bytes, maxPixels, flag);
        img = cv::imdecode(bytes, flags);
    } catch (const cv::Exception& e) {
        if (e.err.find("CV_IO_MAX_IMAGE_PIXELS") != std::string::npos)
            CV_Error(cv::Error::StsError, "cannot read " + name + ": its header claims more pixels than OpenCV decodes "
                                          "(2^30; the environment variable OPENCV_IO_MAX_IMAGE_PIXELS raises that)");
        CV_Error(cv::Error::StsError, e.err.rfind("cannot read", 0) == 0 ? e.err : "cannot read " + name + ": " + e.err);
    }
    if (img.empty())
        CV_Error(cv::Error::StsError,
                 "cannot read " + name + ": not an image, damaged, or a format this OpenCV cannot decode");
    return img;
}

} // namespace tools
} // namespace cvomni
