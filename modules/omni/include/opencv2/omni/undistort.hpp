// cvomni: undistortion of omnidirectional images into perspective, equirectangular and cubemap views.
#ifndef OPENCV_OMNI_UNDISTORT_HPP
#define OPENCV_OMNI_UNDISTORT_HPP

#include "opencv2/omni/camera.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace cv {
namespace omni {

//! @addtogroup omni
//! @{

/** @brief The views undistortImage() makes of a fisheye image.

Every output pixel (u, v) (origin at the top-left corner of the top-left pixel, pixel centres at +0.5) has a
direction \f$\mathbf{d}\f$ in the frame of the virtual camera; the fisheye ray it looks along is
\f$R^\top \mathbf{d}\f$ (R rotates the fisheye camera frame into the virtual one, as the R of OpenCV's
initUndistortRectifyMap), and OmniCamera::rayToPixel gives the fisheye pixel that is sampled. Frames: x right,
y down, z forward.

The names without the UNDISTORT_ prefix are the previous spelling, kept for one release (deprecated: PERSPECTIVE
is too generic a name for a namespace that user code opens with a using-directive).
*/
enum UndistortMode : int {
    /** A virtual pinhole: \f$\mathbf{d} = K^{-1} (u, v, 1)^\top\f$ with, unless K is given,
    \f$K = [f\ 0\ w/2;\ 0\ f\ h/2;\ 0\ 0\ 1]\f$, \f$f = (w/2) / \tan(\mathtt{fov}/2)\f$, fov the horizontal angle
    (in (0, 180) degrees, default 90). Any direction R, including sideways and backwards past 90 degrees for
    lenses that see that far. */
    UNDISTORT_PERSPECTIVE = 1,
    /** The sphere as longitude \f$\lambda\f$ across and latitude \f$\phi\f$ down:
    \f$\lambda = (u / w - 1/2)\,\mathtt{fov}\f$, \f$\phi = (v / h - 1/2)\,\mathtt{fov}\,h / w\f$,
    \f$\mathbf{d} = (\cos\phi \sin\lambda,\ \sin\phi,\ \cos\phi \cos\lambda)\f$. The default fov = 360 with
    w = 2h is the whole sphere: the optical axis (R = I) at the image centre, up (-y) along the top row, the
    backward direction at the left and right edges. fov * h / w must not exceed 180. */
    UNDISTORT_EQUIRECTANGULAR = 2,
    /** Six 90-degree perspective faces of side s in a horizontal cross, size (4s, 3s):
    @code
              [ up   ]
     [ left ] [ front] [ right] [ back ]
              [ down ]
    @endcode
    front looks along +z, right along +x, back along -z, left along -x, up along -y, down along +y (all after
    R); adjacent faces share their edges in the picture. The six empty cells are filled with the border
    value. Face k is exactly the UNDISTORT_PERSPECTIVE view of size (s, s), fov 90, rotation
    cubemapFaceRotation(k) * R. */
    UNDISTORT_CUBEMAP = 3,
    PERSPECTIVE [[deprecated("use cv::omni::UNDISTORT_PERSPECTIVE")]] = UNDISTORT_PERSPECTIVE,
    EQUIRECTANGULAR [[deprecated("use cv::omni::UNDISTORT_EQUIRECTANGULAR")]] = UNDISTORT_EQUIRECTANGULAR,
    CUBEMAP [[deprecated("use cv::omni::UNDISTORT_CUBEMAP")]] = UNDISTORT_CUBEMAP
};

/** @brief Faces of a UNDISTORT_CUBEMAP view, in the order cubemapFaceRotation() and cubemapFaceRect() take. */
enum CubemapFace : int {
    CUBEMAP_FRONT = 0,
    CUBEMAP_RIGHT = 1,
    CUBEMAP_BACK = 2,
    CUBEMAP_LEFT = 3,
    CUBEMAP_UP = 4,
    CUBEMAP_DOWN = 5
};

/** @brief Rotation of a cubemap face: d_face = cubemapFaceRotation(face) * d_cube.
Throws cv::Exception when face is not a CubemapFace. */
CV_EXPORTS Matx33d cubemapFaceRotation(CubemapFace face);

/** @brief Where a face lies in a UNDISTORT_CUBEMAP image of the given size (4s x 3s).
Throws cv::Exception when face is not a CubemapFace or the size is not (4s, 3s). */
CV_EXPORTS Rect cubemapFaceRect(CubemapFace face, Size size);

/** @brief The camera matrix of the default UNDISTORT_PERSPECTIVE view: f = (w/2) / tan(fov/2), principal point
(w/2, h/2) in this project's pixel convention (OpenCV's integer-centre convention has (w-1)/2). */
CV_EXPORTS Matx33d perspectiveCameraMatrix(Size size, double fov);

/** @brief Computes the maps of an undistortion, for cv::remap.

@param camera the fisheye lens (centre, radius, a, b, affine).
@param mode UNDISTORT_PERSPECTIVE, UNDISTORT_EQUIRECTANGULAR or UNDISTORT_CUBEMAP.
@param size size of the undistorted image; for UNDISTORT_CUBEMAP (4s, 3s).
@param map1 output: x map (CV_32FC1, m1type = CV_32FC1), the (x, y) map (CV_32FC2), or the fixed-point map
(CV_16SC2, with map2 CV_16UC1), in OpenCV's coordinates as cv::remap expects (pixel centres at integers).
@param map2 output: y map (CV_32FC1), interpolation table (CV_16SC2), or empty (CV_32FC2).
@param R optional 3x3 rotation from the fisheye camera frame to the virtual camera frame (identity when
empty). It must be a rotation (orthonormal, det +1, to 1e-6).
@param fov UNDISTORT_PERSPECTIVE: horizontal angle in degrees in (0, 180), UNDISTORT_EQUIRECTANGULAR: horizontal
span in (0, 360]; 0 takes the default (90 and 360); negative is an error. Ignored for UNDISTORT_CUBEMAP.
@param K optional 3x3 camera matrix of the UNDISTORT_PERSPECTIVE view in this project's pixel convention; overrides fov.
@param m1type CV_32FC1 (default), CV_32FC2 or CV_16SC2.

Output pixels whose direction the lens does not see (outside the view field |A (u - c)| <= radius, or beyond
the model's range) are mapped far outside the source image, so cv::remap fills them with the border value under
BORDER_CONSTANT (BORDER_TRANSPARENT leaves the destination as it was). The maps are computed in parallel
(cv::parallel_for_ over rows).
Throws cv::Exception on an unknown mode or m1type, a size that does not suit the mode, a fov out of range, or
an R / K that is not a 3x3 rotation / invertible matrix.
*/
CV_EXPORTS void initUndistortMap(const OmniCamera& camera, UndistortMode mode, Size size,
                                 OutputArray map1, OutputArray map2,
                                 InputArray R = noArray(), double fov = 0, InputArray K = noArray(),
                                 int m1type = CV_32FC1);

/** @brief Undistorts a fisheye image: initUndistortMap() then cv::remap().
@param image the fisheye image: 1 to 4 channels of any depth (CV_8U, CV_8S, CV_16U, CV_16S, CV_16F, CV_32S,
CV_32F, CV_64F).
@param undistorted output image of the given size and of the type of image (depth and channels). The depths
cv::remap cannot interpolate are interpolated in a wider one that holds their values exactly (CV_8S in CV_16S,
CV_32S in CV_64F, CV_16F in CV_32F) and converted back, rounded and saturated as remap does for its integer
depths (INTER_CUBIC and INTER_LANCZOS4 can overshoot the input's range).
@param camera, mode, size, R, fov, K see initUndistortMap().
@param interpolation cv::InterpolationFlags (INTER_LINEAR by default; INTER_NEAREST, INTER_CUBIC,
INTER_LANCZOS4).
@param borderMode cv::BorderTypes: BORDER_CONSTANT (default) fills what the lens does not see with
borderValue; BORDER_REPLICATE, BORDER_REFLECT, BORDER_WRAP, BORDER_REFLECT_101 and BORDER_TRANSPARENT as in
cv::remap; any other value is an error.
@param borderValue the fill value. */
CV_EXPORTS void undistortImage(InputArray image, OutputArray undistorted, const OmniCamera& camera,
                               UndistortMode mode, Size size, InputArray R = noArray(), double fov = 0,
                               InputArray K = noArray(),
                               int interpolation = INTER_LINEAR, int borderMode = BORDER_CONSTANT,
                               const Scalar& borderValue = Scalar());

/** @brief Where fisheye pixels appear in an undistorted view (the inverse of the map): pixel -> ray
(OmniCamera::pixelToRay) -> R ray -> view coordinates.
@param points N x 2 fisheye pixels (any layout toPoints2d accepts).
@param undistorted output N x 2 CV_64F, in this project's pixel convention. Coordinates are returned wherever
the view's projection is defined, also outside the output image (a perspective view: for rays in front of it;
equirectangular: always; cubemap: on the face the ray points to); (-1, -1) where it is not (behind a
perspective view, or so near its plane that the coordinates pass the doubles) or where the point lies outside
the view field.
@param camera, mode, size, R, fov, K as in initUndistortMap().
@param mask optional output N x 1 CV_8U, 1 where the point lies in the view field and its image inside the
output image. */
CV_EXPORTS void undistortPoints(InputArray points, OutputArray undistorted, const OmniCamera& camera,
                                UndistortMode mode, Size size, InputArray R = noArray(), double fov = 0,
                                InputArray K = noArray(), OutputArray mask = noArray());

//! @}

} // namespace omni
} // namespace cv

#endif
