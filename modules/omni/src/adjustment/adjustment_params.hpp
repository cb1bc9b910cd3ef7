// The checks of a bundle adjustment's input: its options and its index arrays.
#ifndef OMNI_SRC_ADJUSTMENT_PARAMS_HPP
#define OMNI_SRC_ADJUSTMENT_PARAMS_HPP

#include "opencv2/omni/bundle_adjustment.hpp"

#include <vector>

namespace cv {
namespace omni {
namespace detail {

/** Throws cv::Exception naming the option that is out of its range: minTrackLength >= 2 observations,
minTriangulationAngle in [0, 90) degrees (the track rules of BundleOptions and of RigCalibrationParams). */
void checkTrackRules(int minTrackLength, double minTriangulationAngle);

/** Throws cv::Exception naming the option of p that is out of its range. */
void checkAdjustmentParams(const BundleOptions& p);

/** A K x 1 (or 1 x K) array of non-negative integers as a vector; throws cv::Exception naming `what` otherwise. */
std::vector<int> toIndexVector(InputArray arr, const char* what);

} // namespace detail
} // namespace omni
} // namespace cv

#endif
