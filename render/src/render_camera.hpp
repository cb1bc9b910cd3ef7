// The cameras omni_render can render through: the division-model fisheye and its equidistant special case
// (both cv::omni::OmniCamera, the one definition of the lens), and two render-only models, a pinhole and an
// equirectangular panorama, so that undistorted views can be checked against direct renders.
#ifndef CVOMNI_RENDER_CAMERA_HPP
#define CVOMNI_RENDER_CAMERA_HPP

#include <opencv2/omni/camera.hpp>

#include <nlohmann/json.hpp>

#include <string>

namespace cvomni {
namespace render {

enum class CameraModel { Division, Equidistant, Pinhole, Equirect, Lens };

CameraModel parseCameraModel(const std::string& name); //!< throws cv::Exception on an unknown name
std::string cameraModelName(CameraModel model);

/** @brief An image-forming model: pixel (u, v) (origin at the top-left corner of the top-left pixel, pixel
centres at +0.5) <-> unit ray in the camera frame (x right, y down, z the optical axis).

- Division / Equidistant: cv::omni::OmniCamera::fromFieldOfView(center, radius, fov, b); a pixel has a ray
  when it lies inside the view-field circle |affine (u - center)| <= radius.
- Pinhole: focal f = (width / 2) / tan(fov / 2), fov the horizontal angle, principal point the centre.
- Equirect: longitude (u / width - 1/2) fov, latitude (v / height - 1/2) fov height / width (both in
  radians), ray (cos lat sin lon, sin lat, cos lat cos lon). */
class RenderCamera {
public:
    /** @param fov degrees: full angle at radius (fisheye), horizontal angle (pinhole, equirect).
    @param radius view-field radius in pixels (fisheye only). @param b division parameter (division only).
    Throws cv::Exception with a clear message on nonsensical parameters. */
    RenderCamera(CameraModel model, int width, int height, double fov, double radius, double b,
                 cv::Point2d center);
    /** A camera of any lens model of cv::omni (kb, ds, eucm, mei, ocam, radial_poly, or division and equidistant
    with their view field): it renders through lens.pixelToRay inside lens's view field and the image
    (lens.width x lens.height). Throws cv::Exception when the lens is not valid or has no image size. */
    explicit RenderCamera(const cv::omni::OmniCamera& lens);

    CameraModel model() const { return model_; }
    int width() const { return width_; }
    int height() const { return height_; }
    double fov() const { return fov_; }
    bool isFisheye() const
    {
        return model_ == CameraModel::Division || model_ == CameraModel::Equidistant || model_ == CameraModel::Lens;
    }
    const cv::omni::OmniCamera& lens() const { return lens_; } //!< valid for the fisheye models only
    double focal() const { return focal_; }                     //!< pinhole only

    /** Sets the fisheye's affine A (OmniCamera::affine: A (u - center) maps the view-field ellipse to the
    circle of the radius). Throws cv::Exception for a non-fisheye model or an A that OmniCamera refuses
    (not finite, singular values outside [1e-3, 1e3]). */
    void setAffine(const cv::Matx22d& A);

    /** Ray of an image point; false where the image has no ray (outside the view field or the image). */
    bool pixelToRay(const cv::Point2d& pixel, cv::Vec3d& ray) const;
    /** Pixel of a ray; false where the ray is not imaged inside the view field and the image. */
    bool rayToPixel(const cv::Vec3d& ray, cv::Point2d& pixel) const;
    /** True where a point lies in the image rectangle and, for the fisheye, inside the view-field circle. */
    bool inViewField(const cv::Point2d& pixel) const;

    /** The "camera" object of ground_truth.json (architecture.md). */
    nlohmann::json toJson() const;

private:
    CameraModel model_;
    int width_, height_;
    double fov_;
    cv::omni::OmniCamera lens_;
    double focal_ = 0;
    cv::Point2d center_;
    double lonSpan_ = 0, latSpan_ = 0;
};

} // namespace render
} // namespace cvomni

#endif
