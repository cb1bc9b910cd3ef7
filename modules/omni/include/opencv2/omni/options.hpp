// cvomni: the options shared by the estimators, the sequences, the rigs and the tools: the robust loop
// (RobustOptions) and the refinement of a two-view estimate (RefineOptions). The bundle adjustment's are
// BundleOptions (opencv2/omni/bundle_adjustment.hpp).
#ifndef OPENCV_OMNI_OPTIONS_HPP
#define OPENCV_OMNI_OPTIONS_HPP

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>

namespace cv {
namespace omni {

//! @addtogroup omni
//! @{

/** @brief Estimation methods of findOmniEssential, findEssentialWithLens and calibrateSequence.

OMNI_RANSAC and OMNI_LMEDS carry the values of OpenCV's cv::RANSAC and cv::LMEDS. The names without the OMNI_
prefix are the previous spelling, kept for one release: they are deprecated because, under
`using namespace cv; using namespace cv::omni;`, they are ambiguous with calib3d's cv::RANSAC and cv::LMEDS. */
enum OmniEstimationMethod : int {
    OMNI_LEAST_SQUARES = 0, //!< no robust loop: the QEP over all correspondences, re-linearised
    OMNI_LMEDS = 4,         //!< least median of squares (9-point pre-test, then 15-point)
    OMNI_RANSAC = 8,        //!< 9-point RANSAC pre-test, then 15-point RANSAC (the paper's algorithm)
    LEAST_SQUARES [[deprecated("use cv::omni::OMNI_LEAST_SQUARES")]] = OMNI_LEAST_SQUARES,
    LMEDS [[deprecated("use cv::omni::OMNI_LMEDS")]] = OMNI_LMEDS,
    RANSAC [[deprecated("use cv::omni::OMNI_RANSAC")]] = OMNI_RANSAC
};

/** @brief The threshold (RobustOptions::threshold, findOmniEssential's threshold argument) that asks for the inlier
threshold to be estimated from the data: the noise scale sigma of the correspondences is estimated from the epipolar
residuals of the robust loop's model (a truncation-corrected median, see findOmniEssential) and the threshold is
3 sigma. */
constexpr double THRESHOLD_AUTO = 0.0;

/** @brief Options of a robust loop (in the shape of PoseLib's RansacOptions): findOmniEssential,
findEssentialWithLens, every pair of calibrateSequence and of calibrateRig, and the tools (omni_calibrate's
--threshold and --seed).

The same options give the same result: the sampler is seeded by seed, and the correspondences are sorted into one
canonical order before sampling. Where one call runs several loops (the stages of findOmniEssential, the pairs of a
sequence), each derives its own seed from this one (seed + 1 for the second stage, seed + k for pair k). */
struct CV_EXPORTS RobustOptions {
    /** OMNI_RANSAC (the default), OMNI_LMEDS or OMNI_LEAST_SQUARES (no sampling: every correspondence). Read by
    findOmniEssential and findEssentialWithLens (which takes OMNI_RANSAC or OMNI_LEAST_SQUARES); a sequence or a
    rig chooses the method of each of its stages itself and takes OMNI_RANSAC only. */
    OmniEstimationMethod method = OMNI_RANSAC;
    /** Inlier threshold in pixels (> 0): the Oliensis angle converted to pixels at the ray; THRESHOLD_AUTO (0, the
    default): estimated from the data. */
    double threshold = THRESHOLD_AUTO;
    double confidence = 0.999;  //!< the probability that the loop draws one all-inlier sample, in (0, 1)
    int maxIterations = 10000;  //!< iteration limit of each robust stage, >= 1
    uint64_t seed = 0;          //!< seed of the random sampler

