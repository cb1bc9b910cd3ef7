// Python bindings of the estimator: findOmniEssential, recoverOmniPose, omniEpipolarError (Micusik and Pajdla,
// CVPR 2003, sections 3-4).
#include "convert.hpp"
#include "options.hpp"

#include "opencv2/omni/essential.hpp"

namespace cvomni_py {

using cv::omni::OmniCamera;
using cv::omni::OmniEssentialInfo;
using cv::omni::OmniEssentialParams;

namespace {

// The estimation methods of the robust loop, under their names and their previous ones, and the automatic
// threshold.
void registerEstimationMethods(py::module_& m)
{
    m.attr("OMNI_LEAST_SQUARES") = static_cast<int>(cv::omni::OMNI_LEAST_SQUARES);
    m.attr("OMNI_LMEDS") = static_cast<int>(cv::omni::OMNI_LMEDS);
    m.attr("OMNI_RANSAC") = static_cast<int>(cv::omni::OMNI_RANSAC);
    // The previous names, kept for one release (deprecated in C++, where they clash with cv::RANSAC).
    m.attr("LEAST_SQUARES") = static_cast<int>(cv::omni::OMNI_LEAST_SQUARES);
    m.attr("LMEDS") = static_cast<int>(cv::omni::OMNI_LMEDS);
    m.attr("RANSAC") = static_cast<int>(cv::omni::OMNI_RANSAC);

    m.attr("THRESHOLD_AUTO") = cv::omni::THRESHOLD_AUTO;
}

void registerOmniEssentialInfo(py::module_& m)
{
    py::class_<OmniEssentialInfo>(m, "OmniEssentialInfo", R"doc(
What findOmniEssential measured beside its estimate (findOmniEssential(..., return_info=True)): the noise
scale of the correspondences and the inlier threshold of the final selection.
)doc")
        .def(py::init<>())
        .def_readonly("noiseSigma", &OmniEssentialInfo::noiseSigma,
                      "Pixels: the noise scale of the inliers, the standard deviation of Gaussian noise in each "
                      "coordinate of each point that their epipolar residuals show under the returned model; "
                      "estimated whatever the threshold, 0 when no model was found.")
        .def_readonly("threshold", &OmniEssentialInfo::threshold,
                      "Pixels: the inlier threshold used (the given one, or 3 noiseSigma when estimated).")
        .def_readonly("thresholdEstimated", &OmniEssentialInfo::thresholdEstimated,
                      "The threshold was estimated from the data (threshold=None or THRESHOLD_AUTO).")
        .def_readonly("numInliers", &OmniEssentialInfo::numInliers, "Inliers of the returned mask.")
        .def("__repr__", [](const OmniEssentialInfo& i) {
            return py::str("OmniEssentialInfo(noiseSigma={}, threshold={}, thresholdEstimated={}, numInliers={})")
                .format(i.noiseSigma, i.threshold, i.thresholdEstimated, i.numInliers);
        });
}

/** findOmniEssential: the keywords merged with the robust= and params= objects, the estimate (the GIL released),
then (E or None, camera, mask) and info with return_info. */
py::tuple findOmniEssentialPy(const ArrayLike& points1, const ArrayLike& points2, const OmniCamera& camera0,
                              int method, double prob, const std::optional<double>& threshold, int maxIters,
                              uint64_t seed, bool pretest9, int relinearizeIters, double fovTolerance, bool refine,
                              bool localOptimization, const py::typing::Optional<ArrayLike>& matchScores,
                              double fovPriorSigma, double fovPriorCheck, const std::string& lensModel,
                              const py::object& robustObject, const py::object& paramsObject, bool returnInfo)
{
    const cv::Mat p1 = points2dFromNumpy(points1, "points1");
    const cv::Mat p2 = points2dFromNumpy(points2, "points2");
    const OmniEssentialParams d;
    OptionsMerge<OmniEssentialParams> pm("findOmniEssential", "params", essentialParamsObject(paramsObject));
    OmniEssentialParams& params = pm.options();
    pm.keyword("pretest9", pretest9, d.pretest9, params.pretest9, "pretest9")
        .keyword("relinearizeIters", relinearizeIters, d.relinearizeIters, params.relinearizeIters,
                 "relinearizeIters")
        .keyword("fovTolerance", fovTolerance, d.fovTolerance, params.fovTolerance, "fovTolerance")
        .keyword("refine", refine, d.refine, params.refine, "refine")
        .keyword("localOptimization", localOptimization, d.localOptimization, params.localOptimization,
                 "localOptimization")
        .keyword("fovPriorSigma", fovPriorSigma, d.fovPriorSigma, params.fovPriorSigma, "fovPriorSigma")
        .keyword("fovPriorCheck", fovPriorCheck, d.fovPriorCheck, params.fovPriorCheck, "fovPriorCheck")
        .keyword("lensModel", lensModel, d.lensModel, params.lensModel, "lensModel");
    if (!matchScores.is_none()) {
        if (pm.given() && !params.matchScores.empty())
            throw py::value_error("findOmniEssential: matchScores= and params= with matchScores were both "
                                  "given: give one of them");
        const cv::Mat scores = vectorFromNumpy(matchScores, "matchScores");
        params.matchScores.assign(scores.begin<double>(), scores.end<double>());
    }
    // The seed: robust.seed with robust=, else the keyword, else params.seed.
    if (pm.given() && robustObject.is_none() && seed == d.seed)
        seed = params.seed;
    const cv::omni::RobustOptions robust =
        robustOptions("findOmniEssential", robustObject, method, prob, threshold, maxIters, seed);
    OmniCamera camera;
    OmniEssentialInfo info;
    cv::Mat E, mask;
    {
        py::gil_scoped_release release;
        E = cv::omni::findOmniEssential(p1, p2, camera0, camera, robust, params, mask, &info);
    }
    if (mask.empty())
        mask = cv::Mat::zeros(p1.rows, 1, CV_8U);
    py::object e = E.empty() ? py::object(py::none()) : py::object(toNumpy(E));
    if (returnInfo)
        return py::tuple(py::make_tuple(e, camera, toNumpy1d(mask), info));
    return py::tuple(py::make_tuple(e, camera, toNumpy1d(mask)));
}

const char* const kFindOmniEssentialDoc = R"doc(
Estimates the lens model (a, b) and the essential matrix from correspondences between two views of one
omnidirectional camera (Micusik and Pajdla, CVPR 2003, algorithm of section 4): a 9-point one-parameter
RANSAC pre-test, a 15-point two-parameter RANSAC on what survives, then the estimate from all inliers.

Parameters
----------
points1, points2 : array_like, shape (N, 2) or (N, 1, 2), float32 or float64
    Pixel coordinates of corresponding points, N >= 15 (>= 9 when the 15-point stage cannot run).
camera0 : OmniCamera
    The prior: centre, radius and field of view of the view field (a, b ignored), e.g.
    OmniCamera.fromViewField(center, radius, fov).
method : int
    OMNI_RANSAC, OMNI_LMEDS or OMNI_LEAST_SQUARES (no robust loop); RANSAC, LMEDS and LEAST_SQUARES are
    the previous names of the same values.
prob : float
    Confidence of the robust loop, in (0, 1).
threshold : float or None
    Inlier threshold in pixels (> 0): the Oliensis angle converted to pixels at the ray. None (the default) or
    THRESHOLD_AUTO (0): estimated from the data, 3 times the noise scale of the residuals (a truncation-corrected
    median, iterated with the refinement; see the C++ documentation). Negative, NaN and inf raise ValueError.
maxIters : int
    Iteration limit of each robust stage, >= 1.
seed : int
    Seed of the random sampler: the same seed gives the same result.
pretest9 : bool
    Run the 9-point one-parameter RANSAC as a pre-test (section 2.1).
relinearizeIters : int
    Re-linearisation rounds of eq. (7) at the current estimate.
fovTolerance : float
    Reject models whose theta(radius) differs from theta_m by more than this (relative).
refine : bool
    Non-linear refinement of (a, b, R, t) on the inliers (False gives the paper's estimate).
localOptimization : bool
    Local optimisation inside both robust loops (LO-RANSAC): every new best model is refined by a few
    Levenberg-Marquardt steps on (up to 100 of) its inliers and kept when its score improves. Only with
    refine=True, so that refine=False is the paper's algorithm.
matchScores : array_like, shape (N,), optional
    Match quality of each correspondence (higher = better, e.g. the negated descriptor distance or the
    ratio-test margin): the samplers then follow PROSAC (Chum and Matas 2005), drawing from the
    best-ranked correspondences first. None: uniform sampling.
fovPriorSigma : float
    The field-of-view prior of the final refinement, centred on camera0.fov, in degrees: 0 (the default)
    no prior, the lens from the correspondences alone; > 0 the standard deviation of camera0.fov, the term
    ((2 theta(radius) - fov) / fovPriorSigma)^2 added to the squared pixel residuals (weighted as against one
    pixel of noise, as bundleAdjustOmni's fovPriorSigma; at least 1e-6); < 0 camera0.fov is exact and only b is refined (the
    paper's one-parameter lens). Two views leave the scale of theta weakly observed on a short baseline: a lens
    specification's view angle pins the rim, as far as the specification is right.
fovPriorCheck : float
    The test of the soft prior (fovPriorSigma > 0) against the correspondences, in standard deviations
    (>= 0); 0 (the default) off. When > 0 the final refinement runs again without the prior, from the prior's
    result, both fits are compared on the points they both keep, and the prior-data conflict
    z = |fov_D - fov| / sqrt(sigma_D^2 + fovPriorSigma^2) follows from them (fov_D the view angle without the
    prior, sigma_D its standard deviation from the rise of the cost and the noise of the residuals). When z
    exceeds fovPriorCheck (3: a right prior does that by chance 0.27 % of the time under Gaussian noise),
    camera0.fov is taken to be wrong and the estimate without the prior is returned; where the data hardly
    constrain the view angle, z stays small and the prior is kept. Off by default: two views can prefer a
    wrong view angle with confidence (bundleAdjustOmni's test, on many views, is on by default).
lensModel : str, keyword only
    The lens model of the result: "division" (the default) the paper's lens; "kb", "ds", "eucm", "mei", "ocam" or
    "radial_poly": the refined division estimate converted into that model (convertCamera; ds through eucm) and
    refined with R, t by Levenberg-Marquardt on the pixel epipolar residuals (the Sampson distance through the
    lens's derivatives in the pixels) of the correspondences within the threshold, selected again over all of them
    until the set is stable; the principal point is held, the soft prior (fovPriorSigma > 0) is on twice the mean
    ray angle over the rim. The mask, threshold and noise scale are then that model's. "auto": the division
    estimate, kb, radial_poly, eucm and ds, the one of the least Bayesian information criterion (a richer model
    only where it also lowers the truncated cost by 5 %, as bundleAdjustOmni's "auto"). Needs refine=True;
    not with fovPriorSigma < 0.
robust : RobustOptions, keyword only, optional
    The robust loop's options as one object (method, threshold, confidence, maxIterations, seed), in place of the
    keywords method, prob, threshold, maxIters and seed; a keyword given with it must keep its default.
params : OmniEssentialParams or RefineOptions, keyword only, optional
    The refinement's and the stages' options as one object, in place of the keywords pretest9 ... fovPriorCheck
    (the same rule); its seed is read when robust is not given.
return_info : bool, keyword only
    Also return an OmniEssentialInfo (the estimated noise scale noiseSigma and the threshold used) as a fourth
    element.

Returns
-------
E : ndarray, shape (3, 3), float64, or None
    The essential matrix E = [t]x R with q' E p = 0 for rays p (view 1) and q (view 2), singular values
    (1, 1, 0); None when no model is found (then the mask is all 0 and camera equals camera0).
camera : OmniCamera
    camera0 with the estimated a and b (in lensModel when that is not "division").
mask : ndarray, shape (N,), uint8
    1 for inliers. Points the model cannot map are outliers.
info : OmniEssentialInfo
    Only with return_info=True.

The inlier residual is the Oliensis angle (eqs. 9-10) in pixels: the Sampson distance of the pair to
q' E p = 0 through the lens's radial and tangential derivative at each ray; the robust loops use MSAC scoring,
an adaptive iteration count, Wald's sequential probability ratio test (Matas and Chum, ICCV 2005) to reject bad
hypotheses early, and early termination of scoring. Stage 2 uses seed + 1. With OMNI_LMEDS
the final inliers are within 2.5 robust standard deviations.

The GIL is released during the estimation. Bad input (too few points, mismatched lengths, NaN/inf,
bad parameters) raises ValueError (TypeError for a wrong dtype).
)doc";

void registerFindOmniEssential(py::module_& m)
{
    const OmniEssentialParams defaults;
    m.def(
        "findOmniEssential", &findOmniEssentialPy,
        py::arg("points1"), py::arg("points2"), py::arg("camera0"), py::arg("method") = static_cast<int>(cv::omni::OMNI_RANSAC),
        py::arg("prob") = 0.999, py::arg("threshold") = py::none(), py::arg("maxIters") = 10000,
        py::arg("seed") = defaults.seed, py::arg("pretest9") = defaults.pretest9,
        py::arg("relinearizeIters") = defaults.relinearizeIters, py::arg("fovTolerance") = defaults.fovTolerance,
        py::arg("refine") = defaults.refine, py::arg("localOptimization") = defaults.localOptimization,
        py::arg("matchScores") = py::none(), py::arg("fovPriorSigma") = defaults.fovPriorSigma,
        py::arg("fovPriorCheck") = defaults.fovPriorCheck, py::kw_only(), py::arg("lensModel") = defaults.lensModel,
        py::arg("robust") = py::none(),
        py::arg("params") = py::none(), py::arg("return_info") = false, kFindOmniEssentialDoc);
}

void registerRecoverOmniPose(py::module_& m)
{
    m.def(
        "recoverOmniPose",
        [](const ArrayLike& E, const ArrayLike& points1, const ArrayLike& points2, const OmniCamera& camera,
           const py::typing::Optional<ArrayLike>& mask) {
            const cv::Mat e = matrixFromNumpy(E, "E", 3, 3);
            const cv::Mat p1 = points2dFromNumpy(points1, "points1");
            const cv::Mat p2 = points2dFromNumpy(points2, "points2");
            cv::Mat maskIO = pointMaskFromNumpy(mask, p1.rows, "mask");
            cv::Mat R, t;
            int n = 0;
            {
                py::gil_scoped_release release;
                n = cv::omni::recoverOmniPose(e, p1, p2, camera, R, t, maskIO);
            }
            if (maskIO.empty())
                maskIO = cv::Mat::zeros(p1.rows, 1, CV_8U);
            return py::typing::Tuple<int, py::array, py::array, py::array>(
                py::make_tuple(n, toNumpy(R), toNumpy(t.reshape(1, 3)), toNumpy1d(maskIO)));
        },
        py::arg("E"), py::arg("points1"), py::arg("points2"), py::arg("camera"), py::arg("mask") = py::none(),
        R"doc(
Recovers the relative pose X2 = R X1 + t, |t| = 1, from an essential matrix, choosing among the four
decompositions by cheirality of rays that may point backwards (theta > 90 degrees): a point is in front of
a camera when its depth along the ray is positive, whatever the ray's direction.

Parameters
----------
E : array_like, shape (3, 3)
    Essential matrix (e.g. from findOmniEssential).
points1, points2 : array_like, shape (N, 2) or (N, 1, 2), float32 or float64
    Pixel coordinates as in findOmniEssential.
camera : OmniCamera
    The calibrated camera.
mask : array_like, shape (N,) or (N, 1), optional
    The inliers to use (non-zero); all points when None.

Returns
-------
n : int
    Number of points that pass cheirality.
R : ndarray, shape (3, 3), float64
t : ndarray, shape (3, 1), float64
    Unit translation (OpenCV's recoverPose layout).
mask : ndarray, shape (N,), uint8
    The inliers that pass cheirality.
)doc");
}

// The first-order uncertainty of a two-view lens: its result type, then the function.
void registerOmniLensUncertainty(py::module_& m)
{
    py::class_<cv::omni::OmniLensUncertainty>(m, "OmniLensUncertainty", R"doc(
The first-order uncertainty of a two-view lens (omniLensUncertainty): lensCovariance (2, 2) of (a, b), and in
degrees fovStdDev (the view angle at the radius) and rayAngleStdDev (the largest over the view field of theta);
inf (and a zero covariance) when the correspondences leave the lens undetermined.)doc")
        .def_property_readonly("lensCovariance",
                               [](const cv::omni::OmniLensUncertainty& u) { return toNumpy(cv::Mat(u.lensCovariance)); })
        .def_readonly("fovStdDev", &cv::omni::OmniLensUncertainty::fovStdDev)
        .def_readonly("rayAngleStdDev", &cv::omni::OmniLensUncertainty::rayAngleStdDev);

    m.def(
        "omniLensUncertainty",
        [](const ArrayLike& points1, const ArrayLike& points2, const OmniCamera& camera, const ArrayLike& R,
           const ArrayLike& t, const py::typing::Optional<ArrayLike>& mask, double fovPriorSigma) {
            const cv::Mat p1 = points2dFromNumpy(points1, "points1");
            const cv::Mat p2 = points2dFromNumpy(points2, "points2");
            const cv::Mat Rm = matrixFromNumpy(R, "R", 3, 3);
            const cv::Mat tv = vectorFromNumpy(t, "t");
            cv::Mat m8 = pointMaskFromNumpy(mask, p1.rows, "mask");
            py::gil_scoped_release release;
            return cv::omni::omniLensUncertainty(p1, p2, camera, Rm, tv, m8, fovPriorSigma);
        },
        py::arg("points1"), py::arg("points2"), py::arg("camera"), py::arg("R"), py::arg("t"),
        py::arg("mask") = py::none(), py::arg("fovPriorSigma") = 0.0, R"doc(
The first-order covariance of the lens of a two-view estimate -> OmniLensUncertainty: the Gauss-Newton normal
matrix of (a, b, R, t) for the pixel epipolar residuals of the inliers (as findOmniEssential refines them), the
pose marginalised, the noise from the residuals.

Parameters
----------
points1, points2 : array_like, shape (N, 2)
    Pixel coordinates as in findOmniEssential.
camera : OmniCamera
    The estimated camera (e.g. findOmniEssential's).
R : array_like (3, 3), t : array_like (3,)
    The relative pose X2 = R X1 + t (e.g. recoverOmniPose's); t of any non-zero length.
mask : array_like (N,), optional
    The inliers (non-zero) to use; all when None; at least 8.
fovPriorSigma : float
    The field-of-view prior of the estimate (degrees; 0 none, < 0 exact), as findOmniEssential's.
)doc");
}

void registerOmniEpipolarError(py::module_& m)
{
    m.def(
        "omniEpipolarError",
        [](const ArrayLike& rays1, const ArrayLike& rays2, const ArrayLike& E) {
            const cv::Mat r1 = points3dFromNumpy(rays1, "rays1");
            const cv::Mat r2 = points3dFromNumpy(rays2, "rays2");
            const cv::Mat e = matrixFromNumpy(E, "E", 3, 3);
            cv::Mat errors;
            {
                py::gil_scoped_release release;
                cv::omni::omniEpipolarError(r1, r2, e, errors);
            }
            if (errors.empty())
                errors = cv::Mat(0, 1, CV_64F);
            return toNumpy1d(errors);
        },
        py::arg("rays1"), py::arg("rays2"), py::arg("E"), R"doc(
The Oliensis error (Micusik and Pajdla eqs. 9-10) of each correspondence:
eps = A/2 - sqrt(A^2/4 - B), A = p' E' E p + q' E E' q, B = (q' E p)^2. E is scaled internally so that
its two largest singular values average 1 (eps is quadratic in E); for an essential matrix eps is then the
least sum of squared sines of the angles that move the two rays onto a pair of epipolar planes (about the
squared angle for small errors).

Parameters
----------
rays1, rays2 : array_like, shape (N, 3) or (N, 1, 3), float32 or float64
    Rays of view 1 (p) and view 2 (q), normalised internally.
E : array_like, shape (3, 3)

Returns
-------
errors : ndarray, shape (N,), float64
)doc");
}

} // namespace

void register_essential(py::module_& m)
{
    registerEstimationMethods(m);
    registerOmniEssentialInfo(m);
    registerFindOmniEssential(m);
    registerRecoverOmniPose(m);
    registerOmniLensUncertainty(m);
    registerOmniEpipolarError(m);
}

} // namespace cvomni_py
