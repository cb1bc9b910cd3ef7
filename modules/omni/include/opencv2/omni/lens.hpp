// cvomni: the lens models an OmniCamera can carry, and the conversion between them.
#ifndef OPENCV_OMNI_LENS_HPP
#define OPENCV_OMNI_LENS_HPP

#include <string>
#include <vector>

#include "opencv2/omni/camera.hpp"

namespace cv {
namespace omni {

//! @addtogroup omni
//! @{

/** @brief The names of the lens models of OmniCamera::model, with their parameters (OmniCamera::params, in this
order; pixel coordinates in cvomni's convention, pixel centres at +0.5):

- "division" {a, b}: \f$\theta = a r / (1 + b r^2)\f$, r = |affine (u - center)| / scale (Micusik and Pajdla).
- "equidistant" {a}: \f$\theta = a r\f$ in the same frame.
- "kb" {fx, fy, cx, cy, k1, k2, k3, k4}: Kannala-Brandt, \f$|m| = \theta (1 + k_1 \theta^2 + k_2 \theta^4 + k_3
  \theta^6 + k_4 \theta^8)\f$, m = ((u - cx) / fx, (v - cy) / fy) (OpenCV fisheye, Basalt kb4, Kalibr pinhole-equi).
- "ds" {fx, fy, cx, cy, xi, alpha}: double sphere (Usenko et al. 2018; Basalt, Kalibr ds-none).
- "eucm" {fx, fy, cx, cy, alpha, beta}: extended unified (Khomenko et al. 2016; Basalt, Kalibr eucm-none).
- "mei" {xi, fx, fy, s, cx, cy, k1, k2, p1, p2}: unified with radial-tangential distortion (Mei and Rives 2007;
  OpenCV omnidir, Kalibr omni-radtan).
- "ocam" {xc, yc, c, d, e, N, pol_0 .. pol_{N-1}, invpol_0 ..}: Scaramuzza's model as OCamCalib holds it (centre
  as row, column; the cam2world polynomial pol, pol_0 < 0, and the world2cam polynomial invpol).
- "radial_poly" {k1, k2, k3, k4, cx_offset, cy_offset, aspect_ratio}: WoodScape, \f$\rho = k_1 \theta + k_2
  \theta^2 + k_3 \theta^3 + k_4 \theta^4\f$ pixels about (width / 2 + cx_offset, height / 2 + cy_offset).

The three-parameter ds and eucm cannot follow every lens: converting into them can lose a tenth of a degree or
more over a wide field (convertCamera reports by how much). */
CV_EXPORTS std::vector<std::string> lensModelNames();

/** @brief The parameter names of a model, in the order of OmniCamera::params (for ocam the six fixed ones, which
the coefficients follow). Throws cv::Exception on an unknown model. */
CV_EXPORTS std::vector<std::string> lensModelParamNames(const std::string& model);

/** @brief The camera in another lens model: a least-squares fit of the rays over the view field (a polar grid of
it, the rim included), from several starts where the model is non-linear.
@param camera the source camera (any model).
@param model the target model's name.
@param converted output: the fitted camera. Its view field, width and height are the source's; for division and
equidistant, whose frame is the view field, the centre moves to the fitted principal point and the radius grows to
cover the source's view field.
@return the largest angle (degrees) between the rays of the two cameras over a dense grid of the view field, 180
where the target has no ray. 0 when the model is the source's (converted = camera).
Throws cv::Exception on an unknown model or when no start gives a valid lens over the field. */
CV_EXPORTS double convertCamera(const OmniCamera& camera, const std::string& model, OmniCamera& converted);

/** @brief The largest angle (degrees) between the rays of two cameras over a dense grid of the view field of the
first (180 where either has no ray). */
CV_EXPORTS double maxRayAngleBetween(const OmniCamera& reference, const OmniCamera& other);

//! @}

} // namespace omni
} // namespace cv

#endif
