// Non-linear refinement of the lens (a, b) and the relative pose (R, t) on the inliers: the
// paper's estimate is "a starting point for a bundle adjustment"; this is the two-view version of it.
#ifndef OMNI_SRC_REFINE_HPP
#define OMNI_SRC_REFINE_HPP

#include "epipolar_residual.hpp"

#include <opencv2/core.hpp>

#include <vector>

namespace cv {
namespace omni {
namespace detail {

/** A lens and a relative pose X2 = R X1 + t, |t| = 1; E = [t]x R. */
struct LensPose {
    double a = 1.0;
    double b = 0.0;
    Matx33d R = Matx33d::eye();
    Vec3d t = Vec3d(1, 0, 0);
    Matx33d essential() const;
};

/** The settings of one Levenberg-Marquardt refinement of a LensPose (refineLensPose): what the public RefineOptions
asks for, in model units, with the schedule of rounds, the subset and the known-lens switch of the local
optimisation. */
struct RefineSettings {
    double scale = 1000.0;   //!< pixels per model unit (for the pixel residual)
    double threshold = 1.0;  //!< inlier threshold in pixels, also the scale of the Cauchy loss
    double viewRadius = 0.5; //!< view-field radius in model units: (a, b) must stay a valid lens up to it
    int maxIters = 30;       //!< Levenberg-Marquardt iterations per round
    int maxRounds = 3;       //!< rounds of refine + inlier re-selection over all points
    bool fixLens = false;    //!< refine the pose only (known lens)
    int maxPoints = 0;       //!< > 0: use at most this many inliers (evenly spread) in LM (for LO inside RANSAC)
    bool leaveOneOut = false; //!< after the rounds, drop the inliers whose leave-one-out residual is not below
                              //!< the threshold and refit, until none is dropped (at most kLeaveOneOutPasses
                              //!< passes; the final refinement of the estimate)
    double lossScale = 0;    //!< scale of the Cauchy loss in pixels; 0: the threshold. The final refinement uses a
                             //!< multiple of the threshold: in effect least squares on the selected set
    /** every selection also needs the point in front of both cameras under the model's (R, t) where its parallax
    decides it (cheiralityCut); the final refinement of findOmniEssential */
    bool cheirality = false;
    /** The field-of-view prior (findOmniEssential's OmniEssentialParams::fovPriorSigma): 0 off; > 0 the standard
    deviation in degrees of the full view angle 2 theta(viewRadius) about 2 thetaM, the cost term
    ((2 theta(viewRadius) - 2 thetaM) / fovPriorSigma)^2 added to the squared pixel residuals (so weighted as against
    residuals of one pixel of noise, as BundleOptions::fovPriorSigma); < 0 theta(viewRadius) = thetaM
    exactly (the paper's one-parameter lens, a = thetaM (1 + b R^2) / R): only b is estimated, a follows. */
    double fovPriorSigma = 0;
    double thetaM = 0; //!< half view angle of the prior at viewRadius, radians (read when fovPriorSigma != 0)
};

/** The prior's term of the cost (RefineSettings::fovPriorSigma): 0 when off or exact. */
double fovPriorCost(double a, double b, const RefineSettings& options);

/** a of the one-parameter lens of b: theta(viewRadius) = thetaM (the exact prior, fovPriorSigma < 0). */
inline double aOnViewField(double b, const RefineSettings& options)
{
    return lens::DivisionLens::aOfViewAngle(b, options.viewRadius, options.thetaM);
}

/** At most maxPoints of the indices idx, evenly spread: idx[k size / maxPoints] for k < maxPoints (unchanged when
maxPoints <= 0 or idx is no longer). The local optimisation and the fits of selectOmniMotion work on such a subset. */
inline void keepEvenlySpread(std::vector<int>& idx, int maxPoints)
{
    if (maxPoints <= 0 || static_cast<int>(idx.size()) <= maxPoints)
        return;
    std::vector<int> sub(maxPoints);
    for (int k = 0; k < maxPoints; ++k)
        sub[k] = idx[static_cast<size_t>(k) * idx.size() / maxPoints];
    idx.swap(sub);
}

/** The most refit passes of the leave-one-out test (RefineSettings::leaveOneOut); it stops earlier when a pass drops
nothing. */
constexpr int kLeaveOneOutPasses = 10;

/** Levenberg-Marquardt of (a, b, R (so3), t (S2)) minimising the Cauchy-robust sum (scale lossScale) of the pixel
epipolar residuals (epipolar_residual.hpp) of the correspondences with inlier[i] != 0; then the inliers are selected
again over all n points (residual below threshold) and the refinement repeated until the set is stable.
Only steps that lower the cost are taken, so the cost never rises. With the field-of-view prior
(options.fovPriorSigma) the cost has its term too; with the exact prior the start lens is first moved onto it (a of
b). x1, x2: centred, scaled image points (polarOf).
inlier: in/out n flags (in: the start set, with a lossScale above the threshold only its points with residual below
the threshold under the start model, if 8 or more; out: the final set, the points with residual below the threshold under
the returned model (and with cheirality in front of both cameras, see cheiralityCut), unless fewer than 8 would remain: then the set is left as it was; with leaveOneOut also without
the points rejected by the leave-one-out test). Returns the MSAC score of
the returned model over all n points, sum of min(residual^2, threshold^2) (px^2); startScore (optional) receives that
of the start model (after the exact prior's move), with the same selection, from the same pass. */
double refineLensPose(const PolarPoint* x1, const PolarPoint* x2, int n, LensPose& model, std::vector<uchar>& inlier,
                      const RefineSettings& options, double* startScore = nullptr);

/** The covariance of the lens (a, b) of model, to first order, from the pixel epipolar residuals of the points with
inlier[i] != 0: sigma^2 (H^-1)_{ab}, H the Gauss-Newton normal matrix of (a, b, R, t) in least squares (the pose
marginalised), sigma^2 the residuals' sum of squares over their count less the parameters. With options'
field-of-view prior: soft, its information added (Sherman-Morrison on the pixel-only covariance); exact, the
rank-one covariance along a = thetaM (1 + b R^2) / R. False with fewer than 8 points or a normal matrix singular to
working precision (the correspondences leave the lens or the motion undetermined). */
bool lensPoseCovariance(const PolarPoint* x1, const PolarPoint* x2, int n, const LensPose& model,
                        const std::vector<uchar>& inlier, const RefineSettings& options, Matx22d& cov);

/** exp([w]x), Rodrigues' formula: the rotation by |w| about w (the pose steps of the refinements). */
Matx33d so3Exp(const Vec3d& w);

/** Cheirality of the selection: sets res2[i] to infinity for the points within the threshold that triangulate
behind either camera under (R, t) with a parallax (the angle between R p and q) above twice the threshold's
angle at the pair (threshold times the largest angular rate of the two rays): a wrong match that sits on an
epipolar curve lands anywhere on it, about half the time on the side no point can be seen from, while the
parallax of a true point at infinity is noise, and the sign of its depth with it. First (R, t) becomes the one
of the four decompositions of its E (t or -t, R or R turned half about t: the same residuals) that puts most
decided points in front. */
void cheiralityCut(const PolarPoint* x1, const PolarPoint* x2, int n, LensPose& model, double threshold,
                   double scale, double* res2);

/** Squared pixel residuals of all n correspondences under model (inf where the lens has no ray). */
void lensPoseResiduals2(const PolarPoint* x1, const PolarPoint* x2, int n, double a, double b, const Matx33d& E,
                        double scale, double* res2);

} // namespace detail
} // namespace omni
} // namespace cv

#endif
