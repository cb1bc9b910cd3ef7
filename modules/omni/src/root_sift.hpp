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

/** N x D descriptors (any depth, non-negative values) -> N x D CV_32F, each row d -> sqrt(d / |d|_1) (unit L2
norm); an all-zero row stays zero. */
inline Mat rootSiftDescriptors(const Mat& sift)
{
    Mat out;
    sift.convertTo(out, CV_32F);
    for (int i = 0; i < out.rows; ++i) {
        float* row = out.ptr<float>(i);
        double l1 = 0;
        for (int k = 0; k < out.cols; ++k)
            l1 += std::abs(row[k]);
        if (!(l1 > 0))
            continue;
        for (int k = 0; k < out.cols; ++k)
            row[k] = static_cast<float>(std::sqrt(std::abs(row[k]) / l1));
    }
    return out;
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
