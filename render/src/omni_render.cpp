// omni_render: renders a fisheye sequence of a textured scene under the paper's motions, with exact ground
// truth (architecture.md, "Command-line tools" and "Files").
#include "cli_parse.hpp"
#include "interrupt_cleanup.hpp"
#include "rig.hpp"
#include "sequence.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>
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

// A comma-separated list of finite numbers (--params).
std::vector<double> parseList(const std::string& s, const char* flag)
{
    std::vector<double> out;
    size_t pos = 0;
    while (pos <= s.size()) {
        const size_t end = std::min(s.find(',', pos), s.size());
        const std::string item = s.substr(pos, end - pos);
        char* stop = nullptr;
        const double v = std::strtod(item.c_str(), &stop);
        if (item.empty() || stop != item.c_str() + item.size() || !std::isfinite(v))
            CV_Error(cv::Error::StsBadArg, cv::format("%s: '%s' is not a finite number (expected P1,P2,...)", flag,
                                                      item.c_str()));
        out.push_back(v);
        pos = end + 1;
    }
    return out;
}

/** "A00,A01,A10,A11" -> the 2x2 matrix; the message names --affine. */
cv::Matx22d parseAffine(const std::string& s)
{
    std::stringstream ss(s);
    std::vector<double> v;
    std::string item;
    const std::string msg = "--affine must be A00,A01,A10,A11, four finite numbers (got '" + s + "')";
    while (std::getline(ss, item, ',')) {
        try {
            size_t used = 0;
            v.push_back(std::stod(item, &used));
            if (used != item.size() || !std::isfinite(v.back()))
                throw std::invalid_argument(item);
        } catch (const std::exception&) {
            CV_Error(cv::Error::StsBadArg, msg);
        }
    }
    if (v.size() != 4)
        CV_Error(cv::Error::StsBadArg, msg);
    return cv::Matx22d(v[0], v[1], v[2], v[3]);
}

/** The flags' values as parsed, before they are checked and turned into the settings. */
struct CliOptions {
    RenderSettings s;
    std::string motion = "turntable", start, turntableCenter, centerStr, affineStr, preset, paramsStr;
    std::vector<std::string> markers;
    double step = std::nan("");
    unsigned long long seed = 0;
    double radius = 0;
};

void addSceneOptions(CLI::App& app, CliOptions& o)
{
    RenderSettings& s = o.s;
    app.add_option("--scene", s.scene.name, "Scene: room (a textured office-sized box with a dozen objects), "
                                            "room-photo (the room in CC0 photographs, blank walls and a window "
                                            "onto a sky brighter than white), empty (markers only) or file "
                                            "(--scene-file)")
        ->check(CLI::IsMember({"room", "room-photo", "empty", "file"}));
    app.add_option("--scene-file", s.scene.file, "Wavefront OBJ (+ MTL with texture paths) to render; implies --scene file");
    app.add_option("--texture-dir", s.scene.textureDir,
                   "Folder of image files (png, jpg, tif, exr) to texture the room with instead of generated textures");
    app.add_option("--texture-cache", s.scene.textureCache,
                   "Folder where generated textures are cached (default $CVOMNI_TEXTURE_CACHE or ~/.cache/cvomni/textures)");
    app.add_option("--marker", o.markers, "A small white emissive sphere at X,Y,Z[,RADIUS] (metres, world frame; "
                                          "radius 0.02 by default); repeatable")
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}

