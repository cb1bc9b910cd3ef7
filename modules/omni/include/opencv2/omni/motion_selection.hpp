// cvomni: is the motion of a pair observable? Torr's GRIC model selection between the essential matrix (general
// motion), a homography of the rays (a planar scene) and a rotation (no parallax), through the calibrated lens.
#ifndef OPENCV_OMNI_MOTION_SELECTION_HPP
#define OPENCV_OMNI_MOTION_SELECTION_HPP

#include <opencv2/core.hpp>

#include "opencv2/omni/camera.hpp"

namespace cv {
namespace omni {

//! @addtogroup omni
//! @{

//! The motion models that selectOmniMotion compares.
enum OmniMotion : int {
    /** The essential matrix explains the correspondences best: the scene has depth and the camera translated
    enough for it to show (the translation direction is observable). */
    OMNI_MOTION_GENERAL = 0,
    /** A rotation of the rays, q = R p, explains them as well: no parallax above the noise (a pure rotation, or
    a baseline too short for the depths). Every unit t fits the epipolar constraint, so the translation
    direction of E, and the choice between the decompositions of E (R or R rotated by a half turn about t), are
    not determined; the rotation of this model is. */
    OMNI_MOTION_ROTATION = 1,
    /** A homography of the rays, q ~ H p (H = R + t n' / d), explains them as well: the points lie on one
    plane. The essential matrix of a plane is not unique (two motions fit a calibrated view pair, a family
    fits the linear solvers), so the lens and the motion of findOmniEssential may be wrong. */
    OMNI_MOTION_PLANAR = 2
};

/** @brief The result of selectOmniMotion: the chosen model, the three scores, and the two degenerate models. */
struct CV_EXPORTS OmniMotionSelection {
    OmniMotion motion = OMNI_MOTION_GENERAL; //!< the motion chosen (see selectOmniMotion)
    double gricE = 0;  //!< GRIC of the essential matrix (lower is better)
    double gricH = 0;  //!< GRIC of the homography of the rays
    double gricR = 0;  //!< GRIC of the rotation
    double sigma = 0;  //!< the noise level (pixels) the scores use
    int numPoints = 0; //!< correspondences scored (those selected by the mask that the lens maps in both views)
    int inliersE = 0, inliersH = 0, inliersR = 0; //!< of them, those within the threshold of each model
    Matx33d H = Matx33d::eye(); //!< the homography of the rays, q ~ H p, |H| = 1 (Frobenius)
    Matx33d R = Matx33d::eye(); //!< the rotation, q = R p
    /** camera with the lens (a, b, and fov, the view angle at radius) that the homography was refined with: where
    the points lie on a plane (OMNI_MOTION_PLANAR) E leaves the lens ambiguous, H does not */
    OmniCamera cameraH;
    /** camera with the lens the rotation was refined with: where there is no parallax (OMNI_MOTION_ROTATION) the
    rotation of the rays, q = R p, observes the lens better than E, whose translation is noise */
    OmniCamera cameraR;
};

/** @brief Chooses between general motion, a planar scene and a pure rotation for a calibrated pair, by Torr's
geometric robust information criterion (GRIC; P. H. S. Torr, "Geometric motion segmentation and model
selection", Phil. Trans. R. Soc. A 356, 1998):

\f[\mathrm{GRIC} = \sum_i \min\left(e_i^2 / \sigma^2,\; 2 (r - d)\right) + n d \ln r + k \ln (r n)\f]

with r = 4 (two image points per correspondence), and for the essential matrix d = 3, k = 5; for the homography
d = 2, k = 8; for the rotation d = 2, k = 3 (the lens is common to the three and is not counted). The residual
e of every model is the first-order (Sampson) distance in pixels of the correspondence to the model, through the
lens's local derivative at both rays, so that the three are comparable: for E the residual findOmniEssential
scores, for H and R the 2-vector of the transferred ray in the tangent plane of the ray it should meet. The
homography and the rotation are fitted to the scored correspondences (a linear fit on the rays weighted to
pixels, then refitted on those within the threshold), and all three are refined with their own lens
(Levenberg-Marquardt of a, b and the model on the correspondences within the threshold), so that none is judged on
a lens fitted to another. Of two models that explain the data equally, the one with fewer dimensions and
parameters wins: a rotation is also a homography and rays of a rotation also fit every E. A degenerate model is
chosen only when its GRIC is below E's by more than 10 ("very strong" evidence on the scale of 2 ln(Bayes factor),
Kass and Raftery 1995); of H and R, the lower.

@param E 3x3 essential matrix of the pair (q' E p = 0), e.g. from findOmniEssential.
@param points1, points2 N x 2 pixel coordinates as in findOmniEssential, N >= 8.
@param camera the calibrated camera (e.g. the camera findOmniEssential returns).
@param threshold inlier threshold in pixels (> 0), as given to findOmniEssential.
@param mask optional N x 1 CV_8U: the correspondences to score (non-zero), e.g. the mask of findOmniEssential;
empty: all. Fewer than 8 scored correspondences throw cv::Exception.
@return the selection; sigma is the noise level of E's residuals within the threshold (their root mean square,
corrected for the truncation), at least threshold / 10 and at most threshold. */
CV_EXPORTS OmniMotionSelection selectOmniMotion(InputArray E, InputArray points1, InputArray points2,
                                                const OmniCamera& camera, double threshold = 1.0,
                                                InputArray mask = noArray());

//! @}

} // namespace omni
} // namespace cv

#endif
