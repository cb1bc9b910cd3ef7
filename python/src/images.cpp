// Python bindings of the image functions: detectViewField (the paper's step 1), matchFeatures, and the
// undistortion (initUndistortMap, undistortImage, undistortPoints, cubemap helpers).
#include "convert.hpp"

#include "opencv2/omni/features.hpp"
#include "opencv2/omni/guided_matching.hpp"
#include "opencv2/omni/undistort.hpp"
#include "opencv2/omni/view_field.hpp"

#include <opencv2/imgproc.hpp>

namespace cvomni_py {

using cv::omni::OmniCamera;

namespace {

cv::Mat optionalMatrix(const py::object& obj, const char* name, int rows, int cols)
{
    if (obj.is_none())
        return cv::Mat();
    return matrixFromNumpy(obj, name, rows, cols);
}

cv::Scalar scalarFrom(const py::object& obj)
{
    if (obj.is_none())
        return cv::Scalar();
    if (py::isinstance<py::float_>(obj) || py::isinstance<py::int_>(obj))
        return cv::Scalar::all(obj.cast<double>());
    const cv::Mat v = vectorFromNumpy(obj, "borderValue");
    if (v.total() < 1 || v.total() > 4)
        throw py::value_error("borderValue must be a number or 1 to 4 numbers");
    cv::Scalar s;
    for (int i = 0; i < static_cast<int>(v.total()); ++i)
        s[i] = v.at<double>(i);
    return s;
}

py::tuple pointTuple(const cv::Point2d& p) { return py::make_tuple(p.x, p.y); }

cv::omni::MatchFeaturesParams matchParamsFrom(int maxFeatures, double ratio, bool crossCheck, bool useViewField,
                                              double rimMargin, const py::object& center, const py::object& radius,
                                              const py::object& affine, bool rootSift, bool perspectiveRim, double fov,
                                              double rimAngle)
{
    cv::omni::MatchFeaturesParams p;
    p.maxFeatures = maxFeatures;
    p.ratio = ratio;
    p.crossCheck = crossCheck;
    p.useViewField = useViewField;
    p.rimMargin = rimMargin;
    p.rootSift = rootSift;
    p.perspectiveRim = perspectiveRim;
    p.fov = fov;
    p.rimAngle = rimAngle;
    if (center.is_none() != radius.is_none())
        throw py::value_error("pass both center and radius of the view field, or neither (then it is "
                              "detected in each image)");
    if (!center.is_none()) {
        p.center = point2dFrom(center, "center");
        p.radius = radius.cast<double>();
        if (!(p.radius > 0))
            throw py::value_error("radius must be positive (got " + py::repr(py::float_(p.radius)).cast<std::string>() +
                                  ")");
    }
    if (!affine.is_none()) {
        const cv::Mat A = matrixFromNumpy(affine, "affine", 2, 2);
        p.affine = cv::Matx22d(A.at<double>(0, 0), A.at<double>(0, 1), A.at<double>(1, 0), A.at<double>(1, 1));
    }
    return p;
}

py::tuple matchesTuple(cv::Mat p1, cv::Mat p2, cv::Mat s, bool return_scores)
{
    if (p1.empty()) {
        p1 = cv::Mat(0, 2, CV_64F);
        p2 = cv::Mat(0, 2, CV_64F);
        s = cv::Mat(0, 1, CV_64F);
    }
    if (return_scores)
        return py::make_tuple(toNumpy(p1), toNumpy(p2), toNumpy1d(s));
    return py::make_tuple(toNumpy(p1), toNumpy(p2));
}

// The paper's step 1: the view field of a fisheye image.
void registerDetectViewField(py::module_& m)
{
    m.def(
        "detectViewField",
        [](const ArrayLike& image, bool allowEllipse, int rays, double ellipseTolerance, double minContrast,
           bool return_ellipse, const py::object& mask, bool refineAtStep) -> py::tuple {
            const cv::Mat img = unsignedOrFloatImageFromNumpy(image, "image", "detectViewField");
            cv::omni::ViewFieldParams p;
            if (!mask.is_none()) {
                const cv::Mat m = imageFromNumpy(mask, "mask");
                if (m.channels() != 1 || m.size() != img.size())
                    throw py::value_error("mask must be a 2-d array of the image's height and width (non-zero = "
                                          "usable pixels)");
                p.mask = m != 0;
            }
            p.refineAtStep = refineAtStep;
            p.allowEllipse = allowEllipse;
            if (rays < 0)
                throw py::value_error("rays must be >= 0 (0 chooses automatically)");
            p.rays = rays;
            p.ellipseTolerance = ellipseTolerance;
            p.minContrast = minContrast;
            cv::omni::ViewField vf;
            {
                py::gil_scoped_release release;
                vf = cv::omni::detectViewField(img, p);
            }
            if (!return_ellipse)
                return py::make_tuple(pointTuple(vf.center), vf.radius);
            const cv::RotatedRect& e = vf.ellipse;
            py::tuple ellipse = py::make_tuple(py::make_tuple(e.center.x, e.center.y),
                                               py::make_tuple(e.size.width, e.size.height), e.angle);
            return py::make_tuple(pointTuple(vf.center), vf.radius, ellipse, toNumpy(cv::Mat(vf.affine)));
        },
        py::arg("image"), py::arg("allowEllipse") = true, py::arg("rays") = 0, py::arg("ellipseTolerance") = 0.5,
        py::arg("minContrast") = 0.08, py::arg("return_ellipse") = false, py::arg("mask") = py::none(),
        py::arg("refineAtStep") = true,
        R"doc(
The view field of a fisheye image (the paper's step 1): its circle, or ellipse.

image: (H, W) or (H, W, C) array, C = 1, 3 or 4, uint8, uint16, float32 or float64 (the brightest colour
channel is used). The area outside the field must be darker than the field; the field may be cut by the
image border, and the scene may be dark near the rim (the boundary is the outermost rise into the field
along rays from the centre, fitted robustly).

Returns (center, radius), center = (u, v) in pixels (origin at the top-left corner of the top-left pixel).
With return_ellipse=True: (center, radius, ellipse, affine), ellipse = ((u, v), (width, height), angle_deg)
the boundary in the image (full axes; subtract 0.5 from the centre to draw it with cv2.ellipse), and affine
the 2x2 matrix A, symmetric with det 1, such that the boundary is |A (u - center)| = radius (the identity
for a circular field): exactly OmniCamera's center, radius and affine.

allowEllipse=False fits a circle only; an ellipse is reported only when its semi-axes differ by more than
ellipseTolerance pixels. rays: number of rays in [0, 65536] (0 = automatic). minContrast: rise above the
background, as a fraction of the median brightness inside, that counts as inside the field. mask: optional
(H, W) array, non-zero = usable pixels (masked-out pixels give no boundary point). refineAtStep=False keeps the
boundary points of the threshold walk instead of the brightness step near the fitted curve.
Raises ValueError when no view field is found (e.g. an all-black or all-white image), saying why.
)doc");
}

void registerMatchFeatures(py::module_& m)
{
    m.def(
        "matchFeatures",
        [](const ArrayLike& image1, const ArrayLike& image2, int maxFeatures, double ratio, bool crossCheck,
           bool useViewField, double rimMargin, const py::object& center, const py::object& radius,
           const py::object& affine, bool return_scores, bool rootSift, bool perspectiveRim, double fov,
           double rimAngle) -> py::tuple {
            const cv::Mat i1 = unsignedOrFloatImageFromNumpy(image1, "image1", "matchFeatures");
            const cv::Mat i2 = unsignedOrFloatImageFromNumpy(image2, "image2", "matchFeatures");
            cv::omni::MatchFeaturesParams p = matchParamsFrom(maxFeatures, ratio, crossCheck, useViewField, rimMargin,
                                                              center, radius, affine, rootSift, perspectiveRim, fov,
                                                              rimAngle);
            cv::Mat p1, p2, s;
            {
                py::gil_scoped_release release;
                cv::omni::matchFeatures(i1, i2, p1, p2, s, p);
            }
            return matchesTuple(p1, p2, s, return_scores);
        },
        py::arg("image1"), py::arg("image2"), py::arg("maxFeatures") = 0, py::arg("ratio") = 0.8,
        py::arg("crossCheck") = true, py::arg("useViewField") = true, py::arg("rimMargin") = 0.03,
        py::arg("center") = py::none(), py::arg("radius") = py::none(), py::arg("affine") = py::none(),
        py::arg("return_scores") = false, py::arg("rootSift") = true, py::arg("perspectiveRim") = false,
        py::arg("fov") = 0.0, py::arg("rimAngle") = 55.0,
        R"doc(
Point correspondences between two fisheye images: SIFT inside the view field (a band of rimMargin * radius
+ 3 px at the rim excluded), RootSIFT descriptors (rootSift, default True: each descriptor L1-normalised and
square-rooted), Lowe's ratio test (ratio), mutual check (crossCheck), duplicates removed.

center, radius (and affine): the view field when known, used for both images; otherwise detected in each
(detectViewField). useViewField=False uses the whole image (pictures without a dark surround).
maxFeatures: keep the strongest SIFT keypoints of each image (0 = all).
perspectiveRim=True (needs center, radius and fov, the view angle at radius in degrees): the keypoints more than
rimAngle degrees off the axis are detected and described on 8 perspective views of the rim (resampled with the
equidistant lens of the view field) and mapped back, so that the rim's radial compression does not change them.

Returns (points1, points2), float64 arrays of shape (N, 2) in pixels of the original images (origin at the
top-left corner of the top-left pixel), best match first; with return_scores=True also scores (N,), the
distinctiveness 1 - d1/d2 (higher is better: pass it as findOmniEssential's matchScores for PROSAC).
Raises ValueError naming the image when one is empty, has no view field or no texture.
)doc");
}

// Matching again under the epipolar geometry of a first estimate.
void registerGuidedMatchFeatures(py::module_& m)
{
    m.def(
        "guidedMatchFeatures",
        [](const ArrayLike& image1, const ArrayLike& image2, const OmniCamera& camera, const py::object& E,
           double noiseSigma, double sigmas, double minThreshold, double ratio, double rivalFactor, bool crossCheck,
           int maxFeatures,
           bool useViewField, double rimMargin, const py::object& center, const py::object& radius,
           const py::object& affine, bool rootSift, bool perspectiveRim, double fov, double rimAngle,
           bool return_scores) -> py::tuple {
            const cv::Mat i1 = unsignedOrFloatImageFromNumpy(image1, "image1", "guidedMatchFeatures");
            const cv::Mat i2 = unsignedOrFloatImageFromNumpy(image2, "image2", "guidedMatchFeatures");
            const cv::Mat e = E.is_none() ? cv::Mat() : matrixFromNumpy(E, "E");
            cv::omni::MatchFeaturesParams fp = matchParamsFrom(maxFeatures, 0.8, true, useViewField, rimMargin, center,
                                                               radius, affine, rootSift, perspectiveRim, fov, rimAngle);
            cv::omni::GuidedMatchParams gp;
            gp.sigmas = sigmas;
            gp.minThreshold = minThreshold;
            gp.ratio = ratio;
            gp.rivalFactor = rivalFactor;
            gp.crossCheck = crossCheck;
            cv::Mat p1, p2, s;
            {
                py::gil_scoped_release release;
                cv::omni::guidedMatchFeatures(i1, i2, camera, e, noiseSigma, p1, p2, s, gp, fp);
            }
            return matchesTuple(p1, p2, s, return_scores);
        },
        py::arg("image1"), py::arg("image2"), py::arg("camera"), py::arg("E"), py::arg("noiseSigma"),
        py::arg("sigmas") = 3.0, py::arg("minThreshold") = 1.0, py::arg("ratio") = 0.8, py::arg("rivalFactor") = 3.0,
        py::arg("crossCheck") = true,
        py::arg("maxFeatures") = 0, py::arg("useViewField") = true, py::arg("rimMargin") = 0.03,
        py::arg("center") = py::none(), py::arg("radius") = py::none(), py::arg("affine") = py::none(),
        py::arg("rootSift") = true, py::arg("perspectiveRim") = false, py::arg("fov") = 0.0,
        py::arg("rimAngle") = 55.0, py::arg("return_scores") = false,
        R"doc(
Guided matching: the features of both images (as matchFeatures detects them: maxFeatures, the view field,
rootSift, perspectiveRim) matched again under the epipolar geometry of a first estimate, e.g.
findOmniEssential's (E, camera, info.noiseSigma). A pair of keypoints is a candidate when the Sampson distance
in pixels of its rays to y' E x = 0 (through the lens's derivative) is below max(sigmas * noiseSigma,
minThreshold); Lowe's ratio test (ratio) runs among the candidates only (against the best other keypoint within
rivalFactor times that bound), then the mutual check (crossCheck).

camera: OmniCamera of both images (any lens model). E: 3x3 essential matrix (q' E p = 0). noiseSigma: pixels.
Returns (points1, points2) (and scores with return_scores=True), as matchFeatures, best first.
Raises ValueError naming the argument on bad input (E not 3x3 or NaN, noiseSigma negative, ...).
)doc");
}

// The undistortion modes (under their names and their previous ones) and the cubemap faces.
void registerUndistortConstants(py::module_& m)
{
    m.attr("UNDISTORT_PERSPECTIVE") = static_cast<int>(cv::omni::UNDISTORT_PERSPECTIVE);
    m.attr("UNDISTORT_EQUIRECTANGULAR") = static_cast<int>(cv::omni::UNDISTORT_EQUIRECTANGULAR);
    m.attr("UNDISTORT_CUBEMAP") = static_cast<int>(cv::omni::UNDISTORT_CUBEMAP);
    // The previous names, kept for one release (deprecated in C++).
    m.attr("PERSPECTIVE") = static_cast<int>(cv::omni::UNDISTORT_PERSPECTIVE);
    m.attr("EQUIRECTANGULAR") = static_cast<int>(cv::omni::UNDISTORT_EQUIRECTANGULAR);
    m.attr("CUBEMAP") = static_cast<int>(cv::omni::UNDISTORT_CUBEMAP);
    m.attr("CUBEMAP_FRONT") = static_cast<int>(cv::omni::CUBEMAP_FRONT);
    m.attr("CUBEMAP_RIGHT") = static_cast<int>(cv::omni::CUBEMAP_RIGHT);
    m.attr("CUBEMAP_BACK") = static_cast<int>(cv::omni::CUBEMAP_BACK);
    m.attr("CUBEMAP_LEFT") = static_cast<int>(cv::omni::CUBEMAP_LEFT);
    m.attr("CUBEMAP_UP") = static_cast<int>(cv::omni::CUBEMAP_UP);
    m.attr("CUBEMAP_DOWN") = static_cast<int>(cv::omni::CUBEMAP_DOWN);
}

// The modes and the view's parameters, the end of the undistortion functions' docstrings.
const char* const kModes = R"doc(
mode: UNDISTORT_PERSPECTIVE (a virtual pinhole, K = [f 0 w/2; 0 f h/2; 0 0 1], f = (w/2) / tan(fov/2), fov the
horizontal angle in (0, 180), default 90; any direction R, also past 90 degrees), UNDISTORT_EQUIRECTANGULAR
(longitude (u/w - 1/2) fov across, latitude (v/h - 1/2) fov h/w down, direction (cos lat sin lon, sin lat,
cos lat cos lon); default fov 360 with w = 2h: the whole sphere, optical axis at the centre, up at the top),
or UNDISTORT_CUBEMAP (six 90-degree faces in a horizontal cross of size (4s, 3s): up above front; left, front, right,
back in the middle row; down below front).
size: (width, height) of the view. R: 3x3 rotation from the fisheye camera frame to the view's (the ray
sampled for a view direction d is R' d), identity when None. K: 3x3 camera matrix of a UNDISTORT_PERSPECTIVE view (in
this project's pixel convention), overrides fov. Directions the lens does not see get the border value.
)doc";

void registerInitUndistortMap(py::module_& m)
{
    m.def(
        "initUndistortMap",
        [](const OmniCamera& camera, int mode, const ArrayLike& size, const py::object& R, double fov,
           const py::object& K, int m1type) {
            const cv::Size s = sizeFrom(size, "size");
            const cv::Mat r = optionalMatrix(R, "R", 3, 3), k = optionalMatrix(K, "K", 3, 3);
            cv::Mat m1, m2;
            {
                py::gil_scoped_release release;
                cv::omni::initUndistortMap(camera, static_cast<cv::omni::UndistortMode>(mode), s, m1, m2, r, fov, k, m1type);
            }
            py::object second = m2.empty() ? py::object(py::none()) : py::object(toNumpy(m2));
            return py::make_tuple(toNumpy(m1), second);
        },
        py::arg("camera"), py::arg("mode"), py::arg("size"), py::arg("R") = py::none(), py::arg("fov") = 0.0,
        py::arg("K") = py::none(), py::arg("m1type") = CV_32FC1,
        []() {
            static const std::string doc = std::string(R"doc(
Maps for cv2.remap of an undistorted view of a fisheye image: (map1, map2), in cv2.remap's coordinates.
m1type: cv2.CV_32FC1 (default: x and y maps), cv2.CV_32FC2 (map2 is None) or cv2.CV_16SC2.
)doc") + kModes;
            return doc.c_str();
        }());
}

void registerUndistortImage(py::module_& m)
{
    m.def(
        "undistortImage",
        [](const ArrayLike& image, const OmniCamera& camera, int mode, const ArrayLike& size, const py::object& R,
           double fov, const py::object& K, int interpolation, int borderMode, const py::object& borderValue) {
            const cv::Mat img = imageFromNumpy(image, "image");
            const py::dtype dtype = asArray(image, "image").dtype();
            const cv::Size s = sizeFrom(size, "size");
            const cv::Mat r = optionalMatrix(R, "R", 3, 3), k = optionalMatrix(K, "K", 3, 3);
            const cv::Scalar bv = scalarFrom(borderValue);
            cv::Mat out;
            {
                py::gil_scoped_release release;
                cv::omni::undistortImage(img, out, camera, static_cast<cv::omni::UndistortMode>(mode), s, r, fov, k, interpolation, borderMode, bv);
            }
            py::array view = toNumpy(out);
            if (view.dtype().is(dtype))
                return view;
            // The dtypes imageFromNumpy widened (bool and int8 to uint8 and int16; int64, uint32, ... to int32):
            // back to the input's, saturated.
            py::module_ np = py::module_::import("numpy");
            if (dtype.kind() == 'b')
                return py::reinterpret_borrow<py::array>(view.attr("astype")("bool"));
            const py::object info = np.attr("iinfo")(dtype), builtins = py::module_::import("builtins");
            const py::object lo = builtins.attr("max")(info.attr("min"), INT32_MIN);
            const py::object hi = builtins.attr("min")(info.attr("max"), INT32_MAX);
            return py::reinterpret_borrow<py::array>(np.attr("clip")(view, lo, hi).attr("astype")(dtype));
        },
        py::arg("image"), py::arg("camera"), py::arg("mode"), py::arg("size"), py::arg("R") = py::none(),
        py::arg("fov") = 0.0, py::arg("K") = py::none(), py::arg("interpolation") = static_cast<int>(cv::INTER_LINEAR),
        py::arg("borderMode") = static_cast<int>(cv::BORDER_CONSTANT), py::arg("borderValue") = 0.0,
        []() {
            static const std::string doc = std::string(R"doc(
An undistorted view of a fisheye image (initUndistortMap + cv2.remap), of the image's dtype and channels.
image: (H, W) or (H, W, C), C = 1, 3 or 4, of dtype bool, uint8, int8, uint16, int16, float32, float64, or any
other integer dtype whose values fit in int32 (a nested list is read as float64). Dtypes cv2.remap cannot
interpolate are interpolated in a wider one and converted back, rounded and clipped to the dtype's range
(INTER_CUBIC and INTER_LANCZOS4 can overshoot): bool as 0/1 (True where the interpolated value rounds to 1),
int8 as int16, the other integers as float64.
interpolation: cv2.INTER_NEAREST, INTER_LINEAR (default), INTER_CUBIC or INTER_LANCZOS4; borderMode and
borderValue (a number or up to 4) as in cv2.remap.
)doc") + kModes;
            return doc.c_str();
        }());
}

void registerUndistortPoints(py::module_& m)
{
    m.def(
        "undistortPoints",
        [](const ArrayLike& points, const OmniCamera& camera, int mode, const ArrayLike& size, const py::object& R,
           double fov, const py::object& K, bool return_mask) -> py::object {
            const cv::Mat p = points2dFromNumpy(points, "points");
            const cv::Size s = sizeFrom(size, "size");
            const cv::Mat r = optionalMatrix(R, "R", 3, 3), k = optionalMatrix(K, "K", 3, 3);
            cv::Mat out, mask;
            cv::omni::undistortPoints(p, out, camera, static_cast<cv::omni::UndistortMode>(mode), s, r, fov, k, mask);
            if (return_mask)
                return py::make_tuple(toNumpy(out), toNumpy1d(mask).attr("astype")("bool"));
            return toNumpy(out);
        },
        py::arg("points"), py::arg("camera"), py::arg("mode"), py::arg("size"), py::arg("R") = py::none(),
        py::arg("fov") = 0.0, py::arg("K") = py::none(), py::arg("return_mask") = false,
        []() {
            static const std::string doc = std::string(R"doc(
Where fisheye pixels (N, 2) appear in an undistorted view: (N, 2) float64 in the view's pixels, (-1, -1)
where undefined (outside the view field, behind a UNDISTORT_PERSPECTIVE view). With return_mask=True also a bool mask
(N,), True where the point lies in the view field and inside the view image.
)doc") + kModes;
            return doc.c_str();
        }());
}

// The cubemap's faces and the default perspective view.
void registerViewGeometry(py::module_& m)
{
    m.def(
        "cubemapFaceRotation", [](int face) { return toNumpy(cv::Mat(cv::omni::cubemapFaceRotation(static_cast<cv::omni::CubemapFace>(face)))); },
        py::arg("face"),
        "Rotation of a UNDISTORT_CUBEMAP face (CUBEMAP_FRONT ... CUBEMAP_DOWN): d_face = cubemapFaceRotation(face) @ d_cube. "
        "Face k equals the UNDISTORT_PERSPECTIVE view (s, s), fov 90, R = cubemapFaceRotation(k) @ R.");
    m.def(
        "cubemapFaceRect",
        [](int face, const ArrayLike& size) {
            const cv::Rect r = cv::omni::cubemapFaceRect(static_cast<cv::omni::CubemapFace>(face), sizeFrom(size, "size"));
            return py::make_tuple(r.x, r.y, r.width, r.height);
        },
        py::arg("face"), py::arg("size"), "(x, y, width, height) of a face in a UNDISTORT_CUBEMAP image of size (4s, 3s).");
    m.def(
        "perspectiveCameraMatrix",
        [](const ArrayLike& size, double fov) {
            return toNumpy(cv::Mat(cv::omni::perspectiveCameraMatrix(sizeFrom(size, "size"), fov)));
        },
        py::arg("size"), py::arg("fov"),
        "K of the default UNDISTORT_PERSPECTIVE view: f = (w/2) / tan(fov/2), principal point (w/2, h/2) in this project's "
        "pixel convention (origin at the top-left corner of the top-left pixel).");
}

} // namespace

void register_images(py::module_& m)
{
    registerDetectViewField(m);
    registerMatchFeatures(m);
    registerGuidedMatchFeatures(m);
    registerUndistortConstants(m);
    registerInitUndistortMap(m);
    registerUndistortImage(m);
    registerUndistortPoints(m);
    registerViewGeometry(m);
}

} // namespace cvomni_py
