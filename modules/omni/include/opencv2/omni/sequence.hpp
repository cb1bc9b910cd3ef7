// cvomni: a sequence of views of one omnidirectional camera, the three approaches of Micusik and Pajdla
// (CVPR 2003, section 5), and the trajectory chained from the relative motions.
#ifndef OPENCV_OMNI_SEQUENCE_HPP
#define OPENCV_OMNI_SEQUENCE_HPP

#include <opencv2/core.hpp>

#include <vector>

#include "opencv2/omni/camera.hpp"
#include "opencv2/omni/essential.hpp"
#include "opencv2/omni/motion_selection.hpp"

namespace cv {
namespace omni {

//! @addtogroup omni
//! @{

/** @brief The paper's three approaches to a sequence of one camera (section 5, figures 7 and 8). */
enum SequenceApproach : int {
    /** (1) a, b and E estimated for every pair independently by the least-squares QEP (findOmniEssential with
    OMNI_LEAST_SQUARES); every pair keeps its own lens (figure 8a). The paper uses all correspondences; here they pass
    an outlier pre-test first (the inliers of findOmniEssential with OMNI_RANSAC): over gross outliers the
    least-squares lens is meaningless. */
    SEQUENCE_PER_PAIR = 1,
    /** (2) one lens \f$\hat a, \hat b\f$, the medians of the per-pair estimates of (1); then E for every pair by
    least squares over its pre-tested correspondences, as rays of that common lens (figure 8b). */
    SEQUENCE_MEDIAN = 2,
    /** (3) as (2), but the per-pair lens comes from the 9-point then 15-point RANSAC (findOmniEssential with
    OMNI_RANSAC), and E of every pair with the common lens is estimated robustly (8-point RANSAC on the rays,
    Oliensis error); the paper's best (figure 8c). */
    SEQUENCE_MEDIAN_RANSAC = 3
};

/** @brief Options of calibrateSequence. */
struct CV_EXPORTS SequenceParams {
    /** The robust loops of every pair: threshold in pixels (> 0) for findOmniEssential and the essential on rays, or
    THRESHOLD_AUTO (0, the default): every pair's findOmniEssential estimates its own (OmniEssentialInfo), and the
    essential matrices on the rays of the common lens and the motion selection use 3 times the median of the pairs'
    noise scales; confidence and maxIterations of every robust stage; seed (pair k uses seed + k, so that pairs do
    not share samples). method must be OMNI_RANSAC: the approach decides where least squares runs. */
    RobustOptions robust;
    /** Options handed to findOmniEssential: the refinement (RefineOptions) and the stages; its seed is not read
    (robust.seed is). */
    OmniEssentialParams essential;
};

/** @brief One pair (i, j) of a sequence: its lens estimate and the relative motion
\f$X_j = R X_i + t\f$, \f$|t| = 1\f$, \f$E = [t]_\times R\f$. */
struct CV_EXPORTS SequencePair {
    int i = -1;             //!< index of the first frame
    int j = -1;             //!< index of the second frame
    bool valid = false;     //!< false when the estimation of this pair failed (then R, t, E are not used)
    double a = 0;           //!< a estimated from this pair alone (the value that enters the median)
    double b = 0;           //!< b estimated from this pair alone
    Matx33d E = Matx33d::zeros(); //!< essential matrix with the lens used for the motion (see SequenceApproach)
    Matx33d R = Matx33d::eye();   //!< relative rotation, frame i to frame j
    /** relative unit translation, frame i to frame j (when motion is OMNI_MOTION_ROTATION: E's epipole, which the
    data do not determine) */
    Vec3d t = Vec3d(0, 0, 0);
    /** the OmniMotion of the pair by selectOmniMotion (GRIC). OMNI_MOTION_ROTATION: no parallax above the noise, R is
    the rotation model's and chainRelativePoses does not move the centre over the pair; OMNI_MOTION_PLANAR: E's
    motion is kept, although a planar scene leaves it ambiguous */
    OmniMotion motion = OMNI_MOTION_GENERAL;
    /** N x 1 CV_8U, 1 for the correspondences that are inliers of E and pass cheirality (for a rotation: the
    inliers of E, cheirality needs a baseline) */
    Mat mask;
    int inliers = 0;        //!< number of non-zero entries of mask
};

/** @brief The calibration of a sequence: one camera, the pairwise motions, and the trajectory. */
struct CV_EXPORTS SequenceCalibration {
    SequenceApproach approach = SEQUENCE_MEDIAN_RANSAC; //!< the approach that produced it
    /** The common camera: for (2) and (3) the median lens; for (1) the median too, although every pair's motion
    was computed with that pair's own lens. fov is the view angle at radius of that lens. */
    OmniCamera camera;
    std::vector<SequencePair> pairs;       //!< one entry per input pair, in the input order
    /** World-to-camera rotation of every frame, X_cam = R_cw X_world + t_cw; frame 0 (or the first frame reached)
    is the world frame. */
    std::vector<Matx33d> R_cw;
    std::vector<Vec3d> t_cw;               //!< world-to-camera translation of every frame
    std::vector<uchar> posed;              //!< 1 for the frames the chaining reached (the others keep identity)
    /** Pixels: the noise scale of the correspondences, the median of the valid pairs' OmniEssentialInfo::noiseSigma,
    and the threshold the motions with the common lens were estimated with (SequenceParams::threshold, or 3 times
    noiseSigma when that is THRESHOLD_AUTO). */
    double noiseSigma = 0;
    double threshold = 0;
};

/** @brief Chains relative motions into world-to-camera poses (the paper's trajectories, figures 8, 9a, 10a, 11b).

Every step keeps the unit translation of its pair (the scale of a step is not observable from two views; the
paper assumes unit length; a pair of motion OMNI_MOTION_ROTATION does not move the centre, t = 0 below): for a
pair (i, j) with frame i posed,
\f$R_j = R R_i,\; t_j = R t_i + t\f$ (and the inverse motion when j is posed first), so that the optical centre
moves by exactly |t| = 1. Frame 0 (the smallest index of the pairs) is the world frame; the chaining walks a
spanning tree of the valid pairs that prefers consecutive frames (|j - i| = 1), then the shortest gaps.
@param pairs the pairs (only the valid ones are used).
@param numFrames number of frames (>= every index + 1).
@param R_cw, t_cw output poses, numFrames each; frames no valid pair reaches keep (I, 0).
@return per frame 1 when it was reached. */
CV_EXPORTS std::vector<uchar> chainRelativePoses(const std::vector<SequencePair>& pairs, int numFrames,
                                                 std::vector<Matx33d>& R_cw, std::vector<Vec3d>& t_cw);

/** @brief Calibrates one camera from a sequence of views with the paper's approach 1, 2 or 3 (section 5).

@param points1, points2 the correspondences of every pair: points1[k] (in frame i_k) matches points2[k]
(in frame j_k), each as accepted by findOmniEssential (N_k x 2 pixels, N_k >= 15).
@param camera0 the prior: centre, radius and field of view of the view field (a, b ignored).
@param approach a SequenceApproach.
@param pairFrames optional M x 2 CV_32S (i_k, j_k) with i_k != j_k >= 0; empty: consecutive pairs (k, k + 1).
@param params options (SequenceParams: the robust loops, the refinement of every pair).
@return the common camera, every pair's lens, motion and inliers, and the chained trajectory.

Every pair's motion is classified by selectOmniMotion (SequencePair::motion): a pair without parallax above the
noise (OMNI_MOTION_ROTATION) gets the rotation model's R and leaves the centre in place in the chaining. A pair whose estimation fails (an exception of findOmniEssential, or
fewer than 15 correspondences that pass cheirality, or for a rotation fewer than 15 inliers) is kept with
valid = false; if every pair
fails, cv::Exception is thrown. Empty input, different numbers of arrays, different lengths within a pair,
non-finite coordinates or bad pair indices throw cv::Exception saying which. */
CV_EXPORTS SequenceCalibration calibrateSequence(InputArrayOfArrays points1, InputArrayOfArrays points2,
                                                 const OmniCamera& camera0,
                                                 SequenceApproach approach = SEQUENCE_MEDIAN_RANSAC,
                                                 InputArray pairFrames = noArray(),
                                                 const SequenceParams& params = SequenceParams());

/** @brief The essential matrix of ray correspondences of a camera with a known lens: the 8-point algorithm on
unit rays (valid past 90 degrees) inside the robust loop of findOmniEssential (MSAC on the same pixel epipolar
residual, the Oliensis angle of eqs. 9-10 converted to pixels through the lens, with local optimisation of the pose),
then the pose refined on all the inliers, which are selected again (residual below the threshold, in front of both
cameras). The correspondences are used in a canonical order: a permutation gives the same E and the permuted mask.
@param points1, points2 N x 2 pixels, N >= 8.
@param camera the calibrated camera.
@param method OMNI_RANSAC, or OMNI_LEAST_SQUARES (the 8-point algorithm on every correspondence the lens maps, no sampling
and no refinement).
@param prob, threshold, maxIters as in findOmniEssential (threshold in pixels, > 0).
@param mask optional output N x 1 CV_8U inliers (for OMNI_LEAST_SQUARES: those within the threshold).
@param seed seed of the sampler.
@return the 3x3 CV_64F essential matrix, q' E p = 0; empty when no model was found. */
CV_EXPORTS Mat findEssentialWithLens(InputArray points1, InputArray points2, const OmniCamera& camera,
                                     OmniEstimationMethod method = OMNI_RANSAC, double prob = 0.999,
                                     double threshold = 1.0,
                                     int maxIters = 10000, OutputArray mask = noArray(), uint64_t seed = 0);

/** @overload
@param robust method (OMNI_RANSAC or OMNI_LEAST_SQUARES), threshold (pixels, > 0: it is not estimated here),
confidence, maxIterations and seed (RobustOptions). */
CV_EXPORTS Mat findEssentialWithLens(InputArray points1, InputArray points2, const OmniCamera& camera,
                                     const RobustOptions& robust, OutputArray mask = noArray());

//! @}

} // namespace omni
} // namespace cv

#endif