void addMotionOptions(CLI::App& app, CliOptions& o)
{
    RenderSettings& s = o.s;
    app.add_option("--motion", o.motion, "Camera motion: turntable (optical centre on a circle, the camera turning "
                                         "with the table), side (translation perpendicular to the optical axis), "
                                         "forward (along it), u-shape (planar U path with two right-angle turns)")
        ->check(CLI::IsMember({"turntable", "side", "forward", "u-shape"}));
    app.add_option("--frames", s.motion.frames, "Number of frames");
    app.add_option("--step", o.step, "Step between frames: degrees for the turntable (default 10), metres for the "
                                     "other motions (default 0.05)")
        ->default_str("10 deg | 0.05 m");
    app.add_option("--axis", s.motion.axis, "Turntable optical-axis direction in the table frame at angle 0: radial "
                                            "(outwards), tangent (along the motion), up, down, or x,y,z");
    app.add_option("--turntable-radius", s.motion.turntableRadius, "Radius of the optical centre's circle, metres");
    app.add_option("--turntable-center", o.turntableCenter, "Centre of the turntable X,Y,Z, metres (default 0,0,0)");
    app.add_option("--start-angle", s.motion.startAngle, "Turntable angle of the first frame, degrees");
    app.add_option("--start", o.start, "side/forward/u-shape: optical centre of the first frame X,Y,Z, metres "
                                       "(default: the path centred on the room's centre)");
    app.add_option("--heading", s.motion.heading, "side/forward/u-shape: yaw of the optical axis of the first "
                                                  "frame, degrees (0 = +z, 90 = +x)");
}

void addCameraOptions(CLI::App& app, CliOptions& o)
{
    RenderSettings& s = o.s;
    app.add_option("--width", s.width, "Image width, pixels");
    app.add_option("--height", s.height, "Image height, pixels (default: --width when only that is given)");
    app.add_option("--model", s.model, "Camera model: division (theta = a r / (1 + b r^2)), equidistant (b = 0), "
                                       "pinhole (fov horizontal) or equirect (fov horizontal, fov*height/width vertical)")
        ->check(CLI::IsMember({"division", "equidistant", "pinhole", "equirect", "kb", "ds", "eucm", "mei", "ocam",
                               "radial_poly"}));
    app.add_option("--params", o.paramsStr, "The lens's parameters P1,P2,... for --model kb|ds|eucm|mei|ocam|radial_poly, "
                                            "in that model's order (cv::omni::lensModelParamNames; pixel coordinates "
                                            "with pixel centres at +0.5)");
    app.add_option("--lens", s.lensFile, "A camera file to render through (calib.json, ground_truth.json, or any "
                                         "file cv::omni::readCamera reads); replaces --model and its parameters");
    app.add_option("--rig", s.rig, "Render a rig instead of one camera: ring4 (four cameras turned by 90 degrees "
                                   "about the vertical, 0.08 m from the hub's centre, 220 degrees each), dual (two "
                                   "lenses back to back, 0.03 m apart, 200 degrees each), or a rig file FILE.json "
                                   "(render/README.md, \"Rigs\"). The lens flags give the built-in rigs' lens; the "
                                   "motion moves the rig. Writes images/<camera>/%06d.png and mask.png, "
                                   "depth/<camera>/, correspondences/<cam>_<frame>__<cam>_<frame>.txt")
        ->default_str("one camera");
    app.add_option("--fov", s.fov, "Field of view, degrees: the full angle at --radius for the fisheye models; "
                                   "a follows from theta(radius) = fov / 2");
    app.add_option("--radius", o.radius, "View-field radius, pixels (default 0.48 min(width, height))")
        ->default_str("0.48 min(W, H)");
    app.add_option("--center", o.centerStr, "View-field centre CX,CY in pixels (default width/2, height/2)");
    app.add_option("--b", s.b, "Division-model parameter b (paper's units, r in thousands of pixels)");
}

void addSamplingOptions(CLI::App& app, CliOptions& o)
{
    RenderSettings& s = o.s;
    app.add_option("--spp", s.spp, "Samples per pixel (stratified; 1 = the pixel centre)");
    app.add_option("--seed", o.seed, "Seed of the scene layout, textures, sampling and correspondences")
        ->check(cvomni::tools::integerIn(0, 9223372036854775807LL));
    app.add_option("--points", s.points, "Correspondences per pair (at most)");
    app.add_flag("--all-pairs", s.allPairs, "Correspondences for every pair of frames, not only consecutive ones");
    app.add_option("--match-noise", s.matchNoise, "Gaussian pixel noise sigma of correspondences_noisy/ (the exact "
                                                  "files are always written)");
    app.add_option("--outliers", s.outliers, "Fraction of outliers in correspondences_noisy/, in [0, 1)");
}

