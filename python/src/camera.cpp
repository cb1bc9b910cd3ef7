// Python bindings of cv::omni::OmniCamera (the division model of Micusik and Pajdla, CVPR 2003, eqs. 1-4).
#include "convert.hpp"

#include "opencv2/omni/camera.hpp"
#include "opencv2/omni/lens.hpp"
#include "opencv2/omni/io.hpp"

#include <cmath>
#include <sstream>

namespace cvomni_py {

using cv::omni::OmniCamera;

namespace {

// Above this many points pixelsToRays / raysToPixels release the GIL (below, the release costs more).
constexpr int kReleaseGilPoints = 4096;

// pixelsToRays / raysToPixels return the array, or (array, mask) with return_mask=True.
using ArrayOrPair = py::typing::Union<py::array, py::typing::Tuple<py::array, py::array>>;

py::typing::Tuple<float, float> centerTuple(const OmniCamera& c)
{
    return py::make_tuple(c.center.x, c.center.y);
}

py::array affineArray(const OmniCamera& c) { return toNumpy(cv::Mat(c.affine)); }

cv::Matx22d affineFrom(const py::handle& obj)
{
    const cv::Mat m = matrixFromNumpy(obj, "affine", 2, 2);
    return cv::Matx22d(m.at<double>(0, 0), m.at<double>(0, 1), m.at<double>(1, 0), m.at<double>(1, 1));
}

/** Assigns one parameter through a copy so that a rejected value leaves the camera as it was. */
template <typename Setter>
void setValidated(OmniCamera& c, Setter set)
{
    OmniCamera next = c;
    set(next);
    next.validate();
    c = next;
}

std::string reprOf(const OmniCamera& c)
{
    auto r = [](double x) { return py::repr(py::float_(x)).cast<std::string>(); };
    std::ostringstream s;
    if (c.model != "division" && c.model != "equidistant") {
        s << "OmniCamera(model=" << py::repr(py::str(c.model)).cast<std::string>() << ", params=[";
        for (size_t k = 0; k < c.params.size(); ++k)
            s << (k ? ", " : "") << r(c.params[k]);
        s << "], center=(" << r(c.center.x) << ", " << r(c.center.y) << "), radius=" << r(c.radius)
          << ", fov=" << r(c.fov) << ", width=" << c.width << ", height=" << c.height << ")";
        return s.str();
    }
    s << "OmniCamera(a=" << r(c.a) << ", b=" << r(c.b) << ", center=(" << r(c.center.x) << ", " << r(c.center.y)
      << "), radius=" << r(c.radius) << ", fov=" << r(c.fov) << ", scale=" << r(c.scale);
    if (c.affine != cv::Matx22d::eye())
        s << ", affine=[[" << r(c.affine(0, 0)) << ", " << r(c.affine(0, 1)) << "], [" << r(c.affine(1, 0)) << ", "
          << r(c.affine(1, 1)) << "]]";
    s << ")";
    return s.str();
}

py::tuple stateOf(const OmniCamera& c)
{
    return py::make_tuple(c.a, c.b, c.center.x, c.center.y, c.radius, c.fov, c.scale, c.affine(0, 0), c.affine(0, 1),
                          c.affine(1, 0), c.affine(1, 1), c.model, c.params, c.width, c.height);
}

OmniCamera fromState(const py::tuple& t)
{
    if (t.size() != 11 && t.size() != 15)
        throw py::value_error("invalid OmniCamera state (expected 15 values, got " + std::to_string(t.size()) + ")");
    OmniCamera c;
    c.a = t[0].cast<double>();
    c.b = t[1].cast<double>();
    c.center = cv::Point2d(t[2].cast<double>(), t[3].cast<double>());
    c.radius = t[4].cast<double>();
    c.fov = t[5].cast<double>();
    c.scale = t[6].cast<double>();
    c.affine = cv::Matx22d(t[7].cast<double>(), t[8].cast<double>(), t[9].cast<double>(), t[10].cast<double>());
    if (t.size() == 15) {
        c.model = t[11].cast<std::string>();
        c.params = t[12].cast<std::vector<double>>();
        c.width = t[13].cast<int>();
        c.height = t[14].cast<int>();
    }
    c.validate();
    return c;
}

std::vector<double> paramsFrom(const py::handle& obj)
{
    std::vector<double> p;
    try {
        for (const py::handle& v : py::iter(obj))
            p.push_back(py::cast<double>(v));
    } catch (const py::error_already_set&) {
        throw py::type_error("params must be a sequence of numbers");
    } catch (const py::cast_error&) {
        throw py::type_error("params must be a sequence of numbers");
    }
    return p;
}

template <typename Fn>
void maybeReleased(int n, Fn fn)
{
    if (n >= kReleaseGilPoints) {
        py::gil_scoped_release release;
        fn();
    } else {
        fn();
    }
}

double finiteScalar(double x, const char* name)
{
    if (!std::isfinite(x))
        throw py::value_error(std::string(name) + " must be finite (got " +
                              py::repr(py::float_(x)).cast<std::string>() + ")");
    return x;
}

// The constructors: from a, b and the view field; fromViewField, fromFieldOfView (each under two names).
void registerCameraConstructors(py::class_<OmniCamera>& cls)
{
    cls.def(py::init([](double a, double b, const ArrayLike& center, double radius, double fov, double scale) {
                return OmniCamera(a, b, point2dFrom(center, "center"), radius, fov, scale);
            }),
            py::arg("a"), py::arg("b"), py::arg("center"), py::arg("radius"), py::arg("fov"),
            py::arg("scale") = 1000.0, R"doc(
A camera of known model.

Parameters
----------
a, b : float
    Division model parameters in the paper's units (theta in radians, r in units of `scale` pixels).
center : (float, float)
    Centre of the view field in pixels (tuple, list or 2-element array).
radius : float
    Radius of the view field in pixels, > 0.
fov : float
    Full view angle at `radius` in degrees, in (0, 360).
scale : float
    Pixels per model unit (the paper's u := u / 1000), > 0.

Raises ValueError when a parameter is not finite or out of range, or when theta(r) is not increasing
over the view field.
)doc");

    auto fromViewField = [](const ArrayLike& center, double radius, double fov, double scale) {
        return OmniCamera::fromViewField(point2dFrom(center, "center"), radius, fov, scale);
    };
    const char* fromViewFieldDoc = R"doc(
The paper's starting point (section 2.1): a0 = theta_m / R, b0 = 0, i.e. the equidistant lens whose view
field of radius R (pixels, converted to model units by `scale`) spans `fov` degrees (theta_m = fov / 2).
Also available as `from_view_field`.
)doc";
    for (const char* name : {"fromViewField", "from_view_field"})
        cls.def_static(name, fromViewField, py::arg("center"), py::arg("radius"), py::arg("fov"),
                       py::arg("scale") = 1000.0, fromViewFieldDoc);

    auto fromFieldOfView = [](const ArrayLike& center, double radius, double fov, double b, double scale) {
        return OmniCamera::fromFieldOfView(point2dFrom(center, "center"), radius, fov, b, scale);
    };
    const char* fromFieldOfViewDoc = R"doc(
The division lens with a given b whose view field of radius R spans `fov` degrees:
a = (1 + b R^2) theta_m / R (section 2.1 ad ii), R = radius / scale. Also available as `from_field_of_view`.
)doc";
    for (const char* name : {"fromFieldOfView", "from_field_of_view"})
        cls.def_static(name, fromFieldOfView, py::arg("center"), py::arg("radius"), py::arg("fov"), py::arg("b"),
                       py::arg("scale") = 1000.0, fromFieldOfViewDoc);
}

// The division model's parameters and the view field, each set through a validated copy.
void registerDivisionProperties(py::class_<OmniCamera>& cls)
{
    cls.def_property(
           "a", [](const OmniCamera& c) { return c.a; },
           [](OmniCamera& c, double v) { setValidated(c, [v](OmniCamera& n) { n.a = v; }); },
           "Division model parameter a (paper's units: theta in radians, r in `scale` pixels).")
        .def_property(
            "b", [](const OmniCamera& c) { return c.b; },
            [](OmniCamera& c, double v) { setValidated(c, [v](OmniCamera& n) { n.b = v; }); },
            "Division model parameter b (paper's units).")
        .def_property(
            "center", &centerTuple,
            [](OmniCamera& c, const ArrayLike& v) {
                const cv::Point2d p = point2dFrom(v, "center");
                setValidated(c, [p](OmniCamera& n) { n.center = p; });
            },
            "Centre of the view field in pixels, a tuple (x, y).")
        .def_property(
            "radius", [](const OmniCamera& c) { return c.radius; },
            [](OmniCamera& c, double v) { setValidated(c, [v](OmniCamera& n) { n.radius = v; }); },
            "Radius of the view field in pixels (after affine).")
        .def_property(
            "fov", [](const OmniCamera& c) { return c.fov; },
            [](OmniCamera& c, double v) { setValidated(c, [v](OmniCamera& n) { n.fov = v; }); },
            "Full view angle at `radius` in degrees (the prior theta_m = fov / 2).")
        .def_property(
            "scale", [](const OmniCamera& c) { return c.scale; },
            [](OmniCamera& c, double v) { setValidated(c, [v](OmniCamera& n) { n.scale = v; }); },
            "Pixels per model unit (the paper's u := u / 1000).")
        .def_property(
            "affine", &affineArray,
            [](OmniCamera& c, const ArrayLike& v) {
                const cv::Matx22d A = affineFrom(v);
                setValidated(c, [A](OmniCamera& n) { n.affine = A; });
            },
            "A of the paper's step 1, a 2x2 float64 array (a copy): maps the view-field ellipse to a circle.");
}

// Any lens model: model, params, the image size, and the constructor fromModel.
void registerLensModel(py::class_<OmniCamera>& cls)
{
    cls.def_property(
           "model", [](const OmniCamera& c) { return c.model; },
           [](OmniCamera& c, const std::string& v) { setValidated(c, [&v](OmniCamera& n) { n.model = v; }); },
           "The lens model: 'division' (a, b), 'equidistant' (a) or one of lensModelNames().")
        .def_property(
            "params", [](const OmniCamera& c) { return c.lensParams(); },
            [](OmniCamera& c, const py::object& v) {
                const std::vector<double> p = paramsFrom(v);
                setValidated(c, [&p](OmniCamera& n) {
                    if (n.model == "division" || n.model == "equidistant") {
                        if (p.size() != (n.model == "division" ? 2u : 1u))
                            throw py::value_error("the " + n.model + " lens takes " +
                                                  (n.model == "division" ? "2 parameters (a, b)" : "1 parameter (a)") +
                                                  ", got " + std::to_string(p.size()));
                        n.a = p[0];
                        n.b = n.model == "division" ? p[1] : 0.0;
                    } else {
                        n.params = p;
                    }
                });
            },
            "The lens model's parameters (a list, in the order of lensModelParamNames(model)); [a, b] for division.")
        .def_property(
            "width", [](const OmniCamera& c) { return c.width; },
            [](OmniCamera& c, int v) { setValidated(c, [v](OmniCamera& n) { n.width = v; }); },
            "Image width in pixels (0: unknown).")
        .def_property(
            "height", [](const OmniCamera& c) { return c.height; },
            [](OmniCamera& c, int v) { setValidated(c, [v](OmniCamera& n) { n.height = v; }); },
            "Image height in pixels (0: unknown).");

    auto fromModel = [](const std::string& model, const py::object& params, int width, int height, double radius,
                        double fov) { return OmniCamera::fromModel(model, paramsFrom(params), width, height, radius, fov); };
    const char* fromModelDoc = R"doc(
A camera of any lens model (see lensModelNames()).

Parameters
----------
model : str
    'division', 'equidistant', 'kb', 'ds', 'eucm', 'mei', 'ocam' or 'radial_poly'.
params : sequence of float
    The model's parameters in the order of lensModelParamNames(model); pixel coordinates in cvomni's
    convention (pixel centres at +0.5).
width, height : int
    The image size in pixels.
radius : float
    View-field radius in pixels around the principal point; <= 0: where the lens reaches fov / 2 when fov > 0,
    otherwise the largest circle about the principal point inside the image where the lens is valid.
fov : float
    Full view angle at the radius in degrees; <= 0: the lens's own.

Raises ValueError naming the model and the parameter on bad input. Also available as `from_model`.
)doc";
    for (const char* name : {"fromModel", "from_model"})
        cls.def_static(name, fromModel, py::arg("model"), py::arg("params"), py::arg("width"), py::arg("height"),
                       py::arg("radius") = -1.0, py::arg("fov") = -1.0, fromModelDoc);
}

