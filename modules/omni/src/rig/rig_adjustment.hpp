// The bundle adjustment of a rig held rigid (calibrateRig): every lens, the cameras' poses in the rig, the rig's pose
// at every frame and every point, the pose of camera c at frame f the composition of the two.
#ifndef OMNI_SRC_RIG_RIG_ADJUSTMENT_HPP
#define OMNI_SRC_RIG_RIG_ADJUSTMENT_HPP

#include "rig_views.hpp"

namespace cv {
namespace omni {
namespace detail {

/** The observations of the adjustment: the camera, frame, track and pixel of every one. */
struct RigObservations {
    std::vector<int> camera, frame, track;
    std::vector<Point2d> pix;
    int numTracks = 0;
};

/** The adjusted rig: lenses and poses as RigPoses, the uncertainties (degrees, see RigCameraCalibration), and every
observation's reprojection error (-1: its point is not reconstructed) and inlier flag. */
struct RigAdjustment {
    std::vector<OmniCamera> cameras;
    RigPoses poses;
    std::vector<double> fovStdDev, rayAngleStdDev, rotationStdDev, translationDirectionStdDev;
    std::vector<Mat> lensParamCovariance;
    std::vector<double> errors;
    std::vector<uchar> inliers;
    int iterations = 0;
};

/** The adjustment from the cameras (each in its own lens model; with shared, camera 0's lens is every camera's) and the
poses of `start` (the cameras of start.cameraPosed take part; frames are held at the root of their component, see
RigPoses). Passes, thresholds and track rules of params as bundleAdjustOmni; the field-of-view prior of each camera is
centred on fovPriors[c] (degrees). Throws cv::Exception when no track can be reconstructed. */
RigAdjustment adjustRig(const RigObservations& obs, const std::vector<OmniCamera>& cameras, const RigPoses& start,
                        const std::vector<double>& fovPriors, const BundleOptions& params, bool shared);

} // namespace detail
} // namespace omni
} // namespace cv

#endif
