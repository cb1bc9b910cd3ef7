// The residuals of the bundle adjustments (bundleAdjustOmni, calibrateRig) for Ceres' automatic derivatives: the
// reprojection error of one observation through the paper's division lens or any lens model of lens/, and the
// field-of-view prior.
#ifndef OMNI_SRC_ADJUSTMENT_REPROJECTION_ERROR_HPP
#define OMNI_SRC_ADJUSTMENT_REPROJECTION_ERROR_HPP

#include "opencv2/omni/camera.hpp"

#include "../lens/lens_models.hpp"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <cmath>

namespace cv {
namespace omni {
namespace detail {

/** The residual (image of q - u) of the observation u of the direction q (camera frame) through the paper's lens
(a, b) = lens, centred on centre, in the view field's affine and scale: lens::DivisionLens::project. False where the
lens has no image of q. */
template <typename T>
inline bool paperLensResidual(const T* q, const T* lens, const T* centre, const Matx22d& Ainv, double scale,
                              const Point2d& u, T* res)
{
    lens::LensFrame<T> f;
    f.cx = centre[0];
    f.cy = centre[1];
    f.affineInv = Ainv;
    f.scale = scale;
    T pu, pv;
    if (!lens::DivisionLens::project(lens, f, q, pu, pv))
        return false;
    res[0] = pu - T(u.x);
    res[1] = pv - T(u.y);
    return true;
}

/** Reprojection error of one observation: camera rotation (angle-axis), optical centre C, homogeneous point
(X, W), lens (a, b), view-field centre. The point seen from the camera lies along R (X - C W). False where the lens has
no image of it. */
struct ReprojectionError {
    ReprojectionError(const Point2d& u, const Matx22d& Ainv, double scale) : u_(u), Ainv_(Ainv), scale_(scale) {}

    template <typename T>
    bool operator()(const T* rot, const T* C, const T* X, const T* lens, const T* centre, T* res) const
    {
        const T p[3] = {X[0] - C[0] * X[3], X[1] - C[1] * X[3], X[2] - C[2] * X[3]};
        T q[3];
        ceres::AngleAxisRotatePoint(rot, p, q);
        return paperLensResidual(q, lens, centre, Ainv_, scale_, u_, res);
    }

    Point2d u_;
    Matx22d Ainv_;
    double scale_;
};

/** ReprojectionError with the view-field centre held: a constant of the cost, not a parameter block, so that the
automatic derivatives carry two numbers fewer. */
struct HeldCentreReprojectionError {
    HeldCentreReprojectionError(const Point2d& u, const Matx22d& Ainv, double scale, const Point2d& centre)
        : e_(u, Ainv, scale), centre_(centre)
    {
    }

    template <typename T>
    bool operator()(const T* rot, const T* C, const T* X, const T* lens, T* res) const
    {
        const T centre[2] = {T(centre_.x), T(centre_.y)};
        return e_(rot, C, X, lens, centre, res);
    }

    ReprojectionError e_;
    Point2d centre_;
};

/** The field-of-view prior: (2 theta(R) - fov) / sigma in degrees, theta of lens::DivisionLens. */
struct FovPriorError {
    FovPriorError(double R, double fovDeg, double sigmaDeg) : R_(R), fov_(fovDeg), sigma_(sigmaDeg) {}

    template <typename T>
    bool operator()(const T* lens, T* res) const
    {
        const T theta = lens::DivisionLens::theta(T(R_), lens[0], lens[1]);
        res[0] = (T(2.0 * 180.0 / CV_PI) * theta - T(fov_)) / T(sigma_);
        return true;
    }

