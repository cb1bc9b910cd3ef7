// Long sequences (a video, or images with a keyframe step): the frames are read one at a time, twice (the view
// field in some of them, then every frame for the keyframes with their features); only the keyframes' features are
// kept.
#include "pipeline/pipeline.hpp"

#include "keyframe_overlap.hpp"
#include "opencv2/omni/keyframes.hpp"

#include <algorithm>

namespace cv {
namespace omni {
namespace pipeline {

namespace {

/** A keyframe: its frame number and its features (the pixels are not kept). */
struct Keyframe {
    int index = 0;
    detail::ImageFeatures features;
    std::string error;  // why it has no features
};

/** 2nd, 3rd, 4th, 11th, 21st, ... */
std::string ordinal(int n)
{
    const int tens = n % 100, units = n % 10;
    const char* suffix = tens >= 11 && tens <= 13 ? "th" : units == 1 ? "st" : units == 2 ? "nd" : units == 3 ? "rd" : "th";
    return std::to_string(n) + suffix;
}

/** Pass 1: the frames counted, and the view field (detected in up to about 60 frames spread over the sequence,
and in those frames together). The frames between them are stepped over (FrameSource::skip): consecutive frames of
a video add nothing to the view field or to the static pixels, and a frame converted costs as much as the
tracking of pass 2. */
SequenceViewField videoViewField(FrameSource& src, const Mat& mask, const CalibrateImagesParams& params,
                                 int& numFrames, Reporter& reporter)
{
    const bool given = params.radius > 0;
    const int hint = src.countHint();
    const int stride = hint > 60 ? (hint + 59) / 60 : 1;
    reporter.stage("reading the " + src.what() + (hint > 0 ? " (" + std::to_string(hint) + " frames)" : "") +
                   (given ? "" : ": the view field in every " +
                                     (stride > 1 ? ordinal(stride) + " frame" : std::string("frame"))));
    ViewFieldParams vfp;
    vfp.mask = mask;
    ViewFieldSequence seq;
    SequenceViewField out;
    out.mask = mask;
    std::vector<ViewField> fields;
    std::vector<char> ok;
    std::vector<std::string> names;
    Mat img;
    int k = 0;
    reporter.startClock();
    for (;;) {
        if (k % stride != 0) {
            if (!src.skip())
                break;
            ++k;
            reporter.tick(k, hint, src.name(k - 1));
            continue;
        }
        if (!src.next(img))
            break;
        if (out.size.empty())
            out.size = img.size();
        if (!mask.empty() && mask.size() != out.size)
            fail("the mask is " + std::to_string(mask.cols) + "x" + std::to_string(mask.rows) +
                 " but the frames of the " + src.what() + " are " + std::to_string(out.size.width) + "x" +
                 std::to_string(out.size.height));
        try {
            seq.add(img);
        } catch (const Exception& e) {
            fail("frame " + src.name(k) + " of the " + src.what() + ": " + e.err);
        }
        if (!given) {
            names.push_back(src.name(k));
            fields.emplace_back();
            ok.push_back(0);
            try {
                fields.back() = detectViewField(img, vfp);
                ok.back() = 1;
            } catch (const Exception& e) {
                reporter.warn("no view field found in " + src.name(k) + ": " + e.err);
            }
        }
        ++k;
        reporter.tick(k, hint, src.name(k - 1));
    }
    numFrames = k;
    if (k < 2)
        fail("the " + src.what() + " has only one frame: the calibration needs at least two views");
    out.viewField = given ? givenViewField(params, out.size, "frames", reporter)
                          : commonViewField(names, fields, ok, seq, mask, reporter);
    checkLens(out.viewField, params.fov);
    out.usable = usablePixels(mask, seq, reporter);
    return out;
}

/** At more than maxKeyframes: every other keyframe dropped and the step doubled, so that a video of any length
ends with at most that many, spread over all of it. */
void thinKeyframes(std::vector<Keyframe>& keys, KeyframeSelector& sel, int maxKeyframes, Reporter& reporter)
{
    std::vector<Keyframe> kept;
    for (size_t i = 0; i < keys.size(); i += 2)
        kept.push_back(std::move(keys[i]));
    keys = std::move(kept);
    KeyframeParams p = sel.params();
    p.minAngle = std::min(90.0, 2 * p.minAngle);
    if (p.maxFrameGap > 0)
        p.maxFrameGap *= 2;
    sel.setParams(p);
    reporter.warn("more than --max-keyframes " + std::to_string(maxKeyframes) +
                  " keyframes: every other one dropped, the step is now " + fmt("%g", p.minAngle) + " deg");
}

/** Pass 2: the keyframes (KeyframeSelector) and their SIFT features. */
std::vector<Keyframe> selectKeyframes(FrameSource& src, const SequenceViewField& svf, const MatchFeaturesParams& mp,
                                      const CalibrateImagesParams& params, int numFrames, Reporter& reporter)
{
    KeyframeParams kp;
    kp.minAngle = params.keyframeStep > 0 ? params.keyframeStep : 90.0;
    if (params.keyframeStep == 0)
        kp.maxFrameGap = 1;  // a step of 0: every frame
    kp.minTrackedFraction = params.keyframeTracks;
    kp.mask = svf.usable;
    std::unique_ptr<KeyframeSelector> sel;
    try {
        sel = std::make_unique<KeyframeSelector>(svf.viewField.camera(params.fov), kp);
    } catch (const Exception& e) {
        fail("the keyframe selection: " + e.err);
    }
    reporter.stage("choosing keyframes: a new one when the tracked points moved " + fmt("%g", kp.minAngle) +
                   " deg on the sphere (median), or fewer than " + fmt("%.0f", 100 * kp.minTrackedFraction) +
                   " % of them are still tracked; SIFT features of each");
    std::vector<Keyframe> keys;
    Mat img, last;
    KeyframeDecision d;
    src.rewind();
    reporter.startClock();
    int k = 0;
    auto addKey = [&](const Mat& image, int index) {
        Keyframe key;
        key.index = index;
        try {
            key.features = detail::detectImageFeatures(image, mp, src.name(index));
        } catch (const Exception& e) {
            key.error = e.err;
        }
        keys.push_back(std::move(key));
    };
    while (src.next(img)) {
        d = sel->add(img);
        if (d.keyframe) {
            addKey(img, k);
            if (params.maxKeyframes > 0 && static_cast<int>(keys.size()) > params.maxKeyframes)
                thinKeyframes(keys, *sel, params.maxKeyframes, reporter);
        }
        img.copyTo(last);  // the source decodes the next frame into img
        ++k;
        reporter.tick(k, numFrames,
                      std::to_string(keys.size()) + " keyframes, " + src.name(k - 1) + ": moved " +
                          fmt("%.2f", d.medianAngle) + " deg, " + std::to_string(d.tracked) + " tracks" +
                          (d.keyframe ? std::string(", keyframe (") + d.reason + ")" : std::string()),
                      d.keyframe);
    }
    // The end of the sequence is worth a keyframe when it moved half a step since the last one.
    if (!d.keyframe && !last.empty() && d.medianAngle >= 0.5 * sel->params().minAngle)
        addKey(last, k - 1);
    if (keys.size() < 2)
        fail("only one keyframe in the " + src.what() + " (" + std::to_string(numFrames) +
             " frames): the tracked points moved less than --keyframe-step " + fmt("%g", params.keyframeStep) +
             " deg over it. Does the camera move? A smaller --keyframe-step takes smaller motions");
    reporter.stage(std::to_string(keys.size()) + " keyframes of " + std::to_string(numFrames) + " frames");
    if (keys.size() < 3)
        reporter.warn("only " + std::to_string(keys.size()) + " keyframes: one pair and no bundle adjustment. The "
                      "tracked points moved little on the sphere (a short video, or a translation, whose median "
                      "parallax grows slowly); a smaller --keyframe-step (e.g. 3) takes more keyframes");
    return keys;
}

/** The global descriptors of the keyframes (bags of SIFT words) for the loop closures; empty: none. */
std::vector<Mat> keyframeWords(const std::vector<Keyframe>& keys, const CalibrateImagesParams& params, int maxGap)
{
    std::vector<Mat> globals(keys.size());
    if (params.loopPairs <= 0 || static_cast<int>(keys.size()) <= maxGap + 1)
        return globals;
    std::vector<Mat> desc;
    int total = 0;
    for (const Keyframe& k : keys) {
        desc.push_back(k.features.descriptors);
        total += k.features.descriptors.rows;
    }
    if (total >= 256) {
        detail::KeyframeVocabulary voc;
        voc.train(desc, 64, 20000, params.robust.seed);
        for (size_t k = 0; k < keys.size(); ++k)
            globals[k] = voc.describe(keys[k].features.descriptors);
    }
    return globals;
}

/** The pairs of keyframes matched: up to maxGap apart, then loop closures (keyframe_overlap.hpp). */
Matches matchKeyframes(const std::vector<Keyframe>& keys, const std::vector<Frame>& frames,
                       const MatchFeaturesParams& mp, const CalibrateImagesParams& params, int maxGap,
                       Reporter& reporter)
{
    const int kMinLoopMatches = 40;
    const double kMinSimilarity = 0.5;
    const std::vector<Mat> globals = keyframeWords(keys, params, maxGap);
    const std::vector<Vec2i> todo = detail::keyframePairs(
        globals, maxGap, globals.empty() || globals[0].empty() ? 0 : params.loopPairs, kMinSimilarity);
    int numNear = 0, loops = 0;
    for (const Vec2i& p : todo)
        numNear += p[1] - p[0] <= maxGap;
    reporter.stage("matching " + std::to_string(todo.size()) + " pairs of keyframes (" + std::to_string(numNear) +
                   " up to " + std::to_string(maxGap) + " apart, " + std::to_string(todo.size() - numNear) +
                   " loop-closure candidates by their bag of words)");
    Matches m;
    m.numPairsMatched = static_cast<int>(todo.size());
    for (const Keyframe& k : keys)
        m.frameErrors.push_back(k.error);
    reporter.startClock();
    for (size_t t = 0; t < todo.size(); ++t) {
        const int i = todo[t][0], j = todo[t][1];
        const bool loop = j - i > maxGap;
        const std::string names = frames[i].name() + " - " + frames[j].name();
        Mat p1, p2;
        int count = 0;
        if (keys[i].error.empty() && keys[j].error.empty()) {
            try {
                count = detail::matchImageFeatures(keys[i].features, keys[j].features, p1, p2, noArray(), mp);
            } catch (const Exception& e) {
                reporter.warn("no matches for " + names + ": " + e.err);
            }
        } else if (!loop) {
            reporter.warn("no matches for " + names + ": " + (keys[i].error.empty() ? keys[j].error : keys[i].error));
        }
        reporter.tick(static_cast<int>(t + 1), static_cast<int>(todo.size()),
                      names + ": " + std::to_string(count) + " matches" + (loop ? " (loop closure)" : ""));
        if (count < (loop ? kMinLoopMatches : kMinMatches)) {
            if (!loop)
                reporter.warn("pair " + names + " has " + std::to_string(count) + " matches (at least " +
                              std::to_string(kMinMatches) + " needed); the pair is not used");
            continue;
        }
        loops += loop;
        m.points1.push_back(p1);
        m.points2.push_back(p2);
        m.frames.emplace_back(i, j);
    }
    if (loops > 0)
        reporter.stage(std::to_string(loops) + " loop-closure pairs kept (" + std::to_string(kMinLoopMatches) +
                       " matches or more)");
    if (m.frames.empty())
        fail("nothing matches: no pair of keyframes has " + std::to_string(kMinMatches) +
             " or more feature matches. The frames must show one rigid, textured scene");
    return m;
}

} // namespace

CalibrateImagesResult calibrateKeyframes(FrameSource& source, const Mat& mask, const CalibrateImagesParams& params,
                                         Reporter& reporter)
{
    int numFrames = 0;
    const SequenceViewField svf = videoViewField(source, mask, params, numFrames, reporter);
    const MatchFeaturesParams mp = featureParams(svf.viewField, svf.usable, params);
    const std::vector<Keyframe> keys = selectKeyframes(source, svf, mp, params, numFrames, reporter);
    std::vector<Frame> frames;
    for (const Keyframe& k : keys)
        frames.push_back({source.path(k.index), source.name(k.index), k.index});
    const int maxGap = params.maxGap > 0 ? params.maxGap : 3;
    const Matches m = matchKeyframes(keys, frames, mp, params, maxGap, reporter);
    CalibrateImagesResult res = calibrateMatches(m, svf.viewField, params, frames, svf.size, reporter);
    res.numInputFrames = numFrames;
    res.keyframes = true;
    return res;
}

} // namespace pipeline
} // namespace omni
} // namespace cv
