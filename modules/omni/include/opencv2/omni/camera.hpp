// cvomni: self-calibration of omnidirectional cameras (Micusik and Pajdla, CVPR 2003).
#ifndef OPENCV_OMNI_CAMERA_HPP
#define OPENCV_OMNI_CAMERA_HPP

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace cv {
namespace omni {

//! @addtogroup omni
//! @{

/** @brief The omnidirectional camera of Micusik and Pajdla (CVPR 2003, eqs. 1-4): a central camera with a
spherical retina and the division model

\f[ \theta = \frac{a\, r}{1 + b\, r^2}, \qquad
    r(\theta) = \frac{a - \sqrt{a^2 - 4 b \theta^2}}{2 b \theta} = \frac{2\theta}{a + \sqrt{a^2 - 4 b \theta^2}} \f]

where \f$\theta\f$ is the angle between a ray and the optical axis and \f$r\f$ the distance of its image
from the centre of the view field, in the paper's units:

\f[ \mathbf{x} = \mathtt{affine}\,(\mathbf{u}' - \mathtt{center}), \qquad r = |\mathbf{x}| / \mathtt{scale} \f]

with \f$\mathbf{u}'\f$ in pixels, (u, v) = (column, row), the origin at the top-left corner of the top-left
pixel. The ray of a pixel is the unit vector \f$(\sin\theta\, \mathbf{x}/|\mathbf{x}|, \cos\theta)\f$ in the
camera frame (x right, y down, z the optical axis); past 90 degrees it points backwards, so one ray stands
for one scene direction up to \f$\theta = \pi\f$. Equidistant = division with b = 0.

The lens is valid where \f$\theta(r)\f$ increases, i.e. \f$1 - b r^2 > 0\f$ (and \f$1 + b r^2 > 0\f$), and where
\f$\theta \le \pi\f$. The constructor checks that the whole view field (r up to radius / scale) is valid, and
that the numbers are those of a lens: radius / scale in [1e-6, 1e6], \f$\theta\f$(radius) in [1e-6, \f$\pi\f$] rad,
the centre within 2^31 px of the origin, the radius below 2^31 px, and the singular values of affine in
[1e-3, 1e3].

Other lens models (`model`, `params`; the definitions and their parameters are listed in opencv2/omni/lens.hpp):
"equidistant" (theta = a r in the same frame), "kb" (Kannala-Brandt), "ds" (double sphere), "eucm" (extended
unified), "mei" (unified with radial-tangential distortion), "ocam" (Scaramuzza) and "radial_poly" (WoodScape).
They carry their own principal point and focal lengths in params; for them the view field (center, radius,
affine) only bounds the part of the image that sees the scene, and fov is twice the mean ray angle over its rim.
Pixel coordinates in params follow cvomni's convention above.

This class is the one definition of the lens in cvomni: the estimator, the undistortion and the renderer
all use it.
*/
class CV_EXPORTS OmniCamera {
public:
    double a = 1.0;            //!< division model parameter a (paper's units: theta in radians, r in scale px)
    double b = 0.0;            //!< division model parameter b (paper's units)
    Point2d center;            //!< centre of the view field, pixels
    double radius = 1.0;       //!< radius of the view field, pixels (after affine)
    double fov = 180.0;        //!< full view angle at radius, degrees (the prior theta_m = fov / 2)
    double scale = 1000.0;     //!< pixels per model unit (the paper's u := u / 1000)
    Matx22d affine = Matx22d::eye(); //!< A of the paper's step 1: maps the view-field ellipse to a circle
    /** The lens model: "division" (the default: a, b above), "equidistant" (a, with b = 0), or one of the models of
    opencv2/omni/lens.hpp, whose parameters are in params. */
    std::string model = "division";
    /** The parameters of the lens model, in that model's order (lensModelParamNames). Not read for "division" and
    "equidistant", whose parameters are a and b (lensParams() gives them as a vector). */
    std::vector<double> params;
    int width = 0;  //!< image width in pixels (0: unknown; radial_poly needs it)
    int height = 0; //!< image height in pixels (0: unknown)

    OmniCamera() = default;

    /** @brief A camera of known model.
    @param a, b division model parameters in the paper's units.
    @param center view-field centre in pixels.
    @param radius view-field radius in pixels, > 0.
    @param fov full view angle at radius in degrees, in (0, 360).
    @param scale pixels per model unit, > 0.
    Throws cv::Exception when a parameter is not finite or out of range (radius / scale outside [1e-6, 1e6], the
    centre or the radius beyond 2^31 px), when theta(r) is not increasing over the view field, or when
    theta(radius) is below 1e-6 rad or past pi. validate() checks the same, and affine too. */
    OmniCamera(double a, double b, Point2d center, double radius, double fov, double scale = 1000.0);

    /** @brief The paper's starting point: a0 = theta_m / R, b0 = 0 (section 2.1; algorithm step 2 has it
    upside down), i.e. the equidistant lens whose view field of radius R spans fov degrees. */
    static OmniCamera fromViewField(Point2d center, double radius, double fov, double scale = 1000.0);

    /** @brief The division lens with a given b whose view field of radius R spans fov degrees:
    a = (1 + b R^2) theta_m / R (section 2.1 ad ii), R in model units. */
    static OmniCamera fromFieldOfView(Point2d center, double radius, double fov, double b,
                                      double scale = 1000.0);

    /** @brief A camera of any lens model.
    @param model a name of lensModelNames().
    @param params its parameters (lensModelParamNames(model)); for "division" {a, b}, for "equidistant" {a}, both in
    the frame of the view field (centred on the principal point, scale 1000).
    @param width, height the image size in pixels (> 0).
    @param radius the view-field radius in pixels around the principal point; <= 0: the radius where the lens reaches
    fov / 2 when fov > 0, otherwise the largest circle about the principal point that lies inside the image and
    where the lens is valid.
    @param fov the full view angle at radius in degrees; <= 0: the lens's own (twice its mean ray angle over the rim).
    Throws cv::Exception naming the model and the parameter when the model is unknown, the number of parameters is
    wrong, a value is not finite or out of its range, or the lens is not valid over the view field. */
    static OmniCamera fromModel(const std::string& model, const std::vector<double>& params, int width, int height,
                                double radius = -1, double fov = -1);

    /** @brief The lens's parameters as a vector, in the order of lensModelParamNames(model): {a, b} for division,
    {a} for equidistant, params otherwise. */
    std::vector<double> lensParams() const;

    /** @brief The principal point in pixels: the image of the optical axis (the view field's centre for division
    and equidistant). */
    Point2d principalPoint() const;

    /** @brief Angle to the optical axis (radians) of an image point at distance r pixels from the centre
    (after affine). For the models with a principal point of their own: of the point at distance r from it along
    +u. */
    double theta(double r) const;

    /** @brief Distance from the centre in pixels of the image of a ray at angle theta (radians) to the
    optical axis: the closed-form inverse of theta(r) (for the other models its numerical inverse, along +u).
    Returns a negative value where the model has no image of that angle (theta beyond the largest angle the lens
    maps). */
    double radiusOf(double theta) const;

    /** @brief The largest angle (radians) the model maps monotonically: a / (2 sqrt(b)) for b > 0,
    otherwise unbounded (returns pi). Never more than pi. */
    double maxTheta() const;

    /** @brief The largest radius (pixels) where theta(r) increases and theta <= pi. */
    double maxRadius() const;

    /** @brief Rays of image points.
    @param points N x 2 pixel coordinates: Mat/vector of Point2d, Point2f, or an N x 2 / N x 1 x 2 array of
    CV_32F or CV_64F.
    @param rays output N x 3 CV_64F, unit vectors. A point the model cannot map (theta(r) not increasing
    there, or theta > pi) gets the zero vector and 0 in mask.
    @param mask optional output N x 1 CV_8U, 1 where the ray is valid.
    Non-finite coordinates throw cv::Exception. */
    void pixelsToRays(InputArray points, OutputArray rays, OutputArray mask = noArray()) const;

    /** @brief Pixels of rays.
    @param rays N x 3 (or N x 1 x 3), CV_32F/CV_64F, any non-zero length.
    @param points output N x 2 CV_64F. A ray the model cannot image gets (-1, -1) and 0 in mask.
    @param mask optional output N x 1 CV_8U. */
    void raysToPixels(InputArray rays, OutputArray points, OutputArray mask = noArray()) const;

    /** @brief Ray of one pixel; returns false (and leaves ray untouched) where the model has no ray. */
    bool pixelToRay(const Point2d& pixel, Vec3d& ray) const;
    /** @brief Pixel of one ray; returns false where the model has no image of it (the backward axis too where the
    lens reaches theta = pi: its image is the circle of that angle, not one pixel). */
    bool rayToPixel(const Vec3d& ray, Point2d& pixel) const;

    /** @brief Throws cv::Exception with a message saying what is wrong if the parameters are invalid. */
    void validate() const;
};

/** @brief Converts an N x 2 point array of any accepted layout (vector<Point2f/Point2d>, N x 2, N x 1 x 2,
1 x N x 2, CV_32F or CV_64F) to an N x 2 CV_64F matrix. Throws cv::Exception on a wrong shape, depth, or a
non-finite value; `what` names the argument in the message. */
CV_EXPORTS Mat toPoints2d(InputArray points, const char* what = "points");

/** @brief As toPoints2d for N x 3 arrays (rays). */
CV_EXPORTS Mat toPoints3d(InputArray points, const char* what = "rays");

//! @}

} // namespace omni
} // namespace cv

#endif
