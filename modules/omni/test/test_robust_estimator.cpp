// Tests of the robust loop (robust_estimator.hpp) on a toy problem whose behaviour is scripted.
#include "robust_estimator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace od = cv::omni::detail;

namespace {

/** A 1-D location problem: 60 points near 0 (the right answer) and 40 tightly near 10. The minimal "solver" is
scripted and imprecise: the samples give the script's models in turn (by default 10.9, then 0.95), every later one
100 (no inliers). The local optimisation moves a model to the mean of its inliers (threshold 1); refined lists the
models it started from. */
class ScriptedLocation {
public:
    struct Model {
        double x;
    };

    explicit ScriptedLocation(std::vector<double> script = {10.9, 0.95}) : script_(std::move(script))
    {
        for (int i = 0; i < 60; ++i)
            data_.push_back(-0.4 + 0.8 * i / 59.0);
        for (int i = 0; i < 40; ++i)
            data_.push_back(9.8 + 0.4 * i / 39.0);
    }

    int numData() const { return static_cast<int>(data_.size()); }
    int sampleSize() const { return 1; }
    bool polish(Model&) { return true; }
    int generate(const int*, std::vector<Model>& models)
    {
        models.push_back(Model{calls_ < static_cast<int>(script_.size()) ? script_[calls_] : 100.0});
        ++calls_;
        return 1;
    }
    double residual2(const Model& m, int i) const { return (data_[i] - m.x) * (data_[i] - m.x); }
    bool refine(Model& m, std::vector<uchar>& inlier, double*)
    {
        refined.push_back(m.x);
        double sum = 0;
        int count = 0;
        for (int i = 0; i < numData(); ++i)
            if (inlier[i]) {
                sum += data_[i];
                ++count;
            }
        if (count == 0)
            return false;
        m.x = sum / count;
        return true;
    }

    std::vector<double> refined;

private:
    std::vector<double> data_;
    std::vector<double> script_;
    int calls_ = 0;
};

// The robust loop on the scripted problem: threshold 1, no SPRT (every model is scored), up to 50 samples.
bool estimateScripted(ScriptedLocation& est, ScriptedLocation::Model& best, std::vector<uchar>& inliers,
                      od::RobustStats* stats = nullptr)
{
    od::LoopSettings opt;
    opt.threshold = 1.0;
    opt.sprt = false;
    opt.maxIters = 50;
    return od::robustEstimate(est, opt, best, inliers, stats);
}

} // namespace

TEST(RobustEstimate, LocalOptimisationAlsoRunsOnModelsThatOnlyBeatTheBestScoreBeforeItsOptimisation)
{
    // The first model, optimised, settles on the cluster at 10 (score ~60). The second, 0.95, scores ~86 before
    // optimisation: worse than the optimised first, better than the first before its optimisation. Optimised it
    // finds the 60 points near 0 (score ~40). Comparing raw models with the optimised best only (as LO-RANSAC
    // is often written) would never optimise it and return 10: the drift of findOmniEssential on 150 points
    // (a 4 % off, two outliers near the rim taken in) had this cause.
    ScriptedLocation est;
    ScriptedLocation::Model best{0};
    std::vector<uchar> inliers;
    od::RobustStats stats;
    ASSERT_TRUE(estimateScripted(est, best, inliers, &stats));
    EXPECT_NEAR(best.x, 0.0, 0.05);
    int near0 = 0;
    for (int i = 0; i < 60; ++i)
        near0 += inliers[i];
    EXPECT_EQ(near0, 60);
    EXPECT_EQ(std::count(inliers.begin() + 60, inliers.end(), 1), 0);
    EXPECT_NEAR(stats.score, 40 + 60 * 0.0544, 0.5); // 40 outliers at t^2 = 1, inliers' mean square ~0.054
}

