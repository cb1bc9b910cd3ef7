// The views of a rig (a camera at a frame) and what calibrateRig passes between its steps: the checked input, the
// pairwise estimates, the poses.
#ifndef OMNI_SRC_RIG_RIG_VIEWS_HPP
#define OMNI_SRC_RIG_RIG_VIEWS_HPP

#include "opencv2/omni/rig.hpp"

#include <vector>

namespace cv {
namespace omni {
namespace detail {

/** The checked input of calibrateRig: the cameras' view fields, every pair's points as N x 2 CV_64F, and which of its
matches are usable (both points inside their masks). */
struct RigInput {
    std::vector<OmniCamera> cameras;
    std::vector<std::string> names;
    std::vector<RigPair> pairs;  //!< points1, points2 as N x 2 CV_64F
    std::vector<Mat> usable;     //!< per pair N x 1 CV_8U
    int numFrames = 0;           //!< 1 + the largest frame index
    int view(int camera, int frame) const { return camera * numFrames + frame; }
};

/** Checks the input (see calibrateRig) and brings it into RigInput. Throws cv::Exception naming what is wrong. */
RigInput checkRigInput(const std::vector<RigCamera>& cameras, const std::vector<RigPair>& pairs,
                       const RigCalibrationParams& params);

/** One pair's estimate for the initialisation: the lens of findOmniEssential in units of the first camera's
view-field radius (theta = alpha rho / (1 + beta rho^2), rho = r / radius), its inliers, and the motion
X_2 = R X_1 + t, |t| = 1 (translation false: no parallax above the noise, t not measured). */
struct RigPairEstimate {
    bool valid = false;
    double alpha = 0, beta = 0;
    Mat inliers; //!< N x 1 CV_8U
    int numInliers = 0;
    double threshold = 0; //!< pixels: the inlier threshold of findOmniEssential (given, or 3 times the noise's scale)
    Matx33d R = Matx33d::eye();
    Vec3d t = Vec3d(0, 0, 0);
    bool translation = true;
};

/** The poses of a rig: every camera in the rig (X_cam = R_cr X_rig + t_cr) and the rig at every frame (X_rig = R_rw
X_world + t_rw). cameraPosed: the camera is linked to camera 0; frameRoot: the first frame of the frame's component
(frames linked by pairs over time), whose pose is the gauge (identity) of its component. */
struct RigPoses {
    std::vector<Matx33d> R_cr, R_rw;
    std::vector<Vec3d> t_cr, t_rw;
    std::vector<uchar> cameraPosed;
    std::vector<int> frameRoot;
};

/** The lens of a camera from dimensionless (alpha, beta): the division lens of its view field. */
OmniCamera lensOfCamera(const OmniCamera& viewField, double alpha, double beta);

/** The paper's one-parameter lens of the view field (its view angle at its radius, section 3) with beta = b R^2. */
OmniCamera oneParameterLens(const OmniCamera& viewField, double beta);

} // namespace detail
} // namespace omni
} // namespace cv

#endif
