// The covariance of what a bundle adjustment estimates: the Gauss-Newton covariance at its solution (J'J)^-1, the
// other parameters marginalised, scaled by the noise its residuals show; for a lens, what it says about the ray angles.
#ifndef OMNI_SRC_ADJUSTMENT_COVARIANCE_HPP
#define OMNI_SRC_ADJUSTMENT_COVARIANCE_HPP

#include "opencv2/omni/bundle_adjustment.hpp"
#include "opencv2/omni/camera.hpp"

#include <ceres/ceres.h>

#include <Eigen/Core>

#include <vector>

namespace cv {
namespace omni {
namespace detail {

/** The first k columns of (J'J)^-1, J Ceres' Jacobian of problem's residuals in the tangent spaces of blocks (in that
order: the k leading tangent coordinates are those asked for), cost its cost (half the sum of squares). J'J is factored
by a sparse LDL' (the same bits on every run: Ceres' Covariance orders the blocks by their addresses). False when dof
<= 0 or J'J is singular to working precision (the data leave some parameter undetermined). */
bool normalInverseColumns(ceres::Problem& problem, const std::vector<double*>& blocks, int k, int dof, double& cost,
                          Eigen::MatrixXd& X);

/** The covariance of the lens (a, b) at the solution of problem: sigma^2 (J'J)^-1's lens block over the reprojection
residuals alone (the poses, the points and a free centre marginalised; an exact prior's manifold gives its rank-one
ambient covariance), sigma^2 their cost over dof; then the soft prior's information added (withFovPriorInformation).
The prior's residual block is removed from problem. J is Ceres' Jacobian of the free blocks in the order of blocks (the lens first), J'J
factored by a sparse LDL' (the same bits on every run: Ceres' Covariance orders the blocks by their addresses).
False when J'J is singular to working precision (the images leave the lens, or the motion, undetermined). */
bool lensCovarianceOf(ceres::Problem& problem, ceres::ResidualBlockId prior, double* lens,
                      const std::vector<double*>& blocks, const ceres::Manifold* lensManifold, int dof,
                      const BundleOptions& params, double R, Matx22d& cov);

/** The covariance of all the parameters of a model other than the paper's (held ones: 0), as lensCovarianceOf: the
Gauss-Newton covariance of the free parameters (the tangent space of manifold, or all) over the reprojection residuals,
poses and points marginalised, sigma^2 their cost over dof, the soft prior's information added. */
bool modelParamCovariance(ceres::Problem& problem, ceres::ResidualBlockId prior, std::vector<double>& lens,
                          const std::vector<double*>& blocks, const ceres::Manifold* manifold, int dof, Mat& cov);

/** Degrees: the standard deviations of the view angle (twice the mean angle over the rim) and the largest of the ray
angle over the view field, of a camera of a model other than the paper's whose parameters have covariance cov, to
first order (central differences of the ray angles in the parameters). */
void modelStdDevs(const OmniCamera& c, const Mat& cov, double& fovStd, double& rayStd);

} // namespace detail
} // namespace omni
} // namespace cv

#endif
