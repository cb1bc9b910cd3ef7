// The real roots of small polynomials in (-1, 1) and the Chebyshev interpolation of real_roots.hpp, against
// polynomials built from their roots.
#include "real_roots.hpp"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <algorithm>
#include <complex>
#include <vector>

namespace d = cv::omni::detail;

namespace {

constexpr int kD = 6;

// The monomial coefficients of k prod (t - r_i) prod (t - z_j)(t - conj z_j).
std::vector<double> polynomialOf(const std::vector<double>& real, const std::vector<std::complex<double>>& pairs,
                                 double k)
{
    std::vector<double> p{k};
    auto times = [&p](const std::vector<double>& q) {
        std::vector<double> r(p.size() + q.size() - 1, 0.0);
        for (size_t i = 0; i < p.size(); ++i)
            for (size_t j = 0; j < q.size(); ++j)
                r[i + j] += p[i] * q[j];
        p = r;
    };
    for (double r : real)
        times({-r, 1.0});
    for (std::complex<double> z : pairs)
        times({std::norm(z), -2.0 * z.real(), 1.0});
    return p;
}

// polynomialOf in an array of degree D (zeros above its own degree).
template <int D = kD>
void fromRoots(const std::vector<double>& real, const std::vector<std::complex<double>>& pairs, double k,
               double (&c)[D + 1])
{
    const std::vector<double> p = polynomialOf(real, pairs, k);
    ASSERT_LE(p.size(), size_t(D + 1));
    std::fill(c, c + D + 1, 0.0);
    std::copy(p.begin(), p.end(), c);
}

// p(t) = c[0] + c[1] t + ... + c[degree] t^degree by Horner's rule.
double evalPolynomial(const double* c, int degree, double t)
{
    double v = c[degree];
    for (int i = degree - 1; i >= 0; --i)
        v = v * t + c[i];
    return v;
}

std::vector<double> inside(std::vector<double> r)
{
    r.erase(std::remove_if(r.begin(), r.end(), [](double x) { return !(x > -1 && x < 1); }), r.end());
    std::sort(r.begin(), r.end());
    return r;
}

} // namespace

TEST(RealRoots, RandomRootsInsideAndOutsideAndComplexPairs)
{
    cv::RNG rng(3001);
    for (int trial = 0; trial < 2000; ++trial) {
        const int nPairs = rng.uniform(0, 4);
        std::vector<double> real;
        for (int i = 0; i < kD - 2 * nPairs; ++i)
            real.push_back(rng.uniform(-1.5, 1.5));
        std::vector<std::complex<double>> pairs;
        for (int j = 0; j < nPairs; ++j) {
            const auto ry = rng.uniform(0.01, 1.0);
            const auto rx = rng.uniform(-1.5, 1.5);
            pairs.emplace_back(rx, ry);
        }
        double c[kD + 1];
        fromRoots(real, pairs, rng.uniform(-3.0, 3.0) + 3.5, c);
        const std::vector<double> want = inside(real);
        bool separated = true; // roots closer than 1e-4 (or to +-1) make the count ambiguous at this tolerance
        for (size_t i = 0; i < real.size(); ++i) {
            separated = separated && std::abs(std::abs(real[i]) - 1) > 1e-4;
            for (size_t j = i + 1; j < real.size(); ++j)
                separated = separated && std::abs(real[i] - real[j]) > 1e-4;
        }
        if (!separated)
            continue;
        double got[kD];
        const int n = d::realRootsInUnitInterval<kD>(c, got);
        ASSERT_EQ(n, static_cast<int>(want.size())) << "trial " << trial;
        for (int i = 0; i < n; ++i) {
            EXPECT_NEAR(got[i], want[i], 1e-9) << "trial " << trial << ", root " << i;
            if (i > 0) {
                EXPECT_LT(got[i - 1], got[i]);
            }
        }
    }
}

