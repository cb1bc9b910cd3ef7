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
scripted and imprecise: it gives the listed models in turn (default: 10.9, then 0.95), then 100 (no inliers). The
local optimisation moves a model to the mean of its inliers (threshold 1) and counts its calls. */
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
        models.push_back(Model{calls_ < script_.size() ? script_[calls_] : 100.0});
        ++calls_;
        return 1;
    }
    double residual2(const Model& m, int i) const { return (data_[i] - m.x) * (data_[i] - m.x); }
    bool refine(Model& m, std::vector<uchar>& inlier, double*)
    {
        ++refines;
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

    int refines = 0;

private:
    std::vector<double> script_;
    std::vector<double> data_;
    size_t calls_ = 0;
};

} // namespace

TEST(RobustEstimate, LocalOptimisationAlsoRunsOnModelsThatOnlyBeatTheBestScoreBeforeItsOptimisation)
{
    // The first model, optimised, settles on the cluster at 10 (score ~60). The second, 0.95, scores ~86 before
    // optimisation: worse than the optimised first, better than the first before its optimisation. Optimised it
    // finds the 60 points near 0 (score ~40). Comparing raw models with the optimised best only (as LO-RANSAC
    // is often written) would never optimise it and return 10: the drift of findOmniEssential on 150 points
    // (a 4 % off, two outliers near the rim taken in) had this cause.
    ScriptedLocation est;
    od::RobustOptions opt;
    opt.threshold = 1.0;
    opt.preTestPoints = 0;
    opt.maxIters = 50;
    ScriptedLocation::Model best{0};
    std::vector<uchar> inliers;
    od::RobustStats stats;
    ASSERT_TRUE(od::robustEstimate(est, opt, best, inliers, &stats));
    EXPECT_NEAR(best.x, 0.0, 0.05);
    int near0 = 0;
    for (int i = 0; i < 60; ++i)
        near0 += inliers[i];
    EXPECT_EQ(near0, 60);
    EXPECT_EQ(std::count(inliers.begin() + 60, inliers.end(), 1), 0);
    EXPECT_NEAR(stats.score, 40 + 60 * 0.0544, 0.5); // 40 outliers at t^2 = 1, inliers' mean square ~0.054
}

TEST(RobustEstimate, LocalOptimisationIsSkippedWhenItCouldOnlyFindTheBestAgain)
{
    // 0.95 is optimised to the 60 points near 0. Then 0.3 scores better than any model before its optimisation
    // (all 60 points near 0 are its inliers), worse than the optimised best, and its inliers are exactly the
    // best's: optimising it would give the best again, so it is skipped. 0.6 has fewer inliers than the best, all
    // of them the best's: skipped too. -3 has none of the best's inliers (a different solution): it is not skipped,
    // only rejected by its score.
    for (bool lo : {true, false}) {
        ScriptedLocation est({0.95, 0.3, 0.6});
        od::RobustOptions opt;
        opt.threshold = 1.0;
        opt.preTestPoints = 0;
        opt.maxIters = 10;
        opt.localOptimization = lo;
        ScriptedLocation::Model best{0};
        std::vector<uchar> inliers;
        od::RobustStats stats;
        ASSERT_TRUE(od::robustEstimate(est, opt, best, inliers, &stats));
        if (lo) {
            EXPECT_NEAR(best.x, 0.0, 0.05);
            EXPECT_EQ(est.refines, 3); // 0.95: to the mean of its 33 inliers, of all 60, then no improvement
            EXPECT_EQ(stats.redundantLocalOptimizations, 1); // 0.3 (0.6 scores worse than 0.3 before LO)
        } else {
            EXPECT_NEAR(best.x, 0.3, 1e-12);
            EXPECT_EQ(est.refines, 0);
            EXPECT_EQ(stats.redundantLocalOptimizations, 0);
        }
        EXPECT_EQ(std::count(inliers.begin(), inliers.begin() + 60, 1), 60);
    }
}

TEST(RobustEstimate, AdaptiveCountOfTheOneOfDPretest)
{
    // d = 1 is T(1,1): an all-inlier sample passes with probability w, as if the sample had m + 1 points.
    EXPECT_EQ(od::adaptiveIterations(0.7, 9, 1, 0.999, 100000), od::adaptiveIterations(0.7, 10, 0, 0.999, 100000));
    // One of d passes more good samples as d grows, so fewer samples are needed, down to no pre-test at all.
    int prev = od::adaptiveIterations(0.7, 9, 1, 0.999, 100000);
    for (int d = 2; d <= 6; ++d) {
        const int k = od::adaptiveIterations(0.7, 9, d, 0.999, 100000);
        EXPECT_LT(k, prev) << d;
        EXPECT_GE(k, od::adaptiveIterations(0.7, 9, 0, 0.999, 100000)) << d;
        prev = k;
    }
    // w = 0.7, m = 9, d = 2: log(0.001) / log(1 - 0.7^9 (1 - 0.3^2)) = 184.6.
    EXPECT_EQ(od::adaptiveIterations(0.7, 9, 2, 0.999, 100000), 185);
    EXPECT_EQ(od::adaptiveIterations(0.0, 9, 2, 0.999, 5000), 5000);
    EXPECT_EQ(od::adaptiveIterations(1.0, 9, 2, 0.999, 5000), 1);
}