void addImageOptions(CLI::App& app, CliOptions& o)
{
    RenderSettings& s = o.s;
    app.add_option("--affine", o.affineStr, "Elliptic view field: the 2x2 OmniCamera affine A00,A01,A10,A11, "
                                            "|A (u - center)| <= radius inside the field (default 1,0,0,1)");
    app.add_option("--vignette", s.photometry.vignette, "Vignetting S in [0, 1]: the radiance times "
                   "1 - S (1 - cos^4(pi/2 rho)), rho the distance from the view-field centre over its radius "
                   "(0 none, 1 black at the rim)");
    app.add_option("--glare", s.photometry.glare, "Glare G: light brighter than white spreads as G times a Gaussian "
                   "(sigma 2 % of the image size) of its excess, across the view-field rim too");
    app.add_option("--noise", s.photometry.noise, "Sensor noise: Gaussian sigma in 8-bit levels added to every "
                   "pixel of the images (seeded; geometry and correspondences untouched)");
    app.add_option("--jpeg", s.photometry.jpeg, "Write images/%06d.jpg at this JPEG quality (1..100) instead of PNG")
        ->default_str("PNG");
    app.add_option("--motion-blur", s.motionBlur, "Motion blur: the exposure spans this fraction of a frame step "
                   "around each frame's pose (in [0, 1]), sampled within --spp (use 4 or more); the ground truth "
                   "is the pose at the middle of the exposure");
}

void addRunOptions(CLI::App& app, CliOptions& o)
{
    RenderSettings& s = o.s;
    app.add_option("--preset", o.preset, "realistic: --scene room-photo --jpeg 85 --vignette 0.6 --noise 2 --fov 190 "
                   "--height 3/4 width --radius 0.6 height (a full-frame fisheye: the circle cut by the top and "
                   "bottom of the image); flags given explicitly win")
        ->check(CLI::IsMember({"realistic"}));
    app.add_option("--threads", s.threads, "Worker threads (0 = all cores); the output does not depend on it");
    app.add_flag("--quiet", s.quiet, "No progress bar");
    app.add_option("--out", s.out, "Output folder (locked while it is written: DIR/.cvomni.lock, see SECURITY.md)");
    app.add_option("--max-image-pixels", s.scene.maxImagePixels,
                   "A texture (--texture-dir, an OBJ's map_Kd) whose header claims more pixels is refused before "
                   "it is decoded")
        ->check(cvomni::tools::integerIn(1, 1LL << 40));
    app.add_flag("--allow-outside-paths", s.scene.allowOutsidePaths,
                 "Let the OBJ's mtllib and map_Kd name files outside the OBJ's folder (absolute paths, '..')");
}

/** Every flag, in the order --help lists them. */
void addOptions(CLI::App& app, CliOptions& o)
{
    app.option_defaults()->always_capture_default()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
    addSceneOptions(app, o);
    addMotionOptions(app, o);
    addCameraOptions(app, o);
    addSamplingOptions(app, o);
    addImageOptions(app, o);
    addRunOptions(app, o);
    // NaN and inf are refused for every floating-point flag (each message names its flag).
    cvomni::tools::requireFiniteFloats(app);
}

/** --out, --scene-file, --jpeg and --preset: the preset's values where no flag was given. */
void applyOutputAndPreset(const CLI::App& app, CliOptions& o)
{
    RenderSettings& s = o.s;
    if (s.out.empty())
        CV_Error(cv::Error::StsBadArg, "--out must name a folder (got an empty name)");
    if (!s.scene.file.empty() && s.scene.name == "room")
        s.scene.name = "file";
    if (app.count("--jpeg") && s.photometry.jpeg == 0)
        CV_Error(cv::Error::StsOutOfRange, "--jpeg must be a JPEG quality in 1..100 (got 0; leave it out for PNG)");
    if (o.preset == "realistic") {
        if (!app.count("--scene") && s.scene.file.empty()) s.scene.name = "room-photo";
        if (!app.count("--jpeg")) s.photometry.jpeg = 85;
        if (!app.count("--vignette")) s.photometry.vignette = 0.6;
        if (!app.count("--noise")) s.photometry.noise = 2.0;
        if (!app.count("--fov")) s.fov = 190;
        if (!app.count("--height")) s.height = (3 * s.width + 2) / 4;
        if (!app.count("--radius")) o.radius = 0.6 * s.height;
    } else if (app.count("--width") && !app.count("--height"))
        s.height = s.width;
    if (o.preset == "realistic" && !app.count("--radius"))
        s.radius = o.radius;
}