    /** Throws cv::Exception (StsBadFlag, StsOutOfRange) naming the field that is out of range: a method that is
    none of the three, confidence outside (0, 1), a negative or non-finite threshold, maxIterations < 1. */
    void validate() const;
};

/** @brief Options of the refinement of a two-view estimate (the lens (a, b) with R, t, by Levenberg-Marquardt on
the pixel epipolar residuals of the inliers): findOmniEssential, and every pair of calibrateSequence and of
calibrateRig. OmniEssentialParams extends it. */
struct CV_EXPORTS RefineOptions {
    bool refine = true; //!< non-linear refinement of (a, b, R, t) on the inliers (false: the paper's estimate)
    /** Local optimisation inside the robust loops (LO-RANSAC): every model that scores better than every earlier
    model did before its optimisation is refined by a few Levenberg-Marquardt steps on (up to 100 of) its
    inliers, and becomes the best when its refined score is. Only with refine = true, so that refine = false is the
    paper's algorithm. */
    bool localOptimization = true;
    /** The field-of-view prior of the final refinement (refine = true), centred on the prior camera's fov, in degrees:
    0 (the default) no prior, the lens from the correspondences alone; > 0 the standard deviation of that fov, the
    term ((2 theta(radius) - fov) / fovPriorSigma)^2 added to the squared pixel residuals (weighted as against one
    pixel of noise, as BundleOptions::fovPriorSigma; at least 1e-6); < 0 the fov is exact: theta(radius) = fov / 2
    and only b is refined (the paper's one-parameter lens, section 3). Two views leave the scale of theta weakly
    observed on a short baseline, and the view-field rim then carries most of the lens error: a lens specification's
    view angle pins it, as far as the specification is right. */
    double fovPriorSigma = 0;
    /** The test of the soft prior (fovPriorSigma > 0) against the correspondences, in standard deviations; 0 (the
    default) off. When > 0 the final refinement runs again without the prior, from the prior's result, both fits are
    compared on the points they both keep, and the prior-data conflict
    \f$z = |\mathrm{fov}_D - \mathrm{fov}| / \sqrt{\sigma_D^2 + \mathrm{fovPriorSigma}^2}\f$ follows from them
    (\f$\mathrm{fov}_D\f$ the view angle at radius without the prior, \f$\sigma_D\f$ its standard deviation from
    the rise of the cost and the noise of the residuals). When z exceeds fovPriorCheck (3: a right prior does that
    by chance 0.27 % of the time under Gaussian noise), the prior's fov is taken to be wrong and the estimate without
    the prior is returned; where the data hardly constrain the view angle, z stays small and the prior is kept.
    Off by default because two views can prefer a wrong view angle with confidence, and the test would then drop a
    right prior; many views pin the view angle, and there BundleOptions::fovPriorCheck is on by default
    (docs/benchmarks.md, "When the view angle you give is wrong"). >= 0. */
    double fovPriorCheck = 0;
    /** The lens model of the result (opencv2/omni/lens.hpp): "division" (the default) the paper's lens, which the
    QEP and the refinement above estimate; a model of a richer curve ("kb", "ds", "eucm", "mei", "ocam",
    "radial_poly"): from the refined division estimate, the lens converted into that model (convertCamera; ds through
    eucm) and refined with R, t by Levenberg-Marquardt on the pixel epipolar residuals (the Sampson distance through
    the lens's derivatives in the pixels) of the correspondences within the threshold, selected again over all of
    them (with the division refinement's cheirality rule) until the set is stable; the principal point is held (two
    views hardly determine it) and the soft prior (fovPriorSigma > 0) is on twice the mean ray angle over the view
    field's rim, as in BundleOptions (its test, fovPriorCheck, is the division refinement's: where that dropped the
    prior, the model is refined without it). The mask, the threshold and the noise scale are then those of that model.
    "auto": the division estimate, kb, radial_poly, eucm and ds, the one of the least Bayesian information
    criterion n ln(cost / n) + k ln n (cost: the squared residuals truncated at the division estimate's threshold, k
    the lens parameters moved), a model other than the division lens only where its cost is also at least 5 % below
    the division estimate's (as BundleOptions::lensModel). Needs refine = true; not with the exact prior (fovPriorSigma < 0), the division
    lens's one-parameter model. The three-parameter ds and eucm cannot hold every lens: convertCamera reports by how
    much. Two views determine a richer curve less well than the two parameters of the division lens: where the
    division curve's misfit is small against the noise, the richer estimate can be further off (docs/benchmarks.md,
    "Two views in a richer lens model"). */
    std::string lensModel = "division";
};

//! @}

} // namespace omni
} // namespace cv

#endif
