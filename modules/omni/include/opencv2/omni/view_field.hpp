// cvomni: the view field of an omnidirectional image (Micusik and Pajdla, CVPR 2003, algorithm step 1).
#ifndef OPENCV_OMNI_VIEW_FIELD_HPP
#define OPENCV_OMNI_VIEW_FIELD_HPP

#include "opencv2/omni/camera.hpp"

#include <opencv2/core.hpp>

namespace cv {
namespace omni {

//! @addtogroup omni
//! @{

/** @brief The view field of a fisheye lens found in an image: the circle, or the ellipse, that bounds the part
of the sensor the lens illuminates.

The paper's step 1 finds "an ellipse corresponding to the view field of the lens" and the affine transform
\f$A\f$ that turns it into a circle. Here the boundary is

\f[ \{\, \mathbf{u} : |A\,(\mathbf{u} - \mathtt{center})| = \mathtt{radius} \,\} \f]

with \f$\mathbf{u}\f$ in pixels ((u, v) = (column, row), origin at the top-left corner of the top-left pixel) and
\f$A\f$ symmetric positive definite with \f$\det A = 1\f$, so that radius is the geometric mean of the two
semi-axes and A neither rotates nor rescales the image on average. For a circular view field A is the identity
and radius is the circle's radius. These are exactly OmniCamera's center, radius and affine (see camera()).
*/
struct CV_EXPORTS ViewField {
    Point2d center;                   //!< centre of the view field, pixels
    double radius = 0.0;              //!< radius of the circle |A (u - center)| = radius, pixels
    Matx22d affine = Matx22d::eye();  //!< A: maps the view-field ellipse onto the circle; identity for a circle
    RotatedRect ellipse;              //!< the boundary in the image: centre in this project's pixel convention
                                      //!< (subtract 0.5 for cv::ellipse), full axes, angle of the first axis
                                      //!< in degrees; a circle has equal axes
    bool elliptic = false;            //!< true when an ellipse fits significantly better than a circle
    double rms = 0.0;                 //!< RMS distance of the boundary inliers to the fitted curve, pixels
    int boundaryPoints = 0;           //!< boundary points found along the rays
    int inliers = 0;                  //!< boundary points consistent with the fit

