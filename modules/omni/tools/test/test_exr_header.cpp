// Tests of the OpenEXR header check (exr_header.hpp) on files OpenCV writes, and on the damaged ones it must refuse
// before OpenEXR allocates what they announce.
#include "exr_header.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace od = cv::omni::detail;

namespace {

std::vector<unsigned char> exrOf(const cv::Mat& img, int compression)
{
    setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);
    std::vector<unsigned char> buf;
    const std::vector<int> params = {cv::IMWRITE_EXR_COMPRESSION, compression};
    EXPECT_TRUE(cv::imencode(".exr", img, buf, params));
    return buf;
}

// The offset of the 4-byte size of the attribute named name (its name and type name before it).
size_t sizeOffset(const std::vector<unsigned char>& f, const std::string& name)
{
    for (size_t i = 8; i + name.size() + 1 < f.size(); ++i)
        if (std::memcmp(&f[i], name.c_str(), name.size() + 1) == 0) {
            size_t p = i + name.size() + 1;
            while (p < f.size() && f[p] != 0)
                ++p; // the type name
            return p + 1;
        }
    ADD_FAILURE() << "no attribute " << name;
    return 0;
}

void putInt32(std::vector<unsigned char>& f, size_t at, int32_t v)
{
    uint32_t u;
    std::memcpy(&u, &v, sizeof u);
    for (int k = 0; k < 4; ++k)
        f[at + k] = static_cast<unsigned char>(u >> (8 * k));
}

} // namespace

// A single-part tiled header with the attributes the check reads: dataWindow (w x h), compression ZIP and tiles
// (tx x ty, one level), followed by extra bytes (where the offset table would be).
std::vector<unsigned char> tiledHeader(int w, int h, int tx, int ty, size_t extra)
{
    std::vector<unsigned char> f = {0x76, 0x2f, 0x31, 0x01, 2, 0x02, 0, 0}; // version 2, the tiled flag (0x200)
    auto attr = [&](const std::string& name, const std::string& type, const std::vector<int32_t>& ints,
                    size_t bytes) {
        f.insert(f.end(), name.begin(), name.end());
        f.push_back(0);
        f.insert(f.end(), type.begin(), type.end());
        f.push_back(0);
        f.resize(f.size() + 4);
        putInt32(f, f.size() - 4, static_cast<int32_t>(bytes));
        const size_t at = f.size();
        f.resize(at + bytes, 0);
        for (size_t k = 0; k < ints.size(); ++k)
            putInt32(f, at + 4 * k, ints[k]);
    };
    attr("compression", "compression", {}, 1);
    f.back() = 3; // ZIP
    attr("dataWindow", "box2i", {0, 0, w - 1, h - 1}, 16);
    attr("tiles", "tiledesc", {tx, ty}, 9);
    f.push_back(0); // the end of the header
    f.resize(f.size() + extra, 0);
    return f;
}

TEST(ExrHeader, TiledOffsetTablesMustFit)
{
    std::string why;
    // 1024 x 1024 in 64 x 64 tiles: 256 offsets, 2048 bytes.
    std::vector<unsigned char> f = tiledHeader(1024, 1024, 64, 64, 2048);
    EXPECT_TRUE(od::exrHeaderFits(f.data(), f.size(), &why)) << why;
    f = tiledHeader(1024, 1024, 64, 64, 2047);
    EXPECT_FALSE(od::exrHeaderFits(f.data(), f.size(), &why));
    EXPECT_NE(why.find("256 chunk offsets"), std::string::npos) << why;
    // One-pixel tiles: 2^20 offsets (8 MB) announced by a header of a hundred bytes.
    f = tiledHeader(1024, 1024, 1, 1, 2048);
    EXPECT_FALSE(od::exrHeaderFits(f.data(), f.size(), &why));
    f = tiledHeader(1024, 1024, 0, 64, 2048);
    EXPECT_FALSE(od::exrHeaderFits(f.data(), f.size(), &why));
    EXPECT_NE(why.find("tile size"), std::string::npos) << why;
}

TEST(ExrHeader, FilesOpenCVWritesFit)
{
    cv::Mat img(48, 64, CV_32FC3);
    cv::randu(img, 0.0f, 1.0f);
    for (int compression : {cv::IMWRITE_EXR_COMPRESSION_NO, cv::IMWRITE_EXR_COMPRESSION_ZIP,
                            cv::IMWRITE_EXR_COMPRESSION_PIZ}) {
        const std::vector<unsigned char> f = exrOf(img, compression);
        std::string why;
        EXPECT_TRUE(od::isExr(f.data(), f.size()));
        EXPECT_TRUE(od::exrHeaderFits(f.data(), f.size(), &why)) << compression << ": " << why;
        EXPECT_FALSE(cv::imdecode(f, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR).empty());
    }
}

TEST(ExrHeader, DamagedHeadersDoNotFit)
{
    cv::Mat img(48, 64, CV_32FC1, cv::Scalar(0.5));
    const std::vector<unsigned char> good = exrOf(img, cv::IMWRITE_EXR_COMPRESSION_ZIP);
    std::string why;
    // An attribute that claims more bytes than the file has (the fuzzer's 2 GB string).
    std::vector<unsigned char> f = good;
    putInt32(f, sizeOffset(f, "channels"), 0x77000013);
    EXPECT_FALSE(od::exrHeaderFits(f.data(), f.size(), &why));
    EXPECT_NE(why.find("'channels' claims 1996488723 bytes"), std::string::npos) << why;
    putInt32(f, sizeOffset(f, "channels"), -1);
    EXPECT_FALSE(od::exrHeaderFits(f.data(), f.size(), &why));
    // A data window of 2^21 lines, or one whose offset table is not in the file.
    f = good;
    const size_t window = sizeOffset(f, "dataWindow") + 4;
    putInt32(f, window + 12, (1 << 21));
    EXPECT_FALSE(od::exrHeaderFits(f.data(), f.size(), &why));
    EXPECT_NE(why.find("data window"), std::string::npos) << why;
    putInt32(f, window + 12, 1 << 19); // 2^19 lines of ZIP: 32768 offsets, 256 KB, in a file of a few KB
    EXPECT_FALSE(od::exrHeaderFits(f.data(), f.size(), &why));
    EXPECT_NE(why.find("chunk offsets"), std::string::npos) << why;
    // Cut off inside the header, and a name without its end.
    EXPECT_FALSE(od::exrHeaderFits(good.data(), 40, &why));
    f = good;
    for (size_t i = 8; i < 8 + 40; ++i)
        f[i] = 'x';
    EXPECT_FALSE(od::exrHeaderFits(f.data(), f.size(), &why));
    EXPECT_NE(why.find("does not end within 31 bytes"), std::string::npos) << why;
    // Not OpenEXR at all.
    const unsigned char png[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    EXPECT_FALSE(od::isExr(png, sizeof png));
    EXPECT_FALSE(od::exrHeaderFits(png, sizeof png, &why));
    EXPECT_FALSE(od::exrHeaderFits(nullptr, 0, &why));
}
