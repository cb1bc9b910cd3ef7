// The shared options (opencv2/omni/options.hpp): RobustOptions::validate names the field, and the overloads that take
// RobustOptions / RefineOptions give exactly what the positional arguments they stand for give.
#include "expect_error.hpp"
#include "opencv2/omni/bundle_adjustment.hpp"
#include "opencv2/omni/essential.hpp"
#include "opencv2/omni/options.hpp"
#include "opencv2/omni/rig.hpp"
#include "opencv2/omni/sequence.hpp"

#include "omni_synthetic.hpp"
#include "sequence_synthetic.hpp"

#include <gtest/gtest.h>

#include <type_traits>

using namespace cv;
using namespace cv::omni;
using namespace omni_test;

namespace {

OmniCamera priorOf(const OmniCamera& c)
{
    return OmniCamera::fromViewField(c.center, c.radius, c.fov, c.scale);
}

OmniCamera testCamera()
{
    return OmniCamera::fromFieldOfView(Point2d(512, 512), 480, 183, -0.15 / (0.48 * 0.48));
}

void expectSameMat(const Mat& a, const Mat& b)
{
    ASSERT_EQ(a.size(), b.size());
    ASSERT_EQ(a.type(), b.type());
    EXPECT_EQ(norm(a, b, NORM_INF), 0.0);
}

} // namespace

TEST(Options, RobustOptionsValidateNamesTheField)
{
    RobustOptions ok;
    EXPECT_NO_THROW(ok.validate());
    RobustOptions r;
    r.confidence = 1.0;
    expectThrowsWith([&] { r.validate(); }, "RobustOptions.confidence (prob) must be in (0, 1)");
    r = RobustOptions();
    r.maxIterations = 0;
    expectThrowsWith([&] { r.validate(); }, "RobustOptions.maxIterations (maxIters) must be >= 1");
    r = RobustOptions();
    r.threshold = -1;
    expectThrowsWith([&] { r.validate(); }, "RobustOptions.threshold must be a positive");
    r.threshold = std::numeric_limits<double>::infinity();
    expectThrowsWith([&] { r.validate(); }, "RobustOptions.threshold must be a positive");
    r = RobustOptions();
    r.method = static_cast<OmniEstimationMethod>(3);
    expectThrowsWith([&] { r.validate(); }, "RobustOptions.method must be");
}

TEST(Options, AnOmniEssentialParamsIsARefineOptionsWithTheStages)
{
    RefineOptions refine;
    refine.refine = false;
    refine.localOptimization = false;
    refine.fovPriorSigma = 2.5;
    refine.fovPriorCheck = 3;
    const OmniEssentialParams p = refine;
    EXPECT_FALSE(p.refine);
    EXPECT_FALSE(p.localOptimization);
    EXPECT_EQ(p.fovPriorSigma, 2.5);
    EXPECT_EQ(p.fovPriorCheck, 3);
    const OmniEssentialParams d;
    EXPECT_EQ(p.seed, d.seed);
    EXPECT_EQ(p.pretest9, d.pretest9);
    EXPECT_EQ(p.relinearizeIters, d.relinearizeIters);
    EXPECT_EQ(p.fovTolerance, d.fovTolerance);
    // the defaults of the structs are those of the positional arguments
    const RobustOptions r;
    EXPECT_EQ(r.method, OMNI_RANSAC);
    EXPECT_EQ(r.threshold, THRESHOLD_AUTO);
    EXPECT_EQ(r.confidence, 0.999);
    EXPECT_EQ(r.maxIterations, 10000);
    EXPECT_EQ(r.seed, 0u);
}

TEST(Options, FindOmniEssentialWithOptionsIsThePositionalCall)
{
    const TwoViews d = makeTwoViews(testCamera(), 300, 0.2, 0.5, 11);
    const OmniCamera prior = priorOf(d.camera);
    for (const OmniEstimationMethod method : {OMNI_RANSAC, OMNI_LMEDS, OMNI_LEAST_SQUARES}) {
        SCOPED_TRACE(int(method));
        OmniEssentialParams params;
        params.seed = 17;
        params.fovPriorSigma = 2.0;
        OmniCamera c1, c2;
        OmniEssentialInfo i1, i2;
        Mat m1, m2;
        const Mat E1 = findOmniEssential(d.x1, d.x2, prior, c1, i1, method, 0.99, 1.5, 3000, m1, params);
        RobustOptions robust;
        robust.method = method;
        robust.confidence = 0.99;
        robust.threshold = 1.5;
        robust.maxIterations = 3000;
        robust.seed = 17;
        OmniEssentialParams other = params;
        other.seed = 99; // not read: robust.seed is
        const Mat E2 = findOmniEssential(d.x1, d.x2, prior, c2, robust, other, m2, &i2);
        ASSERT_FALSE(E1.empty());
        expectSameMat(E1, E2);
        expectSameMat(m1, m2);
        EXPECT_EQ(c1.a, c2.a);
        EXPECT_EQ(c1.b, c2.b);
        EXPECT_EQ(i1.threshold, i2.threshold);
        EXPECT_EQ(i1.noiseSigma, i2.noiseSigma);
    }
    // a RefineOptions stands for the OmniEssentialParams with that refinement
    RefineOptions refine;
    refine.refine = false;
    OmniCamera c1, c2;
    OmniEssentialParams params;
    params.refine = false;
    const Mat E1 = findOmniEssential(d.x1, d.x2, prior, c1, OMNI_RANSAC, 0.999, THRESHOLD_AUTO, 10000, noArray(), params);
    const Mat E2 = findOmniEssential(d.x1, d.x2, prior, c2, RobustOptions(), refine);
    expectSameMat(E1, E2);
    EXPECT_EQ(c1.b, c2.b);
    RobustOptions bad;
    bad.confidence = 0;
    OmniCamera c;
    expectThrowsWith([&] { findOmniEssential(d.x1, d.x2, prior, c, bad); }, "RobustOptions.confidence");
}

