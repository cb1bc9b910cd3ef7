// The view field of a sequence of frames from one camera (the per-pixel maximum over the frames) and the pixels
// whose content does not change over it (the camera's own body): ViewFieldSequence.
#include "opencv2/omni/view_field.hpp"

#include "view_field_brightness.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <vector>

namespace cv {
namespace omni {

void ViewFieldSequence::add(InputArray image)
{
    const Mat b = detail::viewFieldBrightness(image, "ViewFieldSequence::add");
    if (frames_ > 0 && b.size() != max_.size())
        CV_Error(Error::StsBadSize, format("ViewFieldSequence::add: frame %d is %d x %d, the first was %d x %d: the "
                                           "frames of one camera have one size", frames_ + 1, b.cols, b.rows,
                                           max_.cols, max_.rows));
    Mat smooth;
    GaussianBlur(b, smooth, Size(), 1.5, 1.5, BORDER_REPLICATE);
    if (frames_ == 0) {
        max_ = b.clone();
        smoothMin_ = smooth.clone();
        smoothMax_ = smooth;
    } else {
        max_ = cv::max(max_, b);
        smoothMin_ = cv::min(smoothMin_, smooth);
        smoothMax_ = cv::max(smoothMax_, smooth);
    }
    ++frames_;
}

Mat ViewFieldSequence::staticPixels(double tolerance, int minArea) const
{
    if (!(tolerance > 0 && tolerance < 1) || minArea < 1)
        CV_Error(Error::StsOutOfRange, format("ViewFieldSequence::staticPixels: need tolerance in (0, 1) and minArea "
                                              ">= 1 (got %g and %d)", tolerance, minArea));
    if (frames_ == 0)
        return Mat();
    Mat out(max_.size(), CV_8U, Scalar(0));
    if (frames_ < 3)
        return out;
    // The dark border's level: the median of the darker class of the maximum (Otsu); the range: up to its 99th
    // percentile (a few saturated pixels do not set it).
    double lo, hi;
    minMaxLoc(smoothMax_, &lo, &hi);
    if (!(hi > lo))
        return out;
    Mat u8;
    smoothMax_.convertTo(u8, CV_8U, 255.0 / (hi - lo), -255.0 * lo / (hi - lo));
    Mat dark;
    const double otsu = threshold(u8, dark, 0, 255, THRESH_BINARY_INV | THRESH_OTSU);
    int hist[256] = {0};
    for (int y = 0; y < u8.rows; ++y)
        for (int x = 0; x < u8.cols; ++x)
            ++hist[u8.at<uchar>(y, x)];
    auto quantile = [&](double q, int below) {
        long total = 0;
        for (int i = 0; i < below; ++i)
            total += hist[i];
        long acc = 0;
        for (int i = 0; i < below; ++i)
            if ((acc += hist[i]) >= q * total)
                return lo + (hi - lo) * i / 255.0;
        return lo + (hi - lo) * (below - 1) / 255.0;
    };
    const double border = quantile(0.5, std::max(1, static_cast<int>(otsu)));
    const double top = quantile(0.99, 256);
    const double tol = tolerance * std::max(top - border, 1e-12);
    Mat range = smoothMax_ - smoothMin_;
    Mat still = (range < tol) & (smoothMin_ > border + tol);
    morphologyEx(still, still, MORPH_OPEN, getStructuringElement(MORPH_ELLIPSE, Size(5, 5)));
    Mat labels, stats, centroids;
    const int n = connectedComponentsWithStats(still, labels, stats, centroids, 8, CV_32S);
    std::vector<uchar> keep(n, 0);
    for (int i = 1; i < n; ++i)
        keep[i] = stats.at<int>(i, CC_STAT_AREA) >= minArea ? 255 : 0;
    for (int y = 0; y < out.rows; ++y)
        for (int x = 0; x < out.cols; ++x)
            out.at<uchar>(y, x) = keep[labels.at<int>(y, x)];
    dilate(out, out, getStructuringElement(MORPH_ELLIPSE, Size(5, 5)));
    return out;
}

ViewField ViewFieldSequence::detect(const ViewFieldParams& params) const
{
    if (frames_ == 0)
        CV_Error(Error::StsBadArg, "ViewFieldSequence::detect: no frame was added");
    const Mat still = staticPixels();
    if (countNonZero(still) == 0)
        return detectViewField(max_, params);
    ViewFieldParams p = params;
    Mat usable = still == 0;
    if (!params.mask.empty()) {
        detail::checkViewFieldMask(params.mask, max_.size(), "ViewFieldSequence::detect");
        usable &= params.mask != 0;
    }
    p.mask = usable;
    try {
        return detectViewField(max_, p);
    } catch (const cv::Exception&) {
        // The static pixels took too much of the rim (a scene that hardly moved): without them.
        return detectViewField(max_, params);
    }
}

} // namespace omni
} // namespace cv