TEST(RealRoots, ClusteredRootsAreSeparated)
{
    double c[kD + 1];
    fromRoots({0.3, 0.3 + 1e-3, 0.3 + 2e-3, -0.7, -0.7 + 1e-3, 0.9}, {}, 1.0, c);
    double got[kD];
    ASSERT_EQ(d::realRootsInUnitInterval<kD>(c, got), 6);
    const double want[] = {-0.7, -0.7 + 1e-3, 0.3, 0.3 + 1e-3, 0.3 + 2e-3, 0.9};
    for (int i = 0; i < 6; ++i)
        EXPECT_NEAR(got[i], want[i], 1e-8);
}

TEST(RealRoots, LowerDegreeZeroRootAndNoRoot)
{
    // Leading coefficients zero (infinite roots of the pencil): a cubic in a degree-6 array.
    double c[kD + 1];
    fromRoots({-0.5, 0.0, 0.25}, {}, 2.0, c);
    double got[kD];
    ASSERT_EQ(d::realRootsInUnitInterval<kD>(c, got), 3);
    EXPECT_NEAR(got[0], -0.5, 1e-12);
    EXPECT_NEAR(got[1], 0.0, 1e-12);
    EXPECT_NEAR(got[2], 0.25, 1e-12);

    fromRoots({}, {{0.2, 0.1}, {-0.4, 0.5}, {0.9, 0.05}}, 1.0, c);
    EXPECT_EQ(d::realRootsInUnitInterval<kD>(c, got), 0);

    const double zero[kD + 1] = {};
    EXPECT_EQ(d::realRootsInUnitInterval<kD>(zero, got), 0);
}

TEST(RealRoots, ATangencyIsNotARootButACrossingTripleRootIs)
{
    double c[kD + 1];
    // (t - 0.2)^2 touches zero without a sign change: not reported. (t - 0.2)^3 crosses: reported once.
    fromRoots({0.2, 0.2, 0.6, 0.8}, {{0.0, 2.0}}, 1.0, c);
    double got[kD];
    const int n = d::realRootsInUnitInterval<kD>(c, got);
    ASSERT_GE(n, 2);
    EXPECT_NEAR(got[n - 2], 0.6, 1e-9);
    EXPECT_NEAR(got[n - 1], 0.8, 1e-9);
    fromRoots({0.2, 0.2, 0.2, 0.8}, {{0.0, 2.0}}, 1.0, c);
    ASSERT_EQ(d::realRootsInUnitInterval<kD>(c, got), 2);
    EXPECT_NEAR(got[0], 0.2, 1e-5); // a triple root: accurate to the cube root of the rounding error
    EXPECT_NEAR(got[1], 0.8, 1e-9);
}

TEST(ChebyshevInterpolation, ReproducesAPolynomialOfItsDegree)
{
    cv::RNG rng(3002);
    for (int trial = 0; trial < 100; ++trial) {
        double c[kD + 1], f[kD + 1], back[kD + 1];
        for (double& ci : c)
            ci = rng.uniform(-2.0, 2.0);
        for (int k = 0; k <= kD; ++k)
            f[k] = evalPolynomial(c, kD, d::chebyshevNode<kD>(k));
        d::chebyshevInterpolation<kD>(f, back);
        for (int i = 0; i <= kD; ++i)
            EXPECT_NEAR(back[i], c[i], 1e-13) << "trial " << trial << ", coefficient " << i;
    }
    EXPECT_NEAR(d::chebyshevNode<kD>(0), std::cos(CV_PI / 14), 1e-15);
    EXPECT_NEAR(d::chebyshevNode<kD>(kD), -std::cos(CV_PI / 14), 1e-15);
}