TEST(Options, FindEssentialWithLensWithOptionsIsThePositionalCall)
{
    const TwoViews d = makeTwoViews(testCamera(), 300, 0.2, 0.5, 5);
    Mat m1, m2;
    const Mat E1 = findEssentialWithLens(d.x1, d.x2, d.camera, OMNI_RANSAC, 0.995, 1.5, 4000, m1, 8);
    RobustOptions robust;
    robust.confidence = 0.995;
    robust.threshold = 1.5;
    robust.maxIterations = 4000;
    robust.seed = 8;
    const Mat E2 = findEssentialWithLens(d.x1, d.x2, d.camera, robust, m2);
    ASSERT_FALSE(E1.empty());
    expectSameMat(E1, E2);
    expectSameMat(m1, m2);
    expectThrowsWith([&] { findEssentialWithLens(d.x1, d.x2, d.camera, RobustOptions()); },
                     "RobustOptions.threshold must be given");
    robust.method = OMNI_LMEDS;
    expectThrowsWith([&] { findEssentialWithLens(d.x1, d.x2, d.camera, robust); },
                     "must be OMNI_RANSAC or OMNI_LEAST_SQUARES");
}

TEST(Options, SequencesAndRigsTakeTheRansacMethodOnly)
{
    const Sequence s = makeSequence(Motion::General, 3, 0.3, 0.0, 4, 200);
    SequenceParams sp;
    sp.robust.method = OMNI_LMEDS;
    expectThrowsWith([&] { calibrateSequence(s.points1, s.points2, priorOf(s.camera), SEQUENCE_MEDIAN_RANSAC, noArray(), sp); },
                     "SequenceParams.robust.method must be OMNI_RANSAC");
    sp = SequenceParams();
    sp.robust.maxIterations = -1;
    expectThrowsWith([&] { calibrateSequence(s.points1, s.points2, priorOf(s.camera), SEQUENCE_MEDIAN_RANSAC, noArray(), sp); },
                     "RobustOptions.maxIterations");

    std::vector<RigCamera> cams(2);
    for (RigCamera& c : cams) {
        c.camera = priorOf(s.camera);
        c.camera.width = c.camera.height = 1024;
    }
    cams[0].name = "a";
    cams[1].name = "b";
    RigPair p;
    p.camera1 = 0;
    p.camera2 = 1;
    p.points1 = Mat(s.points1[0]).reshape(1);
    p.points2 = Mat(s.points2[0]).reshape(1);
    RigCalibrationParams rp;
    rp.robust.method = OMNI_LEAST_SQUARES;
    expectThrowsWith([&] { calibrateRig(cams, {p}, rp); }, "RigCalibrationParams.robust.method must be OMNI_RANSAC");
}

TEST(Options, ASequenceGivesItsRobustOptionsToEveryPair)
{
    // The pairs' estimates of calibrateSequence are findOmniEssential's with robust.seed + k: the lens of pair k
    // is that of the call with those options.
    const Sequence s = makeSequence(Motion::General, 3, 0.3, 0.1, 6, 200);
    SequenceParams sp;
    sp.robust.threshold = 1.2;
    sp.robust.seed = 40;
    sp.robust.maxIterations = 2000;
    sp.essential.fovPriorSigma = 1.0;
    const SequenceCalibration sc =
        calibrateSequence(s.points1, s.points2, priorOf(s.camera), SEQUENCE_MEDIAN_RANSAC, noArray(), sp);
    for (size_t k = 0; k < sc.pairs.size(); ++k) {
        SCOPED_TRACE(k);
        RobustOptions r = sp.robust;
        r.seed += k;
        OmniCamera c;
        const Mat E = findOmniEssential(s.points1[k], s.points2[k], priorOf(s.camera), c, r, sp.essential);
        ASSERT_FALSE(E.empty());
        ASSERT_TRUE(sc.pairs[k].valid);
        EXPECT_EQ(sc.pairs[k].a, c.a);
        EXPECT_EQ(sc.pairs[k].b, c.b);
    }
    EXPECT_EQ(sc.threshold, 1.2);
}

TEST(Options, BundleAdjustmentParamsIsThePreviousNameOfBundleOptions)
{
    static_assert(std::is_same<BundleAdjustmentParams, BundleOptions>::value, "the previous name is an alias");
    const BundleAdjustmentParams p;
    EXPECT_EQ(p.threshold, 3.0);
    EXPECT_EQ(p.loss, BA_LOSS_HUBER);
}