// The principal point and the radial mapping: theta(r), its inverse and their limits.
void registerRadialMapping(py::class_<OmniCamera>& cls)
{
    cls.def("principalPoint", [](const OmniCamera& c) {
        const cv::Point2d p = c.principalPoint();
        return py::make_tuple(p.x, p.y);
    }, "The image of the optical axis, pixels (u, v).");

    cls.def("theta", py::vectorize([](OmniCamera& c, double r) {
                return c.theta(finiteScalar(r, "r"));
            }),
            py::arg("r"), R"doc(
Angle to the optical axis (radians) of an image point at distance `r` pixels from the centre (after
affine): theta = a (r/scale) / (1 + b (r/scale)^2). Scalar in, scalar out; arrays elementwise.
)doc");

    cls.def("radiusOf", py::vectorize([](OmniCamera& c, double th) {
                return c.radiusOf(finiteScalar(th, "theta"));
            }),
            py::arg("theta"), R"doc(
Distance from the centre in pixels of the image of a ray at angle `theta` (radians) to the optical axis:
the closed-form inverse of theta(r), 2 theta / (a + sqrt(a^2 - 4 b theta^2)) * scale. Negative (-1) where
the model has no image of that angle. Scalar in, scalar out; arrays elementwise.
)doc");

    cls.def("maxTheta", &OmniCamera::maxTheta, R"doc(
The largest angle (radians) the model maps monotonically: a / (2 sqrt(b)) for b > 0, otherwise pi.
Never more than pi.
)doc");
    cls.def("maxRadius", &OmniCamera::maxRadius,
            "The largest radius (pixels) where theta(r) increases and theta <= pi.");
}

