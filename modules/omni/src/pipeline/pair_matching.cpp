// Correspondences of the pairs of images: the SIFT features of every image inside the common view field, the pairs
// up to maxGap apart matched, each re-matched under a first estimate of its epipolar geometry (guided matching).
#include "pipeline/pipeline.hpp"

#include "opencv2/omni/essential.hpp"
#include "opencv2/omni/guided_matching.hpp"

#include <algorithm>

namespace cv {
namespace omni {
namespace pipeline {

namespace {

/** Consecutive pairs first (the trajectory is chained along them), then wider gaps. */
std::vector<Vec2i> pairsToMatch(int numFrames, int maxGap)
{
    std::vector<Vec2i> todo;
    for (int gap = 1; gap <= std::min(maxGap, numFrames - 1); ++gap)
        for (int i = 0; i + gap < numFrames; ++i)
            todo.emplace_back(i, i + gap);
    return todo;
}

} // namespace

/** The features of every frame inside the common view field, each image decoded once more and released;
`errors[k]` is why frame k has none (empty when it has). */
std::vector<ImageFeatures> detectFeatures(const std::vector<Frame>& frames, const MatchFeaturesParams& mp,
                                                  Size size, uint64_t maxPixels, std::vector<std::string>& errors,
                                                  Reporter& reporter)
{
    reporter.stage("detecting SIFT features inside the view field of every image");
    std::vector<ImageFeatures> features(frames.size());
    errors.assign(frames.size(), std::string());
    for (size_t k = 0; k < frames.size(); ++k) {
        const Mat img = readImage(frames, k, size, maxPixels);
        try {
            features[k] = detail::detectImageFeatures(img, mp, frames[k].name());
        } catch (const Exception& e) {
            errors[k] = e.err;
        }
        reporter.item(static_cast<int>(k + 1), static_cast<int>(frames.size()),
                      frames[k].name() + ": " +
                          (errors[k].empty() ? std::to_string(features[k].points.size()) + " keypoints"
                                             : std::string("none (see the pairs)")));
    }
    return features;
}

/** Guided matching of one pair: a first lens and E from the matches p1, p2 (findOmniEssential as the estimation
runs it), then the features matched again under that epipolar geometry (guidedMatchFeatures). Replaces p1, p2 and
count with the guided matches when they are at least as many as the first estimate's inliers (a wrong E gathers few
matches along its curves); a first estimate that fails keeps the first matches. Returns what happened, for the
progress line. */
std::string guidedRematch(const ImageFeatures& f1, const ImageFeatures& f2, const OmniCamera& camera0,
                          const CalibrateImagesParams& params, Mat& p1, Mat& p2, int& count)
{
    OmniEssentialParams ep;
    ep.fovPriorSigma = params.fovSigma;
    OmniCamera cam;
    OmniEssentialInfo info;
    Mat E, g1, g2;
    int guided = 0;
    try {
        E = findOmniEssential(p1, p2, camera0, cam, params.robust, ep, noArray(), &info);
        if (E.empty())
            return " (guided matching not used: no first estimate)";
        guided = guidedMatchFeatures(f1, f2, cam, E, info.noiseSigma, g1, g2);
    } catch (const Exception& e) {
        return " (guided matching not used: " + e.err + ")";
    }
    if (guided < std::max(kMinMatches, info.numInliers))
        return " (guided matching not used: " + std::to_string(guided) + " guided matches for " +
               std::to_string(info.numInliers) + " inliers of the first estimate)";
    const std::string note = " (" + std::to_string(count) + " before guided matching, " +
                             std::to_string(info.numInliers) + " inliers of the first estimate)";
    p1 = g1;
    p2 = g2;
    count = guided;
    return note;
}

MatchFeaturesParams featureParams(const ViewField& vf, const Mat& usable, const CalibrateImagesParams& params)
{
    MatchFeaturesParams mp;
    mp.maxFeatures = params.maxFeatures;
    mp.center = vf.center;
    mp.radius = vf.radius;
    mp.affine = vf.affine;
    mp.mask = usable;
    mp.rootSift = params.rootSift;
    mp.perspectiveRim = params.rimViews;
    mp.fov = params.fov;
    return mp;
}

Matches matchPairs(const std::vector<Frame>& frames, const SequenceViewField& svf, const CalibrateImagesParams& params,
                   Reporter& reporter)
{
    const int maxGap = params.maxGap > 0 ? params.maxGap : 1;
    const MatchFeaturesParams mp = featureParams(svf.viewField, svf.usable, params);
    const OmniCamera camera0 = svf.viewField.camera(params.fov);
    Matches m;
    const std::vector<detail::ImageFeatures> features =
        detectFeatures(frames, mp, svf.size, params.maxImagePixels, m.frameErrors, reporter);
    const std::vector<Vec2i> todo = pairsToMatch(static_cast<int>(frames.size()), maxGap);
    reporter.stage("matching " + std::to_string(todo.size()) + " pairs of images (" +
                   std::string(params.rootSift ? "RootSIFT" : "SIFT") + " inside the view field" +
                   (params.rimViews ? ", the rim from perspective views" : "") +
                   (params.guidedMatching ? ", then guided by a first estimate per pair" : "") +
                   (maxGap > 1 ? ", frames up to " + std::to_string(maxGap) + " apart)" : ", consecutive)"));
    m.numPairsMatched = static_cast<int>(todo.size());
    for (size_t k = 0; k < todo.size(); ++k) {
        const int i = todo[k][0], j = todo[k][1];
        const std::string names = frames[i].name() + " - " + frames[j].name();
        Mat p1, p2;
        int count = 0;
        std::string guidedNote;
        try {
            for (int f : {i, j})
                if (!m.frameErrors[f].empty())
                    throw Exception(Error::StsError, m.frameErrors[f], "", "", 0);
            count = detail::matchImageFeatures(features[i], features[j], p1, p2, noArray(), mp);
            if (params.guidedMatching && count >= kMinMatches)
                guidedNote = guidedRematch(features[i], features[j], camera0, params, p1, p2, count);
        } catch (const Exception& e) {
            reporter.warn("no matches for " + names + ": " + e.err);
            count = 0;
        }
        reporter.item(static_cast<int>(k + 1), static_cast<int>(todo.size()),
                      names + ": " + std::to_string(count) + " matches" + guidedNote);
        if (count < kMinMatches) {
            reporter.warn("pair " + names + " has " + std::to_string(count) + " matches (at least " +
                          std::to_string(kMinMatches) + " needed); the pair is not used");
            continue;
        }
        m.points1.push_back(p1);
        m.points2.push_back(p2);
        m.frames.emplace_back(i, j);
    }
    if (m.frames.empty())
        fail("nothing matches: no pair of images has " + std::to_string(kMinMatches) +
             " or more feature matches. The images must show one rigid, textured scene from nearby "
             "positions, in the order of their file names");
    return m;
}

} // namespace pipeline
} // namespace omni
} // namespace cv
