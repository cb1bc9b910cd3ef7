// Python bindings of the images-to-calibration pipeline (opencv2/omni/calibrate.hpp): calibrateImages,
// calibrateVideo, their result, and calib.json.
#include "convert.hpp"
#include "options.hpp"

#include "opencv2/omni/calibrate.hpp"

#include <pybind11/functional.h>

#include <optional>

namespace cvomni_py {

using cv::omni::CalibratedFrame;
using cv::omni::CalibrateImagesParams;
using cv::omni::CalibrateImagesResult;
using cv::omni::CalibrateProgress;

namespace {

/** A view field as the dict of the results: center (x, y), radius, affine (2, 2), elliptic. */
py::dict viewFieldDict(const cv::omni::ViewField& vf)
{
    py::dict d;
    d["center"] = py::make_tuple(vf.center.x, vf.center.y);
    d["radius"] = vf.radius;
    d["affine"] = toNumpy(cv::Mat(vf.affine));
    d["elliptic"] = vf.elliptic;
    return d;
}

/** The keyword arguments of calibrateImages and calibrateVideo, as CalibrateImagesParams. */
struct Options {
    double fov = 0, fovSigma = 1.0, fovCheck = 3.0;
    std::string lensModel = "division";
    int approach = cv::omni::SEQUENCE_MEDIAN_RANSAC;
    bool bundle = true;
    uint64_t seed = 0;
    std::optional<double> threshold;
    py::object center, radius, mask;
    int maxFeatures = 0;
    bool rootSift = true, rimViews = false, guidedMatching = true;
    int maxGap = 0;
    uint64_t maxImagePixels = uint64_t(1) << 28;
    std::optional<double> keyframeStep;
    double keyframeTracks = 0.5;
    int maxKeyframes = 100, loopPairs = 0;
    py::object robust = py::none(); //!< a RobustOptions in place of seed and threshold
    const char* fn = "calibrateImages"; //!< the function, in messages
};

CalibrateImagesParams paramsFrom(const Options& o)
{
    CalibrateImagesParams p;
    p.fov = o.fov;
    p.fovSigma = o.fovSigma;
    p.fovCheck = o.fovCheck;
    p.lensModel = o.lensModel;
    p.approach = static_cast<cv::omni::SequenceApproach>(o.approach);
    p.bundle = o.bundle;
    p.robust = robustOptions(o.fn, o.robust, static_cast<int>(cv::omni::OMNI_RANSAC), 0.999, o.threshold, 10000, o.seed);
    if (o.center.is_none() != o.radius.is_none())
        throw py::value_error("center and radius go together (the view field given instead of detected)");
    if (!o.center.is_none()) {
        p.center = point2dFrom(o.center, "center");
        p.radius = py::cast<double>(o.radius);
        if (!(p.radius > 0))
            throw py::value_error("radius must be a positive number of pixels (got " + py::str(o.radius).cast<std::string>() + ")");
    }
    if (py::isinstance<py::str>(o.mask) || py::hasattr(o.mask, "__fspath__"))
        p.maskFile = py::str(py::module_::import("os").attr("fspath")(o.mask)).cast<std::string>();
    else if (!o.mask.is_none()) {
        const cv::Mat m = imageFromNumpy(o.mask, "mask");
        if (m.channels() != 1)
            throw py::value_error("mask must be a 2-d array (non-zero = usable pixels) or a file name");
        p.mask = m != 0;
    }
    p.maxFeatures = o.maxFeatures;
    p.rootSift = o.rootSift;
    p.rimViews = o.rimViews;
    p.guidedMatching = o.guidedMatching;
    p.maxGap = o.maxGap;
    p.maxImagePixels = o.maxImagePixels;
    p.keyframeStep = o.keyframeStep.value_or(-1.0);
    p.keyframeTracks = o.keyframeTracks;
    p.maxKeyframes = o.maxKeyframes;
    p.loopPairs = o.loopPairs;
    return p;
}

/** The callback as the library calls it: with the GIL, and Ctrl-C ends the calibration (KeyboardInterrupt). */
cv::omni::CalibrateProgressCallback progressFrom(const py::object& progress)
{
    if (!progress.is_none() && !PyCallable_Check(progress.ptr()))
        throw py::type_error("progress must be a callable taking a CalibrateProgress, or None");
    return [progress](const CalibrateProgress& p) {
        py::gil_scoped_acquire gil;
        if (PyErr_CheckSignals() != 0)
            throw py::error_already_set();
        if (!progress.is_none())
            progress(p);
    };
}

std::string pathOf(const py::handle& obj, const char* name)
{
    if (py::isinstance<py::str>(obj) || py::hasattr(obj, "__fspath__"))
        return py::str(py::module_::import("os").attr("fspath")(obj)).cast<std::string>();
    throw py::type_error(std::string(name) + " must be a path (str or os.PathLike)");
}

/** Registers `name`(input, fov, **options) calling run(input, params, progress); `input` names the input. */
template <typename Run>
void defCalibrate(py::module_& m, const char* name, const char* input, Run run, const char* doc)
{
    m.def(
        name,
        [run, name](const py::object& input, double fov, double fovSigma, double fovCheck, const std::string& lensModel,
              int approach, bool bundle, uint64_t seed, std::optional<double> threshold, const py::object& center,
              const py::object& radius, const py::object& mask, int maxFeatures, bool rootSift, bool rimViews,
              bool guidedMatching, int maxGap, uint64_t maxImagePixels, std::optional<double> keyframeStep,
              double keyframeTracks, int maxKeyframes, int loopPairs, const py::object& progress,
              const py::object& robust) {
            const Options o{fov,           fovSigma,     fovCheck,    lensModel, approach,     bundle,
                            seed,          threshold,    center,      radius,    mask,         maxFeatures,
                            rootSift,      rimViews,     guidedMatching, maxGap, maxImagePixels, keyframeStep,
                            keyframeTracks, maxKeyframes, loopPairs, robust, name};
            const CalibrateImagesParams params = paramsFrom(o);
            const cv::omni::CalibrateProgressCallback callback = progressFrom(progress);
            return run(input, params, callback);
        },
        py::arg(input), py::arg("fov"), py::kw_only(), py::arg("fovSigma") = 1.0, py::arg("fovCheck") = 3.0,
        py::arg("lensModel") = "division", py::arg("approach") = static_cast<int>(cv::omni::SEQUENCE_MEDIAN_RANSAC),
        py::arg("bundle") = true, py::arg("seed") = 0, py::arg("threshold") = py::none(),
        py::arg("center") = py::none(), py::arg("radius") = py::none(), py::arg("mask") = py::none(),
        py::arg("maxFeatures") = 0, py::arg("rootSift") = true, py::arg("rimViews") = false,
        py::arg("guidedMatching") = true, py::arg("maxGap") = 0, py::arg("maxImagePixels") = uint64_t(1) << 28,
        py::arg("keyframeStep") = py::none(), py::arg("keyframeTracks") = 0.5, py::arg("maxKeyframes") = 100,
        py::arg("loopPairs") = 0, py::arg("progress") = py::none(), py::arg("robust") = py::none(), doc);
}

CalibrateImagesResult calibrateImagesOf(const py::object& images, const CalibrateImagesParams& params,
                                        const cv::omni::CalibrateProgressCallback& callback)
{
    if (py::isinstance<py::str>(images) || py::hasattr(images, "__fspath__")) {
        const std::string folder = pathOf(images, "images");
        py::gil_scoped_release release;
        return cv::omni::calibrateImages(folder, params, callback);
    }
    if (!py::isinstance<py::sequence>(images))
        throw py::type_error("images must be a folder (str or os.PathLike) or a list of image files");
    std::vector<std::string> files;
    int k = 0;
    for (const py::handle& item : py::reinterpret_borrow<py::sequence>(images)) {
        const std::string what = "images[" + std::to_string(k++) + "]";
        files.push_back(pathOf(item, what.c_str()));
    }
    py::gil_scoped_release release;
    return cv::omni::calibrateImages(files, params, callback);
}

CalibrateImagesResult calibrateVideoOf(const py::object& file, const CalibrateImagesParams& params,
                                       const cv::omni::CalibrateProgressCallback& callback)
{
    const std::string path = pathOf(file, "file");
    py::gil_scoped_release release;
    return cv::omni::calibrateVideo(path, params, callback);
}

const char* const kOptionsDoc = R"doc(
fov: the lens's full view angle in degrees at the edge of its view field, in (0, 360) (the paper's prior
theta_m = fov / 2). The keyword arguments are CalibrateImagesParams (the flags of omni_calibrate, which the
messages name): fovSigma (degrees, the prior's standard deviation; 0 none, negative: fov exact), fovCheck,
lensModel ("division", "kb", "ds", "eucm", "mei", "radial_poly", "ocam", "auto"), approach (1, 2, 3), bundle,
seed, threshold (pixels; None: estimated), center (x, y) with radius (pixels: the view field given; None:
detected), mask (a file name, or an (H, W) array, non-zero = usable pixels; None: mask.png of the folder if there
is one), maxFeatures (0: all), rootSift, rimViews, guidedMatching, maxGap (0: 1 for every image, 3 for keyframes),
maxImagePixels, keyframeStep (degrees; None: every image / 10 for a video), keyframeTracks, maxKeyframes,
loopPairs. robust: a RobustOptions (the robust loops of every pair: seed, threshold, confidence, maxIterations) in
place of seed and threshold, which must then keep their defaults. progress: None or a callable receiving a
CalibrateProgress for every stage, item and warning.
Raises ValueError with what was wrong and where (a missing folder, an unreadable image, images of different
sizes, options out of range, nothing that matches); Ctrl-C raises KeyboardInterrupt at the next report.)doc";

/** calibrateRigImages(folder, fov, **options). */
cv::omni::CalibrateRigImagesResult calibrateRigImagesOf(
    const py::object& folder, double fov, const std::optional<std::vector<double>>& fovs,
    const std::optional<std::vector<std::string>>& lensModels, bool sharedLens, double baseline, double fovSigma,
    double fovCheck, const std::string& lensModel, uint64_t seed, std::optional<double> threshold,
    const py::object& center, const py::object& radius, int maxFeatures, bool rootSift, bool rimViews,
    bool guidedMatching, uint64_t maxImagePixels, const py::object& progress, const py::object& robust)
{
    Options o;
    o.fn = "calibrateRigImages";
    o.robust = robust;
    o.fov = fov;
    o.fovSigma = fovSigma;
    o.fovCheck = fovCheck;
    o.lensModel = lensModel;
    o.seed = seed;
    o.threshold = threshold;
    o.center = center;
    o.radius = radius;
    o.mask = py::none();
    o.maxFeatures = maxFeatures;
    o.rootSift = rootSift;
    o.rimViews = rimViews;
    o.guidedMatching = guidedMatching;
    o.maxImagePixels = maxImagePixels;
    cv::omni::CalibrateRigImagesParams params;
    params.images = paramsFrom(o);
    if (fovs)
        params.fovs = *fovs;
    if (lensModels)
        params.lensModels = *lensModels;
    params.sharedLens = sharedLens;
    params.baseline = baseline;
    const std::string path = pathOf(folder, "folder");
    const cv::omni::CalibrateProgressCallback callback = progressFrom(progress);
    py::gil_scoped_release release;
    return cv::omni::calibrateRigImages(path, params, callback);
}

// The kinds of progress report, and the report.
void registerCalibrateProgress(py::module_& m)
{
    m.attr("CALIBRATE_STAGE") = static_cast<int>(cv::omni::CALIBRATE_STAGE);
    m.attr("CALIBRATE_ITEM") = static_cast<int>(cv::omni::CALIBRATE_ITEM);
    m.attr("CALIBRATE_WARNING") = static_cast<int>(cv::omni::CALIBRATE_WARNING);

    py::class_<CalibrateProgress>(m, "CalibrateProgress", R"doc(
One progress report of calibrateImages / calibrateVideo: kind (CALIBRATE_STAGE, CALIBRATE_ITEM or
CALIBRATE_WARNING), message; for an item, item (1-based) of count (<= 0: unknown), line (worth a log line of its
own), timed (a video pass: elapsed seconds since it began), force.)doc")
        .def_readonly("kind", &CalibrateProgress::kind)
        .def_readonly("message", &CalibrateProgress::message)
        .def_readonly("item", &CalibrateProgress::item)
        .def_readonly("count", &CalibrateProgress::count)
        .def_readonly("line", &CalibrateProgress::line)
        .def_readonly("timed", &CalibrateProgress::timed)
        .def_readonly("force", &CalibrateProgress::force)
        .def_readonly("elapsed", &CalibrateProgress::elapsed)
        .def("__repr__", [](const CalibrateProgress& p) {
            return py::str("CalibrateProgress(kind={}, item={}, count={}, message={!r})")
                .format(p.kind, p.item, p.count, p.message);
        });
}

void registerCalibratedFrame(py::module_& m)
{
    py::class_<CalibratedFrame>(m, "CalibratedFrame", R"doc(
One frame of a calibration: path, name (as in calib.json), index (in the input: the image's in the sorted folder,
the video's frame), posed, the world-to-camera pose R_cw, t_cw (X_cam = R_cw X_world + t_cw), and unposedReason
(why it has no pose; empty when posed).)doc")
        .def_readonly("path", &CalibratedFrame::path)
        .def_readonly("name", &CalibratedFrame::name)
        .def_readonly("index", &CalibratedFrame::index)
        .def_readonly("posed", &CalibratedFrame::posed)
        .def_property_readonly("R_cw", [](const CalibratedFrame& f) { return toNumpy(cv::Mat(f.R_cw)); })
        .def_property_readonly("t_cw", [](const CalibratedFrame& f) { return toNumpy1d(cv::Mat(f.t_cw)); })
        .def_readonly("unposedReason", &CalibratedFrame::unposedReason)
        .def("__repr__", [](const CalibratedFrame& f) {
            return py::str("CalibratedFrame(index={}, name={!r}, posed={})").format(f.index, f.name, f.posed);
        });
}

void registerCalibrateImagesResult(py::module_& m)
{
    py::class_<CalibrateImagesResult>(m, "CalibrateImagesResult", R"doc(
The result of calibrateImages / calibrateVideo: camera (OmniCamera, with the images' width and height), frames
(CalibratedFrame: every image, or the keyframes), pairs (SequencePair: i, j index frames; X_j = R X_i + t, |t| =
1), viewField (dict: center, radius, affine, elliptic), imageSize (width, height), numInputFrames, keyframes,
numPairsMatched, noiseSigma and threshold (pixels), bundleAdjusted, haveLensStd, fovStdDev and rayAngleStdDev
(degrees; inf when the images leave the lens undetermined), warnings. json() is the calib.json text.)doc")
        .def_readonly("camera", &CalibrateImagesResult::camera)
        .def_readonly("frames", &CalibrateImagesResult::frames)
        .def_readonly("pairs", &CalibrateImagesResult::pairs)
        .def_property_readonly("viewField",
                               [](const CalibrateImagesResult& r) { return viewFieldDict(r.viewField); })
        .def_property_readonly("imageSize",
                               [](const CalibrateImagesResult& r) {
                                   return py::make_tuple(r.imageSize.width, r.imageSize.height);
                               })
        .def_readonly("numInputFrames", &CalibrateImagesResult::numInputFrames)
        .def_readonly("keyframes", &CalibrateImagesResult::keyframes)
        .def_readonly("numPairsMatched", &CalibrateImagesResult::numPairsMatched)
        .def_readonly("noiseSigma", &CalibrateImagesResult::noiseSigma)
        .def_readonly("threshold", &CalibrateImagesResult::threshold)
        .def_readonly("bundleAdjusted", &CalibrateImagesResult::bundleAdjusted)
        .def_readonly("haveLensStd", &CalibrateImagesResult::haveLensStd)
        .def_readonly("fovStdDev", &CalibrateImagesResult::fovStdDev)
        .def_readonly("rayAngleStdDev", &CalibrateImagesResult::rayAngleStdDev)
        .def_readonly("warnings", &CalibrateImagesResult::warnings)
        .def("json", &cv::omni::calibrationJson, "The calibration as calib.json text (calibrationJson).")
        .def("__repr__", [](const CalibrateImagesResult& r) {
            return py::str("CalibrateImagesResult(frames={}, pairs={}, fov={:.3f}, bundleAdjusted={})")
                .format(r.frames.size(), r.pairs.size(), r.camera.fov, r.bundleAdjusted);
        });
}

void registerCalibrateImagesAndVideo(py::module_& m)
{
    // pybind11 keeps a copy of a docstring; these are static anyway.
    static const std::string imagesDoc = std::string(R"doc(
Calibrates an omnidirectional camera from images of a rigid scene: images is a folder (its image files sorted
by name; mask.png is the mask of usable pixels) or a list of image files in the order of the sequence. The chain of
omni_calibrate: the view field (detected, or given), RootSIFT features inside it, the pairs matched (guided by a
first estimate), the paper's sequence approach, and the bundle adjustment. Returns a CalibrateImagesResult.
)doc") + kOptionsDoc;
    static const std::string videoDoc = std::string(R"doc(
Calibrates an omnidirectional camera from a video file of a rigid scene through its keyframes (keyframeStep
degrees of motion on the sphere, 10 by default); result.frames are the keyframes, their index the frame number.
)doc") + kOptionsDoc;
    defCalibrate(m, "calibrateImages", "images", calibrateImagesOf, imagesDoc.c_str());
    defCalibrate(m, "calibrateVideo", "file", calibrateVideoOf, videoDoc.c_str());
}

void registerCalibrateRigImagesResult(py::module_& m)
{
    py::class_<cv::omni::CalibrateRigImagesResult>(m, "CalibrateRigImagesResult", R"doc(
The result of calibrateRigImages: rig (RigCalibration: cameras with their lenses, R_cr, t_cr and uncertainties; the
rig's pose R_rw, t_rw at every frame), frameNames (the instants, sorted), images (per camera, per frame: the file, ''
where the camera has none), masks (per camera: (H, W) uint8, 255 usable, or None), viewFields (per camera: dict center,
radius, affine, elliptic), imageSizes (per camera: (width, height)), pairs (dicts camera1, frame1, camera2, frame2,
matches, used, inliers, points1, points2 (N, 2) the matches given to calibrateRig: every pair of views matched), warnings. json() is the rig's calib.json text.)doc")
        .def_readonly("rig", &cv::omni::CalibrateRigImagesResult::rig)
        .def_readonly("frameNames", &cv::omni::CalibrateRigImagesResult::frameNames)
        .def_readonly("images", &cv::omni::CalibrateRigImagesResult::images)
        .def_property_readonly("masks",
                               [](const cv::omni::CalibrateRigImagesResult& r) {
                                   py::list l;
                                   for (const cv::Mat& mk : r.masks)
                                       l.append(mk.empty() ? py::object(py::none()) : py::object(toNumpy(mk)));
                                   return l;
                               })
        .def_property_readonly("viewFields",
                               [](const cv::omni::CalibrateRigImagesResult& r) {
                                   py::list l;
                                   for (const cv::omni::ViewField& vf : r.viewFields)
                                       l.append(viewFieldDict(vf));
                                   return l;
                               })
        .def_property_readonly("imageSizes",
                               [](const cv::omni::CalibrateRigImagesResult& r) {
                                   py::list l;
                                   for (const cv::Size& sz : r.imageSizes)
                                       l.append(py::make_tuple(sz.width, sz.height));
                                   return l;
                               })
        .def_property_readonly("pairs",
                               [](const cv::omni::CalibrateRigImagesResult& r) {
                                   py::list l;
                                   for (const cv::omni::RigImagePair& p : r.pairs) {
                                       py::dict d;
                                       d["camera1"] = p.camera1;
                                       d["frame1"] = p.frame1;
                                       d["camera2"] = p.camera2;
                                       d["frame2"] = p.frame2;
                                       d["matches"] = p.matches;
                                       d["used"] = p.used;
                                       d["inliers"] = p.inliers;
                                       d["points1"] = toNumpy(p.points1.empty() ? cv::Mat(0, 2, CV_64F) : p.points1);
                                       d["points2"] = toNumpy(p.points2.empty() ? cv::Mat(0, 2, CV_64F) : p.points2);
                                       l.append(d);
                                   }
                                   return l;
                               })
        .def_readonly("warnings", &cv::omni::CalibrateRigImagesResult::warnings)
        .def("json", &cv::omni::rigCalibrationJson, "The rig's calib.json text (rigCalibrationJson).")
        .def("__repr__", [](const cv::omni::CalibrateRigImagesResult& r) {
            return py::str("CalibrateRigImagesResult(cameras={}, frames={}, pairs={}, rms={:.3f})")
                .format(r.rig.cameras.size(), r.frameNames.size(), r.pairs.size(), r.rig.finalRms);
        });
}

void registerCalibrateRigImages(py::module_& m)
{
    m.def("calibrateRigImages", &calibrateRigImagesOf, py::arg("folder"), py::arg("fov"), py::kw_only(),
          py::arg("fovs") = py::none(), py::arg("lensModels") = py::none(), py::arg("sharedLens") = false,
          py::arg("baseline") = 1.0, py::arg("fovSigma") = 1.0, py::arg("fovCheck") = 3.0,
          py::arg("lensModel") = "division", py::arg("seed") = 0, py::arg("threshold") = py::none(),
          py::arg("center") = py::none(), py::arg("radius") = py::none(), py::arg("maxFeatures") = 0,
          py::arg("rootSift") = true, py::arg("rimViews") = false, py::arg("guidedMatching") = true,
          py::arg("maxImagePixels") = uint64_t(1) << 28, py::arg("progress") = py::none(),
          py::arg("robust") = py::none(), R"doc(
Self-calibrates a rig of omnidirectional cameras from a folder of images -> CalibrateRigImagesResult, as
omni_calibrate --rig: folder/<camera>/<frame>.png|jpg (cameras in name order, the first is the rig frame; the same frame
name is the same instant; a camera may miss frames) and folder/<camera>/mask.png (non-zero = usable). Per camera its
view field (detected, or center and radius for every camera), its features; each camera's consecutive frames and every
two cameras at each instant matched; then calibrateRig.

fov: every camera's full view angle in degrees (fovs: one per camera, overrides). lensModel: every camera's model
(lensModels: one per camera); sharedLens: one lens for all; baseline: the distance between cameras 0 and 1 (the scale).
fovSigma, fovCheck, seed, threshold, center, radius, maxFeatures, rootSift, rimViews, guidedMatching, maxImagePixels, robust: as calibrateImages. progress: None or a callable receiving a CalibrateProgress. Raises ValueError saying what was wrong and
where (a missing folder, a camera without images, images of two sizes in one camera, a camera with no usable pair).)doc");
}

// calib.json: the text and the file, of a rig and of one camera.
void registerCalibrationJson(py::module_& m)
{
    m.def("rigCalibrationJson", &cv::omni::rigCalibrationJson, py::arg("result"),
          "The rig's calibration as calib.json text: rig (cameras), frames, pairs.");
    m.def(
        "writeRigCalibration",
        [](const cv::omni::CalibrateRigImagesResult& result, const py::object& path) {
            cv::omni::writeRigCalibration(result, pathOf(path, "path"));
        },
        py::arg("result"), py::arg("path"), "Writes the rig's calib.json completely or not at all.");

    m.def("calibrationJson", &cv::omni::calibrationJson, py::arg("result"),
          "The calibration as calib.json text: camera, pairs, poses (keyframes, lens_std).");
    m.def(
        "writeCalibration",
        [](const CalibrateImagesResult& result, const py::object& path) {
            cv::omni::writeCalibration(result, pathOf(path, "path"));
        },
        py::arg("result"), py::arg("path"),
        "Writes calib.json completely or not at all (a temporary file renamed into place).");
}

} // namespace

void register_calibrate(py::module_& m)
{
    registerCalibrateProgress(m);
    registerCalibratedFrame(m);
    registerCalibrateImagesResult(m); // holds CalibratedFrame
    registerCalibrateImagesAndVideo(m); // returns CalibrateImagesResult
    registerCalibrateRigImagesResult(m);
    registerCalibrateRigImages(m); // returns CalibrateRigImagesResult
    registerCalibrationJson(m);
}

} // namespace cvomni_py
