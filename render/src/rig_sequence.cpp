#include "rig_sequence.hpp"
#include "correspondences.hpp"
#include "folder_lock.hpp"
#include "output.hpp"
#include "progress_bar.hpp"
#include "renderer.hpp"
#include "safe_output.hpp"

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <filesystem>
#include <functional>
#include <memory>
#include <set>

namespace fs = std::filesystem;

namespace cvomni {
namespace render {

cv::Mat rigBodyMask(const Rig& rig, size_t camera, const Scene* bodyOnly)
{
    const RigCamera& rc = rig.cameras[camera];
    const RenderCamera& cam = rc.camera;
    cv::Mat mask(cam.height(), cam.width(), CV_8UC1, cv::Scalar(0));
    const cv::Vec3d C = rc.centerInRig();
    const cv::Matx33d R_rc = rc.R_cr.t();
    // bodyOnly holds the body where the rig frame is the world frame.
    auto meetsBody = [&](const cv::Point2d& p) {
        cv::Vec3d d;
        if (!cam.pixelToRay(p, d))
            return false;
        cv::Vec3d dir = R_rc * d;
        dir = dir / cv::norm(dir);
        return bodyOnly && traceRay(*bodyOnly, C, dir) > 0;
    };
    tbb::parallel_for(tbb::blocked_range<int>(0, cam.height()), [&](const tbb::blocked_range<int>& rows) {
        for (int y = rows.begin(); y < rows.end(); ++y)
            for (int x = 0; x < cam.width(); ++x) {
                const cv::Point2d c(x + 0.5, y + 0.5);
                cv::Vec3d d;
                if (!cam.pixelToRay(c, d))
                    continue;
                bool body = meetsBody(c);
                for (int k = 0; k < 4 && !body; ++k)
                    body = meetsBody(cv::Point2d(x + (k & 1), y + (k >> 1)));
                mask.at<uchar>(y, x) = body ? 0 : 255;
            }
    });
    return mask;
}

namespace {

nlohmann::json matJson(const cv::Matx33d& R)
{
    return {{R(0, 0), R(0, 1), R(0, 2)}, {R(1, 0), R(1, 1), R(1, 2)}, {R(2, 0), R(2, 1), R(2, 2)}};
}

nlohmann::json vecJson(const cv::Vec3d& v) { return {v[0], v[1], v[2]}; }

/** One view of a pair: camera index and frame index. */
struct RigPair {
    int a, i, b, j;
};

/** The pairs: the cameras of each instant (every a < b), each camera over time (consecutive frames, or every
i < j with allPairs), and with allPairs also every two cameras at two instants. */
std::vector<RigPair> rigPairs(int cameras, int frames, bool allPairs)
{
    std::vector<RigPair> out;
    for (int i = 0; i < frames; ++i)
        for (int a = 0; a < cameras; ++a)
            for (int b = a + 1; b < cameras; ++b)
                out.push_back({a, i, b, i});
    for (int a = 0; a < cameras; ++a)
        for (int i = 0; i < frames; ++i)
            for (int j = i + 1; j < frames; ++j)
                if (allPairs || j == i + 1)
                    out.push_back({a, i, a, j});
    if (allPairs)
        for (int i = 0; i < frames; ++i)
            for (int j = i + 1; j < frames; ++j)
                for (int a = 0; a < cameras; ++a)
                    for (int b = 0; b < cameras; ++b)
                        if (a != b)
                            out.push_back({a, i, b, j});
    return out;
}

/** "<camera>_<6 digits>__<camera>_<6 digits>.txt": a rig pair's file. */
bool isRigPairName(const std::string& name)
{
    const size_t sep = name.find("__");
    if (name.size() < 4 || name.compare(name.size() - 4, 4, ".txt") != 0 || sep == std::string::npos)
        return false;
    auto side = [](const std::string& s) {
        return s.size() >= 8 && s[s.size() - 7] == '_' &&
               s.find_first_not_of("0123456789", s.size() - 6) == std::string::npos;
    };
    return side(name.substr(0, sep)) && side(name.substr(sep + 2, name.size() - 4 - sep - 2));
}

bool isSinglePairName(const std::string& name)
{
    return name.size() == 17 && name[6] == '_' && name.compare(13, 4, ".txt") == 0 &&
           name.substr(0, 6).find_first_not_of("0123456789") == std::string::npos &&
           name.substr(7, 6).find_first_not_of("0123456789") == std::string::npos;
}

/** Removes the files an earlier run (of a rig or of one camera) left in the folder that this run did not write, so
that the folder is one rig sequence: frames and masks of other cameras or past the current count, single-camera
frames, pairs not rendered now, temporaries of killed runs. Only names omni_render writes are touched. */
void removeStaleRigFiles(const fs::path& out, const std::set<std::string>& keep)
{
    const auto ours = [](const std::string& target) {
        const size_t dot = target.rfind('.');
        const std::string ext = dot == std::string::npos ? std::string() : target.substr(dot + 1);
        return ext == "png" || ext == "jpg" || ext == "exr" || ext == "txt" || ext == "json";
    };
    tools::removeDeadTemporaries(out.string(), ours);
    std::error_code ec;
    auto clean = [&](const fs::path& dir, const std::string& rel, const std::function<bool(const std::string&)>& named) {
        tools::removeDeadTemporaries(dir.string(), ours);
        for (const auto& e : fs::directory_iterator(dir, ec)) {
            const std::string name = e.path().filename().string();
            if (fs::is_regular_file(fs::symlink_status(e.path(), ec)) && named(name) && !keep.count(rel + name))
                fs::remove(e.path(), ec);
        }
    };
    for (const char* sub : {"images", "depth"}) {
        if (!fs::is_directory(fs::symlink_status(out / sub, ec)))
            continue;
        clean(out / sub, std::string(sub) + "/", isFrameName);
        for (const auto& e : fs::directory_iterator(out / sub, ec)) {
            if (!fs::is_directory(fs::symlink_status(e.path(), ec)))
                continue;
            const std::string rel = std::string(sub) + "/" + e.path().filename().string() + "/";
            clean(e.path(), rel, [](const std::string& n) { return isFrameName(n) || n == "mask.png"; });
            if (fs::is_empty(e.path(), ec))
                fs::remove(e.path(), ec);
        }
    }
    for (const char* sub : {"correspondences", "correspondences_noisy"})
        if (fs::is_directory(fs::symlink_status(out / sub, ec)))
            clean(out / sub, std::string(sub) + "/",
                  [](const std::string& n) { return isRigPairName(n) || isSinglePairName(n); });
}

/** The ground truth's lines that do not depend on the frames: the rig, the scene, the motion, the settings. */
nlohmann::json rigGroundTruth(const RenderSettings& s, const Rig& rig, const Scene& scene)
{
    nlohmann::json gt;
    nlohmann::json cams = nlohmann::json::array();
    for (const RigCamera& c : rig.cameras)
        cams.push_back({{"name", c.name}, {"camera", c.camera.toJson()}, {"R_cr", matJson(c.R_cr)},
                        {"t_cr", vecJson(c.t_cr)}, {"center_r", vecJson(c.centerInRig())},
                        {"images", "images/" + c.name}, {"mask", "images/" + c.name + "/mask.png"},
                        {"depth", "depth/" + c.name}});
    gt["rig"] = cams;
    gt["rig_source"] = rig.source;
    gt["rig_centre_r"] = vecJson(rig.centre());
    gt["body"] = rig.bodyJson();
    gt["scene"] = s.scene.toJson();
    gt["scene"]["triangles"] = scene.triangleCount();
    nlohmann::json tex = nlohmann::json::array();
    for (int i = 0; i < scene.textures().size(); ++i)
        tex.push_back(scene.textures().file(i));
    gt["scene"]["textures"] = tex;
    gt["motion"] = s.motion.toJson();
    gt["motion"]["moves"] = "the rig's centre (rig_centre_r, the mean of the optical centres), oriented as the rig";
    gt["render"] = {{"spp", s.spp}, {"seed", s.seed}, {"points_per_pair", s.points}, {"all_pairs", s.allPairs},
                    {"match_noise_px", s.matchNoise}, {"outliers", s.outliers},
                    {"photometry", s.photometry.toJson()}};
    gt["conventions"] = {
        {"pixels", "(u, v) = (column, row), origin at the top-left corner of the top-left pixel, centres at +0.5"},
        {"extrinsics", "X_cam = R_cr X_rig + t_cr; the rig frame is the first camera's (in name order)"},
        {"frames", "X_rig = R_rw X_world + t_rw; views[].R_cw, t_cw = R_cr R_rw, R_cr t_rw + t_cr"},
        {"model", "theta = a r / (1 + b r^2), r = |affine (u - center)| / scale (division); params otherwise"},
        {"depth", "float32 distance along the ray of the pixel centre, 0 outside the view field or where no surface"},
        {"mask", "images/<camera>/mask.png: 255 = usable (in the view field, no ray of the pixel meets the rig body)"},
        {"correspondences", "u1 v1 (camera_i, frame_i) u2 v2 (camera_j, frame_j) X Y Z (world); "
                            "correspondences_noisy adds a column inlier (1/0)"}};
    return gt;
}

} // namespace

namespace {

/** The output of one rig run: the scene with the body, the body's placement, the files written. */
class RigWriter {
public:
    RigWriter(const RenderSettings& s, const Rig& rig, const std::vector<Pose>& poses, Scene& scene)
        : s_(s), rig_(rig), poses_(poses), scene_(scene), out_(s.out),
          bar_(!s.quiet, int(poses.size() * rig.cameras.size()))
    {
    }

