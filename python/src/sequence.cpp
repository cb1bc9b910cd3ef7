// Python bindings of the sequence functions: the paper's three approaches (calibrateSequence), the trajectory,
// the essential matrix with a known lens, tracks and the bundle adjustment (Micusik and Pajdla, CVPR 2003,
// section 5, and its "starting point for a bundle adjustment").
#include "convert.hpp"
#include "options.hpp"

#include "opencv2/omni/bundle_adjustment.hpp"
#include "opencv2/omni/sequence.hpp"

namespace cvomni_py {

using cv::omni::BundleOptions;
using cv::omni::BundleAdjustmentResult;
using cv::omni::OmniCamera;
using cv::omni::SequenceCalibration;
using cv::omni::SequencePair;

namespace {

std::vector<cv::Mat> pointList(const py::handle& obj, const char* name)
{
    if (!py::isinstance<py::sequence>(obj) || py::isinstance<py::str>(obj) || py::isinstance<py::array>(obj))
        throw py::type_error(std::string(name) + " must be a list of (N, 2) point arrays, one per pair of frames");
    std::vector<cv::Mat> out;
    int k = 0;
    for (const py::handle& item : py::reinterpret_borrow<py::sequence>(obj)) {
        const std::string what = std::string(name) + "[" + std::to_string(k++) + "]";
        out.push_back(points2dFromNumpy(item, what.c_str()));
    }
    return out;
}

/** Integer-valued arrays (frame indices, track ids) through float64, checked by the C++ side. */
cv::Mat indexMatrix(const py::handle& obj, const char* name, bool column)
{
    py::module_ np = py::module_::import("numpy");
    py::array a = asArray(obj, name);
    if (a.dtype().kind() != 'i' && a.dtype().kind() != 'u' && a.dtype().kind() != 'f')
        throw py::type_error(std::string(name) + " must be an integer array (got dtype " + dtypeString(a) + ")");
    py::object f = np.attr("asarray")(a, "dtype"_a = "float64");
    if (column)
        return vectorFromNumpy(f, name);
    return matrixFromNumpy(f, name, -1, 2);
}


cv::Matx33d toMatx33(const py::handle& obj, const char* name)
{
    const cv::Mat m = matrixFromNumpy(obj, name, 3, 3);
    return cv::Matx33d(m.ptr<double>());
}

cv::Vec3d toVec3(const py::handle& obj, const char* name)
{
    const cv::Mat m = vectorFromNumpy(obj, name);
    if (m.rows != 3)
        throw py::value_error(std::string(name) + " must have 3 elements (got " + std::to_string(m.rows) + ")");
    return cv::Vec3d(m.ptr<double>());
}

/** The BundleOptions of `fn`: options (a BundleOptions or None) with the keywords of CVOMNI_BA_ARGS. */
BundleOptions baParams(const char* fn, const py::object& options, int loss, double lossScale, double threshold,
                                int maxIterations, bool refineLens, bool refineCenter, int minTrackLength,
                                double minTriangulationAngle, double trackTolerance, double fovPrior,
                                double fovPriorSigma, double fovPriorCheck, const std::string& lensModel)
{
    const BundleOptions d;
    OptionsMerge<BundleOptions> m(fn, "options", options);
    BundleOptions& p = m.options();
    int lossField = static_cast<int>(p.loss);
    m.keyword("loss", loss, static_cast<int>(d.loss), lossField, "loss")
        .keyword("lossScale", lossScale, d.lossScale, p.lossScale, "lossScale")
        .keyword("threshold", threshold, d.threshold, p.threshold, "threshold")
        .keyword("maxIterations", maxIterations, d.maxIterations, p.maxIterations, "maxIterations")
        .keyword("refineLens", refineLens, d.refineLens, p.refineLens, "refineLens")
        .keyword("refineCenter", refineCenter, d.refineCenter, p.refineCenter, "refineCenter")
        .keyword("minTrackLength", minTrackLength, d.minTrackLength, p.minTrackLength, "minTrackLength")
        .keyword("minTriangulationAngle", minTriangulationAngle, d.minTriangulationAngle, p.minTriangulationAngle,
                 "minTriangulationAngle")
        .keyword("trackTolerance", trackTolerance, d.trackTolerance, p.trackTolerance, "trackTolerance")
        .keyword("fovPrior", fovPrior, d.fovPrior, p.fovPrior, "fovPrior")
        .keyword("fovPriorSigma", fovPriorSigma, d.fovPriorSigma, p.fovPriorSigma, "fovPriorSigma")
        .keyword("fovPriorCheck", fovPriorCheck, d.fovPriorCheck, p.fovPriorCheck, "fovPriorCheck")
        .keyword("lensModel", lensModel, d.lensModel, p.lensModel, "lensModel");
    p.loss = static_cast<cv::omni::BundleAdjustmentLoss>(lossField);
    return p;
}

#define CVOMNI_BA_ARGS                                                                                          \
    py::arg("loss") = static_cast<int>(cv::omni::BA_LOSS_HUBER), py::arg("lossScale") = 1.0,                   \
    py::arg("threshold") = 3.0, py::arg("maxIterations") = 100, py::arg("refineLens") = true,                   \
    py::arg("refineCenter") = false, py::arg("minTrackLength") = 3, py::arg("minTriangulationAngle") = 0.5,     \
    py::arg("trackTolerance") = 1e-3, py::arg("fovPrior") = 0.0, py::arg("fovPriorSigma") = 0.0,   \
    py::arg("fovPriorCheck") = 3.0, py::arg("lensModel") = std::string(), py::kw_only(),                        \
    py::arg("options") = py::none()

// The sequence approaches and the bundle adjustment's losses.
void registerSequenceConstants(py::module_& m)
{
    m.attr("SEQUENCE_PER_PAIR") = static_cast<int>(cv::omni::SEQUENCE_PER_PAIR);
    m.attr("SEQUENCE_MEDIAN") = static_cast<int>(cv::omni::SEQUENCE_MEDIAN);
    m.attr("SEQUENCE_MEDIAN_RANSAC") = static_cast<int>(cv::omni::SEQUENCE_MEDIAN_RANSAC);
    m.attr("BA_LOSS_SQUARED") = static_cast<int>(cv::omni::BA_LOSS_SQUARED);
    m.attr("BA_LOSS_HUBER") = static_cast<int>(cv::omni::BA_LOSS_HUBER);
    m.attr("BA_LOSS_CAUCHY") = static_cast<int>(cv::omni::BA_LOSS_CAUCHY);
}

void registerSequencePair(py::module_& m)
{
    py::class_<SequencePair>(m, "SequencePair", R"doc(
One pair (i, j) of a sequence: its own lens estimate (a, b) and the relative motion X_j = R X_i + t, |t| = 1,
E = [t]x R (for motion OMNI_MOTION_ROTATION t is not determined by the data); mask (N,) uint8 marks the
correspondences that support it.)doc")
        .def_readonly("i", &SequencePair::i)
        .def_readonly("j", &SequencePair::j)
        .def_readonly("valid", &SequencePair::valid)
        .def_readonly("a", &SequencePair::a)
        .def_readonly("b", &SequencePair::b)
        .def_property_readonly("E", [](const SequencePair& p) { return matx(p.E); })
        .def_property_readonly("R", [](const SequencePair& p) { return matx(p.R); })
        .def_property_readonly("t", [](const SequencePair& p) { return vec(p.t); })
        .def_property_readonly("mask", [](const SequencePair& p) {
            return p.mask.empty() ? toNumpy1d(cv::Mat(0, 1, CV_8U)) : toNumpy1d(p.mask);
        })
        .def_readonly("inliers", &SequencePair::inliers)
        .def_property_readonly("motion", [](const SequencePair& p) { return int(p.motion); },
                      "OMNI_MOTION_GENERAL, OMNI_MOTION_ROTATION (no parallax above the noise: t is not determined and "
                      "the chaining keeps the centre) or OMNI_MOTION_PLANAR (a planar scene: the motion of E is "
                      "ambiguous), by selectOmniMotion.")
        .def("__repr__", [](const SequencePair& p) {
            return py::str("SequencePair(i={}, j={}, valid={}, a={:.5f}, b={:.5f}, inliers={})")
                .format(p.i, p.j, p.valid, p.a, p.b, p.inliers);
        });
}

void registerSequenceCalibration(py::module_& m)
{
    py::class_<SequenceCalibration>(m, "SequenceCalibration", R"doc(
The calibration of a sequence: the common camera, the pairs, and the chained trajectory (world-to-camera poses
X_cam = R_cw X_world + t_cw, frame 0 the world, unit translation per step as in the paper).)doc")
        .def_property_readonly("approach", [](const SequenceCalibration& s) { return int(s.approach); })
        .def_readonly("camera", &SequenceCalibration::camera)
        .def_readonly("pairs", &SequenceCalibration::pairs)
        .def_readonly("noiseSigma", &SequenceCalibration::noiseSigma,
                      "Pixels: the noise scale of the correspondences, the median of the valid pairs' estimates.")
        .def_readonly("threshold", &SequenceCalibration::threshold,
                      "Pixels: the threshold of the motions with the common lens (the given one, or 3 noiseSigma).")
        .def_property_readonly("R_cw", [](const SequenceCalibration& s) { return listOf(s.R_cw, matx); })
        .def_property_readonly("t_cw", [](const SequenceCalibration& s) { return listOf(s.t_cw, vec); })
        .def_property_readonly("posed", [](const SequenceCalibration& s) {
            return toNumpy1d(cv::Mat(s.posed, true));
        });
}

void registerBundleAdjustmentResult(py::module_& m)
{
    py::class_<BundleAdjustmentResult>(m, "BundleAdjustmentResult", R"doc(
The result of a bundle adjustment: camera, world-to-camera poses, homogeneous points (numTracks, 4) with
pointValid, and per observation the reprojection error (pixels, -1 when not computable) and the inlier mask.)doc")
        .def_readonly("camera", &BundleAdjustmentResult::camera)
        .def_property_readonly("R_cw", [](const BundleAdjustmentResult& r) { return listOf(r.R_cw, matx); })
        .def_property_readonly("t_cw", [](const BundleAdjustmentResult& r) { return listOf(r.t_cw, vec); })
        .def_property_readonly("points", [](const BundleAdjustmentResult& r) { return toNumpy(r.points); })
        .def_property_readonly("pointValid", [](const BundleAdjustmentResult& r) { return toNumpy1d(r.pointValid); })
        .def_property_readonly("inliers", [](const BundleAdjustmentResult& r) { return toNumpy1d(r.inliers); })
        .def_property_readonly("errors", [](const BundleAdjustmentResult& r) { return toNumpy1d(r.errors); })
        .def_readonly("initialRms", &BundleAdjustmentResult::initialRms)
        .def_readonly("finalRms", &BundleAdjustmentResult::finalRms)
        .def_readonly("numInliers", &BundleAdjustmentResult::numInliers)
        .def_readonly("iterations", &BundleAdjustmentResult::iterations)
        .def_readonly("fovPriorConflict", &BundleAdjustmentResult::fovPriorConflict,
                      "With the soft field-of-view prior and its test: the prior-data conflict in standard "
                      "deviations; 0 otherwise.")
        .def_readonly("fovPriorDropped", &BundleAdjustmentResult::fovPriorDropped,
                      "The conflict exceeded fovPriorCheck: the result is the adjustment without the prior.")
        .def_readonly("fovPriorProfiled", &BundleAdjustmentResult::fovPriorProfiled,
                      "The two-fit test found a conflict and the profile of the cost at the prior's view angle "
                      "decided it (fovPriorConflict is then the profile's).")
        .def_readonly("fovProfileStdDev", &BundleAdjustmentResult::fovProfileStdDev,
                      "With fovPriorProfiled: the images' standard deviation of the view angle (degrees) along the "
                      "profile of the cost; infinity otherwise.")
        .def_readonly("fovJackknifeStdDev", &BundleAdjustmentResult::fovJackknifeStdDev,
                      "When the profile still found a conflict: the jackknife over groups of frames of the images' "
                      "view angle without the prior (degrees), which the conflict then also uses; infinity otherwise.")
        .def_property_readonly(
            "lensCovariance",
            [](const BundleAdjustmentResult& r) { return toNumpy(cv::Mat(r.lensCovariance)); },
            "(2, 2) covariance of the adjusted (a, b): Gauss-Newton, the noise from the residuals, poses and points "
            "marginalised, the prior included when used; zeros when not known.")
        .def_property_readonly(
            "lensParamCovariance",
            [](const BundleAdjustmentResult& r) {
                return r.lensParamCovariance.empty() ? py::object(py::none()) : py::object(toNumpy(r.lensParamCovariance));
            },
            "(K, K) covariance of camera.params (held parameters 0); None when not known.")
        .def_readonly("fovStdDev", &BundleAdjustmentResult::fovStdDev,
                      "Degrees: standard deviation of the view angle at the radius; inf when the images leave the "
                      "lens undetermined (no covariance), 0 when the lens is held.")
        .def_readonly("rayAngleStdDev", &BundleAdjustmentResult::rayAngleStdDev,
                      "Degrees: the largest standard deviation of theta over the view field; inf / 0 as fovStdDev.");
}

void registerCalibrateSequence(py::module_& m)
{
    m.def(
        "calibrateSequence",
        [](const py::object& points1, const py::object& points2, const OmniCamera& camera0, int approach,
           const py::object& pairFrames, double prob, const std::optional<double>& threshold, int maxIters,
           uint64_t seed, bool refine, double fovPriorSigma, const py::object& robust, const py::object& paramsObject) {
            const std::vector<cv::Mat> p1 = pointList(points1, "points1"), p2 = pointList(points2, "points2");
            const cv::Mat frames = pairFrames.is_none() ? cv::Mat() : indexMatrix(pairFrames, "pairFrames", false);
            cv::omni::SequenceParams params;
            params.robust = robustOptions("calibrateSequence", robust, static_cast<int>(cv::omni::OMNI_RANSAC), prob,
                                          threshold, maxIters, seed);
            const cv::omni::OmniEssentialParams d;
            OptionsMerge<cv::omni::OmniEssentialParams> pm("calibrateSequence", "params",
                                                           essentialParamsObject(paramsObject));
            pm.keyword("refine", refine, d.refine, pm.options().refine, "refine")
                .keyword("fovPriorSigma", fovPriorSigma, d.fovPriorSigma, pm.options().fovPriorSigma, "fovPriorSigma");
            params.essential = pm.options();
            py::gil_scoped_release release;
            return cv::omni::calibrateSequence(p1, p2, camera0, static_cast<cv::omni::SequenceApproach>(approach), frames,
                                               params);
        },
        py::arg("points1"), py::arg("points2"), py::arg("camera0"),
        py::arg("approach") = static_cast<int>(cv::omni::SEQUENCE_MEDIAN_RANSAC), py::arg("pairFrames") = py::none(),
        py::arg("prob") = 0.999, py::arg("threshold") = py::none(), py::arg("maxIters") = 10000, py::arg("seed") = 0,
        py::arg("refine") = true, py::arg("fovPriorSigma") = 0.0, py::kw_only(), py::arg("robust") = py::none(),
        py::arg("params") = py::none(),
        R"doc(
Calibrates one camera from a sequence with the paper's approach 1, 2 or 3 (section 5). points1[k] (frame i_k)
matches points2[k] (frame j_k); pairFrames (M, 2) gives (i_k, j_k), None = consecutive (k, k + 1).
camera0 supplies centre, radius and fov. seed, refine and fovPriorSigma are those of every pair's
findOmniEssential (fovPriorSigma, degrees: the field-of-view prior about camera0.fov, 0 none). threshold: pixels,
None (the default) or THRESHOLD_AUTO to estimate it from the data (every pair's own, and 3 times their median noise
scale for the motions with the common lens; SequenceCalibration.noiseSigma and .threshold report them). Returns a
SequenceCalibration. robust (keyword only): a RobustOptions in place of prob, threshold, maxIters and seed (method
OMNI_RANSAC); params: an OmniEssentialParams or RefineOptions for every pair's findOmniEssential, in place of refine
and fovPriorSigma (its seed is not read); a keyword given with either must keep its default.)doc");
}

void registerFindEssentialWithLens(py::module_& m)
{
    m.def(
        "findEssentialWithLens",
        [](const ArrayLike& points1, const ArrayLike& points2, const OmniCamera& camera, int method, double prob,
           double threshold, int maxIters, uint64_t seed, const py::object& robustObject) {
            const cv::Mat p1 = points2dFromNumpy(points1, "points1"), p2 = points2dFromNumpy(points2, "points2");
            const cv::omni::RobustOptions robust = robustOptions("findEssentialWithLens", robustObject, method, prob,
                                                                 threshold, maxIters, seed, 1.0);
            cv::Mat E, mask;
            {
                py::gil_scoped_release release;
                E = cv::omni::findEssentialWithLens(p1, p2, camera, robust, mask);
            }
            if (mask.empty())
                mask = cv::Mat::zeros(p1.rows, 1, CV_8U);
            py::object e = E.empty() ? py::object(py::none()) : py::object(toNumpy(E));
            return py::make_tuple(e, toNumpy1d(mask));
        },
        py::arg("points1"), py::arg("points2"), py::arg("camera"), py::arg("method") = static_cast<int>(cv::omni::OMNI_RANSAC),
        py::arg("prob") = 0.999, py::arg("threshold") = 1.0, py::arg("maxIters") = 10000, py::arg("seed") = 0,
        py::kw_only(), py::arg("robust") = py::none(),
        "The essential matrix of a camera with a known lens (8-point RANSAC on rays, Oliensis error) -> (E or None, mask). "
        "robust (keyword only): a RobustOptions in place of method, prob, threshold (pixels, > 0), maxIters and seed "
        "(a keyword given with it must keep its default).");
}

void registerBuildTracks(py::module_& m)
{
    m.def(
        "buildTracks",
        [](const py::object& points1, const py::object& points2, const py::object& pairFrames, const py::object& masks,
           double tolerance) {
            const std::vector<cv::Mat> p1 = pointList(points1, "points1"), p2 = pointList(points2, "points2");
            const cv::Mat frames = pairFrames.is_none() ? cv::Mat() : indexMatrix(pairFrames, "pairFrames", false);
            std::vector<cv::Mat> mk;
            if (!masks.is_none()) {
                int k = 0;
                for (const py::handle& item : py::reinterpret_borrow<py::sequence>(masks)) {
                    const std::string what = "masks[" + std::to_string(k++) + "]";
                    mk.push_back(maskFromNumpy(item, what.c_str()));
                }
            }
            cv::Mat f, t, u;
            {
                py::gil_scoped_release release;
                if (mk.empty())
                    cv::omni::buildTracks(p1, p2, frames, cv::noArray(), f, t, u, tolerance);
                else
                    cv::omni::buildTracks(p1, p2, frames, mk, f, t, u, tolerance);
            }
            return py::make_tuple(toNumpy1d(f), toNumpy1d(t), u.empty() ? toNumpy(cv::Mat(0, 2, CV_64F)) : toNumpy(u));
        },
        py::arg("points1"), py::arg("points2"), py::arg("pairFrames") = py::none(), py::arg("masks") = py::none(),
        py::arg("tolerance") = 1e-3,
        "Tracks from pairwise matches (union-find on (frame, pixel)) -> (frameIds, trackIds, pixels).");
}

void registerBundleAdjustOmni(py::module_& m)
{
    m.def(
        "bundleAdjustOmni",
        [](const ArrayLike& frameIds, const ArrayLike& trackIds, const ArrayLike& pixels, const OmniCamera& camera,
           const py::sequence& R_cw, const py::sequence& t_cw, int loss, double lossScale, double threshold,
           int maxIterations, bool refineLens, bool refineCenter, int minTrackLength, double minTriangulationAngle,
           double trackTolerance, double fovPrior, double fovPriorSigma, double fovPriorCheck,
           const std::string& lensModel, const py::object& options) {
            const cv::Mat f = indexMatrix(frameIds, "frameIds", true), t = indexMatrix(trackIds, "trackIds", true);
            const cv::Mat u = points2dFromNumpy(pixels, "pixels");
            std::vector<cv::Matx33d> R;
            std::vector<cv::Vec3d> tr;
            for (const py::handle& h : R_cw)
                R.push_back(toMatx33(h, "R_cw"));
            for (const py::handle& h : t_cw)
                tr.push_back(toVec3(h, "t_cw"));
            const BundleOptions p =
                baParams("bundleAdjustOmni", options, loss, lossScale, threshold, maxIterations, refineLens,
                         refineCenter, minTrackLength, minTriangulationAngle, trackTolerance, fovPrior, fovPriorSigma,
                         fovPriorCheck, lensModel);
            py::gil_scoped_release release;
            return cv::omni::bundleAdjustOmni(f, t, u, camera, R, tr, p);
        },
        py::arg("frameIds"), py::arg("trackIds"), py::arg("pixels"), py::arg("camera"), py::arg("R_cw"),
        py::arg("t_cw"), CVOMNI_BA_ARGS,
        "Bundle adjustment of one camera's lens (a, b), poses and points from observations -> BundleAdjustmentResult. "
        "fovPrior, fovPriorSigma (degrees): the field-of-view prior (sigma 0: off, > 0: the standard deviation of "
        "the full view angle at the view-field radius, < 0: that angle is exact); fovPriorCheck (standard deviations): "
        "the soft prior is dropped when the images contradict it by more (0: never)."
        " lensModel: the model to adjust ('' the camera's own, 'division', 'kb', 'ds', 'eucm', ..., or 'auto': the least BIC)."
        " options (keyword only): a BundleOptions in place of these keywords (a keyword given with it must keep its "
        "default).");
}

void registerBundleAdjustSequence(py::module_& m)
{
    m.def(
        "bundleAdjustSequence",
        [](const py::object& points1, const py::object& points2, const SequenceCalibration& initial,
           const py::object& pairFrames, int loss, double lossScale, double threshold, int maxIterations,
           bool refineLens, bool refineCenter, int minTrackLength, double minTriangulationAngle,
           double trackTolerance, double fovPrior, double fovPriorSigma, double fovPriorCheck,
           const std::string& lensModel, const py::object& options) {
            const std::vector<cv::Mat> p1 = pointList(points1, "points1"), p2 = pointList(points2, "points2");
            const cv::Mat frames = pairFrames.is_none() ? cv::Mat() : indexMatrix(pairFrames, "pairFrames", false);
            const BundleOptions p =
                baParams("bundleAdjustSequence", options, loss, lossScale, threshold, maxIterations, refineLens,
                         refineCenter, minTrackLength, minTriangulationAngle, trackTolerance, fovPrior, fovPriorSigma,
                         fovPriorCheck, lensModel);
            py::gil_scoped_release release;
            return cv::omni::bundleAdjustSequence(p1, p2, initial, frames, p);
        },
        py::arg("points1"), py::arg("points2"), py::arg("initial"), py::arg("pairFrames") = py::none(), CVOMNI_BA_ARGS,
        "Bundle adjustment of a calibrated sequence (the result of calibrateSequence) -> BundleAdjustmentResult. "
        "fovPrior, fovPriorSigma (degrees): the field-of-view prior of BundleOptions (sigma 0: off, > 0: "
        "the standard deviation of the full view angle at the view-field radius, < 0: that angle is exact); "
        "fovPriorCheck (standard deviations): the soft prior is dropped when the images contradict it by more "
        "(0: never)."
        " lensModel: the model to adjust ('' the camera's own, 'division', 'kb', 'ds', 'eucm', ..., or 'auto': the least BIC)."
        " options (keyword only): a BundleOptions in place of these keywords (a keyword given with it must keep its "
        "default).");
}

} // namespace

void register_sequence(py::module_& m)
{
    registerSequenceConstants(m);
    registerSequencePair(m);
    registerSequenceCalibration(m); // holds SequencePair
    registerBundleAdjustmentResult(m);
    registerCalibrateSequence(m);
    registerFindEssentialWithLens(m);
    registerBuildTracks(m);
    registerBundleAdjustOmni(m);
    registerBundleAdjustSequence(m);
}

} // namespace cvomni_py
