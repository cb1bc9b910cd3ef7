// calibrateRigImages (calibrate.hpp): a rig's folder of images to calibrateRig. Per camera the stages of
// calibrateImages (its images checked, its view field, its usable pixels, its features), then the pairs of views
// (each camera over time, every two cameras at each instant) and calibrateRig.
#include "pipeline/pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "opencv2/omni/guided_matching.hpp"

namespace fs = std::filesystem;

namespace cv {
namespace omni {

void CalibrateRigImagesParams::validate() const
{
    using pipeline::fmt;
    CalibrateImagesParams p = images;
    if (!fovs.empty())
        p.fov = fovs[0]; // images.fov may be unset when every camera has its own
    p.validate();
    for (size_t c = 0; c < fovs.size(); ++c)
        if (!(fovs[c] > 0 && fovs[c] < 360))
            CV_Error(Error::StsOutOfRange, "the view angle of camera " + std::to_string(c) +
                                               " must be in (0, 360) degrees (got " + fmt("%g", fovs[c]) + ")");
    static const char* const kModels[] = {"division", "kb", "ds", "eucm", "mei", "radial_poly", "ocam", "auto", ""};
    for (size_t c = 0; c < lensModels.size(); ++c)
        if (std::find(std::begin(kModels), std::end(kModels), lensModels[c]) == std::end(kModels))
            CV_Error(Error::StsOutOfRange, "the lens model '" + lensModels[c] + "' of camera " + std::to_string(c) +
                                               " is not one of division, kb, ds, eucm, mei, radial_poly, ocam, auto");
    if (!(baseline > 0 && std::isfinite(baseline)))
        CV_Error(Error::StsOutOfRange,
                 "--baseline must be a positive, finite distance between cameras 0 and 1 (got " + fmt("%g", baseline) + ")");
    if (!images.mask.empty() || !images.maskFile.empty())
        CV_Error(Error::StsOutOfRange, "--mask is for --images: a rig's masks are the mask.png of each camera's folder");
}

namespace pipeline {
namespace {

/** One camera of the rig folder: its name, its frames (labelled "camera/file"), the instant of each. */
struct RigFolderCamera {
    std::string name, folder;
    std::vector<Frame> frames;
    std::vector<int> instant; // index into the rig's frame names, per frame
};

/** The cameras (the sub-folders, in name order) and the frame names (the images' stems, the union over the cameras,
sorted). */
std::vector<RigFolderCamera> listRig(const std::string& folder, std::vector<std::string>& frameNames, Reporter& reporter)
{
    std::error_code ec;
    std::vector<std::string> names;
    for (const fs::directory_entry& e : folderEntries(folder, "rig", "--rig"))
        if (e.is_directory(ec))
            names.push_back(e.path().filename().string());
    if (names.empty())
        fail("the rig folder '" + folder + "' has no camera sub-folders (it must hold RIG/<camera>/<frame>.png)");
    if (fs::is_regular_file(fs::path(folder) / "ground_truth.json", ec) &&
        std::find(names.begin(), names.end(), "images") != names.end())
        fail("'" + folder + "' is a rendered rig's output folder: give its images folder, --rig " +
             (fs::path(folder) / "images").string());

    std::vector<RigFolderCamera> cams(names.size());
    std::map<std::string, int> instants;
    for (size_t c = 0; c < names.size(); ++c) {
        cams[c].name = names[c];
        cams[c].folder = (fs::path(folder) / names[c]).string();
        const std::vector<std::string> files =
            listImageFiles(cams[c].folder, "the camera folder", names[c] + "/", reporter);
        std::map<std::string, std::string> byStem;
        for (const std::string& f : files) {
            const std::string stem = fs::path(f).stem().string();
            const auto dup = byStem.find(stem);
            if (dup != byStem.end())
                fail("camera '" + names[c] + "' has two images of frame '" + stem + "': '" +
                     fs::path(dup->second).filename().string() + "' and '" + fs::path(f).filename().string() + "'");
            byStem[stem] = f;
            instants[stem] = 0;
        }
        for (const std::string& f : files)
            cams[c].frames.push_back({f, names[c] + "/" + fs::path(f).filename().string(),
                                      static_cast<int>(cams[c].frames.size())});
    }
    frameNames.clear();
    for (auto& kv : instants) {
        kv.second = static_cast<int>(frameNames.size());
        frameNames.push_back(kv.first);
    }
    for (RigFolderCamera& cam : cams)
        for (const Frame& f : cam.frames)
            cam.instant.push_back(instants.at(fs::path(f.path).stem().string()));
    std::string list;
    for (const RigFolderCamera& cam : cams)
        list += (list.empty() ? "" : ", ") + cam.name + " (" + std::to_string(cam.frames.size()) + ")";
    reporter.stage("rig '" + folder + "': " + std::to_string(cams.size()) + " camera(s), " +
                   std::to_string(frameNames.size()) + " frame(s): " + list);
    return cams;
}

/** What one camera contributes: its view field, mask, usable pixels, feature options and features. */
struct CameraFeatures {
    SequenceViewField svf;
    MatchFeaturesParams mp;
    std::vector<ImageFeatures> features;
    std::vector<std::string> errors;
    double fov = 0;
};

CameraFeatures cameraFeatures(const RigFolderCamera& cam, const CalibrateImagesParams& params, Reporter& reporter)
{
    reporter.stage("camera '" + cam.name + "': " + std::to_string(cam.frames.size()) + " image(s), view angle " +
                   fmt("%g", params.fov) + " deg");
    CameraFeatures out;
    out.fov = params.fov;
    const Mat mask = readMask(params, cam.folder, reporter);
    out.svf = imagesViewField(cam.frames, mask, params, reporter);
    out.mp = featureParams(out.svf.viewField, out.svf.usable, params);
    out.features = detectFeatures(cam.frames, out.mp, out.svf.size, params.maxImagePixels, out.errors, reporter);
    return out;
}

/** A pair of views to match: cameras and their frame positions (into each camera's own list). */
struct ViewPair {
    int c1, k1, c2, k2;
};

/** Each camera's consecutive frames, then every two cameras at each instant both have. */
std::vector<ViewPair> viewPairs(const std::vector<RigFolderCamera>& cams, int numFrames)
{
    std::vector<ViewPair> todo;
    const int C = static_cast<int>(cams.size());
    for (int c = 0; c < C; ++c)
        for (int k = 0; k + 1 < static_cast<int>(cams[c].frames.size()); ++k)
            todo.push_back({c, k, c, k + 1});
    std::vector<std::vector<int>> at(C, std::vector<int>(numFrames, -1));
    for (int c = 0; c < C; ++c)
        for (size_t k = 0; k < cams[c].frames.size(); ++k)
            at[c][cams[c].instant[k]] = static_cast<int>(k);
    for (int f = 0; f < numFrames; ++f)
        for (int c1 = 0; c1 < C; ++c1)
            for (int c2 = c1 + 1; c2 < C; ++c2)
                if (at[c1][f] >= 0 && at[c2][f] >= 0)
                    todo.push_back({c1, at[c1][f], c2, at[c2][f]});
    return todo;
}

/** The matches of every pair of views: guided for one camera over time, plain between two cameras. */
std::vector<RigPair> matchRigPairs(const std::vector<RigFolderCamera>& cams, const std::vector<CameraFeatures>& feats,
                                   const std::vector<CalibrateImagesParams>& camParams, int numFrames,
                                   std::vector<RigImagePair>& matched, Reporter& reporter)
{
    const std::vector<ViewPair> todo = viewPairs(cams, numFrames);
    const CalibrateImagesParams& params = camParams[0];
    reporter.stage("matching " + std::to_string(todo.size()) + " pairs of views (" +
                   std::string(params.rootSift ? "RootSIFT" : "SIFT") + " inside the view fields" +
                   (params.rimViews ? ", the rim from perspective views" : "") + "; each camera's consecutive frames" +
                   (params.guidedMatching ? " guided by a first estimate per pair" : "") +
                   ", every two cameras at each instant)");
    std::vector<RigPair> pairs;
    for (size_t n = 0; n < todo.size(); ++n) {
        const ViewPair& v = todo[n];
        const Frame &f1 = cams[v.c1].frames[v.k1], &f2 = cams[v.c2].frames[v.k2];
        const std::string names = f1.name() + " - " + f2.name();
        Mat p1, p2;
        int count = 0;
        std::string note;
        try {
            for (const std::string* err : {&feats[v.c1].errors[v.k1], &feats[v.c2].errors[v.k2]})
                if (!err->empty())
                    throw Exception(Error::StsError, *err, "", "", 0);
            const ImageFeatures &a = feats[v.c1].features[v.k1], &b = feats[v.c2].features[v.k2];
            count = detail::matchImageFeatures(a, b, p1, p2, noArray(), feats[v.c1].mp);
            if (v.c1 == v.c2 && params.guidedMatching && count >= kMinMatches)
                note = guidedRematch(a, b, feats[v.c1].svf.viewField.camera(feats[v.c1].fov), camParams[v.c1], p1, p2,
                                     count);
        } catch (const Exception& e) {
            reporter.warn("no matches for " + names + ": " + e.err);
            count = 0;
        }
        reporter.item(static_cast<int>(n + 1), static_cast<int>(todo.size()),
                      names + ": " + std::to_string(count) + " matches" + note);
        RigImagePair rp;
        rp.camera1 = v.c1;
        rp.frame1 = cams[v.c1].instant[v.k1];
        rp.camera2 = v.c2;
        rp.frame2 = cams[v.c2].instant[v.k2];
        rp.matches = count;
        rp.used = count >= kMinMatches;
        if (rp.used) {
            rp.points1 = p1;
            rp.points2 = p2;
        }
        matched.push_back(rp);
        if (!rp.used) {
            // Cameras that do not overlap are normal in a rig: only say so when a camera's own frames fail.
            if (v.c1 == v.c2)
                reporter.warn("pair " + names + " has " + std::to_string(count) + " matches (at least " +
                              std::to_string(kMinMatches) + " needed); the pair is not used");
            continue;
        }
        RigPair p;
        p.camera1 = rp.camera1;
        p.frame1 = rp.frame1;
        p.camera2 = rp.camera2;
        p.frame2 = rp.frame2;
        p.points1 = p1;
        p.points2 = p2;
        p.imageSize1 = feats[v.c1].svf.size;
        p.imageSize2 = feats[v.c2].svf.size;
        pairs.push_back(p);
    }
    if (pairs.empty())
        fail("nothing matches: no pair of views of the rig has " + std::to_string(kMinMatches) +
             " or more feature matches (neither a camera's consecutive frames nor two cameras at one instant)");
    return pairs;
}

/** Guided matching of a pair of two cameras under the rig's first calibration: camera 2's keypoints are carried into
camera 1's lens (their rays through camera 2's lens, projected by camera 1's: a view with camera 1's lens and camera 2's
orientation), then matched along the epipolar curves of the two cameras' relative pose (E = [t]x R, X_2 = R X_1 + t),
within 3 noise scales of the pair's inlier reprojection errors. Replaces the pair's points when that gives at least as
many matches as its inliers. Returns the number of guided matches (0 when not used). */
int guidedCrossRematch(const ImageFeatures& f1, const ImageFeatures& f2, const RigCameraCalibration& c1,
                       const RigCameraCalibration& c2, const Mat& errors, const Mat& inliers, RigPair& pair)
{
    std::vector<double> e;
    for (int n = 0; n < errors.rows; ++n)
        if (inliers.at<uchar>(n) && errors.at<double>(n) >= 0)
            e.push_back(errors.at<double>(n));
    if (e.size() < static_cast<size_t>(kMinMatches))
        return 0;
    std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
    const double sigma = std::max(0.3, 1.4826 * e[e.size() / 2]);
    ImageFeatures g2;
    g2.rootSift = f2.rootSift;
    std::vector<int> from; // the keypoint of f2 of each of g2
    for (size_t n = 0; n < f2.points.size(); ++n) {
        Vec3d ray;
        Point2d q;
        if (!c2.camera.pixelToRay(f2.points[n], ray) || !c1.camera.rayToPixel(ray, q))
            continue;
        g2.points.push_back(q);
        from.push_back(static_cast<int>(n));
    }
    if (g2.points.size() < static_cast<size_t>(kMinMatches))
        return 0;
    g2.descriptors.create(static_cast<int>(from.size()), f2.descriptors.cols, f2.descriptors.type());
    for (size_t n = 0; n < from.size(); ++n)
        f2.descriptors.row(from[n]).copyTo(g2.descriptors.row(static_cast<int>(n)));
    const Matx33d R = c2.R_cr * c1.R_cr.t();
    const Vec3d t = c2.t_cr - R * c1.t_cr;
    const Matx33d E = Matx33d(0, -t[2], t[1], t[2], 0, -t[0], -t[1], t[0], 0) * R;
    Mat p1, q2;
    const int guided = guidedMatchFeatures(f1, g2, c1.camera, Mat(E), sigma, p1, q2);
    if (guided < std::max(kMinMatches, countNonZero(inliers)))
        return 0;
    // Back to camera 2's pixels: the carried keypoints are found again by their position.
    std::map<std::pair<double, double>, int> at;
    for (size_t n = 0; n < g2.points.size(); ++n)
        at[{g2.points[n].x, g2.points[n].y}] = from[n];
    Mat p2(guided, 2, CV_64F);
    for (int n = 0; n < guided; ++n) {
        const auto it = at.find({q2.at<double>(n, 0), q2.at<double>(n, 1)});
        if (it == at.end())
            return 0;
        p2.at<double>(n, 0) = f2.points[it->second].x;
        p2.at<double>(n, 1) = f2.points[it->second].y;
    }
    pair.points1 = p1;
    pair.points2 = p2;
    return guided;
}

/** The options of calibrateRig from those of the images. */
RigCalibrationParams rigParams(const CalibrateRigImagesParams& params, int numCameras)
{
    const CalibrateImagesParams& ip = params.images;
    RigCalibrationParams rp;
    rp.sharedLens = params.sharedLens;
    rp.baseline = params.baseline;
    rp.lensModels = params.lensModels;
    if (!rp.lensModels.empty() && static_cast<int>(rp.lensModels.size()) != numCameras)
        fail("lens models given for " + std::to_string(rp.lensModels.size()) + " cameras but the rig has " +
             std::to_string(numCameras));
    rp.adjustment.lensModel = ip.lensModel;
    rp.adjustment.fovPriorSigma = ip.fovSigma;
    rp.adjustment.fovPriorCheck = ip.fovCheck;
    // As calibrateImages: 3 px, or 3 times the threshold given.
    rp.adjustment.threshold = ip.robust.threshold > 0 ? std::max(3.0, 3.0 * ip.robust.threshold) : 3.0;
    rp.adjustment.numThreads = 1; // one thread: the same seed gives the same bits
    rp.robust = ip.robust;
    rp.essential.fovPriorSigma = ip.fovSigma;
    rp.minPairMatches = kMinMatches;
    return rp;
}

/** Every pair of two cameras of known pose matched again under the first calibration (guidedCrossRematch); the
pairs' match counts updated. Returns whether any pair changed. */
bool guideCrossPairs(const std::vector<RigFolderCamera>& cams, const std::vector<CameraFeatures>& feats,
                     CalibrateRigImagesResult& res, std::vector<RigPair>& pairs, Reporter& reporter)
{
    std::vector<std::map<int, int>> position(cams.size()); // per camera: instant -> its frame in the camera's list
    for (size_t c = 0; c < cams.size(); ++c)
        for (size_t k = 0; k < cams[c].instant.size(); ++k)
            position[c][cams[c].instant[k]] = static_cast<int>(k);
    std::vector<int> todo;
    for (size_t k = 0; k < pairs.size(); ++k)
        if (pairs[k].camera1 != pairs[k].camera2 && res.rig.cameras[pairs[k].camera1].extrinsicKnown &&
            res.rig.cameras[pairs[k].camera2].extrinsicKnown)
            todo.push_back(static_cast<int>(k));
    if (todo.empty())
        return false;
    reporter.stage("matching the " + std::to_string(todo.size()) + " pairs of two cameras again, guided by the rig's "
                   "first calibration (camera 2's keypoints carried into camera 1's lens, along the epipolar curves "
                   "of their relative pose)");
    std::vector<int> pairOf; // the entry of res.pairs of every used pair
    for (size_t k = 0; k < res.pairs.size(); ++k)
        if (res.pairs[k].used)
            pairOf.push_back(static_cast<int>(k));
    bool changed = false;
    for (size_t n = 0; n < todo.size(); ++n) {
        RigPair& p = pairs[todo[n]];
        const int k1 = position[p.camera1].at(p.frame1), k2 = position[p.camera2].at(p.frame2);
        const int before = p.points1.rows, inl = countNonZero(res.rig.inliers[todo[n]]);
        int guided = 0;
        try {
            guided = guidedCrossRematch(feats[p.camera1].features[k1], feats[p.camera2].features[k2],
                                        res.rig.cameras[p.camera1], res.rig.cameras[p.camera2],
                                        res.rig.errors[todo[n]], res.rig.inliers[todo[n]], p);
        } catch (const Exception& e) {
            reporter.warn("guided matching of " + cams[p.camera1].frames[k1].name() + " - " +
                          cams[p.camera2].frames[k2].name() + " not used: " + e.err);
        }
        if (guided > 0) {
            res.pairs[pairOf[todo[n]]].matches = guided;
            res.pairs[pairOf[todo[n]]].points1 = p.points1;
            res.pairs[pairOf[todo[n]]].points2 = p.points2;
            changed = true;
        }
        reporter.item(static_cast<int>(n + 1), static_cast<int>(todo.size()),
                      cams[p.camera1].frames[k1].name() + " - " + cams[p.camera2].frames[k2].name() + ": " +
                          (guided > 0 ? std::to_string(guided) + " matches (" + std::to_string(before) +
                                            " before, " + std::to_string(inl) + " inliers)"
                                      : "guided matching not used (" + std::to_string(before) + " matches, " +
                                            std::to_string(inl) + " inliers)"));
    }
    return changed;
}

void reportCalibration(const RigCalibration& rig, Reporter& reporter)
{
    for (const RigCameraCalibration& c : rig.cameras) {
        if (!c.extrinsicKnown)
            reporter.warn("camera '" + c.name + "' shares no match with the cameras linked to camera 0: its lens is "
                          "from its own frames alone, its pose in the rig is unknown");
        reporter.stage("camera '" + c.name + "': view angle " + fmt("%.3f", c.camera.fov) + " deg, " +
                       std::to_string(c.numInliers) + " inlier observations, RMS " + fmt("%.3f", c.finalRms) + " px" +
                       (std::isfinite(c.rayAngleStdDev) ? ", ray angle std " + fmt("%.4f", c.rayAngleStdDev) + " deg"
                                                        : ", lens undetermined"));
    }
    reporter.stage("rig: " + std::to_string(rig.numInliers) + " inlier observations, RMS " + fmt("%.3f", rig.finalRms) +
                   " px, " + std::to_string(rig.iterations) + " iterations");
}

} // namespace
} // namespace pipeline

CalibrateRigImagesResult calibrateRigImages(const std::string& folder, const CalibrateRigImagesParams& params,
                                            const CalibrateProgressCallback& progress)
{
    params.validate();
    CalibrateRigImagesResult res;
    pipeline::Reporter reporter(progress, res.warnings);
    const std::vector<pipeline::RigFolderCamera> cams = pipeline::listRig(folder, res.frameNames, reporter);
    const int C = static_cast<int>(cams.size()), F = static_cast<int>(res.frameNames.size());
    if (!params.fovs.empty() && static_cast<int>(params.fovs.size()) != C)
        pipeline::fail("view angles given for " + std::to_string(params.fovs.size()) + " cameras but the rig has " +
                       std::to_string(C));

    std::vector<CalibrateImagesParams> camParams(C, params.images);
    std::vector<pipeline::CameraFeatures> feats;
    for (int c = 0; c < C; ++c) {
        if (!params.fovs.empty())
            camParams[c].fov = params.fovs[c];
        feats.push_back(pipeline::cameraFeatures(cams[c], camParams[c], reporter));
    }
    std::vector<RigPair> pairs = pipeline::matchRigPairs(cams, feats, camParams, F, res.pairs, reporter);

    std::vector<RigCamera> rigCams(C);
    for (int c = 0; c < C; ++c) {
        rigCams[c].name = cams[c].name;
        rigCams[c].camera = feats[c].svf.viewField.camera(camParams[c].fov);
        rigCams[c].camera.width = feats[c].svf.size.width;
        rigCams[c].camera.height = feats[c].svf.size.height;
        rigCams[c].mask = feats[c].svf.mask;
    }
    reporter.stage("calibrating the rig from " + std::to_string(pairs.size()) + " pairs (" +
                   (params.sharedLens ? "one lens for all cameras" : "one lens per camera") + ", model " +
                   (params.lensModels.empty() ? params.images.lensModel : std::string("per camera")) + ")");
    const RigCalibrationParams rp = pipeline::rigParams(params, C);
    res.rig = calibrateRig(rigCams, pairs, rp);
    if (params.images.guidedMatching && pipeline::guideCrossPairs(cams, feats, res, pairs, reporter)) {
        reporter.stage("calibrating the rig again from the guided matches");
        res.rig = calibrateRig(rigCams, pairs, rp);
    }
    pipeline::reportCalibration(res.rig, reporter);

    for (size_t k = 0, used = 0; k < res.pairs.size(); ++k)
        if (res.pairs[k].used) {
            res.pairs[k].inliers = countNonZero(res.rig.inliers[used]);
            ++used;
        }
    res.images.assign(C, std::vector<std::string>(F));
    for (int c = 0; c < C; ++c) {
        for (size_t k = 0; k < cams[c].frames.size(); ++k)
            res.images[c][cams[c].instant[k]] = cams[c].frames[k].path;
        res.masks.push_back(feats[c].svf.mask.empty() ? Mat() : Mat(feats[c].svf.mask != 0));
        res.viewFields.push_back(feats[c].svf.viewField);
        res.imageSizes.push_back(feats[c].svf.size);
    }
    return res;
}

} // namespace omni
} // namespace cv
