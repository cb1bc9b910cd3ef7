// The covariance of what a bundle adjustment estimates (adjustment_covariance.hpp).
#include "adjustment_covariance.hpp"

#include "../lens_covariance.hpp"

#include <Eigen/SparseCholesky>

#include <algorithm>
#include <cmath>

namespace cv {
namespace omni {
namespace detail {

bool normalInverseColumns(ceres::Problem& problem, const std::vector<double*>& blocks, int k, int dof, double& cost,
                          Eigen::MatrixXd& X)
{
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks = blocks;
    ceres::CRSMatrix J;
    if (dof <= 0 || !problem.Evaluate(eo, &cost, nullptr, nullptr, &J))
        return false;
    const Eigen::Map<const Eigen::SparseMatrix<double, Eigen::RowMajor, int>> Jm(
        J.num_rows, J.num_cols, static_cast<int>(J.values.size()), J.rows.data(), J.cols.data(), J.values.data());
    const Eigen::SparseMatrix<double> H = Jm.transpose() * Jm;
    const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(H);
    if (ldlt.info() != Eigen::Success ||
        !definiteToWorkingPrecision(ldlt.vectorD(), Eigen::VectorXd(ldlt.permutationP() * Eigen::VectorXd(H.diagonal()))))
        return false;
    X = ldlt.solve(Eigen::MatrixXd::Identity(H.rows(), k));
    return true;
}

bool lensCovarianceOf(ceres::Problem& problem, ceres::ResidualBlockId prior, double* lens,
                      const std::vector<double*>& blocks, const ceres::Manifold* lensManifold, int dof,
                      const BundleOptions& params, double R, Matx22d& cov)
{
    if (prior)
        problem.RemoveResidualBlock(prior);
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks.push_back(lens);
    for (double* b : blocks)
        if (b != lens && problem.HasParameterBlock(b) && !problem.IsParameterBlockConstant(b))
            eo.parameter_blocks.push_back(b);
    double cost = 0;
    const int k = lensManifold ? lensManifold->TangentSize() : 2;
    Eigen::MatrixXd X;
    if (!normalInverseColumns(problem, eo.parameter_blocks, k, dof, cost, X))
        return false;
    const double noise2 = 2.0 * cost / dof;
    if (k == 2) {
        cov = Matx22d(X(0, 0), X(0, 1), X(1, 0), X(1, 1)) * noise2;
    } else {
        double dir[2];
        lensManifold->PlusJacobian(lens, dir);
        cov = Matx22d(dir[0] * dir[0], dir[0] * dir[1], dir[1] * dir[0], dir[1] * dir[1]) * (X(0, 0) * noise2);
    }
    if (prior)
        cov = detail::withFovPriorInformation(cov, lens[0], lens[1], R, params.fovPriorSigma);
    return detail::usableCovariance(cov);
}

bool modelParamCovariance(ceres::Problem& problem, ceres::ResidualBlockId prior, std::vector<double>& lens,
                          const std::vector<double*>& blocks, const ceres::Manifold* manifold, int dof, Mat& cov)
{
    const int n = static_cast<int>(lens.size());
    const int kt = manifold ? manifold->TangentSize() : n;
    Eigen::MatrixXd P = Eigen::MatrixXd::Identity(n, kt); // tangent -> ambient
    if (manifold) {
        std::vector<double> J(static_cast<size_t>(n) * kt);
        manifold->PlusJacobian(lens.data(), J.data());
        for (int r = 0; r < n; ++r)
            for (int c = 0; c < kt; ++c)
                P(r, c) = J[static_cast<size_t>(r) * kt + c];
    }
    Eigen::VectorXd jp = Eigen::VectorXd::Zero(kt); // the prior's gradient in the tangent space
    bool withPrior = false;
    if (prior) {
        ceres::Problem::EvaluateOptions eo;
        eo.residual_blocks = {prior};
        eo.parameter_blocks = {lens.data()};
        ceres::CRSMatrix Jp;
        double c0 = 0;
        if (problem.Evaluate(eo, &c0, nullptr, nullptr, &Jp) && Jp.num_rows == 1) {
            for (int k = Jp.rows[0]; k < Jp.rows[1]; ++k)
                jp(Jp.cols[k]) = Jp.values[k];
            withPrior = true;
        }
        problem.RemoveResidualBlock(prior);
    }
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks.push_back(lens.data());
    for (double* b : blocks)
        if (problem.HasParameterBlock(b) && !problem.IsParameterBlockConstant(b))
            eo.parameter_blocks.push_back(b);
    double cost = 0;
    Eigen::MatrixXd X;
    if (problem.IsParameterBlockConstant(lens.data()) || !normalInverseColumns(problem, eo.parameter_blocks, kt, dof, cost, X))
        return false;
    Eigen::MatrixXd St = X.topRows(kt) * (2.0 * cost / dof);
    St = 0.5 * (St + St.transpose());
    if (withPrior) { // Sherman-Morrison: the prior bears on the lens alone
        const Eigen::VectorXd Sj = St * jp;
        St -= Sj * Sj.transpose() / (1.0 + jp.dot(Sj));
    }
    const Eigen::MatrixXd S = P * St * P.transpose();
    if (!S.allFinite())
        return false;
    cov.create(n, n, CV_64F);
    for (int r = 0; r < n; ++r)
        for (int c = 0; c < n; ++c)
            cov.at<double>(r, c) = S(r, c);
    return true;
}

void modelStdDevs(const OmniCamera& c, const Mat& cov, double& fovStd, double& rayStd)
{
    const int n = static_cast<int>(c.params.size());
    const Matx22d inv = c.affine.inv();
    std::vector<Point2d> px;
    const int spokes = 16, radii = 8;
    for (int j = 1; j <= radii; ++j)
        for (int k = 0; k < spokes; ++k) {
            const double t = static_cast<double>(j) / radii, phi = 2 * CV_PI * k / spokes;
            const double x = c.radius * t * std::cos(phi), y = c.radius * t * std::sin(phi);
            px.push_back(c.center + Point2d(inv(0, 0) * x + inv(0, 1) * y, inv(1, 0) * x + inv(1, 1) * y));
        }
    auto angles = [&](const OmniCamera& cam, std::vector<double>& a) {
        a.resize(px.size());
        for (size_t i = 0; i < px.size(); ++i) {
            Vec3d r;
            if (!cam.pixelToRay(px[i], r))
                return false;
            a[i] = std::atan2(std::hypot(r[0], r[1]), r[2]);
        }
        return true;
    };
    Mat G = Mat::zeros(static_cast<int>(px.size()), n, CV_64F);
    for (int k = 0; k < n; ++k) {
        if (cov.at<double>(k, k) <= 0)
            continue;
        const double h = 1e-4 * std::sqrt(cov.at<double>(k, k));
        OmniCamera cp = c, cm = c;
        cp.params[k] += h;
        cm.params[k] -= h;
        std::vector<double> ap, am;
        if (!angles(cp, ap) || !angles(cm, am))
            continue;
        for (size_t i = 0; i < px.size(); ++i)
            G.at<double>(static_cast<int>(i), k) = (ap[i] - am[i]) / (2 * h);
    }
    const Mat V = G * cov * G.t();
    rayStd = 0;
    for (int i = 0; i < V.rows; ++i)
        rayStd = std::max(rayStd, std::sqrt(std::max(V.at<double>(i, i), 0.0)));
    Mat rim = Mat::zeros(1, n, CV_64F); // the mean angle over the outermost ring
    for (int k = 0; k < spokes; ++k)
        rim += G.row((radii - 1) * spokes + k) / spokes;
    const Mat vr = rim * cov * rim.t();
    fovStd = 2.0 * std::sqrt(std::max(vr.at<double>(0, 0), 0.0)) * 180.0 / CV_PI;
    rayStd *= 180.0 / CV_PI;
}

} // namespace detail
} // namespace omni
} // namespace cv
