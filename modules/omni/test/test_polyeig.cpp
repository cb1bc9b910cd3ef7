// Tests of cv::omni::polyeig, the QEP (A0 + lambda A1 + lambda^2 A2) v = 0 (as MATLAB's polyeig).
#include "opencv2/omni/polyeig.hpp"

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <limits>
#include <vector>

namespace {

typedef std::complex<double> Complex;

cv::Mat randomMatrix(cv::RNG& rng, int n, double scale = 1.0)
{
    cv::Mat m(n, n, CV_64F);
    rng.fill(m, cv::RNG::NORMAL, 0.0, scale);
    return m;
}

Eigen::MatrixXd toEigen(const cv::Mat& m)
{
    Eigen::MatrixXd e(m.rows, m.cols);
    for (int i = 0; i < m.rows; ++i)
        for (int j = 0; j < m.cols; ++j)
            e(i, j) = m.at<double>(i, j);
    return e;
}

std::vector<Complex> values(const cv::Mat& ev)
{
    std::vector<Complex> out;
    for (int k = 0; k < ev.rows; ++k)
        out.emplace_back(ev.at<cv::Vec2d>(k)[0], ev.at<cv::Vec2d>(k)[1]);
    return out;
}

Eigen::VectorXcd vectorOf(const cv::Mat& V, int k)
{
    Eigen::VectorXcd v(V.rows);
    for (int i = 0; i < V.rows; ++i)
        v(i) = Complex(V.at<cv::Vec2d>(i, k)[0], V.at<cv::Vec2d>(i, k)[1]);
    return v;
}

// |P(lambda) v| / ((|A0| + |lambda| |A1| + |lambda|^2 |A2|) |v|), computed here independently of the library.
double relativeResidual(const cv::Mat& A0, const cv::Mat& A1, const cv::Mat& A2, Complex l, const Eigen::VectorXcd& v)
{
    const Eigen::MatrixXcd P0 = toEigen(A0).cast<Complex>(), P1 = toEigen(A1).cast<Complex>(),
                           P2 = toEigen(A2).cast<Complex>();
    const Eigen::VectorXcd r = P0 * v + l * (P1 * v) + (l * l) * (P2 * v);
    const double al = std::abs(l);
    return r.norm() / ((P0.norm() + al * P1.norm() + al * al * P2.norm()) * v.norm());
}

// Eigenvalues of the standard companion matrix [0 I; -A2^-1 A0, -A2^-1 A1] (A2 invertible).
std::vector<Complex> referenceEigenvalues(const cv::Mat& A0, const cv::Mat& A1, const cv::Mat& A2)
{
    const int n = A0.rows;
    const Eigen::MatrixXd E2 = toEigen(A2);
    const Eigen::PartialPivLU<Eigen::MatrixXd> lu(E2);
    Eigen::MatrixXd C = Eigen::MatrixXd::Zero(2 * n, 2 * n);
    C.topRightCorner(n, n).setIdentity();
    C.bottomLeftCorner(n, n) = -lu.solve(toEigen(A0));
    C.bottomRightCorner(n, n) = -lu.solve(toEigen(A1));
    Eigen::EigenSolver<Eigen::MatrixXd> es(C, false);
    std::vector<Complex> out;
    for (int k = 0; k < 2 * n; ++k)
        out.push_back(es.eigenvalues()(k));
    return out;
}

// Greedy one-to-one matching of two multisets of complex numbers; returns the largest relative distance.
double matchSets(std::vector<Complex> a, std::vector<Complex> b)
{
    EXPECT_EQ(a.size(), b.size());
    double worst = 0.0;
    for (const Complex& x : a) {
        size_t best = 0;
        double bestD = std::numeric_limits<double>::infinity();
        for (size_t j = 0; j < b.size(); ++j) {
            const double d = std::abs(x - b[j]) / std::max(1.0, std::abs(x));
            if (d < bestD) {
                bestD = d;
                best = j;
            }
        }
        if (b.empty())
            return std::numeric_limits<double>::infinity();
        worst = std::max(worst, bestD);
        b.erase(b.begin() + static_cast<long>(best));
    }
    return worst;
}

void checkEigenpairs(const cv::Mat& A0, const cv::Mat& A1, const cv::Mat& A2, const cv::Mat& ev, const cv::Mat& V,
                     int expectInfinite)
{
    const int n = A0.rows;
    ASSERT_EQ(ev.rows, 2 * n);
    ASSERT_EQ(ev.cols, 1);
    ASSERT_EQ(ev.type(), CV_64FC2);
    ASSERT_EQ(V.rows, n);
    ASSERT_EQ(V.cols, 2 * n);
    ASSERT_EQ(V.type(), CV_64FC2);
    int infinite = 0;
    const std::vector<Complex> l = values(ev);
    for (int k = 0; k < 2 * n; ++k) {
        const Eigen::VectorXcd v = vectorOf(V, k);
        EXPECT_NEAR(v.norm(), 1.0, 1e-12) << "eigenvector " << k;
        if (std::isinf(l[k].real())) {
            ++infinite;
            EXPECT_EQ(l[k].imag(), 0.0);
            // The eigenvector of an infinite eigenvalue is a null vector of A2.
            EXPECT_LT((toEigen(A2).cast<Complex>() * v).norm(), 1e-10 * std::max(1.0, cv::norm(A2)));
            continue;
        }
        ASSERT_TRUE(std::isfinite(l[k].real()) && std::isfinite(l[k].imag()));
        EXPECT_LT(relativeResidual(A0, A1, A2, l[k], v), 1e-10) << "eigenvalue " << l[k];
    }
    EXPECT_EQ(infinite, expectInfinite);
}

TEST(Polyeig, ScalarQuadraticHasItsRoots)
{
    // lambda^2 - 3 lambda + 2 = (lambda - 1)(lambda - 2)
    cv::Mat ev, V;
    cv::omni::polyeig(cv::Mat1d(1, 1, 2.0), cv::Mat1d(1, 1, -3.0), cv::Mat1d(1, 1, 1.0), ev, V);
    std::vector<Complex> l = values(ev);
    EXPECT_LT(matchSets(l, {Complex(1, 0), Complex(2, 0)}), 1e-14);
    // lambda^2 + 1: +-i
    cv::omni::polyeig(cv::Mat1d(1, 1, 1.0), cv::Mat1d(1, 1, 0.0), cv::Mat1d(1, 1, 1.0), ev);
    EXPECT_LT(matchSets(values(ev), {Complex(0, 1), Complex(0, -1)}), 1e-14);
}

TEST(Polyeig, RandomProblemsResidualsAndReference)
{
    cv::RNG rng(20260314);
    for (int n : {1, 2, 3, 5, 8, 15}) {
        for (int trial = 0; trial < 5; ++trial) {
            SCOPED_TRACE(cv::format("n = %d, trial %d", n, trial));
            // Unequal norms exercise the scaling.
            const cv::Mat A0 = randomMatrix(rng, n, 100.0), A1 = randomMatrix(rng, n), A2 = randomMatrix(rng, n, 0.01);
            cv::Mat ev, V;
            cv::omni::polyeig(A0, A1, A2, ev, V);
            checkEigenpairs(A0, A1, A2, ev, V, 0);
            EXPECT_LT(matchSets(values(ev), referenceEigenvalues(A0, A1, A2)), 1e-8);
        }
    }
}

TEST(Polyeig, SingularLeadingMatrixGivesInfiniteEigenvalues)
{
    cv::RNG rng(7);
    for (int n : {2, 4, 9, 15}) {
        for (int rank : {n - 1, n / 2}) {
            SCOPED_TRACE(cv::format("n = %d, rank(A2) = %d", n, rank));
            const cv::Mat A0 = randomMatrix(rng, n), A1 = randomMatrix(rng, n);
            cv::Mat U(n, rank, CV_64F), W(rank, n, CV_64F);
            rng.fill(U, cv::RNG::NORMAL, 0, 1);
            rng.fill(W, cv::RNG::NORMAL, 0, 1);
            const cv::Mat A2 = U * W;
            cv::Mat ev, V;
            cv::omni::polyeig(A0, A1, A2, ev, V);
            // Generic A0, A1: det P is of degree n + rank, so 2n - (n + rank) eigenvalues are infinite.
            checkEigenpairs(A0, A1, A2, ev, V, n - rank);
            // The finite ones agree with the reversed problem mu = 1 / lambda (A0 invertible).
            std::vector<Complex> finite;
            for (const Complex& l : values(ev))
                if (!std::isinf(l.real()))
                    finite.push_back(l);
            std::vector<Complex> reversed;
            for (const Complex& mu : referenceEigenvalues(A2, A1, A0))
                if (std::abs(mu) > 1e-9)
                    reversed.push_back(1.0 / mu);
            EXPECT_LT(matchSets(finite, reversed), 1e-7);
        }
    }
}

TEST(Polyeig, ZeroLeadingMatrixIsALinearProblem)
{
    // A0 + lambda A1 = 0: n finite eigenvalues (those of -A1^-1 A0) and n infinite ones.
    cv::RNG rng(11);
    const int n = 4;
    const cv::Mat A0 = randomMatrix(rng, n), A1 = randomMatrix(rng, n), A2 = cv::Mat::zeros(n, n, CV_64F);
    cv::Mat ev, V;
    cv::omni::polyeig(A0, A1, A2, ev, V);
    checkEigenpairs(A0, A1, A2, ev, V, n);
    Eigen::EigenSolver<Eigen::MatrixXd> es(-toEigen(A1).partialPivLu().solve(toEigen(A0)), false);
    std::vector<Complex> expected, finite;
    for (int k = 0; k < n; ++k)
        expected.push_back(es.eigenvalues()(k));
    for (const Complex& l : values(ev))
        if (!std::isinf(l.real()))
            finite.push_back(l);
    EXPECT_LT(matchSets(finite, expected), 1e-10);
}

TEST(Polyeig, FloatInputAndOptionalEigenvectors)
{
    cv::RNG rng(3);
    const cv::Mat A0 = randomMatrix(rng, 3), A1 = randomMatrix(rng, 3), A2 = randomMatrix(rng, 3);
    cv::Mat f0, f1, f2;
    A0.convertTo(f0, CV_32F);
    A1.convertTo(f1, CV_32F);
    A2.convertTo(f2, CV_32F);
    cv::Mat ev32, ev64;
    cv::omni::polyeig(f0, f1, f2, ev32);
    cv::Mat g0, g1, g2;
    f0.convertTo(g0, CV_64F);
    f1.convertTo(g1, CV_64F);
    f2.convertTo(g2, CV_64F);
    cv::omni::polyeig(g0, g1, g2, ev64);
    EXPECT_LT(matchSets(values(ev32), values(ev64)), 1e-12);
}

TEST(Polyeig, BadlyScaledPencilsTerminate)
{
    // The pattern of the fuzzer's regressions/polyeig/qz_hang_tiny_linear_term: A2 ~ 1e92, A1 ~ 1, A0 ~ 1e-150 (zero
    // after the scaling), so the companion pencil has entries 1e-92 beside 1. Eigen's RealQZ never returned on it;
    // the result must come back (eigenpairs or a cv::Exception), with finite values where they are finite.
    const int n = 8;
    cv::Mat A0 = cv::Mat::zeros(n, n, CV_64F), A1 = cv::Mat::zeros(n, n, CV_64F), A2 = cv::Mat::zeros(n, n, CV_64F);
    for (int k = 11; k < 56; ++k)
        A0.at<double>(k / n, k % n) = (k % 3 ? 1e-150 : 1e-151);
    A1.at<double>(0, 0) = -3.8;
    A1.at<double>(3, 2) = -4.7;
    A1.at<double>(5, 1) = 10;
    A1.at<double>(5, 2) = 10;
    A1.at<double>(5, 3) = 9.9;
    A1.at<double>(5, 4) = 1;
    A1.at<double>(5, 5) = 1;
    for (int k = 46; k < 64; ++k)
        A2.at<double>(k / n, k % n) = k < 52 ? 1e92 : 1e91;
    cv::Mat ev, V;
    try {
        cv::omni::polyeig(A0, A1, A2, ev, V);
    } catch (const cv::Exception&) {
        return; // a clear failure is within the contract
    }
    ASSERT_EQ(ev.rows, 2 * n);
    ASSERT_EQ(V.cols, 2 * n);
    for (int k = 0; k < 2 * n; ++k) {
        const cv::Vec2d l = ev.at<cv::Vec2d>(k);
        EXPECT_FALSE(std::isnan(l[0]) || std::isnan(l[1])) << k;
        for (int i = 0; i < n; ++i)
            EXPECT_TRUE(std::isfinite(V.at<cv::Vec2d>(i, k)[0]) && std::isfinite(V.at<cv::Vec2d>(i, k)[1])) << k;
    }
}

TEST(Polyeig, BadInputThrows)
{
    const cv::Mat I = cv::Mat::eye(3, 3, CV_64F);
    cv::Mat ev;
    EXPECT_THROW(cv::omni::polyeig(cv::Mat(), I, I, ev), cv::Exception);
    EXPECT_THROW(cv::omni::polyeig(I, I, cv::Mat(), ev), cv::Exception);
    EXPECT_THROW(cv::omni::polyeig(cv::Mat::eye(3, 2, CV_64F), cv::Mat::eye(3, 2, CV_64F),
                                   cv::Mat::eye(3, 2, CV_64F), ev),
                 cv::Exception);
    EXPECT_THROW(cv::omni::polyeig(I, cv::Mat::eye(2, 2, CV_64F), I, ev), cv::Exception);
    cv::Mat nan = I.clone();
    nan.at<double>(1, 2) = std::numeric_limits<double>::quiet_NaN();
    EXPECT_THROW(cv::omni::polyeig(I, nan, I, ev), cv::Exception);
    cv::Mat inf = I.clone();
    inf.at<double>(0, 0) = std::numeric_limits<double>::infinity();
    EXPECT_THROW(cv::omni::polyeig(inf, I, I, ev), cv::Exception);
    EXPECT_THROW(cv::omni::polyeig(cv::Mat::eye(3, 3, CV_32S), I, I, ev), cv::Exception);
    EXPECT_THROW(cv::omni::polyeig(cv::Mat::eye(3, 3, CV_64FC2), I, I, ev), cv::Exception);
    try {
        cv::omni::polyeig(I, cv::Mat::eye(2, 2, CV_64F), I, ev);
    } catch (const cv::Exception& e) {
        EXPECT_NE(e.err.find("same size"), std::string::npos) << e.err;
    }
}

} // namespace
