// The lens as a block of parameters of the bundle adjustments: which parameters of a model are held, the ranges the
// others stay in, the exact field-of-view constraint of the division lens, and the camera a block describes.
#ifndef OMNI_SRC_ADJUSTMENT_LENS_BLOCK_HPP
#define OMNI_SRC_ADJUSTMENT_LENS_BLOCK_HPP

#include "opencv2/omni/bundle_adjustment.hpp"
#include "opencv2/omni/camera.hpp"

#include "../lens/lens_models.hpp"

#include <ceres/ceres.h>

#include <cmath>
#include <memory>
#include <vector>

namespace cv {
namespace omni {
namespace detail {

/** The parameters of a model the adjustment holds: the principal point unless it is refined, mei's skew, ocam's
coefficient count, its shear and its world2cam polynomial (which the projection does not use). */
std::vector<int> heldModelParams(lens::ModelId id, const std::vector<double>& p, bool refineCentre);

/** A range a model's parameter must stay in (the ranges its checkParams accepts). */
struct ParamBound {
    int index;
    double lo, hi;
};

/** The ranges of a model's parameters while the adjustment moves them (Ceres projects every step onto them): positive
focal lengths, ds's xi in (-1, 1) and alpha in [0, 1), eucm's alpha in [0, 1) and beta > 0, mei's xi >= 0,
radial_poly's k1 and aspect ratio positive. Without them a weakly determined direction (ds's xi, alpha and focal
length trade against each other over a wide field) walks out of the model. */
std::vector<ParamBound> modelParamBounds(lens::ModelId id);

/** The hard field-of-view constraint: the lens (a, b) moves on the line of the paper's one-parameter model
(lens::DivisionLens::aOfViewAngle), with one degree of freedom along (da/db, 1) (aOfViewAngleRate). */
class FixedFovManifold : public ceres::Manifold {
public:
    FixedFovManifold(double R, double thetaM)
    {
        const double dx = lens::DivisionLens::aOfViewAngleRate(R, thetaM), dy = 1.0, n = std::sqrt(dx * dx + dy * dy);
        dir_[0] = dx / n;
        dir_[1] = dy / n;
    }
    int AmbientSize() const override { return 2; }
    int TangentSize() const override { return 1; }
    bool Plus(const double* x, const double* delta, double* xPlusDelta) const override
    {
        xPlusDelta[0] = x[0] + delta[0] * dir_[0];
        xPlusDelta[1] = x[1] + delta[0] * dir_[1];
        return true;
    }
    bool PlusJacobian(const double*, double* jacobian) const override
    {
        jacobian[0] = dir_[0];
        jacobian[1] = dir_[1];
        return true;
    }
    bool Minus(const double* y, const double* x, double* yMinusX) const override
    {
        yMinusX[0] = (y[0] - x[0]) * dir_[0] + (y[1] - x[1]) * dir_[1];
        return true;
    }
    bool MinusJacobian(const double*, double* jacobian) const override
    {
        jacobian[0] = dir_[0];
        jacobian[1] = dir_[1];
        return true;
    }

private:
    double dir_[2];
};

/** The one validity rule of the paper's lens over the view field (lens::DivisionLens::validOverField) as a residual
block of the lens (a, b): its residual is 0 (no cost, no information), and its evaluation fails where (a, b) is no lens
over the view field of radius R (model units), so that Ceres rejects every step that leaves the rule. */
class PaperLensValidity : public ceres::SizedCostFunction<1, 2> {
public:
    explicit PaperLensValidity(double R) : R_(R) {}
    bool Evaluate(double const* const* p, double* residuals, double** jacobians) const override
    {
        if (!lens::DivisionLens::validOverField(p[0][0], p[0][1], R_))
            return false;
        residuals[0] = 0;
        if (jacobians && jacobians[0])
            jacobians[0][0] = jacobians[0][1] = 0;
        return true;
    }

private:
    double R_;
};

/** The lens of one camera as parameters of an adjustment: the paper's (a, b) with the view-field centre, or the
parameters of another model (its principal point among them). The arrays are the caller's; constrainLens fills the
rest. */
struct LensBlock {
    bool paper = true;
    lens::ModelId model = lens::ModelId::Division;
    double* ab = nullptr;              //!< the paper's lens (a, b)
    double* centre = nullptr;          //!< the paper's view-field centre
    std::vector<double>* params = nullptr; //!< another model's parameters
    std::unique_ptr<ceres::Manifold> manifold; //!< the held parameters, or the exact field of view
    ceres::ResidualBlockId prior = nullptr;    //!< the soft field-of-view prior's residual, when added
    int freeParams = 0;                //!< the lens parameters the adjustment moves (the centre not counted)
    double* data() const { return paper ? ab : params->data(); }
};

/** Sets up the lens block of a problem whose residuals are added: held (refineLens false), the paper's lens on the
line of an exact field of view (fovPriorSigma < 0), the soft prior added (fovPriorSigma > 0), the ranges of the model's
parameters (the paper's lens: its validity rule, PaperLensValidity), the paper's centre held unless refineCenter. cam0 gives the view field (its radius / scale: the paper's R).
*/
void constrainLens(ceres::Problem& problem, LensBlock& lb, const OmniCamera& cam0, const BundleOptions& params);

/** The camera of a lens block: cam0's view field with the block's lens (fov: the lens's view angle, at the rim). */
OmniCamera cameraOfLens(const OmniCamera& cam0, bool paper, const double* ab, const double* centre,
                        const std::vector<double>& params);

} // namespace detail
} // namespace omni
} // namespace cv

#endif
