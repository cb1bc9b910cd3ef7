// The brightness image that the view-field detection works on, and the check of its mask: shared by detectViewField
// and ViewFieldSequence.
#ifndef OMNI_SRC_VIEW_FIELD_BRIGHTNESS_HPP
#define OMNI_SRC_VIEW_FIELD_BRIGHTNESS_HPP

#include <opencv2/core.hpp>

namespace cv {
namespace omni {
namespace detail {

/** Brightness of the image as CV_32F, one channel: the brightest colour channel, integers scaled to [0, 1].
Throws cv::Exception, its message starting with `caller`, when the image is empty, not 2-dimensional, of an
unsupported depth (CV_8U, CV_16U, CV_32F, CV_64F) or channel count (1, 3, 4), smaller than 16 x 16, or holds NaN
or infinite values. */
Mat viewFieldBrightness(InputArray image, const char* caller);

/** Throws cv::Exception, its message starting with `caller`, unless mask is CV_8UC1 of the given size. */
void checkViewFieldMask(const Mat& mask, Size size, const char* caller);

} // namespace detail
} // namespace omni
} // namespace cv

#endif