    double R_, fov_, sigma_;
};

/** The residual (image of q - u) of the observation u of the direction q (camera frame) through the lens model M with
parameters lens, in the image frame of fd's size. False where the lens has no image of q. */
template <class M, typename T>
inline bool modelLensResidual(const T* q, const T* lens, const lens::LensFrame<double>& fd, const Point2d& u, T* res)
{
    lens::LensFrame<T> f;
    f.width = fd.width;
    f.height = fd.height;
    T pu, pv;
    if (!M::project(lens, f, q, pu, pv))
        return false;
    res[0] = pu - T(u.x);
    res[1] = pv - T(u.y);
    return true;
}

/** Reprojection error of one observation through a lens model M other than the paper's (the types of lens/): its parameters
are one block (the principal point among them), the frame carries the image size. */
template <class M>
struct ModelReprojectionError {
    ModelReprojectionError(const Point2d& u, const lens::LensFrame<double>& f) : u_(u), f_(f) {}

    template <typename T>
    bool operator()(const T* rot, const T* C, const T* X, const T* lens, T* res) const
    {
        const T p[3] = {X[0] - C[0] * X[3], X[1] - C[1] * X[3], X[2] - C[2] * X[3]};
        T q[3];
        ceres::AngleAxisRotatePoint(rot, p, q);
        return modelLensResidual<M>(q, lens, f_, u_, res);
    }
    // For the dynamic (variable-size) parameter block of ocam.
    template <typename T>
    bool operator()(T const* const* b, T* res) const
    {
        return (*this)(b[0], b[1], b[2], b[3], res);
    }

    Point2d u_;
    lens::LensFrame<double> f_;
};

/** The field-of-view prior of a model other than the paper's: (2 mean theta over the view field's rim - fov) / sigma
in degrees, theta of kRimPoints pixels of the rim. */
template <class M>
struct ModelFovPriorError {
    static constexpr int kRimPoints = 16;
    ModelFovPriorError(const OmniCamera& c, double fovDeg, double sigmaDeg) : fov_(fovDeg), sigma_(sigmaDeg)
    {
        const Matx22d inv = c.affine.inv();
        for (int k = 0; k < kRimPoints; ++k) {
            const double phi = 2 * CV_PI * k / kRimPoints, x = c.radius * std::cos(phi), y = c.radius * std::sin(phi);
            rim_[k] = c.center + Point2d(inv(0, 0) * x + inv(0, 1) * y, inv(1, 0) * x + inv(1, 1) * y);
        }
        f_.width = c.width;
        f_.height = c.height;
    }

    template <typename T>
    bool operator()(const T* lens, T* res) const
    {
        using std::atan2;
        using std::sqrt;
        lens::LensFrame<T> f;
        f.width = f_.width;
        f.height = f_.height;
        T sum = T(0);
        for (const Point2d& px : rim_) {
            T r[3];
            if (!M::unproject(lens, f, T(px.x), T(px.y), r))
                return false;
            sum += atan2(sqrt(r[0] * r[0] + r[1] * r[1]), r[2]);
        }
        res[0] = (T(2.0 * 180.0 / CV_PI / kRimPoints) * sum - T(fov_)) / T(sigma_);
        return true;
    }
    template <typename T>
    bool operator()(T const* const* b, T* res) const
    {
        return (*this)(b[0], res);
    }

