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

/** The frame as 8-bit grey (the tracker's input). */
Mat toGrey8(InputArray image)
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
    const Mat grey = toGrey8(image);
    if (!prev_.empty() && grey.size() != prev_.size())
        CV_Error(Error::StsBadSize, "KeyframeSelector::add: frame " + std::to_string(frames_) + " is " +
                                        std::to_string(grey.cols) + "x" + std::to_string(grey.rows) +
                                        " but the first was " + std::to_string(prev_.cols) + "x" +
                                        std::to_string(prev_.rows));
    if (!params_.mask.empty() && params_.mask.size() != grey.size())
        CV_Error(Error::StsBadSize, "KeyframeSelector::add: the mask is " + std::to_string(params_.mask.cols) +
                                        "x" + std::to_string(params_.mask.rows) + " but the frames are " +
                                        std::to_string(grey.cols) + "x" + std::to_string(grey.rows));
    if (cornerMask_.empty()) {
        // Corners inside |A (u - c)| < radius (1 - rimMargin), u the pixel centre in the project's convention.
        cornerMask_.create(grey.size(), CV_8U);
        const double rmax = camera_.radius * (1.0 - params_.rimMargin);
        const Matx22d& A = camera_.affine;
        for (int y = 0; y < grey.rows; ++y) {
            uchar* row = cornerMask_.ptr<uchar>(y);
            for (int x = 0; x < grey.cols; ++x) {
                const double dx = x + 0.5 - camera_.center.x, dy = y + 0.5 - camera_.center.y;
                row[x] = std::hypot(A(0, 0) * dx + A(0, 1) * dy, A(1, 0) * dx + A(1, 1) * dy) < rmax ? 255 : 0;
            }
        }
        if (!params_.mask.empty())
            cornerMask_ &= params_.mask;
    }

    KeyframeDecision d;
    d.frame = frames_;
    if (prev_.empty()) {
        startKeyframe(grey);
        d.keyframe = true;
        d.reason = "first";
        d.detected = d.tracked = detected_;
        prev_ = grey.clone();
        ++frames_;
        return d;
    }

    // Track from the previous frame, then back: a track is kept when it returns to where it started.
    std::vector<Point2f> next, back;
    std::vector<uchar> status, statusBack;
    std::vector<float> err;
    const Size win(params_.winSize, params_.winSize);
    const TermCriteria crit(TermCriteria::COUNT + TermCriteria::EPS, 30, 0.01);
    if (!points_.empty()) {
        calcOpticalFlowPyrLK(prev_, grey, points_, next, status, err, win, params_.maxLevel, crit);
        calcOpticalFlowPyrLK(grey, prev_, next, back, statusBack, err, win, params_.maxLevel, crit);
    }
    std::vector<uchar> valid;
    const std::vector<Vec3d> rays = raysOf(camera_, next, valid);
    std::vector<double> angles;
    size_t n = 0;
    for (size_t i = 0; i < next.size(); ++i) {
        const int x = cvRound(next[i].x), y = cvRound(next[i].y);
        const bool inside = x >= 0 && y >= 0 && x < grey.cols && y < grey.rows && cornerMask_.at<uchar>(y, x) != 0;
        if (!status[i] || !statusBack[i] || !inside || !valid[i] || norm(back[i] - points_[i]) > params_.maxBackwardError)
            continue;
        angles.push_back(angleDeg(keyRays_[i], rays[i]));
        points_[n] = next[i];
        keyRays_[n] = keyRays_[i];
        ++n;
    }
    points_.resize(n);
    keyRays_.resize(n);

    d.tracked = static_cast<int>(n);
    d.detected = detected_;
    if (!angles.empty()) {
        std::nth_element(angles.begin(), angles.begin() + angles.size() / 2, angles.end());
        d.medianAngle = angles[angles.size() / 2];
    }
    // Lost tracks first: the few that survive a cut or a fast motion give no reliable median.
    if (d.tracked < params_.minTrackedFraction * detected_)
        d.reason = "tracks";
    else if (!angles.empty() && d.medianAngle >= params_.minAngle)
        d.reason = "angle";
    else if (params_.maxFrameGap > 0 && frames_ - lastKeyframe_ >= params_.maxFrameGap)
        d.reason = "gap";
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
