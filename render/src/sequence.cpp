#include "sequence.hpp"
#include "correspondences.hpp"
#include "folder_lock.hpp"
#include "output.hpp"
#include "progress_bar.hpp"
#include "rig_sequence.hpp"
#include "renderer.hpp"
#include "safe_output.hpp"

#include <tbb/global_control.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <set>
#include <string>

#include <opencv2/omni/io.hpp>
#include <opencv2/omni/lens.hpp>

#include <signal.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace cvomni {
namespace render {

RenderCamera RenderSettings::camera() const
{
    if (!lensFile.empty()) {
        cv::omni::OmniCamera lens = cv::omni::readCamera(lensFile);
        if (lens.width <= 0 || lens.height <= 0) {
            lens.width = width;
            lens.height = height;
        }
        return RenderCamera(lens);
    }
    const std::vector<std::string> models = cv::omni::lensModelNames();
    const bool lensModel = model != "division" && model != "equidistant" &&
                           std::find(models.begin(), models.end(), model) != models.end();
    if (lensModel) {
        if (params.empty())
            CV_Error(cv::Error::StsBadArg, cv::format("--model %s needs --params (%s)", model.c_str(), [&] {
                         std::string s;
                         for (const std::string& n : cv::omni::lensModelParamNames(model))
                             s += (s.empty() ? "" : ",") + n;
                         return s;
                     }().c_str()));
        cv::omni::OmniCamera lens = cv::omni::OmniCamera::fromModel(model, params, width, height,
                                                                    std::isnan(radius) ? -1.0 : radius,
                                                                    fovGiven ? fov : -1.0);
        if (center.x >= 0 && center.y >= 0)
            lens.center = center; // the view field's centre; the principal point is in params
        RenderCamera cam(lens);
        if (affine != cv::Matx22d::eye())
            cam.setAffine(affine);
        return cam;
    }
    if (!params.empty())
        CV_Error(cv::Error::StsBadArg, cv::format("--params is for the lens models kb, ds, eucm, mei, ocam and "
                                                  "radial_poly; --model %s takes --fov, --radius and --b",
                                                  model.c_str()));
    const CameraModel m = parseCameraModel(model);
    if (width <= 0 || height <= 0)
        CV_Error(cv::Error::StsOutOfRange, cv::format("--width and --height must be positive (got %d x %d)", width, height));
    const double r = std::isnan(radius) ? 0.48 * std::min(width, height) : radius;
    const cv::Point2d c = center.x >= 0 && center.y >= 0 ? center : cv::Point2d(0.5 * width, 0.5 * height);
    RenderCamera cam(m, width, height, fov, r, b, c);
    if (affine != cv::Matx22d::eye())
        cam.setAffine(affine);
    return cam;
}

void RenderSettings::validate() const
{
    if (!(std::isfinite(fov) && fov > 0 && fov <= 360))
        CV_Error(cv::Error::StsOutOfRange, cv::format("--fov must be in (0, 360] degrees (got %g)", fov));
    if (spp < 1)
        CV_Error(cv::Error::StsOutOfRange, cv::format("--spp must be at least 1 (got %d)", spp));
    if (spp > 4096)
        CV_Error(cv::Error::StsOutOfRange, cv::format("--spp %d is unreasonably large (at most 4096)", spp));
    if (points < 1)
        CV_Error(cv::Error::StsOutOfRange, cv::format("--points must be at least 1 (got %d)", points));
    if (!(std::isfinite(matchNoise) && matchNoise >= 0))
        CV_Error(cv::Error::StsOutOfRange, cv::format("--match-noise must be >= 0 px (got %g)", matchNoise));
    if (!(std::isfinite(outliers) && outliers >= 0 && outliers < 1))
        CV_Error(cv::Error::StsOutOfRange, cv::format("--outliers must be a fraction in [0, 1) (got %g)", outliers));
    if (threads < 0)
        CV_Error(cv::Error::StsOutOfRange, cv::format("--threads must be >= 0 (got %d)", threads));
    photometry.validate();
    if (!(std::isfinite(motionBlur) && motionBlur >= 0 && motionBlur <= 1))
        CV_Error(cv::Error::StsOutOfRange,
                 cv::format("--motion-blur must be a fraction of the frame step in [0, 1] (got %g)", motionBlur));
    camera();
    // The noisy correspondences are redrawn until inside the view field: a sigma of a sizeable part of the image
    // would leave nearly none there (and noise that large is no pixel noise).
    if (matchNoise > 0.05 * std::min(width, height))
        CV_Error(cv::Error::StsOutOfRange, cv::format("--match-noise %g px is more than 5 %% of the image's short side "
                                                      "(%d px)", matchNoise, std::min(width, height)));
    makeTrajectory(motion);
}

namespace {

// The names the renderer writes (a run cleans out those of an earlier, longer run): "<6 digits>.png|exr" for a
// frame, "<6 digits>_<6 digits>.txt" for a pair.
bool digitsAt(const std::string& s, size_t begin, size_t end)
{
    if (end <= begin || end > s.size())
        return false;
    for (size_t i = begin; i < end; ++i)
        if (s[i] < '0' || s[i] > '9')
            return false;
    return true;
}

} // namespace

bool isFrameName(const std::string& name)
{
    return name.size() == 10 && digitsAt(name, 0, 6) && (name.compare(6, 4, ".png") == 0 || name.compare(6, 4, ".jpg") == 0 ||
                                                  name.compare(6, 4, ".exr") == 0);
}

namespace {

bool isPairName(const std::string& name)
{
    return name.size() == 17 && digitsAt(name, 0, 6) && name[6] == '_' && digitsAt(name, 7, 13) &&
           name.compare(13, 4, ".txt") == 0;
}

nlohmann::json matJson(const cv::Matx33d& R)
{
    return {{R(0, 0), R(0, 1), R(0, 2)}, {R(1, 0), R(1, 1), R(1, 2)}, {R(2, 0), R(2, 1), R(2, 2)}};
}

/** Removes files of an earlier run into the same folder that this run did not write (frames past the
current count, pairs not rendered now), so that a folder of images is one sequence (omni_calibrate reads all
images of a folder). Only names omni_render writes are touched. */
void removeStaleFiles(const fs::path& out, const nlohmann::json& frames, const nlohmann::json& pairs)
{
    std::set<std::string> keep;
    for (const auto& f : frames) {
        keep.insert(f["image"].get<std::string>());
        keep.insert(f["depth"].get<std::string>());
    }
    for (const auto& p : pairs) {
        keep.insert(p["file"].get<std::string>());
        if (p.contains("noisy_file"))
            keep.insert(p["noisy_file"].get<std::string>());
    }
    // Temporaries of an earlier run that was killed (SIGKILL, power loss: no signal handler ran) while writing:
    // ".<name>.tmp<pid>_<n>.<ext>" of a process that no longer exists.
    auto removeDeadTemporaries = [&](const fs::path& dir) {
        tools::removeDeadTemporaries(dir.string(), [](const std::string& target) {
            const size_t dot = target.rfind('.');
            const std::string ext = dot == std::string::npos ? std::string() : target.substr(dot + 1);
            return ext == "png" || ext == "exr" || ext == "txt" || ext == "json";
        });
    };
    removeDeadTemporaries(out);
    for (const char* sub : {"images", "depth", "correspondences", "correspondences_noisy"}) {
        removeDeadTemporaries(out / sub);
        std::error_code ec;
        if (!fs::is_directory(out / sub, ec))
            continue;
        for (const auto& e : fs::directory_iterator(out / sub, ec)) {
            const std::string name = e.path().filename().string();
            const bool ours = std::string(sub).rfind("corr", 0) == 0 ? isPairName(name) : isFrameName(name);
            if (ours && !keep.count(std::string(sub) + "/" + name))
                fs::remove(e.path(), ec);
        }
    }
}

} // namespace

void writeFrameImage(const std::string& path, const RenderedFrame& f, const RenderCamera& cam,
                     const PhotometrySettings& photometry, uint64_t seed, int frame)
{
    const cv::Mat color = photometry.changes(f.radiance) ? developImage(f.radiance, cam, photometry, seed, frame)
                                                         : f.color;
    if (photometry.jpeg > 0) {
        const std::vector<unsigned char> jpg = encodeJpeg(color, photometry.jpeg);
        writeText(path, std::string(jpg.begin(), jpg.end()));
    } else {
        writeImage8(path, color);
    }
}

namespace {

/** What the steps of one camera's sequence share. */
struct SequenceRun {
    const RenderSettings& s;
    const RenderCamera& cam;
    const Scene& scene;
    const std::vector<Pose>& poses;
    const fs::path& out;
    bool noisy;
    ProgressBar& bar;
};

/** The subfolders; a previous ground truth is removed (checked first, see below). */
void prepareSubfolders(const fs::path& out, bool noisy)
{
    ensureWritableFolder((out / "images").string());
    ensureWritableFolder((out / "depth").string());
    ensureWritableFolder((out / "correspondences").string());
    if (noisy)
        ensureWritableFolder((out / "correspondences_noisy").string());

    // A previous ground truth would describe a mix of old and new files while this run is under way. It is
    // replaced only when it is a regular file (safe_output.hpp), which is checked before anything is written.
    tools::checkOutputTarget((out / "ground_truth.json").string());
    std::error_code ec;
    if (fs::is_regular_file(fs::symlink_status(out / "ground_truth.json", ec)))
        fs::remove(out / "ground_truth.json", ec);
}

/** Renders and writes every frame's image and depth; returns the frames' ground-truth entries. */
nlohmann::json renderFrames(const SequenceRun& r)
{
    const RenderSettings& s = r.s;
    const std::vector<Pose>& poses = r.poses;
    nlohmann::json frames = nlohmann::json::array();
    for (size_t k = 0; k < poses.size(); ++k) {
        MotionBlur blur;
        blur.fraction = s.motionBlur;
        blur.previous = k > 0 ? &poses[k - 1] : nullptr;
        blur.next = k + 1 < poses.size() ? &poses[k + 1] : nullptr;
        const RenderedFrame f = renderFrame(r.scene, r.cam, poses[k], s.spp, s.seed, int(k), blur,
                                            [&](int done, int total) { r.bar.update(int(k), done, total); });
        const std::string image = cv::format("images/%06d.", int(k)) + s.photometry.extension();
        const std::string depth = cv::format("depth/%06d.exr", int(k));
        writeFrameImage((r.out / image).string(), f, r.cam, s.photometry, s.seed, int(k));
        writeFloatExr((r.out / depth).string(), f.depth);
        const cv::Vec3d C = poses[k].center();
        frames.push_back({{"index", int(k)}, {"image", image}, {"depth", depth}, {"R_cw", matJson(poses[k].R_cw)},
                          {"t_cw", {poses[k].t_cw[0], poses[k].t_cw[1], poses[k].t_cw[2]}},
                          {"center_w", {C[0], C[1], C[2]}}});
    }
    return frames;
}

/** Writes the correspondences of the consecutive (or all) pairs; returns the pairs' ground-truth entries. */
nlohmann::json writePairs(const SequenceRun& r)
{
    const RenderSettings& s = r.s;
    nlohmann::json pairs = nlohmann::json::array();
    const int n = int(r.poses.size());
    int np = 0, total = s.allPairs ? n * (n - 1) / 2 : std::max(0, n - 1);
    for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j) {
            if (!s.allPairs && j != i + 1)
                continue;
            r.bar.message(cv::format("omni_render: correspondences %d/%d", ++np, total));
            const uint64_t pairSeed = s.seed * 1000003ull + uint64_t(i) * 7919ull + uint64_t(j);
            const auto c = findCorrespondences(r.scene, r.cam, r.poses[i], r.poses[j], s.points, pairSeed);
            const std::string file = cv::format("correspondences/%06d_%06d.txt", i, j);
            writeText((r.out / file).string(), formatCorrespondences(c));
            nlohmann::json pj = {{"i", i}, {"j", j}, {"file", file}, {"count", c.size()}};
            if (r.noisy) {
                const std::string nf = cv::format("correspondences_noisy/%06d_%06d.txt", i, j);
                writeText((r.out / nf).string(),
                          formatNoisyCorrespondences(c, r.cam, s.matchNoise, s.outliers, pairSeed));
                pj["noisy_file"] = nf;
            }
            pairs.push_back(pj);
        }
    return pairs;
}

/** ground_truth.json's content: the camera, the frames, the pairs, the scene, the motion and the settings. */
nlohmann::json groundTruth(const SequenceRun& r, const nlohmann::json& frames, const nlohmann::json& pairs)
{
    const RenderSettings& s = r.s;
    nlohmann::json gt;
    gt["camera"] = r.cam.toJson();
    gt["frames"] = frames;
    gt["pairs"] = pairs;
    gt["scene"] = s.scene.toJson();
    gt["scene"]["triangles"] = r.scene.triangleCount();
    nlohmann::json tex = nlohmann::json::array();
    for (int i = 0; i < r.scene.textures().size(); ++i)
        tex.push_back(r.scene.textures().file(i));
    gt["scene"]["textures"] = tex;
    gt["motion"] = s.motion.toJson();
    gt["render"] = {{"spp", s.spp}, {"seed", s.seed}, {"points_per_pair", s.points}, {"all_pairs", s.allPairs},
                    {"match_noise_px", s.matchNoise}, {"outliers", s.outliers},
                    {"photometry", s.photometry.toJson()}, {"motion_blur", s.motionBlur}};
    gt["conventions"] = {
        {"pixels", "(u, v) = (column, row), origin at the top-left corner of the top-left pixel, centres at +0.5"},
        {"pose", "X_cam = R_cw X_world + t_cw; camera x right, y down, z optical axis"},
        {"model", "theta = a r / (1 + b r^2), r = |affine (u - center)| / scale"},
        {"depth", "float32 distance along the ray of the pixel centre, 0 outside the view field or where no surface"},
        {"correspondences", "u1 v1 u2 v2 X Y Z (world); correspondences_noisy adds a column inlier (1/0)"}};
    return gt;
}

} // namespace

