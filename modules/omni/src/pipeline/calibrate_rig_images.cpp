// calibrateRigImages (calibrate.hpp): a rig's folder of images to calibrateRig. Per camera the stages of
// calibrateImages (its images checked, its view field, its usable pixels, its features), then the pairs of views
// (each camera over time, every two cameras at each instant) and calibrateRig.
#include "pipeline/pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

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
    if (!fs::exists(folder, ec))
        fail("the rig folder '" + folder + "' does not exist");
    if (!fs::is_directory(folder, ec))
        fail("--rig '" + folder + "' is not a folder");
    std::vector<std::string> names;
    fs::directory_iterator it(folder, ec);
    if (ec)
        fail("cannot list the rig folder '" + folder + "': " + ec.message());
    for (const fs::directory_entry& e : it) {
        const std::string name = e.path().filename().string();
        if (!name.empty() && name[0] != '.' && e.is_directory(ec))
            names.push_back(name);
    }
    std::sort(names.begin(), names.end());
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
                   std::string(params.rootSift ? "RootSIFT" : "SIFT") +
                   " inside the view fields; each camera's consecutive frames" +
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
    rp.adjustment.threshold = ip.threshold > 0 ? std::max(3.0, 3.0 * ip.threshold) : 3.0;
    rp.adjustment.numThreads = 1; // one thread: the same seed gives the same bits
    rp.essential.seed = ip.seed;
    rp.essential.fovPriorSigma = ip.fovSigma;
    rp.minPairMatches = kMinMatches;
    return rp;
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
    const std::vector<RigPair> pairs = pipeline::matchRigPairs(cams, feats, camParams, F, res.pairs, reporter);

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
    res.rig = calibrateRig(rigCams, pairs, pipeline::rigParams(params, C));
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
