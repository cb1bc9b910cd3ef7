// The 360-degree panorama of a rig: each camera's EQUIRECTANGULAR view of the rig frame (undistort.cpp's maps);
// every direction from the camera that sees it furthest from the edge of its usable pixels, blended with the
// others within blendWidth of the seams.
#include "opencv2/omni/panorama.hpp"
#include "opencv2/omni/undistort.hpp"
#include "essential_input.hpp"
#include "in_view_field.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>

namespace cv {
namespace omni {

namespace {

/** Checks the inputs of stitchPanorama; returns the images and masks (empty Mats where no mask is given). */
void checkPanoramaInputs(const std::vector<Mat>& imgs, const std::vector<Mat>& masks,
                         const std::vector<OmniCamera>& cameras, const std::vector<Matx33d>& R_cr, Size size,
                         const PanoramaParams& params)
{
    const char* fn = "stitchPanorama";
    if (imgs.empty())
        CV_Error(Error::StsBadArg, format("%s: no images", fn));
    if (cameras.size() != imgs.size() || R_cr.size() != imgs.size())
        CV_Error(Error::StsUnmatchedSizes,
                 format("%s: %zu images, %zu cameras and %zu rotations R_cr: one of each per camera", fn, imgs.size(),
                        cameras.size(), R_cr.size()));
    if (!masks.empty() && masks.size() != imgs.size())
        CV_Error(Error::StsUnmatchedSizes,
                 format("%s: %zu masks for %zu images: one per camera, or none", fn, masks.size(), imgs.size()));
    if (size.height < 2 || size.width != 2 * size.height)
        CV_Error(Error::StsBadSize,
                 format("%s: the panorama's size must be (2h, h) with h >= 2 (got %d x %d)", fn, size.width, size.height));
    if (!std::isfinite(params.blendWidth) || params.blendWidth < 0)
        CV_Error(Error::StsOutOfRange, format("%s: blendWidth must be finite and >= 0 (got %g)", fn, params.blendWidth));
    const int interp = params.interpolation;
    if (interp != INTER_NEAREST && interp != INTER_LINEAR && interp != INTER_CUBIC && interp != INTER_LANCZOS4)
        CV_Error(Error::StsBadArg,
                 format("%s: interpolation must be INTER_NEAREST, INTER_LINEAR, INTER_CUBIC or INTER_LANCZOS4 (got %d)",
                        fn, interp));
    for (size_t c = 0; c < R_cr.size(); ++c) {
        const Matx33d& R = R_cr[c];
        const double orth = norm(Mat(R.t() * R - Matx33d::eye()), NORM_INF);
        if (!(orth < 1e-6 && determinant(R) > 0))
            CV_Error(Error::StsBadArg, format("%s: R_cr[%zu] must be a rotation (R'R = I, det R = +1): |R'R - I| = %.3g, "
                                              "det = %.6g", fn, c, orth, determinant(R)));
    }
    const int type = imgs[0].type();
    for (size_t c = 0; c < imgs.size(); ++c) {
        const Mat& im = imgs[c];
        if (im.empty())
            CV_Error(Error::StsBadArg, format("%s: image %zu is empty", fn, c));
        const int d = im.depth(), ch = im.channels();
        if ((d != CV_8U && d != CV_16U && d != CV_32F) || (ch != 1 && ch != 3 && ch != 4))
            CV_Error(Error::StsUnsupportedFormat,
                     format("%s: image %zu must have 1, 3 or 4 channels of CV_8U, CV_16U or CV_32F (got %s)", fn, c,
                            typeToString(im.type()).c_str()));
        if (im.type() != type)
            CV_Error(Error::StsUnmatchedFormats,
                     format("%s: image %zu is %s, image 0 %s: all images must have one type", fn, c,
                            typeToString(im.type()).c_str(), typeToString(type).c_str()));
        const OmniCamera& cam = cameras[c];
        if (cam.width > 0 && cam.height > 0 && (im.cols != cam.width || im.rows != cam.height))
            CV_Error(Error::StsUnmatchedSizes,
                     format("%s: image %zu is %d x %d, its camera's %d x %d", fn, c, im.cols, im.rows, cam.width,
                            cam.height));
        if (!masks.empty() && !masks[c].empty()) {
            const Mat& m = masks[c];
            if (m.type() != CV_8UC1 || m.size() != im.size())
                CV_Error(Error::StsBadArg,
                         format("%s: mask %zu must be CV_8UC1 of its image's size %d x %d (got %s, %d x %d)", fn, c,
                                im.cols, im.rows, typeToString(m.type()).c_str(), m.cols, m.rows));
        }
    }
}

/** The usable pixels of a camera: inside the view field (pixel centres at +0.5) and non-zero in the mask when there
is one. */
Mat usablePixels(const OmniCamera& cam, Size imageSize, const Mat& mask)
{
    Mat usable(imageSize, CV_8U);
    for (int y = 0; y < imageSize.height; ++y) {
        uchar* row = usable.ptr<uchar>(y);
        const uchar* m = mask.empty() ? nullptr : mask.ptr<uchar>(y);
        for (int x = 0; x < imageSize.width; ++x)
            row[x] = (detail::inViewField(cam, Point2d(x + 0.5, y + 0.5)) && (!m || m[x])) ? 255 : 0;
    }
    return usable;
}

/** The distance (pixels) of each pixel to the nearest unusable pixel or to the image's border (CV_32F). */
Mat edgeDistance(const Mat& usable)
{
    Mat padded, dist;
    copyMakeBorder(usable, padded, 1, 1, 1, 1, BORDER_CONSTANT, Scalar(0));
    distanceTransform(padded, dist, DIST_L2, DIST_MASK_PRECISE, CV_32F);
    return dist(Rect(1, 1, usable.cols, usable.rows)).clone();
}

/** The panorama's view of one camera: the maps of its EQUIRECTANGULAR view of the panorama frame (the ray sampled
for d_p is R_cr R' d_p, so the view's rotation fisheye -> panorama is R R_cr'). */
void cameraMaps(const OmniCamera& camera, const Matx33d& R, const Matx33d& R_cr, Size size, Mat& map1, Mat& map2)
{
    initUndistortMap(camera, UNDISTORT_EQUIRECTANGULAR, size, map1, map2, Mat(R * R_cr.t()), 360.0);
}

} // namespace

void stitchPanorama(InputArrayOfArrays images, const std::vector<OmniCamera>& cameras,
                    const std::vector<Matx33d>& R_cr, Size size, OutputArray panorama, InputArrayOfArrays masks,
                    OutputArray coverage, const PanoramaParams& params)
{
    std::vector<Mat> imgs, ms;
    images.getMatVector(imgs);
    if (!masks.empty())
        masks.getMatVector(ms);
    checkPanoramaInputs(imgs, ms, cameras, R_cr, size, params);
    const Matx33d R = detail::rotationArgument(params.R);
    const int channels = imgs[0].channels();

    // Pass 1: each camera's edge distance e_c along every panorama direction, and their maximum.
    const size_t n = imgs.size();
    std::vector<Mat> edge(n);
    Mat edgeMax = Mat::zeros(size, CV_32F);
    for (size_t c = 0; c < n; ++c) {
        cameras[c].validate();
        Mat map1, map2;
        cameraMaps(cameras[c], R, R_cr[c], size, map1, map2);
        const Mat usable = usablePixels(cameras[c], imgs[c].size(), ms.empty() ? Mat() : ms[c]);
        remap(edgeDistance(usable), edge[c], map1, map2, INTER_LINEAR, BORDER_CONSTANT, Scalar(0));
        edge[c].setTo(0, edge[c] < 1e-3f);
        edgeMax = max(edgeMax, edge[c]);
    }
    // Pass 2: the weights max(0, e_c - max e + blendWidth) (the most central camera alone for blendWidth 0) and the
    // weighted sum of the samples.
    const float width = static_cast<float>(params.blendWidth);
    Mat sum = Mat::zeros(size, CV_32FC(channels)), weightSum = Mat::zeros(size, CV_32F);
    Mat count = Mat::zeros(size, CV_8U);
    for (size_t c = 0; c < n; ++c) {
        Mat w;
        if (width > 0)
            w = max(edge[c] - edgeMax + width, 0.0f);
        else {
            w = Mat::zeros(size, CV_32F);
            w.setTo(1.0f, edge[c] >= edgeMax);
        }
        w.setTo(0, edge[c] <= 0);
        if (countNonZero(w) == 0)
            continue;
        Mat map1, map2, image32, sample, wn;
        cameraMaps(cameras[c], R, R_cr[c], size, map1, map2);
        imgs[c].convertTo(image32, CV_32F);
        remap(image32, sample, map1, map2, params.interpolation, BORDER_CONSTANT, Scalar::all(0));
        merge(std::vector<Mat>(static_cast<size_t>(channels), w), wn);
        sum += sample.mul(wn);
        weightSum += w;
        add(count, Scalar(1), count, w > 0);
        edge[c].release();
    }
    Mat sn;
    merge(std::vector<Mat>(static_cast<size_t>(channels), Mat(max(weightSum, 1e-12f))), sn);
    Mat mean = sum / sn;
    mean.setTo(Scalar::all(0), weightSum <= 0);
    mean.convertTo(panorama, imgs[0].depth());
    if (coverage.needed())
        count.copyTo(coverage);
}

} // namespace omni
} // namespace cv
