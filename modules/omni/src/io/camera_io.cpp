// readCamera / writeCamera: a file's LensRecord to an OmniCamera (fromModel) and back, converting the lens with
// convertCamera when the format does not hold the camera's model. The error writeCamera reports is measured on
// what the file holds: the written text is read back and its rays are compared with the camera's over the view
// field, up to the angle the format's tool maps.
#include "opencv2/omni/io.hpp"
#include "opencv2/omni/lens.hpp"

#include "camera_format.hpp"
#include "safe_output.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

namespace cv {
namespace omni {
namespace {

std::string readWholeFile(const std::string& path)
{
    std::ifstream f(path, std::ios::binary);
    if (!f)
        CV_Error(Error::StsError, "'" + path + "': cannot open the file");
    std::ostringstream s;
    s << f.rdbuf();
    if (f.bad())
        CV_Error(Error::StsError, "'" + path + "': cannot read the file");
    return s.str();
}

/** The camera of a record; errors name the file. */
OmniCamera cameraOf(const io::LensRecord& r, const std::string& path)
{
    try {
        if (r.hasViewField && (r.model == "division" || r.model == "equidistant")) {
            OmniCamera cam(r.params.at(0), r.model == "division" ? r.params.at(1) : 0.0, r.center, r.radius,
                           r.fovDeg, r.scale);
            cam.affine = r.affine;
            cam.model = r.model;
            cam.params = r.params;
            cam.width = r.width;
            cam.height = r.height;
            cam.validate();
            return cam;
        }
        OmniCamera cam = r.hasViewField ? OmniCamera::fromModel(r.model, r.params, r.width, r.height, r.radius)
                                        : OmniCamera::fromModel(r.model, r.params, r.width, r.height);
        if (r.hasViewField) {
            cam.center = r.center;
            cam.affine = r.affine;
            cam.fov = r.fovDeg;
            cam.validate();
        }
        return cam;
    } catch (const cv::Exception& e) {
        io::fileError(path, "", e.err);
    }
}

io::LensRecord recordOf(const OmniCamera& cam)
{
    io::LensRecord r;
    r.model = cam.model;
    r.params = cam.params;
    if (r.model == "division")
        r.params = {cam.a, cam.b};
    else if (r.model == "equidistant")
        r.params = {cam.a};
    r.width = cam.width;
    r.height = cam.height;
    r.hasViewField = true;
    r.center = cam.center;
    r.radius = cam.radius;
    r.fovDeg = cam.fov;
    r.scale = cam.scale;
    r.affine = cam.affine;
    return r;
}

std::string chooseModel(const io::CameraFormat& f, const OmniCamera& camera, const std::string& model,
                        const std::string& caller)
{
    const bool any = f.models.empty();
    auto holds = [&](const std::string& m) { return any || std::find(f.models.begin(), f.models.end(), m) != f.models.end(); };
    if (!model.empty()) {
        if (!holds(model)) {
            std::string names;
            for (const std::string& m : f.models)
                names += (names.empty() ? "" : ", ") + m;
            CV_Error(Error::StsBadArg, caller + ": format '" + f.name + "' does not hold the model '" + model +
                                           "' (it holds " + names + ")");
        }
        return model;
    }
    return holds(camera.model) ? camera.model : f.models.front();
}

/** Pixels of a polar grid over a camera's view field (the rim included) and their rays. */
void viewFieldRays(const OmniCamera& a, std::vector<Point2d>& pts, Mat& rays, Mat& mask)
{
    const Matx22d Ainv = a.affine.inv();
    const int rings = 60, perRing = 180;
    for (int i = 1; i <= rings; ++i) {
        const double rho = a.radius * (1.0 - 1e-9) * i / rings;
        for (int k = 0; k < perRing; ++k) {
            const double phi = 2 * CV_PI * (k + 0.5 * (i % 2)) / perRing;
            const Vec2d x = Ainv * Vec2d(rho * std::cos(phi), rho * std::sin(phi));
            pts.emplace_back(a.center.x + x[0], a.center.y + x[1]);
        }
    }
    pts.push_back(a.center);
    a.pixelsToRays(pts, rays, mask);
}

/** The largest angle (degrees) between a ray of the camera's view field and the optical axis. */
double viewFieldHalfAngleDeg(const OmniCamera& a)
{
    std::vector<Point2d> pts;
    Mat rays, mask;
    viewFieldRays(a, pts, rays, mask);
    double worst = 0;
    for (int i = 0; i < rays.rows; ++i)
        if (mask.at<uchar>(i))
            worst = std::max(worst, std::acos(std::max(-1.0, std::min(1.0, rays.at<double>(i, 2)))));
    return worst * 180.0 / CV_PI;
}

/** Largest angle (degrees) between the rays of a and b over a's view field, at pixels whose ray (under a) is at
most maxThetaDeg from the optical axis. */
double maxRayAngleDeg(const OmniCamera& a, const OmniCamera& b, double maxThetaDeg)
{
    std::vector<Point2d> pts;
    Mat ra, rb, ma, mb;
    viewFieldRays(a, pts, ra, ma);
    b.pixelsToRays(pts, rb, mb);
    const double cosMax = std::cos(maxThetaDeg * CV_PI / 180.0);
    double worst = 0;
    for (int i = 0; i < ra.rows; ++i) {
        if (!ma.at<uchar>(i))
            continue;
        const Vec3d u(ra.ptr<double>(i));
        if (u[2] < cosMax - 1e-12)
            continue;
        if (!mb.at<uchar>(i))
            return 180.0;  // the file has no ray where the camera has one
        const Vec3d v(rb.ptr<double>(i));
        const double ang = std::atan2(norm(u.cross(v)), u.dot(v)) * 180.0 / CV_PI;
        worst = std::max(worst, ang);
    }
    return worst;
}

std::string join(const std::vector<std::string>& names)
{
    std::string s;
    for (const std::string& n : names)
        s += (s.empty() ? "" : ", ") + n;
    return s;
}

/** The camera as the record written into format f: its lens converted to the model written (chooseModel). */
io::LensRecord recordIn(const io::CameraFormat& f, const OmniCamera& camera, const std::string& model,
                        const std::string& caller)
{
    camera.validate();
    if (f.name != "cvomni" && (camera.width <= 0 || camera.height <= 0))
        CV_Error(Error::StsBadArg, caller + ": format '" + f.name +
                                       "' needs the image size (the camera's width and height are not set)");
    const std::string target = chooseModel(f, camera, model, caller);
    OmniCamera out = camera;
    if (target != camera.model)
        convertCamera(camera, target, out);
    return recordOf(out);
}

/** What a file holds of a camera, given the record read back from its text: the error over the view field up to the
angle the format's tool maps. */
CameraExport measureWritten(const io::CameraFormat& f, const OmniCamera& camera, const std::string& target,
                            const io::LensRecord& back, const std::string& path)
{
    OmniCamera written;
    try {
        written = back.hasViewField
                      ? cameraOf(back, path)
                      : OmniCamera::fromModel(back.model, back.params, back.width, back.height, camera.radius);
    } catch (const cv::Exception&) {
        written = cameraOf(back, path);
    }
    written.center = camera.center;
    written.radius = camera.radius;
    written.affine = camera.affine;
    CameraExport e;
    e.format = f.name;
    e.model = target;
    e.heldAngleDeg = std::min(f.heldAngleDeg(back), viewFieldHalfAngleDeg(camera));
    e.maxAngularErrorDeg = camera.model == written.model && camera.params == written.params
                               ? 0.0
                               : maxRayAngleDeg(camera, written, e.heldAngleDeg);
    return e;
}

} // namespace

std::vector<std::string> cameraFileFormats()
{
    std::vector<std::string> names;
    for (const io::CameraFormat& f : io::cameraFormats())
        names.push_back(f.name);
    return names;
}

std::vector<std::string> cameraFileFormatModels(const std::string& format)
{
    const io::CameraFormat& f = io::cameraFormat(format);
    return f.models.empty() ? lensModelNames() : f.models;
}

OmniCamera readCamera(const std::string& path, const std::string& format, int index)
{
    const std::string text = readWholeFile(path);
    const io::CameraFormat& f = format.empty() ? io::detectCameraFormat(text, path) : io::cameraFormat(format);
    const std::vector<io::LensRecord> cams = f.read(text, path);
    if (index < 0 || index >= static_cast<int>(cams.size()))
        io::fileError(path, "", "camera index " + std::to_string(index) + " is past the file's " +
                                    std::to_string(cams.size()) + " camera(s)");
    return cameraOf(cams[index], path);
}

double writeCamera(const OmniCamera& camera, const std::string& path, const std::string& format,
                   const std::string& model, CameraExport* report)
{
    const io::CameraFormat& f = io::cameraFormat(format);
    io::LensRecord r = recordIn(f, camera, model, "writeCamera");
    {
        const size_t slash = path.find_last_of('/');
        std::string stem = slash == std::string::npos ? path : path.substr(slash + 1);
        stem = stem.substr(0, stem.find('.'));
        r.name = stem.empty() ? "cam0" : stem;
    }
    const std::string text = f.write(r);
    // What the file holds, read back as its tool would.
    const std::vector<io::LensRecord> back = f.read(text, path);
    CV_Assert(!back.empty());
    const CameraExport e = measureWritten(f, camera, r.model, back[0], path);
    cvomni::tools::writeFileAtomically(path, text); // the tools' one writer: a regular target only, O_EXCL temporary, fsync
    if (report)
        *report = e;
    return e.maxAngularErrorDeg;
}

std::vector<std::string> rigFileFormats()
{
    std::vector<std::string> names;
    for (const io::CameraFormat& f : io::cameraFormats())
        if (f.readRig)
            names.push_back(f.name);
    return names;
}

std::vector<RigCameraCalibration> readRig(const std::string& path, const std::string& format)
{
    const std::string text = readWholeFile(path);
    const io::CameraFormat& f = format.empty() ? io::detectCameraFormat(text, path) : io::cameraFormat(format);
    if (!f.readRig)
        io::fileError(path, "", "format '" + f.name + "' holds one camera and no pose in a rig (the rig formats: " +
                                    join(rigFileFormats()) + "); read its camera with readCamera");
    std::vector<RigCameraCalibration> rig;
    for (const io::RigRecord& r : f.readRig(text, path)) {
        RigCameraCalibration c;
        c.name = r.lens.name.empty() ? "cam" + std::to_string(rig.size()) : r.lens.name;
        c.camera = cameraOf(r.lens, path);
        c.R_cr = r.R_cr;
        c.t_cr = r.t_cr;
        c.extrinsicKnown = r.extrinsicKnown;
        const double unknown = std::numeric_limits<double>::infinity();
        c.fovStdDev = r.hasStatistics ? r.fovStdDev : unknown;
        c.rayAngleStdDev = r.hasStatistics ? r.rayAngleStdDev : unknown;
        c.rotationStdDev = r.hasStatistics ? r.rotationStdDev : unknown;
        c.translationDirectionStdDev = r.hasStatistics ? r.translationDirectionStdDev : unknown;
        c.numInliers = r.numInliers;
        c.finalRms = r.finalRms;
        rig.push_back(c);
    }
    return rig;
}

std::vector<CameraExport> writeRig(const std::vector<RigCameraCalibration>& rig, const std::string& path,
                                   const std::string& format, const std::string& model)
{
    const io::CameraFormat& f = io::cameraFormat(format);
    if (!f.writeRig)
        CV_Error(Error::StsBadArg, "writeRig: format '" + f.name + "' holds one camera and no pose in a rig (the rig "
                                   "formats: " + join(rigFileFormats()) + "); write each camera with writeCamera");
    if (rig.empty())
        CV_Error(Error::StsBadArg, "writeRig: the rig has no camera");
    std::vector<io::RigRecord> records;
    for (size_t i = 0; i < rig.size(); ++i) {
        const RigCameraCalibration& c = rig[i];
        const std::string who = "writeRig: camera " + std::to_string(i) + " ('" + c.name + "')";
        if (f.name != "cvomni" && !c.extrinsicKnown)
            CV_Error(Error::StsBadArg, who + ": its pose in the rig is unknown (extrinsicKnown is false); format '" +
                                           f.name + "' needs every camera's pose (cvomni's own rig file holds it)");
        try {
            io::checkRotation(c.R_cr, "R_cr", "writeRig");
        } catch (const cv::Exception&) {
            CV_Error(Error::StsBadArg, who + ": R_cr is not a rotation (orthonormal, determinant +1, finite)");
        }
        if (!std::isfinite(c.t_cr[0]) || !std::isfinite(c.t_cr[1]) || !std::isfinite(c.t_cr[2]))
            CV_Error(Error::StsBadArg, who + ": t_cr is not finite");
        try {
            c.camera.validate();
        } catch (const cv::Exception& e) {
            CV_Error(e.code, who + ": " + e.err);
        }
        io::RigRecord r;
        r.lens = recordIn(f, c.camera, model, who);
        r.lens.name = c.name;
        r.R_cr = c.R_cr;
        r.t_cr = c.t_cr;
        r.extrinsicKnown = c.extrinsicKnown;
        r.hasStatistics = c.numInliers > 0;
        r.fovStdDev = c.fovStdDev;
        r.rayAngleStdDev = c.rayAngleStdDev;
        r.rotationStdDev = c.rotationStdDev;
        r.translationDirectionStdDev = c.translationDirectionStdDev;
        r.numInliers = c.numInliers;
        r.finalRms = c.finalRms;
        records.push_back(r);
    }
    const std::string text = f.writeRig(records);
    const std::vector<io::RigRecord> back = f.readRig(text, path);
    CV_Assert(back.size() == rig.size());
    std::vector<CameraExport> exports;
    for (size_t i = 0; i < rig.size(); ++i)
        exports.push_back(measureWritten(f, rig[i].camera, records[i].lens.model, back[i].lens, path));
    cvomni::tools::writeFileAtomically(path, text);
    return exports;
}

} // namespace omni
} // namespace cv
