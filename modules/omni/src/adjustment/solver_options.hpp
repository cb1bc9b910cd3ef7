// The options of Ceres' solver for the bundle adjustments, and the robust loss of BundleOptions.
#ifndef OMNI_SRC_ADJUSTMENT_SOLVER_OPTIONS_HPP
#define OMNI_SRC_ADJUSTMENT_SOLVER_OPTIONS_HPP

#include "opencv2/omni/bundle_adjustment.hpp"

#include <ceres/ceres.h>

#include <algorithm>

namespace cv {
namespace omni {
namespace detail {

/** Levenberg-Marquardt on the reduced camera system: sparse Schur when a sparse library is there (the dense Cholesky of
the reduced camera system fails on near-singular steps and makes Levenberg-Marquardt reject them), otherwise dense
Schur, iterative beyond 40 views. Silent. */
inline ceres::Solver::Options adjustmentSolverOptions(const BundleOptions& params, int views)
{
    ceres::Solver::Options so;
    if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) ||
        ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE))
        so.linear_solver_type = ceres::SPARSE_SCHUR;
    else
        so.linear_solver_type = views > 40 ? ceres::ITERATIVE_SCHUR : ceres::DENSE_SCHUR;
    so.max_num_iterations = params.maxIterations;
    so.function_tolerance = 1e-9;
    so.gradient_tolerance = 1e-12;
    so.parameter_tolerance = 1e-10;
    so.num_threads = std::max(1, params.numThreads);
    so.logging_type = ceres::SILENT;
    so.minimizer_progress_to_stdout = false;
    return so;
}

/** The robust loss lossType (a BundleAdjustmentLoss) of scale params.lossScale; null for plain least squares. */
inline ceres::LossFunction* adjustmentLoss(int lossType, const BundleOptions& params)
{
    if (lossType == BA_LOSS_HUBER)
        return new ceres::HuberLoss(params.lossScale);
    if (lossType == BA_LOSS_CAUCHY)
        return new ceres::CauchyLoss(params.lossScale);
    return nullptr;
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
