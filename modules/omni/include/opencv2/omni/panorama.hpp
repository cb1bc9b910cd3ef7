// cvomni: the 360-degree panorama of a rig's images taken at one instant.
#ifndef OPENCV_OMNI_PANORAMA_HPP
#define OPENCV_OMNI_PANORAMA_HPP

#include "opencv2/omni/camera.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <vector>

namespace cv {
namespace omni {

//! @addtogroup omni
//! @{

/** @brief Options of stitchPanorama(). */
struct CV_EXPORTS PanoramaParams {
    /** Rotation from the rig frame to the panorama's, \f$\mathbf{d}_p = R\,\mathbf{d}_r\f$. The identity puts the
    optical axis of camera 0 (the rig frame) at the centre of the panorama and its -y axis up. */
    Matx33d R = Matx33d::eye();
    /** cv::InterpolationFlags used to sample the fisheye images (INTER_NEAREST, INTER_LINEAR, INTER_CUBIC or
    INTER_LANCZOS4). */
    int interpolation = INTER_LINEAR;
    /** Width of the blend across a seam, in pixels of the fisheye images. Each direction is taken from the camera
    that sees it furthest from the edge of its usable pixels; a seam is where two cameras are equally far in. Within
    blendWidth of a seam (in that distance) the cameras are blended, with weights that fall linearly from equal at
    the seam to 0. 0: hard seams (the most central camera alone). */
    double blendWidth = 16;
};

/** @brief Stitches the images of a rig, taken at one instant, into one equirectangular panorama of the whole
sphere, blended across the seams.

Every panorama pixel (u, v) has the direction \f$\mathbf{d}_p\f$ of the EQUIRECTANGULAR view of undistort.hpp
(longitude \f$\lambda = (u / w - 1/2)\,2\pi\f$ across, latitude \f$\phi = (v / h - 1/2)\,\pi\f$ down,
\f$\mathbf{d}_p = (\cos\phi \sin\lambda,\ \sin\phi,\ \cos\phi \cos\lambda)\f$). Camera c sees it along the ray
\f$R_{cr} R^\top \mathbf{d}_p\f$ (X_cam = R_cr X_rig + t_cr; the translations are left out: the panorama is
the view from the rig's centre of a scene far compared with the rig, and near objects show the parallax of the
baseline at the seams). A camera's usable pixels are those inside the view field |A (u - c)| <= radius, inside
the image and, when given, non-zero in its mask; \f$e_c\f$ is the distance in pixels of its fisheye pixel to the
nearest pixel that is not usable. The weight of camera c is \f$\max(0,\ e_c - \max_k e_k + \mathtt{blendWidth})\f$
(only the most central camera when blendWidth = 0), and the panorama the weighted mean of the cameras, 0 where no
camera sees a direction.

A wrong calibration shows at the seams as a double image: the panoramas of the true and the estimated
calibrations can be compared there (where coverage >= 2).

@param images the cameras' images, one per camera, all of one type: 1, 3 or 4 channels of CV_8U, CV_16U or
CV_32F. Each must have its camera's size when the camera knows it (width, height > 0).
@param cameras the lens of each camera.
@param R_cr the rotation of each camera from the rig frame (X_cam = R_cr X_rig + t_cr): rotations to 1e-6.
@param size the panorama's size (2h, h), h >= 2.
@param panorama output, of size and of the images' type.
@param masks optional, one CV_8U single-channel mask per camera of its image's size: non-zero = usable pixels (the
rig's own body and the lens housing zero).
@param coverage optional output CV_8U of size: the number of cameras blended into each pixel (a weight > 0): 1
away from the seams, 2 or more in their blend.
@param params the options.
Throws cv::Exception when the counts of images, cameras, rotations and masks differ or are zero, an image or mask
has the wrong type or size, an R_cr is not a rotation, the size is not (2h, h), or an option is out of range.
*/
CV_EXPORTS void stitchPanorama(InputArrayOfArrays images, const std::vector<OmniCamera>& cameras,
                               const std::vector<Matx33d>& R_cr, Size size, OutputArray panorama,
                               InputArrayOfArrays masks = noArray(), OutputArray coverage = noArray(),
                               const PanoramaParams& params = PanoramaParams());

//! @}

} // namespace omni
} // namespace cv

#endif