TEST(RealRoots, NearlyRealPairsFromTheMinimaOfTheModulus)
{
    // Roots -0.6, 0.1, 0.7 and the pair 0.4 +- 0.01i near the axis (degree 6); the same and -0.2 +- 0.5i, far from
    // the axis (degree 7).
    const std::complex<double> nearPair(0.4, 0.01), farPair(-0.2, 0.5);
    double c[kD + 1];
    fromRoots({-0.6, 0.1, 0.7}, {nearPair}, 1.5, c);
    double c7[kD + 2];
    fromRoots<kD + 1>({-0.6, 0.1, 0.7}, {nearPair, farPair}, 1.5, c7);
    for (int degree : {kD, kD + 1}) {
        SCOPED_TRACE(degree);
        double roots[kD + 1], crit[kD];
        int nCrit = 0, n;
        if (degree == kD)
            n = d::realRootsInUnitInterval<kD>(c, roots, crit, &nCrit);
        else
            n = d::realRootsInUnitInterval<kD + 1>(c7, roots, crit, &nCrit);
        ASSERT_EQ(n, 3);
        EXPECT_NEAR(roots[0], -0.6, 1e-12);
        EXPECT_NEAR(roots[1], 0.1, 1e-12);
        EXPECT_NEAR(roots[2], 0.7, 1e-12);
        // Every critical point is tried: only the minimum of |p| near 0.4 gives the pair.
        int pairs = 0;
        for (int k = 0; k < nCrit; ++k) {
            std::complex<double> z;
            const bool ok =
                degree == kD ? d::nearlyRealPair<kD>(c, crit[k], z) : d::nearlyRealPair<kD + 1>(c7, crit[k], z);
            if (!ok || std::abs(z - nearPair) > 1e-3)
                continue;
            ++pairs;
            EXPECT_NEAR(z.real(), 0.4, 1e-12);
            EXPECT_NEAR(z.imag(), 0.01, 1e-12);
        }
        EXPECT_EQ(pairs, 1);
    }
    // At a maximum of |p| (p p'' < 0) there is no pair to find.
    double q[kD + 1];
    fromRoots({-0.5, 0.5}, {}, 1.0, q); // -0.25 + t^2: minimum at 0 with p < 0 < p'', a maximum of |p|
    std::complex<double> z;
    EXPECT_FALSE(d::nearlyRealPair<kD>(q, 0.0, z));
}

TEST(RealRoots, CriticalPointsAreTheRootsOfTheDerivative)
{
    cv::RNG rng(3003);
    for (int trial = 0; trial < 500; ++trial) {
        std::vector<double> real;
        for (int i = 0; i < kD; ++i)
            real.push_back(rng.uniform(-1.2, 1.2));
        double c[kD + 1];
        fromRoots(real, {}, 1.0, c);
        double dc[kD];
        for (int i = 0; i < kD; ++i)
            dc[i] = (i + 1) * c[i + 1];
        double roots[kD], crit[kD - 1], want[kD - 1];
        int nCrit = -1;
        d::realRootsInUnitInterval<kD>(c, roots, crit, &nCrit);
        const int nWant = d::realRootsInUnitInterval<kD - 1>(dc, want);
        ASSERT_EQ(nCrit, nWant) << "trial " << trial;
        for (int k = 0; k < nCrit; ++k)
            EXPECT_EQ(crit[k], want[k]) << "trial " << trial;
    }
}

TEST(RealRoots, APairAlmostOnTheAxisEndsAtTheFinestSubdivision)
{
    // 0.3 +- 1e-13 i: the Bernstein coefficients keep two sign changes near 0.3 down to the finest interval, where
    // p has the same sign at both ends: no root there (the pair is a tangency to rounding), nor twice 0.3.
    double c[kD + 1];
    fromRoots({-0.5, 0.8}, {{0.3, 1e-13}, {0.0, 1.5}}, 1.0, c);
    double got[kD];
    ASSERT_EQ(d::realRootsInUnitInterval<kD>(c, got), 2);
    EXPECT_NEAR(got[0], -0.5, 1e-12);
    EXPECT_NEAR(got[1], 0.8, 1e-12);
}
