// The lens as a block of parameters of the bundle adjustments (lens_block.hpp).
#include "lens_block.hpp"

#include "reprojection_error.hpp"

#include "../division_model.hpp"

#include <algorithm>
#include <limits>

namespace cv {
namespace omni {
namespace detail {

std::vector<int> heldModelParams(lens::ModelId id, const std::vector<double>& p, bool refineCentre)
{
    std::vector<int> held;
    switch (id) {
    case lens::ModelId::KannalaBrandt:
    case lens::ModelId::DoubleSphere:
    case lens::ModelId::Eucm:
        if (!refineCentre)
            held = {2, 3};
        break;
    case lens::ModelId::Mei:
        held = {3};
        if (!refineCentre)
            held.insert(held.end(), {4, 5});
        break;
    case lens::ModelId::Ocam: {
        held = {3, 4, 5};
        if (!refineCentre)
            held.insert(held.end(), {0, 1});
        for (int k = 6 + static_cast<int>(p[5]); k < static_cast<int>(p.size()); ++k)
            held.push_back(k);
        break;
    }
    case lens::ModelId::RadialPoly:
        if (!refineCentre)
            held = {4, 5};
        break;
    default:
        break;
    }
    std::sort(held.begin(), held.end());
    return held;
}

std::vector<ParamBound> modelParamBounds(lens::ModelId id)
{
    const double eps = 1e-6, big = std::numeric_limits<double>::max();
    switch (id) {
    case lens::ModelId::KannalaBrandt: return {{0, eps, big}, {1, eps, big}};
    case lens::ModelId::DoubleSphere: return {{0, eps, big}, {1, eps, big}, {4, -1 + eps, 1 - eps}, {5, 0, 1 - eps}};
    case lens::ModelId::Eucm: return {{0, eps, big}, {1, eps, big}, {4, 0, 1 - eps}, {5, eps, big}};
    case lens::ModelId::Mei: return {{0, 0, big}, {1, eps, big}, {2, eps, big}};
    case lens::ModelId::RadialPoly: return {{0, eps, big}, {6, eps, big}};
    default: return {};
    }
}


void constrainLens(ceres::Problem& problem, LensBlock& lb, const OmniCamera& cam0, const BundleOptions& params)
{
    const double Rrim = cam0.radius / cam0.scale;
    if (!lb.paper) {
        // A model with its own principal point: its parameters are one block, some of them held.
        std::vector<double>& p = *lb.params;
        double* block = p.data();
        const int n = static_cast<int>(p.size());
        const std::vector<int> held = heldModelParams(lb.model, p, params.refineCenter);
        if (!params.refineLens || static_cast<int>(held.size()) >= n) {
            problem.SetParameterBlockConstant(block);
            lb.freeParams = 0;
        } else {
            lb.freeParams = n - static_cast<int>(held.size());
            if (!held.empty()) {
                lb.manifold.reset(new ceres::SubsetManifold(n, held));
                problem.SetManifold(block, lb.manifold.get());
            }
            for (const ParamBound& b : modelParamBounds(lb.model)) {
                problem.SetParameterLowerBound(block, b.index, std::min(b.lo, p[b.index]));
                problem.SetParameterUpperBound(block, b.index, std::max(b.hi, p[b.index]));
            }
            if (params.fovPriorSigma > 0)
                lb.prior = problem.AddResidualBlock(
                    modelFovPriorCost(lb.model, n, cam0, params.fovPrior, params.fovPriorSigma), nullptr,
                    std::vector<double*>{block});
        }
        return;
    }
    if (!params.refineLens) {
        problem.SetParameterBlockConstant(lb.ab);
        lb.freeParams = 0;
    } else {
        if (params.fovPriorSigma < 0) {
            // The field of view is exact: a follows from b (the start is on the line).
            lb.manifold.reset(new FixedFovManifold(Rrim, 0.5 * params.fovPrior * CV_PI / 180.0));
            problem.SetManifold(lb.ab, lb.manifold.get());
            lb.freeParams = 1;
        } else {
            if (params.fovPriorSigma > 0)
                lb.prior = problem.AddResidualBlock(new ceres::AutoDiffCostFunction<FovPriorError, 1, 2>(
                                                        new FovPriorError(Rrim, params.fovPrior, params.fovPriorSigma)),
                                                    nullptr, lb.ab);
            lb.freeParams = 2;
        }
        problem.AddResidualBlock(new PaperLensValidity(Rrim), nullptr, lb.ab); // the lens stays one over the field
    }
    if (!params.refineCenter && problem.HasParameterBlock(lb.centre))
        problem.SetParameterBlockConstant(lb.centre);
}

OmniCamera cameraOfLens(const OmniCamera& cam0, bool paper, const double* ab, const double* centre,
                        const std::vector<double>& params)
{
    if (paper) {
        OmniCamera c = detail::cameraWithLens(cam0, ab[0], ab[1]);
        c.model = cam0.model;
        c.center = Point2d(centre[0], centre[1]);
        return c;
    }
    OmniCamera c = cam0;
    c.params = params;
    const Matx22d inv = c.affine.inv();
    double sum = 0;
    const int K = 64;
    for (int k = 0; k < K; ++k) {
        const double phi = 2 * CV_PI * k / K, x = c.radius * std::cos(phi), y = c.radius * std::sin(phi);
        Vec3d r;
        if (!c.pixelToRay(c.center + Point2d(inv(0, 0) * x + inv(0, 1) * y, inv(1, 0) * x + inv(1, 1) * y), r))
            return c; // no ray on the rim: the caller's validate() says so
        sum += std::atan2(std::hypot(r[0], r[1]), r[2]);
    }
    c.fov = std::min(359.999, 2.0 * sum / K * 180.0 / CV_PI);
    return c;
}

} // namespace detail
} // namespace omni
} // namespace cv
