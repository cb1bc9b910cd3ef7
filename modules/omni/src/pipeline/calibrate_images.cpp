// calibrateImages and calibrateVideo (calibrate.hpp): the options checked, then the stages of pipeline.hpp.
#include "pipeline/pipeline.hpp"

#include <algorithm>
#include <cmath>

namespace cv {
namespace omni {

namespace {

void outOfRange(const std::string& message)
{
    CV_Error(Error::StsOutOfRange, message);
}

} // namespace

void CalibrateImagesParams::validate() const
{
    using pipeline::fmt;
    if (!std::isfinite(fovSigma))
        outOfRange("--fov-sigma must be a finite number of degrees (got " + fmt("%g", fovSigma) + ")");
    if (fovSigma > 0 && fovSigma < 1e-6)
        outOfRange("--fov-sigma " + fmt("%g", fovSigma) +
                   " is too small to weigh against the residuals (>= 1e-6 degrees); a negative value makes --fov "
                   "exact");
    static const char* const kModels[] = {"division", "kb", "ds", "eucm", "mei", "radial_poly", "ocam", "auto"};
    if (std::find(std::begin(kModels), std::end(kModels), lensModel) == std::end(kModels))
        outOfRange("--lens-model '" + lensModel + "' is not one of division, kb, ds, eucm, mei, radial_poly, ocam, "
                   "auto");
    if (fovSigma < 0 && lensModel != "division")
        outOfRange("a negative --fov-sigma (the view angle exact) is the division lens's one-parameter model; with "
                   "--lens-model " + lensModel + " give a positive --fov-sigma");
    if (!(fovCheck >= 0 && std::isfinite(fovCheck)))
        outOfRange("--fov-check must be >= 0 and finite, in standard deviations (0: the prior is never tested) "
                   "(got " + fmt("%g", fovCheck) + ")");
    if (!(fov > 0 && fov < 360))
        outOfRange("--fov must be the lens's full view angle in degrees, in (0, 360) (got " + fmt("%g", fov) + ")");
    if (!(robust.threshold >= 0 && robust.threshold <= 1000))
        outOfRange("--threshold must be a number of pixels in (0, 1000], or auto (0) to estimate it from the "
                   "matches (got " + fmt("%g", robust.threshold) + ")");
    robust.validate();
    if (robust.method != OMNI_RANSAC)
        outOfRange("robust.method must be OMNI_RANSAC (" + std::to_string(int(OMNI_RANSAC)) + "): the approach decides "
                   "where least squares runs (got " + std::to_string(int(robust.method)) + ")");
    if (maxFeatures < 0)
        outOfRange("--max-features must be >= 0 (0 keeps every keypoint)");
    if (approach < SEQUENCE_PER_PAIR || approach > SEQUENCE_MEDIAN_RANSAC)
        outOfRange("--approach must be 1, 2 or 3 (got " + std::to_string(approach) + ")");
    if (maxGap < 0)
        outOfRange("--max-gap must be >= 1, or 0 for the default (got " + std::to_string(maxGap) + ")");
    if (!(radius >= 0 && std::isfinite(radius)))
        outOfRange("--radius must be a positive number of pixels, or 0 to detect the view field (got " +
                   fmt("%g", radius) + ")");
    if (radius > 0 && !(std::isfinite(center.x) && std::isfinite(center.y)))
        outOfRange("--center must be finite (got " + fmt("%g", center.x) + " " + fmt("%g", center.y) + ")");
    if (!mask.empty() && mask.channels() != 1)
        outOfRange("the mask must have one channel (non-zero = usable; got " + std::to_string(mask.channels()) + ")");
    if (maxImagePixels < 1)
        outOfRange("--max-image-pixels must be >= 1");
    if (std::isnan(keyframeStep) || keyframeStep >= 90)
        outOfRange("--keyframe-step must be in [0, 90) degrees (0: every frame) (got " + fmt("%g", keyframeStep) + ")");
    if (!(keyframeTracks >= 0 && keyframeTracks < 1))
        outOfRange("--keyframe-tracks must be a fraction in [0, 1) (got " + fmt("%g", keyframeTracks) + ")");
    if (maxKeyframes < 0)
        outOfRange("--max-keyframes must be >= 0 (0: no limit; got " + std::to_string(maxKeyframes) + ")");
    if (loopPairs < 0)
        outOfRange("--loop-pairs must be >= 0 (got " + std::to_string(loopPairs) + ")");
}

namespace {

CalibrateImagesResult calibrateFrames(const std::vector<pipeline::Frame>& frames, const std::string& folder,
                                      const CalibrateImagesParams& params, pipeline::Reporter& reporter)
{
    const Mat mask = pipeline::readMask(params, folder, reporter);
    if (params.keyframeStep >= 0) {
        std::unique_ptr<pipeline::FrameSource> src = pipeline::folderSource(frames, folder, params.maxImagePixels);
        return pipeline::calibrateKeyframes(*src, mask, params, reporter);
    }
    const pipeline::SequenceViewField svf = pipeline::imagesViewField(frames, mask, params, reporter);
    const pipeline::Matches m = pipeline::matchPairs(frames, svf, params, reporter);
    return pipeline::calibrateMatches(m, svf.viewField, params, frames, svf.size, reporter);
}

} // namespace

CalibrateImagesResult calibrateImages(const std::string& folder, const CalibrateImagesParams& params,
                                      const CalibrateProgressCallback& progress)
{
    params.validate();
    std::vector<std::string> warnings;
    pipeline::Reporter reporter(progress, warnings);
    const std::vector<pipeline::Frame> frames = pipeline::listImages(folder, reporter);
    CalibrateImagesResult res = calibrateFrames(frames, folder, params, reporter);
    res.warnings = warnings;
    return res;
}

CalibrateImagesResult calibrateImages(const std::vector<std::string>& files, const CalibrateImagesParams& params,
                                      const CalibrateProgressCallback& progress)
{
    params.validate();
    std::vector<std::string> warnings;
    pipeline::Reporter reporter(progress, warnings);
    const std::vector<pipeline::Frame> frames = pipeline::imageFrames(files);
    CalibrateImagesResult res = calibrateFrames(frames, std::string(), params, reporter);
    res.warnings = warnings;
    return res;
}

CalibrateImagesResult calibrateVideo(const std::string& file, const CalibrateImagesParams& params,
                                     const CalibrateProgressCallback& progress)
{
    CalibrateImagesParams p = params;
    if (p.keyframeStep < 0)
        p.keyframeStep = 10.0;
    p.validate();
    std::vector<std::string> warnings;
    pipeline::Reporter reporter(progress, warnings);
    std::unique_ptr<pipeline::FrameSource> src = pipeline::videoSource(file, p.maxImagePixels, reporter);
    const Mat mask = pipeline::readMask(p, std::string(), reporter);
    CalibrateImagesResult res = pipeline::calibrateKeyframes(*src, mask, p, reporter);
    res.warnings = warnings;
    return res;
}

} // namespace omni
} // namespace cv
