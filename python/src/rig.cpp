// Python bindings of the rig calibration (calibrateRig): several omnidirectional cameras fixed to each other, each
// lens, the cameras' poses in the rig and the rig's pose at every instant, from correspondences.
#include "convert.hpp"
#include "options.hpp"

#include "opencv2/omni/rig.hpp"

#include <limits>

namespace cvomni_py {

using cv::omni::OmniCamera;
using cv::omni::RigCalibration;
using cv::omni::RigCameraCalibration;

namespace {


int intField(const py::handle& obj, const char* key, const std::string& where)
{
    const py::object v = py::reinterpret_borrow<py::object>(obj);
    if (!py::isinstance<py::int_>(v) || py::isinstance<py::bool_>(v))
        throw py::type_error(where + "." + key + " must be an int");
    return v.cast<int>();
}

cv::Size sizeField(const py::dict& d, const char* key, const std::string& where)
{
    if (!d.contains(key) || d[key].is_none())
        return cv::Size();
    const py::object v = d[key];
    if (!py::isinstance<py::sequence>(v) || py::len(v) != 2)
        throw py::type_error(where + "." + key + " must be (width, height)");
    const py::sequence s = v.cast<py::sequence>();
    return cv::Size(intField(s[0], "width", where + "." + key), intField(s[1], "height", where + "." + key));
}

/** A pair: a tuple (camera1, frame1, camera2, frame2, points1, points2) or a dict of those keys (and the optional
imageSize1, imageSize2 as (width, height)). */
cv::omni::RigPair pairFrom(const py::handle& obj, int k)
{
    const std::string where = "pairs[" + std::to_string(k) + "]";
    cv::omni::RigPair p;
    if (py::isinstance<py::dict>(obj)) {
        const py::dict d = py::reinterpret_borrow<py::dict>(obj);
        for (const char* key : {"camera1", "frame1", "camera2", "frame2", "points1", "points2"})
            if (!d.contains(key))
                throw py::value_error(where + " has no key '" + key + "'");
        p.camera1 = intField(d["camera1"], "camera1", where);
        p.frame1 = intField(d["frame1"], "frame1", where);
        p.camera2 = intField(d["camera2"], "camera2", where);
        p.frame2 = intField(d["frame2"], "frame2", where);
        p.points1 = points2dFromNumpy(d["points1"], (where + ".points1").c_str());
        p.points2 = points2dFromNumpy(d["points2"], (where + ".points2").c_str());
        p.imageSize1 = sizeField(d, "imageSize1", where);
        p.imageSize2 = sizeField(d, "imageSize2", where);
        return p;
    }
    if (!py::isinstance<py::tuple>(obj) && !py::isinstance<py::list>(obj))
        throw py::type_error(where + " must be a tuple (camera1, frame1, camera2, frame2, points1, points2) or a dict");
    const py::sequence s = py::reinterpret_borrow<py::sequence>(obj);
    if (py::len(s) != 6)
        throw py::value_error(where + " must have 6 entries (camera1, frame1, camera2, frame2, points1, points2), " +
                              "got " + std::to_string(py::len(s)));
    p.camera1 = intField(s[0], "camera1", where);
    p.frame1 = intField(s[1], "frame1", where);
    p.camera2 = intField(s[2], "camera2", where);
    p.frame2 = intField(s[3], "frame2", where);
    p.points1 = points2dFromNumpy(s[4], (where + ".points1").c_str());
    p.points2 = points2dFromNumpy(s[5], (where + ".points2").c_str());
    return p;
}

void registerRigCameraCalibration(py::module_& m)
{
    py::class_<RigCameraCalibration>(m, "RigCameraCalibration", R"doc(
The calibration of one camera of a rig: its lens (camera, in its model), its pose in the rig X_cam = R_cr X_rig + t_cr
(camera 0 is the rig frame), whether that pose is known (extrinsicKnown false: the camera shares no match with the
cameras linked to camera 0 and its lens comes from its own frames alone), and the uncertainties in degrees.
RigCameraCalibration(name, camera, R_cr=None, t_cr=None, extrinsicKnown=True) makes one (for writeRig): R_cr (3, 3)
and t_cr (3,) default to the identity and zero; the uncertainties are then unknown (inf) and numInliers 0.)doc")
        .def(py::init([](const std::string& name, const OmniCamera& camera, const py::object& R, const py::object& t,
                         bool extrinsicKnown) {
                 RigCameraCalibration c;
                 c.name = name;
                 c.camera = camera;
                 if (!R.is_none())
                     c.R_cr = cv::Matx33d(matrixFromNumpy(R, "R_cr", 3, 3));
                 if (!t.is_none()) {
                     const cv::Mat v = vectorFromNumpy(t, "t_cr");
                     if (v.rows != 3)
                         throw py::value_error("t_cr must have shape (3,) (got " + std::to_string(v.rows) + " values)");
                     c.t_cr = cv::Vec3d(v.at<double>(0), v.at<double>(1), v.at<double>(2));
                 }
                 c.extrinsicKnown = extrinsicKnown;
                 const double unknown = std::numeric_limits<double>::infinity();
                 c.fovStdDev = c.rayAngleStdDev = c.rotationStdDev = c.translationDirectionStdDev = unknown;
                 return c;
             }),
             py::arg("name"), py::arg("camera"), py::arg("R_cr") = py::none(), py::arg("t_cr") = py::none(),
             py::arg("extrinsicKnown") = true)
        .def_readonly("name", &RigCameraCalibration::name)
        .def_readonly("camera", &RigCameraCalibration::camera)
        .def_property_readonly("R_cr", [](const RigCameraCalibration& c) { return matx(c.R_cr); })
        .def_property_readonly("t_cr", [](const RigCameraCalibration& c) { return vec(c.t_cr); })
        .def_readonly("extrinsicKnown", &RigCameraCalibration::extrinsicKnown)
        .def_readonly("fovStdDev", &RigCameraCalibration::fovStdDev,
                      "Degrees: standard deviation of the view angle at the radius (inf: undetermined).")
        .def_readonly("rayAngleStdDev", &RigCameraCalibration::rayAngleStdDev,
                      "Degrees: the largest standard deviation of the ray angle over the view field.")
        .def_property_readonly(
            "lensParamCovariance",
            [](const RigCameraCalibration& c) {
                return c.lensParamCovariance.empty() ? py::object(py::none())
                                                     : py::object(toNumpy(c.lensParamCovariance));
            },
            "(K, K) covariance of camera.lensParams(); None when not known.")
        .def_readonly("rotationStdDev", &RigCameraCalibration::rotationStdDev,
                      "Degrees: the largest standard deviation of R_cr over its axes (0 for camera 0, inf unknown).")
        .def_readonly("translationDirectionStdDev", &RigCameraCalibration::translationDirectionStdDev,
                      "Degrees: the standard deviation of the direction of the camera's centre in the rig.")
        .def_readonly("numInliers", &RigCameraCalibration::numInliers)
        .def_readonly("finalRms", &RigCameraCalibration::finalRms)
        .def("__repr__", [](const RigCameraCalibration& c) {
            return py::str("RigCameraCalibration(name='{}', model='{}', extrinsicKnown={}, rayAngleStdDev={:.4f})")
                .format(c.name, c.camera.model, c.extrinsicKnown, c.rayAngleStdDev);
        });
}

void registerRigCalibration(py::module_& m)
{
    py::class_<RigCalibration>(m, "RigCalibration", R"doc(
The calibration of a rig: cameras (RigCameraCalibration, in the input order), the rig's pose at every frame
X_rig = R_rw X_world + t_rw (the world is the rig at the first posed frame; framePosed 0: not determined), and per pair
the inlier mask (N,) uint8 and the reprojection error (N,) (the larger of the match's two, pixels; -1 not
reconstructed).)doc")
        .def_readonly("cameras", &RigCalibration::cameras)
        .def_property_readonly("R_rw", [](const RigCalibration& r) { return listOf(r.R_rw, matx); })
        .def_property_readonly("t_rw", [](const RigCalibration& r) { return listOf(r.t_rw, vec); })
        .def_property_readonly("framePosed",
                               [](const RigCalibration& r) { return toNumpy1d(cv::Mat(r.framePosed, true)); })
        .def_property_readonly("inliers", [](const RigCalibration& r) {
            return listOf(r.inliers, [](const cv::Mat& m) { return toNumpy1d(m); });
        })
        .def_property_readonly("errors", [](const RigCalibration& r) {
            return listOf(r.errors, [](const cv::Mat& m) { return toNumpy1d(m); });
        })
        .def_readonly("finalRms", &RigCalibration::finalRms)
        .def_readonly("numInliers", &RigCalibration::numInliers)
        .def_readonly("iterations", &RigCalibration::iterations);
}

/** calibrateRig's cameras: each camera's prior, its name (names, or its index) and its mask. */
std::vector<cv::omni::RigCamera> rigCamerasFrom(const std::vector<OmniCamera>& cameras,
                                                const std::optional<std::vector<std::string>>& names,
                                                const py::object& masks)
{
    std::vector<cv::omni::RigCamera> rig(cameras.size());
    for (size_t c = 0; c < cameras.size(); ++c) {
        rig[c].camera = cameras[c];
        rig[c].name = std::to_string(c);
    }
    if (names) {
        if (names->size() != cameras.size())
            throw py::value_error("names has " + std::to_string(names->size()) + " entries but there are " +
                                  std::to_string(cameras.size()) + " cameras");
        for (size_t c = 0; c < cameras.size(); ++c)
            rig[c].name = (*names)[c];
    }
    if (!masks.is_none()) {
        if (!py::isinstance<py::sequence>(masks) || py::len(masks) != cameras.size())
            throw py::value_error("masks must be a list with one mask (or None) per camera");
        int c = 0;
        for (const py::handle& mk : masks.cast<py::sequence>()) {
            if (!mk.is_none()) {
                const cv::Mat img = imageFromNumpy(mk, ("masks[" + std::to_string(c) + "]").c_str());
                if (img.channels() != 1)
                    throw py::value_error("masks[" + std::to_string(c) + "] must be a 2-D array");
                cv::Mat m8;
                cv::compare(img, 0, m8, cv::CMP_NE);
                rig[c].mask = m8;
            }
            ++c;
        }
    }
    return rig;
}

/** calibrateRig's pairs (pairFrom each). */
std::vector<cv::omni::RigPair> rigPairsFrom(const py::object& pairs)
{
    if (!py::isinstance<py::sequence>(pairs) || py::isinstance<py::str>(pairs))
        throw py::type_error("pairs must be a list of (camera1, frame1, camera2, frame2, points1, points2)");
    std::vector<cv::omni::RigPair> ps;
    int k = 0;
    for (const py::handle& p : pairs.cast<py::sequence>())
        ps.push_back(pairFrom(p, k++));
    return ps;
}

/** calibrateRig's BundleOptions: bundle (a BundleOptions or None) with the adjustment's keywords. */
cv::omni::BundleOptions rigBundleOptions(const py::object& bundle, const std::string& lensModel, double fovPriorSigma,
                                         double threshold, int loss, double lossScale, int maxIterations,
                                         bool refineCenter)
{
    const cv::omni::BundleOptions d;
    OptionsMerge<cv::omni::BundleOptions> bm("calibrateRig", "bundle", bundle);
    cv::omni::BundleOptions& b = bm.options();
    int lossField = static_cast<int>(b.loss);
    bm.keyword("lensModel", lensModel, d.lensModel, b.lensModel, "lensModel")
        .keyword("fovPriorSigma", fovPriorSigma, d.fovPriorSigma, b.fovPriorSigma, "fovPriorSigma")
        .keyword("threshold", threshold, d.threshold, b.threshold, "threshold")
        .keyword("loss", loss, static_cast<int>(d.loss), lossField, "loss")
        .keyword("lossScale", lossScale, d.lossScale, b.lossScale, "lossScale")
        .keyword("maxIterations", maxIterations, d.maxIterations, b.maxIterations, "maxIterations")
        .keyword("refineCenter", refineCenter, d.refineCenter, b.refineCenter, "refineCenter");
    b.loss = static_cast<cv::omni::BundleAdjustmentLoss>(lossField);
    return b;
}

RigCalibration calibrateRigPy(const std::vector<OmniCamera>& cameras, const py::object& pairs,
                              const std::optional<std::vector<std::string>>& names, const py::object& masks,
                              bool sharedLens, double baseline, const std::string& lensModel,
                              const std::optional<std::vector<std::string>>& lensModels, double fovPriorSigma,
                              double threshold, int loss, double lossScale, int maxIterations, bool refineCenter,
                              int minTrackLength, double minTriangulationAngle, int minPairMatches, uint64_t seed,
                              const py::object& robust, const py::object& paramsObject, const py::object& bundle)
{
    const std::vector<cv::omni::RigCamera> rig = rigCamerasFrom(cameras, names, masks);
    const std::vector<cv::omni::RigPair> ps = rigPairsFrom(pairs);
    cv::omni::RigCalibrationParams params;
    params.sharedLens = sharedLens;
    params.baseline = baseline;
    if (lensModels)
        params.lensModels = *lensModels;
    params.adjustment =
        rigBundleOptions(bundle, lensModel, fovPriorSigma, threshold, loss, lossScale, maxIterations, refineCenter);
    params.minTrackLength = minTrackLength;
    params.minTriangulationAngle = minTriangulationAngle;
    params.minPairMatches = minPairMatches;
    params.robust = robustOptions("calibrateRig", robust, static_cast<int>(cv::omni::OMNI_RANSAC), 0.999,
                                  std::nullopt, 10000, seed);
    OptionsMerge<cv::omni::OmniEssentialParams> pm("calibrateRig", "params", essentialParamsObject(paramsObject));
    params.essential = pm.options();
    py::gil_scoped_release release;
    return cv::omni::calibrateRig(rig, ps, params);
}

void registerCalibrateRig(py::module_& m)
{
    m.def(
        "calibrateRig", &calibrateRigPy,
        py::arg("cameras"), py::arg("pairs"), py::kw_only(), py::arg("names") = py::none(),
        py::arg("masks") = py::none(),
        py::arg("sharedLens") = false, py::arg("baseline") = 1.0, py::arg("lensModel") = std::string(),
        py::arg("lensModels") = py::none(), py::arg("fovPriorSigma") = 0.0, py::arg("threshold") = 3.0,
        py::arg("loss") = static_cast<int>(cv::omni::BA_LOSS_HUBER), py::arg("lossScale") = 1.0,
        py::arg("maxIterations") = 100, py::arg("refineCenter") = false, py::arg("minTrackLength") = 2,
        py::arg("minTriangulationAngle") = 0.25, py::arg("minPairMatches") = 15, py::arg("seed") = 0,
        py::arg("robust") = py::none(), py::arg("params") = py::none(), py::arg("bundle") = py::none(),
        R"doc(
Self-calibrates a rig of omnidirectional cameras from correspondences -> RigCalibration: every lens, every camera's
pose in the rig (camera 0 is the rig frame) and the rig's pose at every frame, the rig held rigid in one bundle
adjustment initialised by findOmniEssential on every pair.

cameras: one OmniCamera per camera with its view field (center, radius, fov: the prior's view angle) and its image
size (width, height); its lens is not read. pairs: (camera1, frame1, camera2, frame2, points1, points2) tuples, or dicts
of those keys with the optional imageSize1, imageSize2 (width, height): the matches between view (camera1, frame1) and
view (camera2, frame2), one camera over time or two cameras at one instant. names: the cameras' names (default '0',
'1', ...); masks: one 2-D array per camera (non-zero = usable pixels) or None. baseline: the distance between cameras 0
and 1 (the scale). lensModel: '' (division) or a model name for every camera, lensModels one per camera (overrides;
'auto' only for a camera calibrated alone); sharedLens: one lens for all. fovPriorSigma (degrees): the soft prior on each
camera's view angle (0 none, < 0 exact). threshold, loss, lossScale, maxIterations, refineCenter: the bundle
adjustment's options; minTrackLength, minTriangulationAngle: the rig adjustment's track rules (a camera calibrated alone
keeps bundleAdjustSequence's defaults, 3 and 0.5); minPairMatches: the matches a pair needs to initialise; seed:
findOmniEssential's. robust: a RobustOptions for the initialisation's robust loops (threshold, confidence,
maxIterations, seed; in place of seed); params: an OmniEssentialParams or RefineOptions for every pair's
findOmniEssential; bundle: a BundleOptions for the adjustment (in place of lensModel, fovPriorSigma, threshold, loss,
lossScale, maxIterations, refineCenter); a keyword given with its object must keep its default. ValueError/TypeError
on bad input (which camera, pair or key).)doc");
}

} // namespace

void register_rig(py::module_& m)
{
    registerRigCameraCalibration(m);
    registerRigCalibration(m); // holds RigCameraCalibration
    registerCalibrateRig(m);
}

} // namespace cvomni_py