void renderSequence(const RenderSettings& s)
{
    if (!s.rig.empty()) {
        renderRigSequence(s);
        return;
    }
    s.validate();
    std::unique_ptr<tbb::global_control> limit;
    if (s.threads > 0)
        limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(s.threads));
    const RenderCamera cam = s.camera();
    const std::vector<Pose> poses = makeTrajectory(s.motion);

    const fs::path out(s.out);
    ensureWritableFolder(s.out);
    // One writer at a time: a second run into the same folder would mix its files with this one's.
    const tools::FolderLock lock(s.out, "omni_render");
    const bool noisy = s.matchNoise > 0 || s.outliers > 0;
    prepareSubfolders(out, noisy);

    const Scene scene(s.scene);
    for (size_t k = 0; k < poses.size(); ++k)
        scene.checkCameraPosition(poses[k].center(), int(k));

    ProgressBar bar(!s.quiet, int(poses.size()));
    const SequenceRun run{s, cam, scene, poses, out, noisy, bar};
    const nlohmann::json frames = renderFrames(run);
    const nlohmann::json pairs = writePairs(run);
    bar.finish();

    const nlohmann::json gt = groundTruth(run, frames, pairs);
    removeStaleFiles(out, frames, pairs);
    writeText((out / "ground_truth.json").string(), gt.dump(2) + "\n");
}

} // namespace render
} // namespace cvomni
