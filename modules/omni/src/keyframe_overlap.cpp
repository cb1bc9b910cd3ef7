// The bag-of-words overlap of keyframes (keyframe_overlap.hpp).
#include "keyframe_overlap.hpp"

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

namespace cv {
namespace omni {
namespace detail {

namespace {

Mat asFloat(const Mat& d)
{
    Mat f;
    d.convertTo(f, CV_32F);
    return f;
}

/** The word of every row of `d` (the nearest centre, L2). */
std::vector<int> assign(const Mat& d, const Mat& centers)
{
    std::vector<int> w;
    if (d.empty())
        return w;
    BFMatcher matcher(NORM_L2);
    std::vector<DMatch> m;
    matcher.match(asFloat(d), centers, m);
    w.resize(static_cast<size_t>(d.rows), -1);
    for (const DMatch& x : m)
        w[static_cast<size_t>(x.queryIdx)] = x.trainIdx;
    return w;
}

} // namespace

void KeyframeVocabulary::train(const std::vector<Mat>& descriptors, int words, int sample, uint64_t seed)
{
    CV_Assert(words >= 2 && sample >= words);
    int total = 0;
    for (const Mat& d : descriptors) {
        CV_Assert(d.empty() || (d.cols == 128 && (d.type() == CV_8U || d.type() == CV_32F)));
        total += d.rows;
    }
    if (total < words)
        CV_Error(Error::StsBadArg, "KeyframeVocabulary::train: " + std::to_string(total) +
                                       " descriptors for " + std::to_string(words) + " words");
    // A sample drawn uniformly over all the descriptors, in a fixed order (the seed).
    std::vector<int> index(static_cast<size_t>(total));
    std::iota(index.begin(), index.end(), 0);
    RNG rng(seed ? seed : 0x9e3779b97f4a7c15ULL);
    const int n = std::min(total, sample);
    for (int i = 0; i < n; ++i)
        std::swap(index[static_cast<size_t>(i)], index[static_cast<size_t>(i + rng.uniform(0, total - i))]);
    std::sort(index.begin(), index.begin() + n);
    Mat data(n, 128, CV_32F);
    size_t k = 0, next = 0;
    int base = 0;
    for (const Mat& d : descriptors) {
        const Mat f = asFloat(d);
        while (next < static_cast<size_t>(n) && index[next] < base + d.rows) {
            f.row(index[next] - base).copyTo(data.row(static_cast<int>(k++)));
            ++next;
        }
        base += d.rows;
    }
    Mat labels;
    theRNG().state = seed ? seed : 0x9e3779b97f4a7c15ULL;  // kmeans++ draws from theRNG(): the same words each run
    kmeans(data, words, labels, TermCriteria(TermCriteria::COUNT + TermCriteria::EPS, 20, 1e-3), 1,
           KMEANS_PP_CENTERS, centers_);
    // The inverse document frequency over the keyframes: a word seen in every keyframe says nothing of overlap.
    std::vector<int> docs(static_cast<size_t>(words), 0);
    int numDocs = 0;
    for (const Mat& d : descriptors) {
        if (d.empty())
            continue;
        ++numDocs;
        std::vector<char> seen(static_cast<size_t>(words), 0);
        for (int w : assign(d, centers_))
            if (w >= 0)
                seen[static_cast<size_t>(w)] = 1;
        for (int w = 0; w < words; ++w)
            docs[static_cast<size_t>(w)] += seen[static_cast<size_t>(w)];
    }
    idf_.create(1, words, CV_32F);
    for (int w = 0; w < words; ++w)
        idf_.at<float>(w) = static_cast<float>(std::log((numDocs + 1.0) / (docs[static_cast<size_t>(w)] + 1.0)) + 1e-3);
}

Mat KeyframeVocabulary::describe(const Mat& descriptors) const
{
    CV_Assert(!centers_.empty());
    Mat h(1, centers_.rows, CV_32F, Scalar(0));
    for (int w : assign(descriptors, centers_))
        if (w >= 0)
            h.at<float>(w) += 1.0f;
    h = h.mul(idf_);
    const double n = norm(h);
    if (n > 0)
        h /= n;
    return h;
}

std::vector<Vec2i> keyframePairs(const std::vector<Mat>& globals, int maxGap, int loopCandidates,
                                 double minSimilarity)
{
    CV_Assert(maxGap >= 1 && loopCandidates >= 0);
    const int n = static_cast<int>(globals.size());
    std::vector<Vec2i> pairs;
    for (int gap = 1; gap <= std::min(maxGap, n - 1); ++gap)
        for (int i = 0; i + gap < n; ++i)
            pairs.emplace_back(i, i + gap);
    if (loopCandidates == 0)
        return pairs;
    for (int j = 0; j < n; ++j) {
        std::vector<std::pair<double, int>> cand;
        for (int i = 0; i < j - maxGap; ++i) {
            if (globals[static_cast<size_t>(i)].empty() || globals[static_cast<size_t>(j)].empty())
                continue;
            const double s = globals[static_cast<size_t>(i)].dot(globals[static_cast<size_t>(j)]);
            if (s >= minSimilarity)
                cand.emplace_back(-s, i);
        }
        std::sort(cand.begin(), cand.end());
        for (size_t c = 0; c < cand.size() && c < static_cast<size_t>(loopCandidates); ++c)
            pairs.emplace_back(cand[c].second, j);
    }
    return pairs;
}

} // namespace detail
} // namespace omni
} // namespace cv
