#include "render_camera.hpp"

#include <cmath>

namespace cvomni {
namespace render {

CameraModel parseCameraModel(const std::string& name)
{
    if (name == "division") return CameraModel::Division;
    if (name == "equidistant") return CameraModel::Equidistant;
    if (name == "pinhole") return CameraModel::Pinhole;
    if (name == "equirect") return CameraModel::Equirect;
    CV_Error(cv::Error::StsBadArg,
             "unknown camera model '" + name + "' (expected division, equidistant, pinhole or equirect)");
}

std::string cameraModelName(CameraModel model)
{
    switch (model) {
    case CameraModel::Division: return "division";
    case CameraModel::Equidistant: return "equidistant";
    case CameraModel::Pinhole: return "pinhole";
    case CameraModel::Equirect: return "equirect";
    case CameraModel::Lens: return "lens";
    }
    return "?";
}

RenderCamera::RenderCamera(CameraModel model, int width, int height, double fov, double radius, double b,
                           cv::Point2d center)
    : model_(model), width_(width), height_(height), fov_(fov), center_(center)
{
    if (width <= 0 || height <= 0)
        CV_Error(cv::Error::StsOutOfRange,
                 cv::format("image size must be positive (got %d x %d)", width, height));
    if (width > 32768 || height > 32768)
        CV_Error(cv::Error::StsOutOfRange,
                 cv::format("image size %d x %d is larger than 32768 x 32768", width, height));
    if (!(std::isfinite(fov) && fov > 0 && fov <= 360))
        CV_Error(cv::Error::StsOutOfRange, cv::format("fov must be in (0, 360] degrees (got %g)", fov));
    if (!(std::isfinite(center.x) && std::isfinite(center.y)))
        CV_Error(cv::Error::StsOutOfRange, "the image centre must be finite");
    switch (model) {
    case CameraModel::Equidistant:
        if (b != 0)
            CV_Error(cv::Error::StsBadArg,
                     cv::format("the equidistant model has b = 0 (got --b %g); use --model division", b));
        /* fall through */
    case CameraModel::Division:
        if (!(fov < 360))
            CV_Error(cv::Error::StsOutOfRange,
                     cv::format("a fisheye fov must be below 360 degrees (got %g)", fov));
        if (!(std::isfinite(radius) && radius > 0))
            CV_Error(cv::Error::StsOutOfRange,
                     cv::format("the view-field radius must be positive (got %g px)", radius));
        // a follows from fov and radius (theta(radius) = fov / 2); OmniCamera refuses a b that makes theta
        // non-monotonic inside the view field.
        lens_ = cv::omni::OmniCamera::fromFieldOfView(center, radius, fov, b);
        if (lens_.theta(radius) > CV_PI + 1e-12)
            CV_Error(cv::Error::StsOutOfRange, "the view field would reach past theta = 180 degrees");
        break;
    case CameraModel::Pinhole:
        if (!(fov < 180))
            CV_Error(cv::Error::StsOutOfRange,
                     cv::format("a pinhole camera needs fov < 180 degrees (got %g)", fov));
        focal_ = 0.5 * width / std::tan(0.5 * fov * CV_PI / 180.0);
        break;
    case CameraModel::Lens:
        CV_Error(cv::Error::StsBadArg, "a lens model's camera is made from its cv::omni::OmniCamera");
    case CameraModel::Equirect:
        lonSpan_ = fov * CV_PI / 180.0;
        latSpan_ = lonSpan_ * height / width;
        if (latSpan_ > CV_PI + 1e-9)
            CV_Error(cv::Error::StsOutOfRange,
                     cv::format("equirect: the vertical span fov * height / width = %g degrees exceeds 180; "
                                "use a wider image or a smaller fov", latSpan_ * 180.0 / CV_PI));
        break;
    }
}

RenderCamera::RenderCamera(const cv::omni::OmniCamera& lens)
    : model_(CameraModel::Lens), width_(lens.width), height_(lens.height), fov_(lens.fov), lens_(lens),
      center_(lens.center)
{
    if (width_ <= 0 || height_ <= 0)
        CV_Error(cv::Error::StsOutOfRange,
                 cv::format("the lens needs an image size (got %d x %d)", width_, height_));
    if (width_ > 32768 || height_ > 32768)
        CV_Error(cv::Error::StsOutOfRange,
                 cv::format("image size %d x %d is larger than 32768 x 32768", width_, height_));
    lens_.validate();
}

void RenderCamera::setAffine(const cv::Matx22d& A)
{
    if (!isFisheye())
        CV_Error(cv::Error::StsBadArg, "--affine applies to the lens models, not to the pinhole and equirect views");
    cv::omni::OmniCamera lens = lens_;
    lens.affine = A;
    try {
        lens.validate();
    } catch (const cv::Exception& e) {
        CV_Error(cv::Error::StsOutOfRange, "--affine: " + e.err);
    }
    lens_ = lens;
}

bool RenderCamera::inViewField(const cv::Point2d& p) const
{
    if (!(p.x >= 0 && p.y >= 0 && p.x <= width_ && p.y <= height_))
        return false;
    if (!isFisheye())
        return true;
    const cv::Point2d d = p - lens_.center;
    const cv::Matx22d& A = lens_.affine;
    return std::hypot(A(0, 0) * d.x + A(0, 1) * d.y, A(1, 0) * d.x + A(1, 1) * d.y) <= lens_.radius;
}

bool RenderCamera::pixelToRay(const cv::Point2d& p, cv::Vec3d& ray) const
{
    if (!inViewField(p))
        return false;
    switch (model_) {
    case CameraModel::Division:
    case CameraModel::Equidistant:
    case CameraModel::Lens:
        return lens_.pixelToRay(p, ray);
    case CameraModel::Pinhole: {
        const cv::Vec3d d((p.x - center_.x) / focal_, (p.y - center_.y) / focal_, 1.0);
        ray = d / cv::norm(d);
        return true;
    }
    case CameraModel::Equirect: {
        const double lon = (p.x / width_ - 0.5) * lonSpan_;
        const double lat = (p.y / height_ - 0.5) * latSpan_;
        ray = cv::Vec3d(std::cos(lat) * std::sin(lon), std::sin(lat), std::cos(lat) * std::cos(lon));
        return true;
    }
    }
    return false;
}

bool RenderCamera::rayToPixel(const cv::Vec3d& ray, cv::Point2d& p) const
{
    const double n = cv::norm(ray);
    if (!(std::isfinite(n) && n > 0))
        return false;
    cv::Point2d q;
    switch (model_) {
    case CameraModel::Division:
    case CameraModel::Equidistant:
    case CameraModel::Lens:
        if (!lens_.rayToPixel(ray, q))
            return false;
        break;
    case CameraModel::Pinhole:
        if (!(ray[2] > 0))
            return false;
        q = cv::Point2d(center_.x + focal_ * ray[0] / ray[2], center_.y + focal_ * ray[1] / ray[2]);
        break;
    case CameraModel::Equirect: {
        const double lon = std::atan2(ray[0], ray[2]);
        const double lat = std::asin(std::max(-1.0, std::min(1.0, ray[1] / n)));
        q = cv::Point2d((lon / lonSpan_ + 0.5) * width_, (lat / latSpan_ + 0.5) * height_);
        break;
    }
    }
    if (!inViewField(q))
        return false;
    p = q;
    return true;
}

nlohmann::json RenderCamera::toJson() const
{
    nlohmann::json j;
    j["model"] = isFisheye() ? lens_.model : cameraModelName(model_);
    j["width"] = width_;
    j["height"] = height_;
    j["fov_deg"] = fov_;
    if (isFisheye()) {
        j["params"] = lens_.lensParams();
        const bool paper = lens_.model == "division" || lens_.model == "equidistant";
        j["a"] = paper ? nlohmann::json(lens_.a) : nlohmann::json(nullptr);
        j["b"] = paper ? nlohmann::json(lens_.b) : nlohmann::json(nullptr);
        j["scale"] = paper ? nlohmann::json(lens_.scale) : nlohmann::json(nullptr);
        j["center"] = {lens_.center.x, lens_.center.y};
        j["radius"] = lens_.radius;
        const cv::Matx22d& A = lens_.affine;
        j["affine"] = {{A(0, 0), A(0, 1)}, {A(1, 0), A(1, 1)}};
    } else {
        j["a"] = nullptr;
        j["b"] = nullptr;
        j["scale"] = nullptr;
        j["center"] = {center_.x, center_.y};
        j["radius"] = nullptr;
        if (model_ == CameraModel::Pinhole)
            j["focal"] = focal_;
        else
            j["vertical_fov_deg"] = latSpan_ * 180.0 / CV_PI;
    }
    return j;
}

} // namespace render
} // namespace cvomni
