// The checks of calibrateRig's input (rig_views.hpp).
#include "rig_views.hpp"

#include "../adjustment/adjustment_params.hpp"

#include <cmath>

namespace cv {
namespace omni {
namespace detail {

namespace {

void checkPoints(const Mat& p, const OmniCamera& cam, const std::string& name, int pair, const char* side)
{
    for (int n = 0; n < p.rows; ++n) {
        const double u = p.at<double>(n, 0), v = p.at<double>(n, 1);
        if (!(u >= 0 && v >= 0 && u <= cam.width && v <= cam.height))
            CV_Error(Error::StsOutOfRange, format("pairs[%d].%s[%d] = (%g, %g) is outside the %d x %d image of camera "
                                                  "'%s'", pair, side, n, u, v, cam.width, cam.height, name.c_str()));
    }
}

bool insideMask(const Mat& mask, double u, double v)
{
    if (mask.empty())
        return true;
    const int x = std::min(mask.cols - 1, static_cast<int>(u)), y = std::min(mask.rows - 1, static_cast<int>(v));
    return mask.at<uchar>(y, x) != 0;
}

/** The options checked against their ranges, naming the field. */
void checkRigParams(const RigCalibrationParams& params, int numCameras)
{
    params.robust.validate();
    if (params.robust.method != OMNI_RANSAC)
        CV_Error(Error::StsBadFlag, format("RigCalibrationParams.robust.method must be OMNI_RANSAC (%d) (got %d)",
                                           OMNI_RANSAC, int(params.robust.method)));
    if (params.essential.lensModel != "division")
        CV_Error(Error::StsBadArg,
                 format("RigCalibrationParams.essential.lensModel must be \"division\" (got \"%s\"): the pairs start the "
                        "rig in the division model; the cameras' models are adjustment.lensModel and lensModels",
                        params.essential.lensModel.c_str()));
    if (!(params.baseline > 0 && std::isfinite(params.baseline)))
        CV_Error(Error::StsOutOfRange, format("baseline must be a positive distance (got %g)", params.baseline));
    if (params.minPairMatches < 9)
        CV_Error(Error::StsOutOfRange, format("minPairMatches must be >= 9 (got %d)", params.minPairMatches));
    checkTrackRules(params.minTrackLength, params.minTriangulationAngle);
    if (!params.lensModels.empty() && static_cast<int>(params.lensModels.size()) != numCameras)
        CV_Error(Error::StsUnmatchedSizes, format("lensModels has %d entries but the rig has %d cameras",
                                                  static_cast<int>(params.lensModels.size()), numCameras));
}

/** Every camera checked (a valid view field, its image size, its mask of that size, a name of its own) into
in.cameras and in.names. */
void addCheckedCameras(const std::vector<RigCamera>& cameras, RigInput& in)
{
    for (size_t c = 0; c < cameras.size(); ++c) {
        const RigCamera& rc = cameras[c];
        const std::string name = rc.name.empty() ? format("%d", static_cast<int>(c)) : rc.name;
        const OmniCamera& cam = rc.camera;
        try {
            cam.validate();
        } catch (const cv::Exception& e) {
            CV_Error(Error::StsBadArg, format("camera '%s': %s", name.c_str(), e.err.c_str()));
        }
        if (cam.width <= 0 || cam.height <= 0)
            CV_Error(Error::StsBadArg, format("camera '%s': its image size (camera.width, camera.height) must be "
                                              "given (got %d x %d)", name.c_str(), cam.width, cam.height));
        if (!rc.mask.empty() && (rc.mask.cols != cam.width || rc.mask.rows != cam.height || rc.mask.channels() != 1))
            CV_Error(Error::StsUnmatchedSizes, format("camera '%s': the mask is %d x %d with %d channels but the images "
                                                      "are %d x %d (one channel expected)", name.c_str(), rc.mask.cols,
                                                      rc.mask.rows, rc.mask.channels(), cam.width, cam.height));
        for (size_t d = 0; d < c; ++d)
            if (in.names[d] == name)
                CV_Error(Error::StsBadArg, format("two cameras are named '%s'", name.c_str()));
        in.cameras.push_back(cam);
        in.names.push_back(name);
    }
}

/** Pair i checked against the cameras of in (indices, frames, image sizes, the points' layout, lengths and values),
with its points as N x 2 CV_64F. */
RigPair checkedPair(const RigPair& given, int i, const RigInput& in)
{
    const int C = static_cast<int>(in.cameras.size());
    RigPair p = given;
    if (p.camera1 < 0 || p.camera1 >= C || p.camera2 < 0 || p.camera2 >= C)
        CV_Error(Error::StsOutOfRange, format("pairs[%d] refers to camera %d and %d but the rig has %d cameras", i,
                                              p.camera1, p.camera2, C));
    if (p.frame1 < 0 || p.frame2 < 0)
        CV_Error(Error::StsOutOfRange, format("pairs[%d]: frames must be >= 0 (got %d and %d)", i, p.frame1,
                                              p.frame2));
    if (p.camera1 == p.camera2 && p.frame1 == p.frame2)
        CV_Error(Error::StsBadArg, format("pairs[%d] matches view (camera '%s', frame %d) with itself", i,
                                          in.names[p.camera1].c_str(), p.frame1));
    const int cs[2] = {p.camera1, p.camera2}, fs[2] = {p.frame1, p.frame2};
    const Size sizes[2] = {p.imageSize1, p.imageSize2};
    for (int s = 0; s < 2; ++s) {
        const OmniCamera& cam = in.cameras[cs[s]];
        if (!sizes[s].empty() && (sizes[s].width != cam.width || sizes[s].height != cam.height))
            CV_Error(Error::StsUnmatchedSizes,
                     format("camera '%s': the image of frame %d is %d x %d but the camera's images are %d x %d "
                            "(every image of one camera must have one size)", in.names[cs[s]].c_str(), fs[s],
                            sizes[s].width, sizes[s].height, cam.width, cam.height));
    }
    p.points1 = toPoints2d(given.points1, format("pairs[%d].points1", i).c_str());
    p.points2 = toPoints2d(given.points2, format("pairs[%d].points2", i).c_str());
    if (p.points1.rows != p.points2.rows)
        CV_Error(Error::StsUnmatchedSizes, format("pairs[%d] has %d points1 but %d points2", i, p.points1.rows,
                                                  p.points2.rows));
    checkPoints(p.points1, in.cameras[p.camera1], in.names[p.camera1], i, "points1");
    checkPoints(p.points2, in.cameras[p.camera2], in.names[p.camera2], i, "points2");
    return p;
}

} // namespace

RigInput checkRigInput(const std::vector<RigCamera>& cameras, const std::vector<RigPair>& pairs,
                       const RigCalibrationParams& params)
{
    if (cameras.empty())
        CV_Error(Error::StsBadArg, "calibrateRig needs at least one camera");
    const int C = static_cast<int>(cameras.size());
    checkRigParams(params, C);
    RigInput in;
    addCheckedCameras(cameras, in);
    std::vector<Mat> masks(C);
    for (int c = 0; c < C; ++c)
        if (!cameras[c].mask.empty())
            cameras[c].mask.convertTo(masks[c], CV_8U);
    for (size_t k = 0; k < pairs.size(); ++k) {
        const RigPair p = checkedPair(pairs[k], static_cast<int>(k), in);
        Mat use(p.points1.rows, 1, CV_8U);
        for (int n = 0; n < p.points1.rows; ++n)
            use.at<uchar>(n) = insideMask(masks[p.camera1], p.points1.at<double>(n, 0), p.points1.at<double>(n, 1)) &&
                               insideMask(masks[p.camera2], p.points2.at<double>(n, 0), p.points2.at<double>(n, 1));
        in.numFrames = std::max(in.numFrames, std::max(p.frame1, p.frame2) + 1);
        in.pairs.push_back(p);
        in.usable.push_back(use);
    }
    return in;
}

} // namespace detail
} // namespace omni
} // namespace cv
