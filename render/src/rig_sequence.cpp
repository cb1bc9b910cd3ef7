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
#include <memory>
#include <set>

namespace fs = std::filesystem;

namespace cvomni {
namespace render {

cv::Mat rigBodyMask(const Rig& rig, size_t camera, const Scene& bodyOnly)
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
        return traceRay(bodyOnly, C, dir) > 0;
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
    const int nc = int(rig.cameras.size()), nf = int(poses.size());

    const fs::path out(s.out);
    ensureWritableFolder(s.out);
    const tools::FolderLock lock(s.out, "omni_render");
    for (const RigCamera& c : rig.cameras) {
        ensureWritableFolder((out / "images" / c.name).string());
        ensureWritableFolder((out / "depth" / c.name).string());
    }
    ensureWritableFolder((out / "correspondences").string());
    const bool noisy = s.matchNoise > 0 || s.outliers > 0;
    if (noisy)
        ensureWritableFolder((out / "correspondences_noisy").string());
    tools::checkOutputTarget((out / "ground_truth.json").string());
    std::error_code ec;
    if (fs::is_regular_file(fs::symlink_status(out / "ground_truth.json", ec)))
        fs::remove(out / "ground_truth.json", ec);

    Scene scene(s.scene, rig.body);
    for (int k = 0; k < nf; ++k)
        for (const RigCamera& c : rig.cameras)
            scene.checkCameraPosition(c.pose(poses[k]).center(), k);

    std::set<std::string> keep;
    ProgressBar bar(!s.quiet, nf * nc);
    if (!rig.body.empty()) {
        bar.message("omni_render: masks of the rig body");
        SceneSettings bodyOnly;
        bodyOnly.name = "empty";
        bodyOnly.seed = s.scene.seed;
        bodyOnly.textureCache = textureCacheFor(s.scene);
        const Scene body(bodyOnly, rig.body);
        for (int c = 0; c < nc; ++c) {
            const std::string file = "images/" + rig.cameras[c].name + "/mask.png";
            writeImage8((out / file).string(), rigBodyMask(rig, size_t(c), body));
            keep.insert(file);
        }
    } else {
        for (int c = 0; c < nc; ++c) {
            const RenderCamera& cam = rig.cameras[c].camera;
            cv::Mat mask(cam.height(), cam.width(), CV_8UC1, cv::Scalar(0));
            for (int y = 0; y < cam.height(); ++y)
                for (int x = 0; x < cam.width(); ++x)
                    mask.at<uchar>(y, x) = cam.inViewField(cv::Point2d(x + 0.5, y + 0.5)) ? 255 : 0;
            const std::string file = "images/" + rig.cameras[c].name + "/mask.png";
            writeImage8((out / file).string(), mask);
            keep.insert(file);
        }
    }

    int placed = -1; // the frame whose pose the rig body stands at
    auto place = [&](int k) {
        if (k != placed)
            scene.placeRigBody(poses[k].R_cw, poses[k].t_cw);
        placed = k;
    };
    nlohmann::json frames = nlohmann::json::array();
    for (int k = 0; k < nf; ++k) {
        place(k);
        const std::string name = cv::format("%06d", k);
        nlohmann::json views = nlohmann::json::array();
        for (int c = 0; c < nc; ++c) {
            const RigCamera& rc = rig.cameras[c];
            const Pose p = rc.pose(poses[k]);
            const int id = k * nc + c; // sampling and sensor noise of its own for each camera
            const RenderedFrame f = renderFrame(scene, rc.camera, p, s.spp, s.seed, id,
                                                [&](int done, int total) { bar.update(id, done, total); });
            const std::string image = "images/" + rc.name + "/" + name + "." + s.photometry.extension();
            const std::string depth = "depth/" + rc.name + "/" + name + ".exr";
            writeFrameImage((out / image).string(), f, rc.camera, s.photometry, s.seed, id);
            writeFloatExr((out / depth).string(), f.depth);
            keep.insert(image);
            keep.insert(depth);
            views.push_back({{"camera", rc.name}, {"image", image}, {"depth", depth}, {"R_cw", matJson(p.R_cw)},
                             {"t_cw", vecJson(p.t_cw)}, {"center_w", vecJson(p.center())}});
        }
        frames.push_back({{"name", name}, {"index", k}, {"R_rw", matJson(poses[k].R_cw)},
                          {"t_rw", vecJson(poses[k].t_cw)}, {"center_w", vecJson(poses[k].center())},
                          {"views", views}});
    }

    const std::vector<RigPair> todo = rigPairs(nc, nf, s.allPairs);
    nlohmann::json pairs = nlohmann::json::array();
    for (size_t n = 0; n < todo.size(); ++n) {
        const RigPair& q = todo[n];
        bar.message(cv::format("omni_render: correspondences %d/%d", int(n) + 1, int(todo.size())));
        const RigCamera &A = rig.cameras[q.a], &B = rig.cameras[q.b];
        const uint64_t pairSeed = s.seed * 1000003ull + (uint64_t(q.a) * nf + q.i) * 7919ull * 64 * 1024 +
                                  uint64_t(q.b) * nf + q.j;
        place(q.i);
        const auto c = findCorrespondences(scene, A.camera, A.pose(poses[q.i]), B.camera, B.pose(poses[q.j]),
                                           s.points, pairSeed, [&] { place(q.j); });
        const std::string stem = cv::format("%s_%06d__%s_%06d", A.name.c_str(), q.i, B.name.c_str(), q.j);
        const std::string file = "correspondences/" + stem + ".txt";
        writeText((out / file).string(), formatCorrespondences(c));
        keep.insert(file);
        nlohmann::json pj = {{"camera_i", A.name}, {"frame_i", q.i}, {"camera_j", B.name}, {"frame_j", q.j},
                             {"file", file}, {"count", c.size()}};
        if (noisy) {
            const std::string nfile = "correspondences_noisy/" + stem + ".txt";
            writeText((out / nfile).string(),
                      formatNoisyCorrespondences(c, A.camera, B.camera, s.matchNoise, s.outliers, pairSeed));
            pj["noisy_file"] = nfile;
            keep.insert(nfile);
        }
        pairs.push_back(pj);
    }
    bar.finish();

    nlohmann::json gt = rigGroundTruth(s, rig, scene);
    gt["frames"] = frames;
    gt["pairs"] = pairs;
    removeStaleRigFiles(out, keep);
    writeText((out / "ground_truth.json").string(), gt.dump(2) + "\n");
}

} // namespace render
} // namespace cvomni