void registerProjection(py::class_<OmniCamera>& cls)
{
    cls.def(
        "pixelsToRays",
        [](const OmniCamera& c, const ArrayLike& points, bool returnMask) -> ArrayOrPair {
            const cv::Mat p = points2dFromNumpy(points, "points");
            cv::Mat rays, mask;
            maybeReleased(p.rows, [&] { c.pixelsToRays(p, rays, mask); });
            if (rays.empty())
                rays = cv::Mat(0, 3, CV_64F);
            if (!returnMask)
                return ArrayOrPair(toNumpy(rays));
            if (mask.empty())
                mask = cv::Mat(0, 1, CV_8U);
            return ArrayOrPair(py::make_tuple(toNumpy(rays), toNumpy1d(mask)));
        },
        py::arg("points"), py::arg("return_mask") = false, R"doc(
Rays of image points.

Parameters
----------
points : array_like, shape (N, 2) or (N, 1, 2), float32 or float64
    Pixel coordinates (u, v). Any memory layout.
return_mask : bool
    Also return the validity mask.

Returns
-------
rays : ndarray, shape (N, 3), float64
    Unit vectors. A point the model cannot map (theta(r) not increasing there, or theta > pi) gets the
    zero vector.
mask : ndarray, shape (N,), uint8  (only with return_mask=True)
    1 where the ray is valid, 0 otherwise.

NaN or infinite coordinates raise ValueError.
)doc");

    cls.def(
        "raysToPixels",
        [](const OmniCamera& c, const ArrayLike& rays, bool returnMask) -> ArrayOrPair {
            const cv::Mat r = points3dFromNumpy(rays, "rays");
            cv::Mat points, mask;
            maybeReleased(r.rows, [&] { c.raysToPixels(r, points, mask); });
            if (points.empty())
                points = cv::Mat(0, 2, CV_64F);
            if (!returnMask)
                return ArrayOrPair(toNumpy(points));
            if (mask.empty())
                mask = cv::Mat(0, 1, CV_8U);
            return ArrayOrPair(py::make_tuple(toNumpy(points), toNumpy1d(mask)));
        },
        py::arg("rays"), py::arg("return_mask") = false, R"doc(
Pixels of rays.

Parameters
----------
rays : array_like, shape (N, 3) or (N, 1, 3), float32 or float64
    Directions in the camera frame, any non-zero length.
return_mask : bool
    Also return the validity mask.

Returns
-------
points : ndarray, shape (N, 2), float64
    Pixel coordinates; (-1, -1) for a ray the model cannot image.
mask : ndarray, shape (N,), uint8  (only with return_mask=True)
    1 where the pixel is valid.
)doc");
}

