// Which keyframes of a long sequence overlap beyond the consecutive ones (loop closure): a bag-of-words global
// descriptor of each keyframe's SIFT descriptors, compared by cosine similarity. Used by omni_calibrate --video to
// choose the pairs it matches; the pairs then go through the same matching and calibrateSequence as the others.
#ifndef OMNI_SRC_KEYFRAME_OVERLAP_HPP
#define OMNI_SRC_KEYFRAME_OVERLAP_HPP

#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

namespace cv {
namespace omni {
namespace detail {

/** A visual vocabulary: k-means centres of SIFT descriptors (Sivic and Zisserman, "Video Google", ICCV 2003), and
the inverse document frequency of each word over the keyframes it was trained on. */
class KeyframeVocabulary {
public:
    /** Trains `words` words on at most `sample` descriptors drawn (with `seed`) from all the keyframes'
    descriptors (N_k x 128, CV_8U or CV_32F each; empty ones are allowed). Throws when there are fewer
    descriptors than words, or words < 2. */
    void train(const std::vector<Mat>& descriptors, int words = 64, int sample = 20000, uint64_t seed = 0);

    /** The global descriptor of one keyframe: its tf-idf histogram over the words, L2-normalised (1 x words,
    CV_32F; all zeros for a keyframe without descriptors). */
    Mat describe(const Mat& descriptors) const;

    int words() const { return centers_.rows; }

private:
    Mat centers_;  // words x 128 CV_32F
    Mat idf_;      // 1 x words CV_32F
};

/** The pairs (i, j), i < j, of keyframes to match: every (k, k + g) for 1 <= g <= maxGap, then, for every keyframe
j, the `loopCandidates` earlier keyframes i < j - maxGap of the highest similarity (dot product of the global
descriptors) that reach `minSimilarity`, best first. No pair twice. */
std::vector<Vec2i> keyframePairs(const std::vector<Mat>& globals, int maxGap, int loopCandidates,
                                 double minSimilarity);

} // namespace detail
} // namespace omni
} // namespace cv

#endif
