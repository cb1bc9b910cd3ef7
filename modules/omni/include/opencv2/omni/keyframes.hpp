// cvomni: keyframes of a long sequence (a video): the frames that add parallax or rotation, the others skipped.
#ifndef OPENCV_OMNI_KEYFRAMES_HPP
#define OPENCV_OMNI_KEYFRAMES_HPP

#include "opencv2/omni/camera.hpp"

#include <opencv2/core.hpp>

#include <vector>

namespace cv {
namespace omni {

//! @addtogroup omni
//! @{

/** @brief Parameters of KeyframeSelector. The defaults suit a hand-held or turntable fisheye video at 30 fps. */
struct CV_EXPORTS KeyframeParams {
    /** A new keyframe when the median angle between the rays of the points tracked from the last keyframe and
    their rays in the current frame reaches this many degrees (the displacement on the sphere: a rotation's
    angle, or the parallax of a translation). In (0, 180). 10 by default: with smaller steps (5 and 8 degrees) the
    bundle adjustment of rendered turntables ended degrees off (docs/benchmarks.md, "Long videos"). */
    double minAngle = 10.0;
    /** A new keyframe when fewer than this fraction of the points detected in the last keyframe are still
    tracked (the view changed too much for the tracks to follow: occlusion, fast motion). In [0, 1). */
    double minTrackedFraction = 0.5;
    /** A new keyframe at least every maxFrameGap frames whatever the motion; 0: no such limit. */
    int maxFrameGap = 0;
    /** Corners detected in a keyframe and tracked (cv::goodFeaturesToTrack's maxCorners), >= 8. */
    int maxCorners = 300;
    /** Smallest distance between the corners, pixels, > 0. */
    double minCornerDistance = 10.0;
    /** Pyramidal Lucas-Kanade: window side (odd, >= 5) and pyramid levels (>= 0). */
    int winSize = 21;
    int maxLevel = 3;
    /** A track is kept only when tracking it back lands within this many pixels of where it started
    (forward-backward check), > 0. */
    double maxBackwardError = 1.0;
    /** Fraction of the radius excluded at the rim, where the black surround is a strong edge, in [0, 1). */
    double rimMargin = 0.05;
    /** Optional CV_8UC1 mask of the image's size: non-zero = usable pixels (the camera body, a tripod left out).
    Empty: the view field alone. */
    Mat mask;
};

/** @brief Why a frame is, or is not, a keyframe: what KeyframeSelector::add() measured. */
struct CV_EXPORTS KeyframeDecision {
    bool keyframe = false;     //!< the frame is a new keyframe
    int frame = -1;            //!< its index among the frames added (0-based)
    double medianAngle = 0.0;  //!< degrees: median ray displacement of the tracks since the last keyframe
    int tracked = 0;           //!< points still tracked from the last keyframe
    int detected = 0;          //!< points detected in the last keyframe (the new one's, for a keyframe)
    /** What made it a keyframe: "first", "angle", "tracks", "gap"; empty for a frame that is not one. */
    const char* reason = "";
};

/** @brief Chooses the keyframes of a sequence one frame at a time, so that redundant frames are skipped.

Corners (cv::goodFeaturesToTrack) detected in a keyframe, inside the lens's view field, are followed from frame to
frame by pyramidal Lucas-Kanade optical flow with a forward-backward check. Through the lens (`camera`: the
current guess, e.g. ViewField::camera() of the view field with the nominal view angle) every tracked point is a
ray; the displacement of a track is the angle between its ray in the keyframe and its ray now. A frame becomes
the next keyframe when fewer than KeyframeParams::minTrackedFraction of the keyframe's corners are still tracked
(tested first: the few tracks that survive a cut give no reliable median), when the median of these angles
reaches KeyframeParams::minAngle, or after
KeyframeParams::maxFrameGap frames; the first frame is always one. Angles on the sphere rather than pixels make
the step the same at the centre and at the rim of a fisheye, and the same for a rotation as for a translation of
equal parallax.

Memory does not grow with the sequence: the selector keeps the previous frame (8-bit grey) and the tracks of the
last keyframe only. The result does not depend on anything random.

@code
    cv::omni::KeyframeSelector sel(vf.camera(183.0));
    cv::Mat frame;
    while (video.read(frame))
        if (sel.add(frame).keyframe)
            keep(frame);
@endcode
*/
class CV_EXPORTS KeyframeSelector {
public:
    /** @param camera the lens that turns tracked pixels into rays (validated); its view field bounds the corners.
    @param params see KeyframeParams; checked here (cv::Exception naming the parameter when out of range). */
    explicit KeyframeSelector(const OmniCamera& camera, const KeyframeParams& params = KeyframeParams());

    /** @brief Adds the next frame and tells whether it is a keyframe.
    @param image 1, 3 or 4 channels (BGR order; a 4th channel is ignored), CV_8U, CV_16U (scaled by 1/257) or
    CV_32F / CV_64F in [0, 1]; every frame of one size. Throws cv::Exception on an empty image, another type, a
    size different from the first frame's or from a mask's. */
    KeyframeDecision add(InputArray image);

    //! the frames added so far
    int frames() const { return frames_; }
    //! the indices (among the frames added) of the keyframes so far, increasing
    const std::vector<int>& keyframes() const { return keyframes_; }
    //! the parameters in use (setParams() changes them for the frames still to come)
    const KeyframeParams& params() const { return params_; }
    /** @brief Changes the parameters for the frames still to come (e.g. a larger minAngle when a cap on the
    number of keyframes is reached); checked as in the constructor. */
    void setParams(const KeyframeParams& params);

private:
    void startKeyframe(const Mat& grey);

    OmniCamera camera_;
    KeyframeParams params_;
    Mat cornerMask_;                    // the view field less the rim, and params.mask
    Mat prev_;                          // the previous frame, 8-bit grey
    Mat grey_;                          // the buffer of a colour frame's grey
    std::vector<Mat> prevPyramid_;      // the previous frame's Lucas-Kanade pyramid with its derivatives
    std::vector<Mat> pyramid_;          // the current frame's
    int pyramidWin_ = 0, pyramidLevels_ = -1;  // the window and levels prevPyramid_ was built with
    std::vector<Point2f> points_;       // the tracks, in the previous frame (OpenCV pixel positions)
    std::vector<Vec3d> keyRays_;        // the ray of each track in the last keyframe
    int detected_ = 0;                  // corners of the last keyframe
    int frames_ = 0;
    int lastKeyframe_ = -1;
    std::vector<int> keyframes_;
};

//! @}

} // namespace omni
} // namespace cv

#endif