/** --affine, --seed, --radius, the motion's flags and --center. */
void applyGeometry(const CLI::App& app, CliOptions& o)
{
    RenderSettings& s = o.s;
    if (!o.affineStr.empty()) {
        s.affine = parseAffine(o.affineStr);
        if (s.model == "pinhole" || s.model == "equirect")
            CV_Error(cv::Error::StsBadArg, "--affine applies to the lens models, not to the pinhole and equirect views");
    }
    s.seed = o.seed;
    if (app.count("--radius")) {
        if (!(o.radius >= 1.0))
            CV_Error(cv::Error::StsOutOfRange, cv::format("--radius must be at least 1 pixel (got %g)", o.radius));
        s.radius = o.radius;
    }
    s.scene.seed = o.seed;
    s.motion.type = parseMotion(o.motion);
    s.motion.step = std::isnan(o.step) ? defaultStep(s.motion.type) : o.step;
    if (!std::isnan(o.step) && !std::isfinite(o.step))
        CV_Error(cv::Error::StsOutOfRange, "--step must be finite");
    if (!o.start.empty()) s.motion.start = parseVec3(o.start, "--start");
    if (!o.turntableCenter.empty()) s.motion.turntableCenter = parseVec3(o.turntableCenter, "--turntable-center");
    if (!o.centerStr.empty()) {
        const std::vector<double> c = cvomni::tools::parseVector(o.centerStr, "--center", 2, "CX,CY (pixels)");
        s.center = cv::Point2d(c[0], c[1]);
    }
}

/** --params, the model's and the rig's default field of view, and --marker. */
void applyLensAndMarkers(const CLI::App& app, CliOptions& o)
{
    RenderSettings& s = o.s;
    s.fovGiven = app.count("--fov") > 0;
    if (!o.paramsStr.empty())
        s.params = parseList(o.paramsStr, "--params");
    if (s.model == "equirect" && !app.count("--fov"))
        s.fov = 360;
    if (s.model == "pinhole" && !app.count("--fov"))
        s.fov = 90;
    if (!s.rig.empty() && !app.count("--fov") && rigDefaultFov(s.rig) > 0)
        s.fov = rigDefaultFov(s.rig);
    for (const auto& m : o.markers)
        s.scene.markers.push_back(parseMarker(m));
}

} // namespace

int main(int argc, char** argv)
{
    // SIGINT/SIGTERM/SIGHUP: remove the temporary of the file being written, keep the finished ones (complete:
    // each was renamed into place), and die of the signal. ground_truth.json is written last, so an interrupted
    // folder has none and a rerun with the same arguments starts cleanly.
    cvomni::interrupt::installHandlers();
    CliOptions o;
    CLI::App app{"omni_render: renders omnidirectional (fisheye, > 180 degrees) image sequences of a textured "
                 "scene with Embree, under the motions of Micusik and Pajdla (CVPR 2003, section 5), and writes "
                 "exact ground truth: images/%06d.png, depth/%06d.exr (float32 distance along the ray), "
                 "correspondences/%06d_%06d.txt (u1 v1 u2 v2 X Y Z) and ground_truth.json (camera in the "
                 "library's units, every frame's R_cw and t_cw: X_cam = R_cw X_world + t_cw)."};
    addOptions(app, o);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    try {
        applyOutputAndPreset(app, o);
        applyGeometry(app, o);
        applyLensAndMarkers(app, o);
        renderSequence(o.s);
    } catch (const cv::Exception& e) {
        std::fprintf(stderr, "\nomni_render: error: %s\n", e.err.c_str());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "\nomni_render: error: %s\n", e.what());
        return 2;
    }
    return 0;
}