// validate, and the Python protocols: repr, equality (unhashable), copy and pickle.
void registerCameraProtocols(py::class_<OmniCamera>& cls)
{
    cls.def("validate", &OmniCamera::validate,
            "Raises ValueError with a message saying what is wrong if the parameters are invalid.");

    cls.def("__repr__", &reprOf);
    cls.def("__eq__", [](const OmniCamera& x, const OmniCamera& y) { return stateOf(x).equal(stateOf(y)); },
            py::is_operator());
    cls.def("__copy__", [](const OmniCamera& c) { return OmniCamera(c); });
    cls.def("__deepcopy__", [](const OmniCamera& c, const py::dict&) { return OmniCamera(c); }, py::arg("memo"));
    cls.def(py::pickle(&stateOf, &fromState));
    cls.attr("__hash__") = py::none();
}

// The module's functions on lens models.
void registerLensModelFunctions(py::module_& m)
{
    m.def("lensModelNames", &cv::omni::lensModelNames, "The names of the lens models OmniCamera.model can take.");
    m.def("lensModelParamNames", &cv::omni::lensModelParamNames, py::arg("model"),
          "The parameter names of a lens model, in the order of OmniCamera.params.");
    m.def(
        "convertCamera",
        [](const OmniCamera& camera, const std::string& model) {
            OmniCamera out;
            double err;
            {
                py::gil_scoped_release release;
                err = cv::omni::convertCamera(camera, model, out);
            }
            return py::make_tuple(out, err);
        },
        py::arg("camera"), py::arg("model"), R"doc(
The camera in another lens model: a least-squares fit of the rays over the view field.

Returns (camera, maxAngularErrorDeg): the fitted camera and the largest angle in degrees between the two
cameras' rays over a dense grid of the view field (180 where the target has no ray; 0 when the model is the
source's). For division and equidistant the centre moves to the fitted principal point and the radius grows to
cover the source's view field.
)doc");
    m.def("maxRayAngleBetween", &cv::omni::maxRayAngleBetween, py::arg("reference"), py::arg("other"),
          "The largest angle (degrees) between two cameras' rays over the view field of the first.");
}

} // namespace

