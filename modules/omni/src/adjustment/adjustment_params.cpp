// The checks of a bundle adjustment's input (adjustment_params.hpp).
#include "adjustment_params.hpp"

#include "../lens/lens_models.hpp"

#include <cmath>

namespace cv {
namespace omni {
namespace detail {

std::vector<int> toIndexVector(InputArray arr, const char* what)
{
    Mat m = arr.getMat();
    if (m.empty())
        return {};
    if (m.dims != 2 || m.channels() != 1 || (m.rows != 1 && m.cols != 1))
        CV_Error(Error::StsBadSize, format("%s must be a K x 1 array of integers (got %d x %d with %d channels)",
                                           what, m.rows, m.cols, m.channels()));
    Mat d;
    m.reshape(1, static_cast<int>(m.total())).convertTo(d, CV_64F);
    std::vector<int> out(d.rows);
    for (int k = 0; k < d.rows; ++k) {
        const double v = d.at<double>(k);
        if (!(std::isfinite(v) && v == std::floor(v) && v >= 0 && v < 2147483647.0))
            CV_Error(Error::StsBadArg, format("%s[%d] must be a non-negative integer (got %g)", what, k, v));
        out[k] = static_cast<int>(v);
    }
    return out;
}

void checkTrackRules(int minTrackLength, double minTriangulationAngle)
{
    if (minTrackLength < 2)
        CV_Error(Error::StsOutOfRange, format("minTrackLength must be >= 2 observations (got %d)", minTrackLength));
    if (!(minTriangulationAngle >= 0 && minTriangulationAngle < 90))
        CV_Error(Error::StsOutOfRange,
                 format("minTriangulationAngle must be in [0, 90) degrees (got %g)", minTriangulationAngle));
}

void checkAdjustmentParams(const BundleOptions& p)
{
    if (p.loss != BA_LOSS_SQUARED && p.loss != BA_LOSS_HUBER && p.loss != BA_LOSS_CAUCHY)
        CV_Error(Error::StsBadArg, format("loss must be BA_LOSS_SQUARED, BA_LOSS_HUBER or BA_LOSS_CAUCHY (got %d)",
                                          p.loss));
    if (!(p.lossScale > 0 && std::isfinite(p.lossScale)))
        CV_Error(Error::StsOutOfRange, format("lossScale must be positive (got %g)", p.lossScale));
    if (!std::isfinite(p.threshold))
        CV_Error(Error::StsOutOfRange, "threshold must be finite");
    if (p.maxIterations < 1)
        CV_Error(Error::StsOutOfRange, format("maxIterations must be >= 1 (got %d)", p.maxIterations));
    checkTrackRules(p.minTrackLength, p.minTriangulationAngle);
    if (!(p.trackTolerance >= 0 && std::isfinite(p.trackTolerance)))
        CV_Error(Error::StsOutOfRange, format("trackTolerance must be >= 0 (got %g)", p.trackTolerance));
    if (!(std::isfinite(p.fovPriorCheck) && p.fovPriorCheck >= 0))
        CV_Error(Error::StsOutOfRange, format("fovPriorCheck must be >= 0 and finite, in standard deviations (0: the "
                                              "prior is never tested) (got %g)", p.fovPriorCheck));
    if (!std::isfinite(p.fovPriorSigma))
        CV_Error(Error::StsOutOfRange, "fovPriorSigma must be finite (0: no prior, > 0: degrees, < 0: exact)");
    if (!p.lensModel.empty() && p.lensModel != "auto") {
        lens::ModelId id;
        if (!lens::modelIdOf(p.lensModel, id))
            CV_Error(Error::StsBadArg, format("lensModel '%s' is not a lens model (division, kb, ds, eucm, mei, ocam, "
                                              "radial_poly, or auto)", p.lensModel.c_str()));
    }
    if (p.fovPriorSigma != 0 && !(p.fovPrior > 0 && p.fovPrior < 360))
        CV_Error(Error::StsOutOfRange, format("fovPrior must be the field of view in (0, 360) degrees when "
                                              "fovPriorSigma is set (got fovPrior %g, fovPriorSigma %g)",
                                              p.fovPrior, p.fovPriorSigma));
}

} // namespace detail
} // namespace omni
} // namespace cv