    Point2d rim_[kRimPoints];
    lens::LensFrame<double> f_;
    double fov_, sigma_;
};

/** The cost of the reprojection error E<M> of one observation u through the lens model M, whose parameter blocks are
of the sizes Blocks... and then the lens: fixed-size blocks, or dynamic ones for a model of variable size (ocam,
kNumParams 0), its lens block numParams long. */
template <template <class> class E, class M, int... Blocks>
inline ceres::CostFunction* modelCostOf(int numParams, const Point2d& u, const lens::LensFrame<double>& fr)
{
    if constexpr (M::kNumParams > 0) {
        return new ceres::AutoDiffCostFunction<E<M>, 2, Blocks..., M::kNumParams>(new E<M>(u, fr));
    } else {
        auto* c = new ceres::DynamicAutoDiffCostFunction<E<M>, 8>(new E<M>(u, fr));
        for (int b : {Blocks..., numParams})
            c->AddParameterBlock(b);
        c->SetNumResiduals(2);
        return c;
    }
}

// The cost functions of a model other than the paper's, by its type (fixed-size blocks, or dynamic for ocam).
inline ceres::CostFunction* modelReprojectionCost(lens::ModelId model, int numParams, const Point2d& u,
                                                  const lens::LensFrame<double>& fr)
{
    return lens::visitModel(model, [&](auto m) -> ceres::CostFunction* {
        return modelCostOf<ModelReprojectionError, decltype(m), 3, 3, 4>(numParams, u, fr);
    });
}

inline ceres::CostFunction* modelFovPriorCost(lens::ModelId model, int numParams, const OmniCamera& cam0, double fovDeg,
                                              double sigmaDeg)
{
    return lens::visitModel(model, [&](auto m) -> ceres::CostFunction* {
        using M = decltype(m);
        auto* f = new ModelFovPriorError<M>(cam0, fovDeg, sigmaDeg);
        if constexpr (M::kNumParams > 0) {
            return new ceres::AutoDiffCostFunction<ModelFovPriorError<M>, 1, M::kNumParams>(f);
        } else {
            auto* c = new ceres::DynamicAutoDiffCostFunction<ModelFovPriorError<M>, 8>(f);
            c->AddParameterBlock(numParams);
            c->SetNumResiduals(1);
            return c;
        }
    });
}

/** The direction of a homogeneous world point (X, W) in a camera of a rig: X_rig = R_f (X - C_f W) (the rig's pose in
frame f, angle-axis and centre), then X_cam = R_c (X_rig - C_c W) (the camera's pose in the rig). */
template <typename T>
inline void rigToCamera(const T* rotF, const T* CF, const T* rotC, const T* CC, const T* X, T* q)
{
    const T p[3] = {X[0] - CF[0] * X[3], X[1] - CF[1] * X[3], X[2] - CF[2] * X[3]};
    T r[3];
    ceres::AngleAxisRotatePoint(rotF, p, r);
    const T s[3] = {r[0] - CC[0] * X[3], r[1] - CC[1] * X[3], r[2] - CC[2] * X[3]};
    ceres::AngleAxisRotatePoint(rotC, s, q);
}

/** Reprojection error of one observation of a camera of a rig, the paper's lens (a, b) and view-field centre. */
struct RigReprojectionError {
    RigReprojectionError(const Point2d& u, const Matx22d& Ainv, double scale) : u_(u), Ainv_(Ainv), scale_(scale) {}

    template <typename T>
    bool operator()(const T* rotF, const T* CF, const T* rotC, const T* CC, const T* X, const T* lens,
                    const T* centre, T* res) const
    {
        T q[3];
        rigToCamera(rotF, CF, rotC, CC, X, q);
        return paperLensResidual(q, lens, centre, Ainv_, scale_, u_, res);
    }

    Point2d u_;
    Matx22d Ainv_;
    double scale_;
};

/** Reprojection error of one observation of a camera of a rig through a lens model M other than the paper's. */
template <class M>
struct RigModelReprojectionError {
    RigModelReprojectionError(const Point2d& u, const lens::LensFrame<double>& f) : u_(u), f_(f) {}

    template <typename T>
    bool operator()(const T* rotF, const T* CF, const T* rotC, const T* CC, const T* X, const T* lens, T* res) const
    {
        T q[3];
        rigToCamera(rotF, CF, rotC, CC, X, q);
        return modelLensResidual<M>(q, lens, f_, u_, res);
    }
    template <typename T>
    bool operator()(T const* const* b, T* res) const
    {
        return (*this)(b[0], b[1], b[2], b[3], b[4], b[5], res);
    }

    Point2d u_;
    lens::LensFrame<double> f_;
};

/** The cost of RigModelReprojectionError for the model (fixed-size blocks, or dynamic for ocam). */
inline ceres::CostFunction* rigModelReprojectionCost(lens::ModelId model, int numParams, const Point2d& u,
                                                     const lens::LensFrame<double>& fr)
{
    return lens::visitModel(model, [&](auto m) -> ceres::CostFunction* {
        return modelCostOf<RigModelReprojectionError, decltype(m), 3, 3, 3, 3, 4>(numParams, u, fr);
    });
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
