// RootSIFT (Arandjelovic and Zisserman, "Three things everyone should know to improve object retrieval", CVPR 2012):
// a SIFT descriptor L1-normalised and square-rooted, so that the Euclidean distance of two RootSIFT descriptors is the
// Hellinger distance of the two SIFT histograms.
#ifndef OMNI_SRC_ROOT_SIFT_HPP
#define OMNI_SRC_ROOT_SIFT_HPP

#include <opencv2/core.hpp>

#include <cmath>

namespace cv {
namespace omni {
namespace detail {

//! RootSIFT values are stored as 8-bit integers of this many per unit (SIFT's own scale: its descriptors are 512 times
//! a unit vector, rounded).
constexpr double kRootSiftScale = 512.0;

/** N x D SIFT descriptors (any depth, non-negative values) -> N x D CV_8U RootSIFT, each row d ->
round(512 sqrt(d / |d|_1)) saturated to 255 (a unit L2 vector times 512, as SIFT stores its own; saturation needs a
bin above a quarter of the L1 norm, which SIFT's clipping of its bins at 0.2 of the L2 norm practically excludes).
An all-zero row stays zero. Stored in 8 bits as SIFT is, so that the features of a long sequence take no more
memory; the rounding leaves the matches of float RootSIFT as they were (docs/benchmarks.md). */
inline Mat rootSiftDescriptors(const Mat& sift)
{
    Mat f;
    sift.convertTo(f, CV_64F);
    Mat out(sift.rows, sift.cols, CV_8U);
    for (int i = 0; i < f.rows; ++i) {
        const double* row = f.ptr<double>(i);
        uchar* o = out.ptr<uchar>(i);
        double l1 = 0;
        for (int k = 0; k < f.cols; ++k)
            l1 += std::abs(row[k]);
        for (int k = 0; k < f.cols; ++k)
            o[k] = l1 > 0 ? saturate_cast<uchar>(kRootSiftScale * std::sqrt(std::abs(row[k]) / l1)) : 0;
    }
    return out;
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
