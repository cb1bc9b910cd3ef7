// omni_render: renders a fisheye sequence of a textured scene under the paper's motions, with exact ground
// truth (architecture.md, "Command-line tools" and "Files").
#include "cli_parse.hpp"
#include "interrupt_cleanup.hpp"
#include "sequence.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

using namespace cvomni::render;

namespace {

cv::Vec4d parseMarker(const std::string& s)
{
    const bool withRadius = std::count(s.begin(), s.end(), ',') == 3;
    const std::vector<double> v =
        withRadius ? cvomni::tools::parseVector(s, "--marker", 4, "X,Y,Z,RADIUS (metres)")
                   : cvomni::tools::parseVector(s, "--marker", 3, "X,Y,Z or X,Y,Z,RADIUS (metres)");
    return cv::Vec4d(v[0], v[1], v[2], withRadius ? v[3] : 0.02);
}

cv::Vec3d parseVec3(const std::string& s, const char* flag)
{
    const std::vector<double> v = cvomni::tools::parseVector(s, flag, 3, "X,Y,Z");
    return cv::Vec3d(v[0], v[1], v[2]);
}

} // namespace

int main(int argc, char** argv)
{
    // SIGINT/SIGTERM/SIGHUP: remove the temporary of the file being written, keep the finished ones (complete:
    // each was renamed into place), and die of the signal. ground_truth.json is written last, so an interrupted
    // folder has none and a rerun with the same arguments starts cleanly.
    cvomni::interrupt::installHandlers();
    RenderSettings s;
    std::string motion = "turntable", start, turntableCenter, centerStr;
    std::vector<std::string> markers;
    double step = std::nan("");
    unsigned long long seed = 0;
    CLI::App app{"omni_render: renders omnidirectional (fisheye, > 180 degrees) image sequences of a textured "
                 "scene with Embree, under the motions of Micusik and Pajdla (CVPR 2003, section 5), and writes "
                 "exact ground truth: images/%06d.png, depth/%06d.exr (float32 distance along the ray), "
                 "correspondences/%06d_%06d.txt (u1 v1 u2 v2 X Y Z) and ground_truth.json (camera in the "
                 "library's units, every frame's R_cw and t_cw: X_cam = R_cw X_world + t_cw)."};
    app.option_defaults()->always_capture_default()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
    app.add_option("--scene", s.scene.name, "Scene: room (a textured office-sized box with a dozen objects), "
                                            "empty (markers only) or file (--scene-file)")
        ->check(CLI::IsMember({"room", "empty", "file"}));
    app.add_option("--scene-file", s.scene.file, "Wavefront OBJ (+ MTL with texture paths) to render; implies --scene file");
    app.add_option("--texture-dir", s.scene.textureDir,
                   "Folder of image files (png, jpg, tif, exr) to texture the room with instead of generated textures");
    app.add_option("--texture-cache", s.scene.textureCache,
                   "Folder where generated textures are cached (default $CVOMNI_TEXTURE_CACHE or ~/.cache/cvomni/textures)");
    app.add_option("--marker", markers, "A small white emissive sphere at X,Y,Z[,RADIUS] (metres, world frame; "
                                        "radius 0.02 by default); repeatable")
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
    app.add_option("--motion", motion, "Camera motion: turntable (optical centre on a circle, the camera turning "
                                       "with the table), side (translation perpendicular to the optical axis), "
                                       "forward (along it), u-shape (planar U path with two right-angle turns)")
        ->check(CLI::IsMember({"turntable", "side", "forward", "u-shape"}));
    app.add_option("--frames", s.motion.frames, "Number of frames");
    app.add_option("--step", step, "Step between frames: degrees for the turntable (default 10), metres for the "
                                   "other motions (default 0.05)")
        ->default_str("10 deg | 0.05 m");
    app.add_option("--axis", s.motion.axis, "Turntable optical-axis direction in the table frame at angle 0: radial "
                                            "(outwards), tangent (along the motion), up, down, or x,y,z");
    app.add_option("--turntable-radius", s.motion.turntableRadius, "Radius of the optical centre's circle, metres");
    app.add_option("--turntable-center", turntableCenter, "Centre of the turntable X,Y,Z, metres (default 0,0,0)");
    app.add_option("--start-angle", s.motion.startAngle, "Turntable angle of the first frame, degrees");
    app.add_option("--start", start, "side/forward/u-shape: optical centre of the first frame X,Y,Z, metres "
                                     "(default: the path centred on the room's centre)");
    app.add_option("--heading", s.motion.heading, "side/forward/u-shape: yaw of the optical axis of the first "
                                                  "frame, degrees (0 = +z, 90 = +x)");
    app.add_option("--width", s.width, "Image width, pixels");
    app.add_option("--height", s.height, "Image height, pixels (default: --width when only that is given)");
    app.add_option("--model", s.model, "Camera model: division (theta = a r / (1 + b r^2)), equidistant (b = 0), "
                                       "pinhole (fov horizontal) or equirect (fov horizontal, fov*height/width vertical)")
        ->check(CLI::IsMember({"division", "equidistant", "pinhole", "equirect"}));
    app.add_option("--fov", s.fov, "Field of view, degrees: the full angle at --radius for the fisheye models; "
                                   "a follows from theta(radius) = fov / 2");
    double radius = 0;
    app.add_option("--radius", radius, "View-field radius, pixels (default 0.48 min(width, height))")
        ->default_str("0.48 min(W, H)");
    app.add_option("--center", centerStr, "View-field centre CX,CY in pixels (default width/2, height/2)");
    app.add_option("--b", s.b, "Division-model parameter b (paper's units, r in thousands of pixels)");
    app.add_option("--spp", s.spp, "Samples per pixel (stratified; 1 = the pixel centre)");
    app.add_option("--seed", seed, "Seed of the scene layout, textures, sampling and correspondences")
        ->check(cvomni::tools::integerIn(0, 9223372036854775807LL));
    app.add_option("--points", s.points, "Correspondences per pair (at most)");
    app.add_flag("--all-pairs", s.allPairs, "Correspondences for every pair of frames, not only consecutive ones");
    app.add_option("--noise", s.noise, "Gaussian pixel noise sigma of correspondences_noisy/ (the exact files are "
                                       "always written)");
    app.add_option("--outliers", s.outliers, "Fraction of outliers in correspondences_noisy/, in [0, 1)");
    app.add_option("--threads", s.threads, "Worker threads (0 = all cores); the output does not depend on it");
    app.add_flag("--quiet", s.quiet, "No progress bar");
    app.add_option("--out", s.out, "Output folder (locked while it is written: DIR/.cvomni.lock, see SECURITY.md)");
    app.add_option("--max-image-pixels", s.scene.maxImagePixels,
                   "A texture (--texture-dir, an OBJ's map_Kd) whose header claims more pixels is refused before "
                   "it is decoded")
        ->check(cvomni::tools::integerIn(1, 1LL << 40));
    app.add_flag("--allow-outside-paths", s.scene.allowOutsidePaths,
                 "Let the OBJ's mtllib and map_Kd name files outside the OBJ's folder (absolute paths, '..')");
    // NaN and inf are refused for every floating-point flag (each message names its flag).
    cvomni::tools::requireFiniteFloats(app);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    try {
        if (s.out.empty())
            CV_Error(cv::Error::StsBadArg, "--out must name a folder (got an empty name)");
        if (!s.scene.file.empty() && s.scene.name == "room")
            s.scene.name = "file";
        if (app.count("--width") && !app.count("--height"))
            s.height = s.width;
        s.seed = seed;
        if (app.count("--radius"))
            s.radius = radius;
        s.scene.seed = seed;
        s.motion.type = parseMotion(motion);
        s.motion.step = std::isnan(step) ? defaultStep(s.motion.type) : step;
        if (!std::isnan(step) && !std::isfinite(step))
            CV_Error(cv::Error::StsOutOfRange, "--step must be finite");
        if (!start.empty()) s.motion.start = parseVec3(start, "--start");
        if (!turntableCenter.empty()) s.motion.turntableCenter = parseVec3(turntableCenter, "--turntable-center");
        if (!centerStr.empty()) {
            const std::vector<double> c = cvomni::tools::parseVector(centerStr, "--center", 2, "CX,CY (pixels)");
            s.center = cv::Point2d(c[0], c[1]);
        }
        if (s.model == "equirect" && !app.count("--fov"))
            s.fov = 360;
        if (s.model == "pinhole" && !app.count("--fov"))
            s.fov = 90;
        for (const auto& m : markers)
            s.scene.markers.push_back(parseMarker(m));
        renderSequence(s);
    } catch (const cv::Exception& e) {
        std::fprintf(stderr, "\nomni_render: error: %s\n", e.err.c_str());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "\nomni_render: error: %s\n", e.what());
        return 2;
    }
    return 0;
}