    void writeMasks()
    {
        std::unique_ptr<Scene> body;
        if (!rig_.body.empty()) {
            bar_.message("omni_render: masks of the rig body");
            SceneSettings bodyOnly;
            bodyOnly.name = "empty";
            bodyOnly.seed = s_.scene.seed;
            bodyOnly.textureCache = textureCacheFor(s_.scene);
            body = std::make_unique<Scene>(bodyOnly, rig_.body);
        }
        for (size_t c = 0; c < rig_.cameras.size(); ++c)
            write("images/" + rig_.cameras[c].name + "/mask.png",
                  [&](const std::string& path) { writeImage8(path, rigBodyMask(rig_, c, body.get())); });
    }

    /** Renders every camera at every frame; returns ground_truth.json's "frames". */
    nlohmann::json renderViews()
    {
        const int nc = int(rig_.cameras.size());
        nlohmann::json frames = nlohmann::json::array();
        for (int k = 0; k < int(poses_.size()); ++k) {
            place(k);
            const std::string name = cv::format("%06d", k);
            nlohmann::json views = nlohmann::json::array();
            for (int c = 0; c < nc; ++c) {
                const RigCamera& rc = rig_.cameras[c];
                const Pose p = rc.pose(poses_[k]);
                const int id = k * nc + c; // sampling and sensor noise of its own for each camera
                const RenderedFrame f = renderFrame(scene_, rc.camera, p, s_.spp, s_.seed, id,
                                                    [&](int done, int total) { bar_.update(id, done, total); });
                const std::string image = "images/" + rc.name + "/" + name + "." + s_.photometry.extension();
                const std::string depth = "depth/" + rc.name + "/" + name + ".exr";
                write(image, [&](const std::string& path) {
                    writeFrameImage(path, f, rc.camera, s_.photometry, s_.seed, id);
                });
                write(depth, [&](const std::string& path) { writeFloatExr(path, f.depth); });
                views.push_back({{"camera", rc.name}, {"image", image}, {"depth", depth}, {"R_cw", matJson(p.R_cw)},
                                 {"t_cw", vecJson(p.t_cw)}, {"center_w", vecJson(p.center())}});
            }
            frames.push_back({{"name", name}, {"index", k}, {"R_rw", matJson(poses_[k].R_cw)},
                              {"t_rw", vecJson(poses_[k].t_cw)}, {"center_w", vecJson(poses_[k].center())},
                              {"views", views}});
        }
        return frames;
    }

