// Writers of the render output folder: each file is written under a temporary name in its folder and
// renamed when complete, so a file is either complete or absent (architecture.md, "Files").
#ifndef CVOMNI_RENDER_OUTPUT_HPP
#define CVOMNI_RENDER_OUTPUT_HPP

#include <opencv2/core.hpp>

#include <string>

namespace cvomni {
namespace render {

/** Creates the folder (and its parents) and checks that a file can be written there; throws
cv::Exception saying which folder and why otherwise. */
void ensureWritableFolder(const std::string& dir, const std::string& what = "output folder");

/** 8-bit RGB (or grey) image through OpenImageIO; the format follows the extension (png, tif, jpg, ...).
@param image CV_8UC3 in RGB order or CV_8UC1. */
void writeImage8(const std::string& path, const cv::Mat& image);
/** float32 single-channel OpenEXR (channel "Y"), e.g. the depth map. */
void writeFloatExr(const std::string& path, const cv::Mat& image);
/** Text file. */
void writeText(const std::string& path, const std::string& text);

/** Reads an image through OpenImageIO as float RGB (CV_32FC3) or, for exr with one channel, CV_32FC1. */
cv::Mat readImageFloat(const std::string& path);

} // namespace render
} // namespace cvomni

#endif