void register_camera(py::module_& m)
{
    py::class_<OmniCamera> cls(m, "OmniCamera", R"doc(
The omnidirectional camera of Micusik and Pajdla (CVPR 2003, eqs. 1-4): a central camera with a spherical
retina and the division model

    theta = a r / (1 + b r^2),   r(theta) = 2 theta / (a + sqrt(a^2 - 4 b theta^2))

where theta is the angle (radians) between a ray and the optical axis and r the distance of its image
from the centre of the view field in model units: x = affine (u - center), r = |x| / scale, with pixels
(u, v) = (column, row) and the origin at the top-left corner of the top-left pixel.

The ray of a pixel is the unit vector (sin(theta) x/|x|, cos(theta)) in the camera frame (x right, y down,
z the optical axis); past 90 degrees it points backwards. Equidistant = division with b = 0.

The constructor checks that the whole view field (r up to radius / scale) is valid: theta(r) increasing
(|b| R^2 < 1), a > 0, radius > 0, fov in (0, 360), everything finite; otherwise ValueError.

Instances can be pickled and copied, and compare equal when all parameters are equal.
)doc");

    registerCameraConstructors(cls);
    registerDivisionProperties(cls);
    registerLensModel(cls);
    registerRadialMapping(cls);
    registerProjection(cls);
    registerCameraProtocols(cls);
    registerLensModelFunctions(m);
}

} // namespace cvomni_py
