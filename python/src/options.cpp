// Python bindings of the shared options: RobustOptions, RefineOptions (and OmniEssentialParams, which extends it),
// BundleOptions. Each is a class with keyword construction, readable and writable fields, and a repr.
#include "options.hpp"

namespace cvomni_py {

using cv::omni::BundleOptions;
using cv::omni::OmniEssentialParams;
using cv::omni::RefineOptions;
using cv::omni::RobustOptions;

namespace {

void registerRobustOptions(py::module_& m)
{
    const RobustOptions d;
    py::class_<RobustOptions>(m, "RobustOptions", R"doc(
Options of a robust loop (PoseLib's RansacOptions in shape): findOmniEssential(robust=...),
findEssentialWithLens(robust=...), calibrateSequence(robust=...), calibrateRig(robust=...),
calibrateImages(robust=...). The same options give the same result; a call that runs several loops derives each
loop's seed from seed (seed + k for pair k).
)doc")
        .def(py::init([](int method, const std::optional<double>& threshold, double confidence, int maxIterations,
                         uint64_t seed) {
                 RobustOptions o;
                 o.method = static_cast<cv::omni::OmniEstimationMethod>(method);
                 o.threshold = threshold.value_or(cv::omni::THRESHOLD_AUTO);
                 o.confidence = confidence;
                 o.maxIterations = maxIterations;
                 o.seed = seed;
                 o.validate();
                 return o;
             }),
             py::kw_only(), py::arg("method") = static_cast<int>(d.method), py::arg("threshold") = py::none(),
             py::arg("confidence") = d.confidence, py::arg("maxIterations") = d.maxIterations,
             py::arg("seed") = d.seed)
        .def_property(
            "method", [](const RobustOptions& o) { return static_cast<int>(o.method); },
            [](RobustOptions& o, int v) { o.method = static_cast<cv::omni::OmniEstimationMethod>(v); },
            "OMNI_RANSAC (the default), OMNI_LMEDS or OMNI_LEAST_SQUARES; a sequence, a rig and calibrateImages take "
            "OMNI_RANSAC only.")
        .def_property(
            "threshold", [](const RobustOptions& o) { return o.threshold; },
            [](RobustOptions& o, const std::optional<double>& v) { o.threshold = v.value_or(cv::omni::THRESHOLD_AUTO); },
            "Inlier threshold in pixels (> 0); THRESHOLD_AUTO (0; None sets it) estimates it from the data.")
        .def_readwrite("confidence", &RobustOptions::confidence,
                       "The probability that the loop draws one all-inlier sample, in (0, 1).")
        .def_readwrite("maxIterations", &RobustOptions::maxIterations, "Iteration limit of each robust stage, >= 1.")
        .def_readwrite("seed", &RobustOptions::seed, "Seed of the random sampler.")
        .def("validate", &RobustOptions::validate, "Raises ValueError naming the field that is out of range.")
        .def("__repr__", [](const RobustOptions& o) {
            return py::str("RobustOptions(method={}, threshold={}, confidence={}, maxIterations={}, seed={})")
                .format(static_cast<int>(o.method), o.threshold, o.confidence, o.maxIterations, o.seed);
        });
}

void registerRefineOptions(py::module_& m)
{
    const RefineOptions d;
    py::class_<RefineOptions>(m, "RefineOptions", R"doc(
Options of the refinement of a two-view estimate (the lens (a, b) with R, t, by Levenberg-Marquardt on the pixel
epipolar residuals of the inliers): findOmniEssential(params=...), calibrateSequence(params=...),
calibrateRig(params=...). OmniEssentialParams extends it.
)doc")
        .def(py::init([](bool refine, bool localOptimization, double fovPriorSigma, double fovPriorCheck,
                         const std::string& lensModel) {
                 RefineOptions o;
                 o.refine = refine;
                 o.localOptimization = localOptimization;
                 o.fovPriorSigma = fovPriorSigma;
                 o.fovPriorCheck = fovPriorCheck;
                 o.lensModel = lensModel;
                 return o;
             }),
             py::kw_only(), py::arg("refine") = d.refine, py::arg("localOptimization") = d.localOptimization,
             py::arg("fovPriorSigma") = d.fovPriorSigma, py::arg("fovPriorCheck") = d.fovPriorCheck,
             py::arg("lensModel") = d.lensModel)
        .def_readwrite("refine", &RefineOptions::refine,
                       "Non-linear refinement of (a, b, R, t) on the inliers (False: the paper's estimate).")
        .def_readwrite("localOptimization", &RefineOptions::localOptimization,
                       "Local optimisation inside the robust loops (LO-RANSAC): every new best model is refined by a "
                       "few Levenberg-Marquardt steps on its inliers and kept when its score improves. Only with "
                       "refine = True.")
        .def_readwrite("fovPriorSigma", &RefineOptions::fovPriorSigma,
                       "The field-of-view prior of the final refinement, centred on the prior camera's fov, in "
                       "degrees: 0 no prior; > 0 the standard deviation of that fov (weighted as against one pixel of "
                       "noise); < 0 the fov is exact (only b is refined).")
        .def_readwrite("fovPriorCheck", &RefineOptions::fovPriorCheck,
                       "The test of the soft prior against the correspondences, in standard deviations (0, the "
                       "default: off): the final refinement runs again without the prior, and when the two fits' "
                       "prior-data conflict exceeds this, the estimate without the prior is returned.")
        .def_readwrite("lensModel", &RefineOptions::lensModel,
                       "The lens model of the result: 'division' (the default) the paper's lens; 'kb', 'ds', 'eucm', "
                       "'mei', 'ocam' or 'radial_poly': the division estimate converted into that model and refined "
                       "with R, t on the pixel epipolar residuals of the correspondences within the threshold, "
                       "selected again until the set is stable (the principal point held); 'auto': the division "
                       "estimate, kb, radial_poly, eucm and ds, the one of the least Bayesian information criterion (a "
                       "richer model only where it also lowers the cost by 5 %). "
                       "Needs refine = True and no exact prior.")
        .def("__repr__", [](const RefineOptions& o) {
            return py::str("RefineOptions(refine={}, localOptimization={}, fovPriorSigma={}, fovPriorCheck={}, "
                           "lensModel={!r})")
                .format(o.refine, o.localOptimization, o.fovPriorSigma, o.fovPriorCheck, o.lensModel);
        });
}

void registerOmniEssentialParams(py::module_& m)
{
    const OmniEssentialParams d;
    py::class_<OmniEssentialParams, RefineOptions>(m, "OmniEssentialParams", R"doc(
Options of findOmniEssential beyond the robust loop's: the refinement (RefineOptions, which it extends), the seed (read
when no RobustOptions is given) and the stages of the lens's estimation. Every field is also a keyword argument of
findOmniEssential.
)doc")
        .def(py::init([](uint64_t seed, bool pretest9, int relinearizeIters, double fovTolerance, bool refine,
                         bool localOptimization, const py::typing::Optional<ArrayLike>& matchScores,
                         double fovPriorSigma, double fovPriorCheck, const std::string& lensModel) {
                 OmniEssentialParams p;
                 p.lensModel = lensModel;
                 p.seed = seed;
                 p.pretest9 = pretest9;
                 p.relinearizeIters = relinearizeIters;
                 p.fovTolerance = fovTolerance;
                 p.refine = refine;
                 p.localOptimization = localOptimization;
                 p.fovPriorSigma = fovPriorSigma;
                 p.fovPriorCheck = fovPriorCheck;
                 if (!matchScores.is_none()) {
                     const cv::Mat s = vectorFromNumpy(matchScores, "matchScores");
                     p.matchScores.assign(s.begin<double>(), s.end<double>());
                 }
                 return p;
             }),
             py::kw_only(), py::arg("seed") = d.seed, py::arg("pretest9") = d.pretest9,
             py::arg("relinearizeIters") = d.relinearizeIters, py::arg("fovTolerance") = d.fovTolerance,
             py::arg("refine") = d.refine, py::arg("localOptimization") = d.localOptimization,
             py::arg("matchScores") = py::none(), py::arg("fovPriorSigma") = d.fovPriorSigma,
             py::arg("fovPriorCheck") = d.fovPriorCheck, py::arg("lensModel") = d.lensModel)
        .def(py::init([](const RefineOptions& r) { return OmniEssentialParams(r); }), py::arg("options"),
             "The refinement's options, the other fields at their defaults.")
        .def_readwrite("seed", &OmniEssentialParams::seed,
                       "Seed of the random sampler, read when no RobustOptions is given (robust.seed is otherwise).")
        .def_readwrite("pretest9", &OmniEssentialParams::pretest9,
                       "Run the 9-point one-parameter RANSAC as a pre-test (section 2.1).")
        .def_readwrite("relinearizeIters", &OmniEssentialParams::relinearizeIters,
                       "Re-linearisation rounds of eq. (7) at the current estimate.")
        .def_readwrite("fovTolerance", &OmniEssentialParams::fovTolerance,
                       "Reject models whose theta(radius) differs from theta_m by more (relative).")
        .def_readwrite("matchScores", &OmniEssentialParams::matchScores,
                       "Optional match quality per correspondence (higher = better), N values: the samplers then "
                       "follow PROSAC. Empty: uniform sampling.")
        .def("__repr__", [](const OmniEssentialParams& p) {
            return py::str("OmniEssentialParams(seed={}, pretest9={}, relinearizeIters={}, fovTolerance={}, "
                           "refine={}, localOptimization={}, matchScores=<{} values>, fovPriorSigma={}, fovPriorCheck={}, "
                           "lensModel={!r})")
                .format(p.seed, p.pretest9, p.relinearizeIters, p.fovTolerance, p.refine, p.localOptimization,
                        p.matchScores.size(), p.fovPriorSigma, p.fovPriorCheck, p.lensModel);
        });
    py::implicitly_convertible<RefineOptions, OmniEssentialParams>();
}

void registerBundleOptions(py::module_& m)
{
    const BundleOptions d;
    py::class_<BundleOptions>(m, "BundleOptions", R"doc(
Options of the bundle adjustment: bundleAdjustOmni(options=...), bundleAdjustSequence(options=...),
calibrateRig(bundle=...). Every field is also a keyword argument of bundleAdjustOmni; see the C++ documentation of
cv::omni::BundleOptions for the schedule of passes and the prior's test.
)doc")
        .def(py::init([](int loss, double lossScale, double threshold, int maxIterations, bool refineLens,
                         bool refineCenter, double fovPrior, double fovPriorSigma, double fovPriorCheck,
                         int minTrackLength, double minTriangulationAngle, double trackTolerance, int numThreads,
                         const std::string& lensModel) {
                 BundleOptions o;
                 o.loss = static_cast<cv::omni::BundleAdjustmentLoss>(loss);
                 o.lossScale = lossScale;
                 o.threshold = threshold;
                 o.maxIterations = maxIterations;
                 o.refineLens = refineLens;
                 o.refineCenter = refineCenter;
                 o.fovPrior = fovPrior;
                 o.fovPriorSigma = fovPriorSigma;
                 o.fovPriorCheck = fovPriorCheck;
                 o.minTrackLength = minTrackLength;
                 o.minTriangulationAngle = minTriangulationAngle;
                 o.trackTolerance = trackTolerance;
                 o.numThreads = numThreads;
                 o.lensModel = lensModel;
                 return o;
             }),
             py::kw_only(), py::arg("loss") = static_cast<int>(d.loss), py::arg("lossScale") = d.lossScale,
             py::arg("threshold") = d.threshold, py::arg("maxIterations") = d.maxIterations,
             py::arg("refineLens") = d.refineLens, py::arg("refineCenter") = d.refineCenter,
             py::arg("fovPrior") = d.fovPrior, py::arg("fovPriorSigma") = d.fovPriorSigma,
             py::arg("fovPriorCheck") = d.fovPriorCheck, py::arg("minTrackLength") = d.minTrackLength,
             py::arg("minTriangulationAngle") = d.minTriangulationAngle, py::arg("trackTolerance") = d.trackTolerance,
             py::arg("numThreads") = d.numThreads, py::arg("lensModel") = d.lensModel)
        .def_property(
            "loss", [](const BundleOptions& o) { return static_cast<int>(o.loss); },
            [](BundleOptions& o, int v) { o.loss = static_cast<cv::omni::BundleAdjustmentLoss>(v); },
            "BA_LOSS_SQUARED, BA_LOSS_HUBER (the default) or BA_LOSS_CAUCHY.")
        .def_readwrite("lossScale", &BundleOptions::lossScale, "Scale of the robust loss, pixels (> 0).")
        .def_readwrite("threshold", &BundleOptions::threshold,
                       "Inlier threshold, pixels, of the coarse-to-fine passes and the final mask (<= 0: one pass).")
        .def_readwrite("maxIterations", &BundleOptions::maxIterations, "Levenberg-Marquardt iterations per pass.")
        .def_readwrite("refineLens", &BundleOptions::refineLens, "Estimate the lens (False: it is held).")
        .def_readwrite("refineCenter", &BundleOptions::refineCenter, "Estimate the view-field centre too.")
        .def_readwrite("fovPrior", &BundleOptions::fovPrior,
                       "Degrees: the centre of the field-of-view prior (read when fovPriorSigma is not 0).")
        .def_readwrite("fovPriorSigma", &BundleOptions::fovPriorSigma,
                       "Degrees: 0 no prior, > 0 its standard deviation, < 0 the view angle exact.")
        .def_readwrite("fovPriorCheck", &BundleOptions::fovPriorCheck,
                       "The test of the soft prior against the images, in standard deviations (0: never).")
        .def_readwrite("minTrackLength", &BundleOptions::minTrackLength, "Tracks with fewer inliers are not used.")
        .def_readwrite("minTriangulationAngle", &BundleOptions::minTriangulationAngle,
                       "Degrees: tracks whose rays meet at a smaller angle are not used.")
        .def_readwrite("trackTolerance", &BundleOptions::trackTolerance,
                       "Pixels: observations of one frame closer than this are one point.")
        .def_readwrite("numThreads", &BundleOptions::numThreads, "Threads of the solver.")
        .def_readwrite("lensModel", &BundleOptions::lensModel,
                       "The model to adjust ('' the camera's own, 'division', 'kb', 'ds', 'eucm', ..., 'auto').")
        .def("__repr__", [](const BundleOptions& o) {
            return py::str("BundleOptions(loss={}, lossScale={}, threshold={}, maxIterations={}, refineLens={}, "
                           "refineCenter={}, fovPrior={}, fovPriorSigma={}, fovPriorCheck={}, minTrackLength={}, "
                           "minTriangulationAngle={}, trackTolerance={}, numThreads={}, lensModel={!r})")
                .format(static_cast<int>(o.loss), o.lossScale, o.threshold, o.maxIterations, o.refineLens,
                        o.refineCenter, o.fovPrior, o.fovPriorSigma, o.fovPriorCheck, o.minTrackLength,
                        o.minTriangulationAngle, o.trackTolerance, o.numThreads, o.lensModel);
        });
}

} // namespace

void register_options(py::module_& m)
{
    registerRobustOptions(m);
    registerRefineOptions(m);
    registerOmniEssentialParams(m);
    registerBundleOptions(m);
}

} // namespace cvomni_py
