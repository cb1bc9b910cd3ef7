// KeyframeSelector: corners of the last keyframe tracked by Lucas-Kanade, their displacement measured on the sphere
// through the lens (opencv2/omni/keyframes.hpp).
#include "opencv2/omni/keyframes.hpp"

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace cv {
namespace omni {

namespace {

void checkParams(const KeyframeParams& p)
{
    CV_Assert(p.minAngle > 0 && p.minAngle < 180 && "KeyframeParams::minAngle must be in (0, 180) degrees");
    CV_Assert(p.minTrackedFraction >= 0 && p.minTrackedFraction < 1 &&
              "KeyframeParams::minTrackedFraction must be in [0, 1)");
    CV_Assert(p.maxFrameGap >= 0 && "KeyframeParams::maxFrameGap must be >= 0 (0: no limit)");
    CV_Assert(p.maxCorners >= 8 && "KeyframeParams::maxCorners must be >= 8");
    CV_Assert(p.minCornerDistance > 0 && std::isfinite(p.minCornerDistance) &&
              "KeyframeParams::minCornerDistance must be > 0 pixels");
    CV_Assert(p.winSize >= 5 && p.winSize % 2 == 1 && "KeyframeParams::winSize must be odd and >= 5");
    CV_Assert(p.maxLevel >= 0 && p.maxLevel <= 10 && "KeyframeParams::maxLevel must be in [0, 10]");
    CV_Assert(p.maxBackwardError > 0 && std::isfinite(p.maxBackwardError) &&
              "KeyframeParams::maxBackwardError must be > 0 pixels");
    CV_Assert(p.rimMargin >= 0 && p.rimMargin < 1 && "KeyframeParams::rimMargin must be in [0, 1)");
    CV_Assert((p.mask.empty() || p.mask.type() == CV_8UC1) && "KeyframeParams::mask must be CV_8UC1");
}

/** The frame as 8-bit grey (the tracker's input); a colour frame of 8 bits is converted into `buffer`, reused from
frame to frame. */
Mat toGrey8(InputArray image, Mat& buffer)
{
    const Mat img = image.getMat();
    if (img.empty())
        CV_Error(Error::StsBadArg, "KeyframeSelector::add: the image is empty");
    const int cn = img.channels(), depth = img.depth();
    if (!(cn == 1 || cn == 3 || cn == 4))
        CV_Error(Error::StsBadArg, "KeyframeSelector::add: the image must have 1, 3 or 4 channels (got " +
                                       std::to_string(cn) + ")");
    if (!(depth == CV_8U || depth == CV_16U || depth == CV_32F || depth == CV_64F))
        CV_Error(Error::StsBadArg, "KeyframeSelector::add: the image must be CV_8U, CV_16U, CV_32F or CV_64F");
    Mat grey;
    if (cn == 1)
        grey = img;
    else if (depth == CV_8U) {
        cvtColor(img, buffer, cn == 3 ? COLOR_BGR2GRAY : COLOR_BGRA2GRAY);
        grey = buffer;
    }
    else
        cvtColor(img, grey, cn == 3 ? COLOR_BGR2GRAY : COLOR_BGRA2GRAY);
    if (depth == CV_8U)
        return grey;
    Mat out;
    grey.convertTo(out, CV_8U, depth == CV_16U ? 1.0 / 257.0 : 255.0);
    return out;
}

std::vector<Vec3d> raysOf(const OmniCamera& camera, const std::vector<Point2f>& pts, std::vector<uchar>& valid)
{
    std::vector<Vec3d> out(pts.size());
    valid.assign(pts.size(), 0);
    if (pts.empty())
        return out;
    Mat p(static_cast<int>(pts.size()), 2, CV_64F);
    for (size_t i = 0; i < pts.size(); ++i) {  // OpenCV positions -> the project's +0.5 convention
        p.at<double>(static_cast<int>(i), 0) = pts[i].x + 0.5;
        p.at<double>(static_cast<int>(i), 1) = pts[i].y + 0.5;
    }
    Mat rays, mask;
    camera.pixelsToRays(p, rays, mask);
    for (size_t i = 0; i < pts.size(); ++i) {
        const int r = static_cast<int>(i);
        out[i] = Vec3d(rays.at<double>(r, 0), rays.at<double>(r, 1), rays.at<double>(r, 2));
        valid[i] = mask.at<uchar>(r) != 0 && std::isfinite(out[i][0]) && std::isfinite(out[i][1]) &&
                   std::isfinite(out[i][2]);
    }
    return out;
}

double angleDeg(const Vec3d& a, const Vec3d& b)
{
    // atan2 of |a x b| and a.b: accurate for the small angles of consecutive frames, where acos is not.
    return std::atan2(norm(a.cross(b)), a.dot(b)) * 180.0 / CV_PI;
}

/** Every frame has the first frame's size, and the mask (when given) that size too. */
void checkFrameSize(const Mat& grey, const Mat& prev, const Mat& mask, int frame)
{
    if (!prev.empty() && grey.size() != prev.size())
        CV_Error(Error::StsBadSize, "KeyframeSelector::add: frame " + std::to_string(frame) + " is " +
                                        std::to_string(grey.cols) + "x" + std::to_string(grey.rows) +
                                        " but the first was " + std::to_string(prev.cols) + "x" +
                                        std::to_string(prev.rows));
    if (!mask.empty() && mask.size() != grey.size())
        CV_Error(Error::StsBadSize, "KeyframeSelector::add: the mask is " + std::to_string(mask.cols) +
                                        "x" + std::to_string(mask.rows) + " but the frames are " +
                                        std::to_string(grey.cols) + "x" + std::to_string(grey.rows));
}

/** Corners inside |A (u - c)| < radius (1 - rimMargin), u the pixel centre in the project's convention, and
inside the mask when one is given. */
Mat cornerMaskFor(const OmniCamera& camera, const KeyframeParams& params, Size size)
{
    Mat cornerMask;
    cornerMask.create(size, CV_8U);
    const double rmax = camera.radius * (1.0 - params.rimMargin);
    const Matx22d& A = camera.affine;
    for (int y = 0; y < size.height; ++y) {
        uchar* row = cornerMask.ptr<uchar>(y);
        for (int x = 0; x < size.width; ++x) {
            const double dx = x + 0.5 - camera.center.x, dy = y + 0.5 - camera.center.y;
            row[x] = std::hypot(A(0, 0) * dx + A(0, 1) * dy, A(1, 0) * dx + A(1, 1) * dy) < rmax ? 255 : 0;
        }
    }
    if (!params.mask.empty())
        cornerMask &= params.mask;
    return cornerMask;
}

/** The keyframe's corners and their rays, tracked from frame to frame. */
struct TrackedCorners {
    std::vector<Point2f>& points;
    std::vector<Vec3d>& keyRays;
};

/** The Lucas-Kanade pyramid of a frame with its derivatives, as calcOpticalFlowPyrLK builds it from an image (the
same borders), so that a frame's pyramid is built once and serves as the next image, then as the previous one. */
void buildPyramid(const Mat& grey, const KeyframeParams& params, std::vector<Mat>& pyramid)
{
    buildOpticalFlowPyramid(grey, pyramid, Size(params.winSize, params.winSize), params.maxLevel, true,
                            BORDER_REFLECT_101, BORDER_CONSTANT, false);
}

/** Track from the previous frame, then back: a track is kept when it returns to where it started, lands inside
the corner mask and has a ray. Keeps the surviving tracks (moved to this frame) and returns the angles, degrees,
between their keyframe rays and their rays now. `prev`, `next`: the frames' pyramids (buildPyramid). */
std::vector<double> trackCorners(const std::vector<Mat>& prev, const std::vector<Mat>& next, const Mat& cornerMask,
                                 const OmniCamera& camera, const KeyframeParams& params, TrackedCorners& c)
{
    std::vector<Point2f> moved, back;
    std::vector<uchar> status, statusBack;
    std::vector<float> err;
    const Size win(params.winSize, params.winSize);
    const TermCriteria crit(TermCriteria::COUNT + TermCriteria::EPS, 30, 0.01);
    if (!c.points.empty()) {
        calcOpticalFlowPyrLK(prev, next, c.points, moved, status, err, win, params.maxLevel, crit);
        calcOpticalFlowPyrLK(next, prev, moved, back, statusBack, err, win, params.maxLevel, crit);
    }
    std::vector<uchar> valid;
    const std::vector<Vec3d> rays = raysOf(camera, moved, valid);
    std::vector<double> angles;
    size_t n = 0;
    for (size_t i = 0; i < moved.size(); ++i) {
        const int x = cvRound(moved[i].x), y = cvRound(moved[i].y);
        const bool inside = x >= 0 && y >= 0 && x < cornerMask.cols && y < cornerMask.rows &&
                            cornerMask.at<uchar>(y, x) != 0;
        if (!status[i] || !statusBack[i] || !inside || !valid[i] || norm(back[i] - c.points[i]) > params.maxBackwardError)
            continue;
        angles.push_back(angleDeg(c.keyRays[i], rays[i]));
        c.points[n] = moved[i];
        c.keyRays[n] = c.keyRays[i];
        ++n;
    }
    c.points.resize(n);
    c.keyRays.resize(n);
    return angles;
}

/** Why the frame is a keyframe ("" when it is not): lost tracks first, since the few that survive a cut or a fast
motion give no reliable median; then the median angle; then the frame gap. */
const char* keyframeReason(const KeyframeDecision& d, const KeyframeParams& params, bool haveAngles, int detected,
                           int framesSinceKeyframe)
{
    if (d.tracked < params.minTrackedFraction * detected)
        return "tracks";
    if (haveAngles && d.medianAngle >= params.minAngle)
        return "angle";
    if (params.maxFrameGap > 0 && framesSinceKeyframe >= params.maxFrameGap)
        return "gap";
    return d.reason;
}

} // namespace

KeyframeSelector::KeyframeSelector(const OmniCamera& camera, const KeyframeParams& params)
    : camera_(camera), params_(params)
{
    camera_.validate();
    checkParams(params_);
}

void KeyframeSelector::setParams(const KeyframeParams& params)
{
    checkParams(params);
    if (!cornerMask_.empty() && !params.mask.empty() && params.mask.size() != cornerMask_.size())
        CV_Error(Error::StsBadSize, "KeyframeSelector::setParams: the mask differs in size from the frames");
    const bool maskChanged = params.mask.data != params_.mask.data || params.rimMargin != params_.rimMargin;
    params_ = params;
    if (maskChanged)
        cornerMask_.release();  // rebuilt at the next frame
}

void KeyframeSelector::startKeyframe(const Mat& grey)
{
    points_.clear();
    goodFeaturesToTrack(grey, points_, params_.maxCorners, 0.01, params_.minCornerDistance, cornerMask_, 3);
    if (!points_.empty())
        cornerSubPix(grey, points_, Size(3, 3), Size(-1, -1),
                     TermCriteria(TermCriteria::COUNT + TermCriteria::EPS, 20, 0.03));
    std::vector<uchar> valid;
    std::vector<Vec3d> rays = raysOf(camera_, points_, valid);
    keyRays_.clear();
    size_t n = 0;
    for (size_t i = 0; i < points_.size(); ++i)
        if (valid[i]) {
            points_[n++] = points_[i];
            keyRays_.push_back(rays[i]);
        }
    points_.resize(n);
    detected_ = static_cast<int>(n);
    lastKeyframe_ = frames_;
    keyframes_.push_back(frames_);
}

KeyframeDecision KeyframeSelector::add(InputArray image)
{
    const Mat grey = toGrey8(image, grey_);
    checkFrameSize(grey, prev_, params_.mask, frames_);
    if (cornerMask_.empty())
        cornerMask_ = cornerMaskFor(camera_, params_, grey.size());

    KeyframeDecision d;
    d.frame = frames_;
    if (prev_.empty()) {
        startKeyframe(grey);
        d.keyframe = true;
        d.reason = "first";
        d.detected = d.tracked = detected_;
        prev_ = grey.clone();
        prevPyramid_.clear();
        ++frames_;
        return d;
    }

    // The previous frame's pyramid is this frame's of the last call, unless the window or the levels changed.
    if (prevPyramid_.empty() || pyramidWin_ != params_.winSize || pyramidLevels_ != params_.maxLevel)
        buildPyramid(prev_, params_, prevPyramid_);
    buildPyramid(grey, params_, pyramid_);
    pyramidWin_ = params_.winSize;
    pyramidLevels_ = params_.maxLevel;
    TrackedCorners corners{points_, keyRays_};
    std::vector<double> angles = trackCorners(prevPyramid_, pyramid_, cornerMask_, camera_, params_, corners);
    std::swap(prevPyramid_, pyramid_);
    d.tracked = static_cast<int>(points_.size());
    d.detected = detected_;
    if (!angles.empty()) {
        std::nth_element(angles.begin(), angles.begin() + angles.size() / 2, angles.end());
        d.medianAngle = angles[angles.size() / 2];
    }
    d.reason = keyframeReason(d, params_, !angles.empty(), detected_, frames_ - lastKeyframe_);
    d.keyframe = *d.reason != '\0';
    if (d.keyframe) {
        startKeyframe(grey);
        d.detected = detected_;
    }
    grey.copyTo(prev_);
    ++frames_;
    return d;
}

} // namespace omni
} // namespace cv