    /** @brief The paper's initial camera for this view field: OmniCamera::fromViewField(center, radius, fov)
    with this affine (a0 = theta_m / R, b0 = 0). */
    OmniCamera camera(double fov, double scale = 1000.0) const;
};

/** @brief Parameters of detectViewField(). The defaults suit renders and ordinary fisheye photographs. */
struct CV_EXPORTS ViewFieldParams {
    /** Rays cast from the rough centre, in [0, 65536]; 0 chooses about one ray per 2 pixels of circumference
    (at least 360, at most 4096). */
    int rays = 0;
    /** Allow an elliptic view field. When false, or when the best ellipse differs from the best circle by
    less than ellipseTolerance, a circle is returned (affine = identity). */
    bool allowEllipse = true;
    /** Smallest difference of the two semi-axes, pixels, for which the ellipse is reported. */
    double ellipseTolerance = 0.5;
    /** Smallest rise above the background (fraction of the median brightness inside the field) that counts
    as the lens's illuminated area when walking a ray from the outside in. */
    double minContrast = 0.08;
    /** Locate the boundary, once a curve is fitted, at the brightness step nearest the outside within a window
    around it (step 4 of detectViewField()); false keeps the points of the threshold walk (step 2), which a
    dim rim (vignetting, a dark scene) moves inwards. */
    bool refineAtStep = true;
    /** Optional CV_8UC1 mask of the image's size: non-zero = usable pixels. Masked-out pixels (the camera's
    body, a tripod, a date stamp) give no boundary point and no brightness level; a boundary point needs its 3 px
    neighbourhood usable. Empty: every pixel is usable. */
    Mat mask;
};

/** @brief Finds the view field of a fisheye lens in an image (the paper's step 1).

The method does not threshold brightness and take the largest blob, which fails where the scene is dark near
the rim. It
1. takes a rough circle from the convex hull of the bright part of the image;
2. casts rays from the rough centre and walks each one inwards from the image border: the first place where
   the (slightly smoothed) brightness rises clearly above the background outside the field is the view-field
   boundary on that ray, located to sub-pixel precision at the peak of the radial derivative. Rays whose rim
   is dark give a point further in, and rays that leave the image before the field ends give none, so a
   circle clipped by the image borders (a "full-frame" fisheye) is fitted to its visible arcs;
3. fits a circle and an ellipse to these points with the project's robust loop (RANSAC on 3- and 5-point
   samples, MSAC scoring and local optimisation on the geometric distance), then iteratively reweighted
   Gauss-Newton with 3-sigma outlier rejection, and repeats steps 2-3 once from the fitted centre;
4. (params.refineAtStep) searches each ray again in a window around the fitted curve for the outermost
   significant brightness step (a rise of at least 5 noise standard deviations, or 1 % of the field's contrast,
   across 5 px), located on a finer gradient, and fits again; twice, the window shrinking with the fit's
   spread. A rim that vignetting or a dark scene makes dim, or that a dark body covers, still shows a step
   where the threshold walk saw none.
An ellipse is returned only when it beats the circle by more than params.ellipseTolerance. The points of the
first search must not lie outside the result (more than 10 % of them beyond it is an error): a scene dark over
most of the rim does not pass for a smaller field inside the true one. Where no single frame shows enough of
the rim, ViewFieldSequence finds the field of the frames together.

@param image the fisheye image: 1, 3 or 4 channels (the brightest colour channel is used; a 4th channel is
ignored), CV_8U, CV_16U, CV_32F or CV_64F. The area outside the view field must be darker than the field
(a black border is the usual case); the field may be cut by the image borders.
@param params see ViewFieldParams.
@return the view field. Throws cv::Exception with a message saying why when the image is empty, of an
unsupported type, contains NaN or infinite values, has no contrast (all black, all white), has no dark
border around a bright field, when too few boundary points fit one circle or ellipse or they cover less than
90 degrees of it, when the bright region is not a circle or an ellipse, on a mask of the wrong type or size,
and on parameters out of range (rays in [0, 65536], ellipseTolerance in [0, 1e6), minContrast in (0, 1)). No
fallback is guessed: a caller that knows the lens may fall back on OmniCamera::fromViewField() with the image
centre and its own radius.
*/
CV_EXPORTS ViewField detectViewField(InputArray image, const ViewFieldParams& params = ViewFieldParams());

/** @brief detectViewField() in OpenCV's output-argument style.
@param image as above.
@param center output: centre of the view field, pixels.
@param radius output: radius of the circle after the affine, pixels.
@param affine optional output: 2x2 CV_64F matrix A (identity for a circular field).
@param allowEllipse whether an elliptic field may be reported.
@return the boundary in the image as a RotatedRect (full axes, angle in degrees).
*/
CV_EXPORTS RotatedRect detectViewField(InputArray image, CV_OUT Point2d& center, CV_OUT double& radius,
                                       OutputArray affine = noArray(), bool allowEllipse = true);

/** @brief The view field seen by a sequence of images from one camera, and the pixels that do not change over it.

Where one frame cannot show the whole boundary (a dark room at the rim, the sun bleeding across it, a hand over
the lens), the frames together can: the scene moves in front of the lens, the boundary stays. The sequence keeps,
per pixel, the maximum of the brightness over the frames (the view field at its most visible) and the minimum and
maximum of the lightly smoothed brightness. Pixels inside the field that stay the same while the scene moves are
the camera's own body, a tripod or the operator: staticPixels() finds them, and detect() leaves them out of the
boundary fit. Memory: three CV_32F images of the frame size, whatever the number of frames.

@code
    cv::omni::ViewFieldSequence seq;
    for (const cv::Mat& img : images)
        seq.add(img);
    cv::omni::ViewField vf = seq.detect();        // the field of all frames together
    cv::Mat usable = ~seq.staticPixels();         // 255 where features may be detected
@endcode
*/
class CV_EXPORTS ViewFieldSequence {
public:
    /** @brief Adds a frame: the image types of detectViewField(); every frame of one size. Throws cv::Exception
    on an image detectViewField() refuses or of another size than the first. */
    void add(InputArray image);

    //! the number of frames added
    int frames() const { return frames_; }

    /** @brief The per-pixel maximum of the brightness (the brightest colour channel, integers scaled to [0, 1])
    over the frames, CV_32F; empty before the first frame. */
    Mat maxImage() const { return max_; }

    /** @brief The pixels whose content does not change over the sequence: CV_8U, 255 where the smoothed
    brightness (Gaussian, sigma 1.5 px) varied by less than `tolerance` times the image's brightness range over
    the frames while brighter than the dark border by more than that, in connected regions of at least `minArea`
    pixels, widened by 2 px. All 0 with fewer than 3 frames (nothing can be told static). Uniform scene areas
    that no motion changes (a clear sky, a blank wall) count as static too: they hold no features either.
    @param tolerance in (0, 1).
    @param minArea pixels, >= 1. */
    Mat staticPixels(double tolerance = 0.02, int minArea = 200) const;

    /** @brief The view field of the frames together: detectViewField() on maxImage(), the static pixels
    (staticPixels() with its defaults, 3 frames or more) and the pixels params.mask marks unusable left out.
    Where the static pixels leave too little of the rim to fit, they are used after all. Throws cv::Exception
    as detectViewField() does, and when no frame was added. */
    ViewField detect(const ViewFieldParams& params = ViewFieldParams()) const;

private:
    int frames_ = 0;
    Mat max_, smoothMin_, smoothMax_;
};

//! @}

} // namespace omni
} // namespace cv

#endif
