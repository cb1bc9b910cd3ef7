// Input checks shared by the sequence functions (sequence.cpp, bundle_adjustment.cpp): lists of point arrays,
// one per pair of frames, and the frame indices of the pairs.
#ifndef OMNI_SRC_SEQUENCE_INPUT_HPP
#define OMNI_SRC_SEQUENCE_INPUT_HPP

#include <opencv2/core.hpp>

#include <vector>

namespace cv {
namespace omni {
namespace detail {

/** Every array of a list (vector<Mat>, vector<vector<Point2f>>, ...) as N x 2 CV_64F via toPoints2d; throws
when `arrays` is not a list or an array is malformed; `what` names the argument in the messages. An empty or
absent list gives an empty vector. */
std::vector<Mat> toPointList(InputArrayOfArrays arrays, const char* what);

/** points1 and points2 of a sequence (toPointList): throws unless there is at least one pair, both lists have as
many arrays and the arrays of each pair as many points. */
void toPointListPairs(InputArrayOfArrays points1, InputArrayOfArrays points2, std::vector<Mat>& P1,
                      std::vector<Mat>& P2);

/** The (i, j) frame indices of numPairs pairs: M x 2 integers (or M x 1 two-channel); empty gives the
consecutive pairs (k, k + 1). Throws on a wrong shape or count, negative, non-integer or equal indices. */
std::vector<Vec2i> pairFrameIndices(InputArray pairFrames, int numPairs);

} // namespace detail
} // namespace omni
} // namespace cv

#endif