    /** The correspondences of every pair of rigPairs; returns ground_truth.json's "pairs". */
    nlohmann::json findPairs()
    {
        const bool noisy = s_.matchNoise > 0 || s_.outliers > 0;
        const uint64_t nf = poses_.size();
        const std::vector<RigPair> todo = rigPairs(int(rig_.cameras.size()), int(nf), s_.allPairs);
        nlohmann::json pairs = nlohmann::json::array();
        for (size_t n = 0; n < todo.size(); ++n) {
            const RigPair& q = todo[n];
            bar_.message(cv::format("omni_render: correspondences %d/%d", int(n) + 1, int(todo.size())));
            const RigCamera &A = rig_.cameras[q.a], &B = rig_.cameras[q.b];
            const uint64_t seed = s_.seed * 1000003ull + (q.a * nf + q.i) * 7919ull * 65536 + q.b * nf + q.j;
            place(q.i);
            const auto c = findCorrespondences(scene_, A.camera, A.pose(poses_[q.i]), B.camera, B.pose(poses_[q.j]),
                                               s_.points, seed, [&] { place(q.j); });
            const std::string stem = cv::format("%s_%06d__%s_%06d", A.name.c_str(), q.i, B.name.c_str(), q.j);
            const std::string file = "correspondences/" + stem + ".txt", noisyFile = "correspondences_noisy/" + stem + ".txt";
            nlohmann::json pj = {{"camera_i", A.name}, {"frame_i", q.i}, {"camera_j", B.name}, {"frame_j", q.j},
                                 {"file", file}, {"count", c.size()}};
            write(file, [&](const std::string& path) { writeText(path, formatCorrespondences(c)); });
            if (noisy) {
                pj["noisy_file"] = noisyFile;
                write(noisyFile, [&](const std::string& path) {
                    writeText(path, formatNoisyCorrespondences(c, A.camera, B.camera, s_.matchNoise, s_.outliers, seed));
                });
            }
            pairs.push_back(pj);
        }
        bar_.finish();
        return pairs;
    }

