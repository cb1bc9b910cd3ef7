// The shared options (RobustOptions, RefineOptions): their check, and the estimators' overloads that take them.
#include "opencv2/omni/essential.hpp"
#include "opencv2/omni/options.hpp"
#include "opencv2/omni/sequence.hpp"

#include <cmath>

namespace cv {
namespace omni {

void RobustOptions::validate() const
{
    if (method != OMNI_RANSAC && method != OMNI_LMEDS && method != OMNI_LEAST_SQUARES)
        CV_Error(Error::StsBadFlag,
                 format("RobustOptions.method must be OMNI_RANSAC (%d), OMNI_LMEDS (%d) or OMNI_LEAST_SQUARES (%d) "
                        "(got %d)",
                        OMNI_RANSAC, OMNI_LMEDS, OMNI_LEAST_SQUARES, int(method)));
    if (!(confidence > 0 && confidence < 1))
        CV_Error(Error::StsOutOfRange, format("RobustOptions.confidence (prob) must be in (0, 1) (got %g)", confidence));
    if (!(threshold >= 0 && std::isfinite(threshold)))
        CV_Error(Error::StsOutOfRange,
                 format("RobustOptions.threshold must be a positive, finite number of pixels, or THRESHOLD_AUTO (0) to "
                        "estimate it from the data (got %g)",
                        threshold));
    if (maxIterations < 1)
        CV_Error(Error::StsOutOfRange, format("RobustOptions.maxIterations (maxIters) must be >= 1 (got %d)", maxIterations));
}

Mat findOmniEssential(InputArray points1, InputArray points2, const OmniCamera& camera0, OmniCamera& camera,
                      const RobustOptions& robust, const OmniEssentialParams& params, OutputArray mask,
                      OmniEssentialInfo* info)
{
    // robust is checked there, as the positional arguments it stands for (RobustOptions::validate).
    OmniEssentialParams p = params;
    p.seed = robust.seed;
    OmniEssentialInfo measured;
    const Mat E = findOmniEssential(points1, points2, camera0, camera, measured, robust.method, robust.confidence,
                                    robust.threshold, robust.maxIterations, mask, p);
    if (info)
        *info = measured;
    return E;
}

Mat findEssentialWithLens(InputArray points1, InputArray points2, const OmniCamera& camera,
                          const RobustOptions& robust, OutputArray mask)
{
    robust.validate();
    if (robust.threshold == THRESHOLD_AUTO)
        CV_Error(Error::StsOutOfRange, "RobustOptions.threshold must be given, in pixels (> 0), to findEssentialWithLens: "
                                       "it does not estimate it (THRESHOLD_AUTO)");
    if (robust.method == OMNI_LMEDS)
        CV_Error(Error::StsBadFlag, "RobustOptions.method of findEssentialWithLens must be OMNI_RANSAC or "
                                    "OMNI_LEAST_SQUARES (got OMNI_LMEDS)");
    return findEssentialWithLens(points1, points2, camera, robust.method, robust.confidence, robust.threshold,
                                 robust.maxIterations, mask, robust.seed);
}

} // namespace omni
} // namespace cv