TEST(RobustEstimate, NoLocalOptimisationForAModelInsideTheBestModelsInliers)
{
    // 0.95 finds the 60 points near 0 by its optimisation (three rounds: from 0.95, 0.18, 0). 0.5 and then -0.3 each
    // score better raw than the raw models before them, but their inliers are the best model's: their optimisation
    // would return there, and does not run (without the rule both ran, and ended at 0 again). 9.9 (the cluster at
    // 10) scores worse than the raw models before it: no candidate. The result is the optimised first.
    ScriptedLocation est({0.95, 0.5, -0.3, 9.9});
    ScriptedLocation::Model best{0};
    std::vector<uchar> inliers;
    ASSERT_TRUE(estimateScripted(est, best, inliers));
    EXPECT_NEAR(best.x, 0.0, 1e-12);
    ASSERT_EQ(est.refined.size(), 3u);
    EXPECT_EQ(est.refined.front(), 0.95);
    EXPECT_EQ(std::count(inliers.begin(), inliers.begin() + 60, 1), 60);
    EXPECT_EQ(std::count(inliers.begin() + 60, inliers.end(), 1), 0);
}

namespace {
// Runs the SPRT once on N points each consistent with probability p (a Bernoulli draw per point, fixed by rng);
// returns whether the model passed, and adds the points checked to checked.
bool sprtOnce(od::SprtTest& test, double p, int N, cv::RNG& rng, od::RobustStats& stats)
{
    std::vector<uchar> consistent(N);
    std::vector<int> order(N);
    for (int i = 0; i < N; ++i) {
        consistent[i] = rng.uniform(0.0, 1.0) < p;
        order[i] = i;
    }
    auto check = [&](const int* idx, int n, bool* in) {
        for (int k = 0; k < n; ++k)
            in[k] = consistent[idx[k]] != 0;
    };
    return test.run(check, order.data(), N, rng.uniform(0, N), stats);
}
} // namespace

TEST(Sprt, GoodModelsPassBadOnesAreRejectedAfterAFewPoints)
{
    // Inlier ratio 0.6 (epsilon = 0.8 x 0.6 = 0.48): a good model whose points are consistent with probability 0.6
    // (or only 0.48, the epsilon assumed) fails with probability at most 1 / A = 1 %, whatever delta the test
    // has learnt; a bad one (consistent points 2 %) is rejected, after about ten points.
    cv::RNG rng(7);
    od::SprtTest test;
    test.setBestInlierRatio(0.6);
    od::RobustStats bad;
    int rejected = 0;
    const int trials = 4000, N = 1000;
    for (int k = 0; k < trials; ++k)
        rejected += !sprtOnce(test, 0.02, N, rng, bad);
    std::printf("bad: rejected %d of %d, %.2f points\n", rejected, trials, double(bad.sprtChecked) / trials);
    EXPECT_GT(rejected, 0.97 * trials);
    EXPECT_EQ(bad.sprtRejected, rejected);
    EXPECT_LT(static_cast<double>(bad.sprtChecked) / trials, 15.0);
    for (double p : {0.6, 0.48}) {
        od::RobustStats good;
        int passed = 0;
        for (int k = 0; k < trials; ++k)
            passed += sprtOnce(test, p, N, rng, good);
        std::printf("p %.2f passed %d of %d, %.2f points\n", p, passed, trials, double(good.sprtChecked) / trials);
        EXPECT_GE(passed, (1.0 - 1.0 / od::SprtTest::kA) * trials - 3 * std::sqrt(trials / od::SprtTest::kA)) << p;
        EXPECT_LT(static_cast<double>(good.sprtChecked) / trials, 10.0) << p; // passes after a few consistent points
    }
    // Fewer than the points a decision needs: the model passes.
    od::RobustStats few;
    EXPECT_TRUE(sprtOnce(test, 0.0, 3, rng, few));
    EXPECT_EQ(few.sprtChecked, 3);
}

TEST(Sprt, AdaptiveIterationsAllowForTheGoodModelsItRejects)
{
    // log(1 - 0.99) / log(1 - pass w^m): w = 0.5, m = 4, pass 1 -> 71.2; pass 0.99 -> 71.9.
    EXPECT_EQ(od::adaptiveIterations(0.5, 4, 1.0, 0.99, 10000), 72);
    EXPECT_EQ(od::adaptiveIterations(0.5, 4, 0.99, 0.99, 10000),
              static_cast<int>(std::ceil(std::log(0.01) / std::log(1 - 0.99 / 16))));
    EXPECT_EQ(od::adaptiveIterations(0.0, 4, 0.99, 0.99, 500), 500);
    EXPECT_EQ(od::adaptiveIterations(1.0, 4, 1.0, 0.99, 500), 1);
}