    const std::set<std::string>& written() const { return keep_; }

private:
    void write(const std::string& rel, const std::function<void(const std::string&)>& writer)
    {
        writer((out_ / rel).string());
        keep_.insert(rel);
    }
    /** Moves the rig body to frame k's pose (rebuilding the BVH only when it moves). */
    void place(int k)
    {
        if (k != placed_)
            scene_.placeRigBody(poses_[k].R_cw, poses_[k].t_cw);
        placed_ = k;
    }

    const RenderSettings& s_;
    const Rig& rig_;
    const std::vector<Pose>& poses_;
    Scene& scene_;
    const fs::path out_;
    ProgressBar bar_;
    std::set<std::string> keep_;
    int placed_ = -1;
};

} // namespace

void renderRigSequence(const RenderSettings& s)
{
    s.validate();
    if (s.motionBlur > 0)
        CV_Error(cv::Error::StsBadArg, "--motion-blur is not supported with --rig (the rig body would blur in its "
                                       "own cameras)");
    std::unique_ptr<tbb::global_control> limit;
    if (s.threads > 0)
        limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(s.threads));
    const Rig rig = makeRig(s.rig, s);
    std::vector<Pose> poses;
    for (const Pose& p : makeTrajectory(s.motion))
        poses.push_back(rig.poseAt(p));

    const fs::path out(s.out);
    ensureWritableFolder(s.out);
    // One writer at a time; the previous ground truth goes first (it would describe a mix of old and new files).
    const tools::FolderLock lock(s.out, "omni_render");
    for (const RigCamera& c : rig.cameras) {
        ensureWritableFolder((out / "images" / c.name).string());
        ensureWritableFolder((out / "depth" / c.name).string());
    }
    ensureWritableFolder((out / "correspondences").string());
    if (s.matchNoise > 0 || s.outliers > 0)
        ensureWritableFolder((out / "correspondences_noisy").string());
    tools::checkOutputTarget((out / "ground_truth.json").string());
    std::error_code ec;
    if (fs::is_regular_file(fs::symlink_status(out / "ground_truth.json", ec)))
        fs::remove(out / "ground_truth.json", ec);

    Scene scene(s.scene, rig.body);
    for (size_t k = 0; k < poses.size(); ++k)
        for (const RigCamera& c : rig.cameras)
            scene.checkCameraPosition(c.pose(poses[k]).center(), int(k));

    RigWriter writer(s, rig, poses, scene);
    writer.writeMasks();
    nlohmann::json gt = rigGroundTruth(s, rig, scene);
    gt["frames"] = writer.renderViews();
    gt["pairs"] = writer.findPairs();
    removeStaleRigFiles(out, writer.written());
    writeText((out / "ground_truth.json").string(), gt.dump(2) + "\n");
}

} // namespace render
} // namespace cvomni
