// calibrateRig on synthetic rigs (rig_synthetic.hpp): ring4 at one instant and over frames, dual with the overlap at
// the rims only, a different lens model per camera, masks, a camera without overlap, frames missing for one camera, a
// rig of one camera against calibrateSequence, and the errors of bad input.
#include "opencv2/omni/bundle_adjustment.hpp"
#include "opencv2/omni/lens.hpp"
#include "opencv2/omni/rig.hpp"
#include "opencv2/omni/sequence.hpp"

#include "expect_error.hpp"
#include "rig/rig_initialisation.hpp"
#include "rig_synthetic.hpp"

#include <gtest/gtest.h>

using namespace cv;
using omni_test::angleDeg;
using omni_test::rotationAngleDeg;

namespace {

omni::RigCalibrationParams paramsFor(const omni_test::SyntheticRig& rig, const std::vector<std::string>& models)
{
    omni::RigCalibrationParams p;
    p.baseline = rig.baseline;
    p.lensModels = models;
    return p;
}

Vec3d centreInRig(const Matx33d& R, const Vec3d& t) { return -(R.t() * t); }

/** Every linked camera's lens within lensDeg (largest ray-angle error over the view field), rotation within rotDeg and
direction of its centre in the rig within dirDeg. */
void expectRig(const omni_test::SyntheticRig& rig, const omni::RigCalibration& r, double lensDeg, double rotDeg,
               double dirDeg)
{
    ASSERT_EQ(r.cameras.size(), rig.truth.size());
    for (size_t c = 0; c < rig.truth.size(); ++c) {
        const omni::RigCameraCalibration& rc = r.cameras[c];
        SCOPED_TRACE(rc.name);
        EXPECT_TRUE(rc.extrinsicKnown);
        EXPECT_EQ(rc.camera.model, rig.truth[c].model);
        EXPECT_LE(omni::maxRayAngleBetween(rig.truth[c], rc.camera), lensDeg);
        EXPECT_LE(rotationAngleDeg(rc.R_cr, rig.R_cr[c]), rotDeg);
        if (c > 0) {
            EXPECT_LE(angleDeg(centreInRig(rc.R_cr, rc.t_cr), centreInRig(rig.R_cr[c], rig.t_cr[c])), dirDeg);
        }
        EXPECT_GT(rc.numInliers, 100);
        EXPECT_TRUE(std::isfinite(rc.rayAngleStdDev) && rc.rayAngleStdDev > 0);
        if (c > 0) {
            EXPECT_TRUE(std::isfinite(rc.rotationStdDev) && rc.rotationStdDev > 0);
        }
    }
    // The baseline is the scale.
    EXPECT_NEAR(norm(centreInRig(r.cameras[1].R_cr, r.cameras[1].t_cr)), rig.baseline, 1e-9);
}

} // namespace

TEST(Rig, Ring4OneInstant)
{
    omni_test::RigSpec spec;
    spec.frames = 1;
    spec.sigma = 0.2;
    spec.numPoints = 800;
    const omni_test::SyntheticRig rig = omni_test::makeRig(spec);
    const omni::RigCalibration r = omni::calibrateRig(rig.cameras, rig.pairs, paramsFor(rig, {}));
    // One instant: the lens's scale of theta trades against the depths over the short baselines (a mirrored rig would
    // be 180 degrees off); the view fields' view angle (here the true one) holds it.
    expectRig(rig, r, 0.3, 0.1, 3.0);
    EXPECT_EQ(r.framePosed, std::vector<uchar>{1});
    EXPECT_LT(r.finalRms, 0.4);
}

TEST(Rig, Ring4OverFramesMixedModels)
{
    omni_test::RigSpec spec;
    spec.frames = 3;
    spec.numPoints = 800;
    spec.models = {"kb", "division", "eucm", "division"};
    const omni_test::SyntheticRig rig = omni_test::makeRig(spec);
    const omni::RigCalibration r = omni::calibrateRig(rig.cameras, rig.pairs, paramsFor(rig, spec.models));
    expectRig(rig, r, 0.2, 0.05, 2.0);
}

TEST(Rig, Ring4OverFrames)
{
    omni_test::RigSpec spec;
    spec.frames = 3;
    spec.numPoints = 1000;
    const omni_test::SyntheticRig rig = omni_test::makeRig(spec);
    const omni::RigCalibration r = omni::calibrateRig(rig.cameras, rig.pairs, paramsFor(rig, {}));
    expectRig(rig, r, 0.1, 0.05, 2.0);
    // The frames: the world is the rig at frame 0, so the relative motions are compared.
    for (int f = 1; f < spec.frames; ++f) {
        EXPECT_TRUE(r.framePosed[f]);
        const Matx33d Rrel = r.R_rw[f] * r.R_rw[0].t(), Rtrue = rig.R_rw[f] * rig.R_rw[0].t();
        EXPECT_LE(rotationAngleDeg(Rrel, Rtrue), 0.05);
        const Vec3d Ce = centreInRig(r.R_rw[f], r.t_rw[f]) - centreInRig(r.R_rw[0], r.t_rw[0]);
        const Vec3d Ct = rig.R_rw[0] * (centreInRig(rig.R_rw[f], rig.t_rw[f]) - centreInRig(rig.R_rw[0], rig.t_rw[0]));
        EXPECT_LE(norm(Ce - Ct), 0.01 * norm(Ct)); // metric: the baseline gives the scale
    }
    // Per match errors and inliers: most true matches are inliers, the outliers are not.
    int in = 0, total = 0;
    for (size_t k = 0; k < rig.pairs.size(); ++k) {
        ASSERT_EQ(r.inliers[k].rows, rig.pairs[k].points1.rows);
        in += countNonZero(r.inliers[k]);
        total += r.inliers[k].rows;
    }
    EXPECT_GT(in, 0.85 * total);
    EXPECT_LT(in, 0.97 * total); // 5 % outliers
}

TEST(Rig, DualBackToBackRimBand)
{
    // Two 200-degree lenses back to back: the cameras of one instant overlap in a band of 20 degrees at the rims.
    omni_test::RigSpec spec;
    spec.layout = "dual";
    spec.frames = 3;
    spec.numPoints = 1000;
    spec.models = {"ds", "kb"};
    const omni_test::SyntheticRig rig = omni_test::makeRig(spec);
    const omni::RigCalibration r = omni::calibrateRig(rig.cameras, rig.pairs, paramsFor(rig, spec.models));
    expectRig(rig, r, 0.15, 0.1, 5.0);
}

TEST(Rig, DualStepsAlongTheAxes)
{
    // Steps along the dual's optical axes (every radial line kept: those pairs leave the lens undetermined, their own
    // lens can be tens of degrees off) and 90-degree turns: the lens comes from the pairs that determine it.
    omni_test::RigSpec spec;
    spec.layout = "dual";
    spec.motion = "u-shape";
    spec.frames = 5;
    spec.numPoints = 1000;
    const omni_test::SyntheticRig rig = omni_test::makeRig(spec);
    const omni::RigCalibration r = omni::calibrateRig(rig.cameras, rig.pairs, paramsFor(rig, {}));
    expectRig(rig, r, 0.1, 0.05, 3.0);
}

namespace {

/** Every pair of rig with its true motion (X_2 = R X_1 + t, |t| = 1), as the initialisation estimates it; the pairs of
two cameras with t negated where crossMirrored. */
std::vector<omni::detail::RigPairEstimate> trueEstimates(const omni_test::SyntheticRig& rig, bool crossMirrored)
{
    std::vector<omni::detail::RigPairEstimate> est;
    for (const omni::RigPair& p : rig.pairs) {
        const Matx33d R1 = rig.R_cr[p.camera1] * rig.R_rw[p.frame1], R2 = rig.R_cr[p.camera2] * rig.R_rw[p.frame2];
        const Vec3d t1 = rig.R_cr[p.camera1] * rig.t_rw[p.frame1] + rig.t_cr[p.camera1];
        const Vec3d t2 = rig.R_cr[p.camera2] * rig.t_rw[p.frame2] + rig.t_cr[p.camera2];
        omni::detail::RigPairEstimate e;
        e.valid = true;
        e.numInliers = p.points1.rows;
        e.R = R2 * R1.t();
        e.t = normalize(t2 - e.R * t1);
        if (crossMirrored && p.camera1 != p.camera2)
            e.t = -e.t;
        est.push_back(e);
    }
    return est;
}

} // namespace

TEST(Rig, InitialOffsetsFollowTheMotionWhereThePairsOfOneInstantVoteForTheMirror)
{
    // Back to back, every meridian is an epipolar curve of the two cameras: matches slid along it (repeated texture
    // along the rims) pass every epipolar test, and where they outnumber the true matches of the narrow overlap the
    // pairs of one instant give camera 1's offset mirrored, which the adjustment cannot undo (the scale camera's
    // centre stays on its sphere). Where the rig turns, the cameras' own motions tell the sign.
    omni_test::RigSpec spec;
    spec.layout = "dual";
    spec.motion = "u-shape";
    spec.frames = 5;
    spec.numPoints = 300;
    const omni_test::SyntheticRig rig = omni_test::makeRig(spec);
    const omni::RigCalibrationParams params = paramsFor(rig, {});
    const omni::detail::RigInput in = omni::detail::checkRigInput(rig.cameras, rig.pairs, params);
    const Vec3d trueC1 = centreInRig(rig.R_cr[1], rig.t_cr[1]);
    for (bool crossMirrored : {false, true}) {
        SCOPED_TRACE(crossMirrored ? "the pairs of one instant mirrored" : "true pairs");
        const omni::detail::RigPoses poses =
            omni::detail::initialRigPoses(in, trueEstimates(rig, crossMirrored), {1, 1}, rig.baseline);
        EXPECT_LE(angleDeg(centreInRig(poses.R_cr[1], poses.t_cr[1]), trueC1), 1.0);
        // The turns' frame centres follow (those of the steps along the axes have their lengths from a weak prior).
        for (int f : {2, 4}) {
            const Vec3d Ce = -(poses.R_rw[f].t() * poses.t_rw[f]) + poses.R_rw[f - 1].t() * poses.t_rw[f - 1];
            const Vec3d Ct = -(rig.R_rw[f].t() * rig.t_rw[f]) + rig.R_rw[f - 1].t() * rig.t_rw[f - 1];
            EXPECT_LE(angleDeg(Ce, Ct), 5.0) << "frame " << f;
        }
    }
    // One instant: nothing but the vote tells the sign (no motion): the mirrored vote stands.
    omni_test::RigSpec one = spec;
    one.frames = 1;
    const omni_test::SyntheticRig still = omni_test::makeRig(one);
    const omni::detail::RigInput in1 = omni::detail::checkRigInput(still.cameras, still.pairs, paramsFor(still, {}));
    const omni::detail::RigPoses p1 =
        omni::detail::initialRigPoses(in1, trueEstimates(still, true), {1, 1}, still.baseline);
    EXPECT_GE(angleDeg(centreInRig(p1.R_cr[1], p1.t_cr[1]), centreInRig(still.R_cr[1], still.t_cr[1])), 179.0);
}

TEST(Rig, SharedLens)
{
    omni_test::RigSpec spec;
    spec.layout = "dual";
    spec.frames = 3;
    spec.numPoints = 1000;
    const omni_test::SyntheticRig rig = omni_test::makeRig(spec); // both division lenses of one (fov, b)
    omni::RigCalibrationParams p = paramsFor(rig, {});
    p.sharedLens = true;
    const omni::RigCalibration r = omni::calibrateRig(rig.cameras, rig.pairs, p);
    EXPECT_EQ(r.cameras[0].camera.a, r.cameras[1].camera.a);
    EXPECT_EQ(r.cameras[0].camera.b, r.cameras[1].camera.b);
    EXPECT_NE(r.cameras[0].camera.center, r.cameras[1].camera.center); // each keeps its view field
    expectRig(rig, r, 0.1, 0.1, 5.0);
}

TEST(Rig, CameraWithItsOwnFramesOnly)
{
    omni_test::RigSpec spec;
    spec.frames = 3;
    spec.numPoints = 1000;
    omni_test::SyntheticRig rig = omni_test::makeRig(spec);
    std::vector<omni::RigPair> pairs;
    for (const omni::RigPair& p : rig.pairs)
        if (p.camera1 == p.camera2 || (p.camera1 != 3 && p.camera2 != 3))
            pairs.push_back(p);
    const omni::RigCalibration r = omni::calibrateRig(rig.cameras, pairs, paramsFor(rig, {}));
    EXPECT_FALSE(r.cameras[3].extrinsicKnown);
    EXPECT_EQ(r.cameras[3].R_cr, Matx33d::eye());
    EXPECT_TRUE(std::isinf(r.cameras[3].rotationStdDev));
    EXPECT_LE(omni::maxRayAngleBetween(rig.truth[3], r.cameras[3].camera), 0.5); // from its own frames alone
    for (int c = 0; c < 3; ++c) {
        EXPECT_TRUE(r.cameras[c].extrinsicKnown);
        EXPECT_LE(rotationAngleDeg(r.cameras[c].R_cr, rig.R_cr[c]), 0.05);
        EXPECT_LE(omni::maxRayAngleBetween(rig.truth[c], r.cameras[c].camera), 0.1);
    }
}

TEST(Rig, FramesMissingForOneCamera)
{
    omni_test::RigSpec spec;
    spec.frames = 3;
    spec.numPoints = 1000;
    omni_test::SyntheticRig rig = omni_test::makeRig(spec);
    std::vector<omni::RigPair> pairs;
    for (const omni::RigPair& p : rig.pairs)
        if (!((p.camera1 == 2 && p.frame1 == 1) || (p.camera2 == 2 && p.frame2 == 1)))
            pairs.push_back(p);
    ASSERT_LT(pairs.size(), rig.pairs.size());
    const omni::RigCalibration r = omni::calibrateRig(rig.cameras, pairs, paramsFor(rig, {}));
    rig.pairs = pairs;
    expectRig(rig, r, 0.1, 0.05, 2.0);
}

TEST(Rig, MaskedPixelsAreNotUsed)
{
    omni_test::RigSpec spec;
    spec.frames = 3;
    spec.numPoints = 1000;
    omni_test::SyntheticRig rig = omni_test::makeRig(spec);
    // Camera 1's left half is the rig's body.
    rig.cameras[1].mask = Mat(spec.size, spec.size, CV_8U, Scalar(255));
    rig.cameras[1].mask.colRange(0, spec.size / 2).setTo(0);
    const omni::RigCalibration r = omni::calibrateRig(rig.cameras, rig.pairs, paramsFor(rig, {}));
    int masked = 0;
    for (size_t k = 0; k < rig.pairs.size(); ++k) {
        const omni::RigPair& p = rig.pairs[k];
        for (int n = 0; n < p.points1.rows; ++n) {
            const bool hidden = (p.camera1 == 1 && p.points1.at<double>(n, 0) < spec.size / 2) ||
                                (p.camera2 == 1 && p.points2.at<double>(n, 0) < spec.size / 2);
            if (hidden) {
                ++masked;
                EXPECT_EQ(r.inliers[k].at<uchar>(n), 0);
                EXPECT_EQ(r.errors[k].at<double>(n), -1);
            }
        }
    }
    EXPECT_GT(masked, 100);
    expectRig(rig, r, 0.15, 0.1, 2.0);
}

TEST(Rig, OneCameraIsCalibrateSequence)
{
    omni_test::RigSpec spec;
    spec.frames = 4;
    spec.numPoints = 1000;
    const omni_test::SyntheticRig rig = omni_test::makeRig(spec);
    std::vector<omni::RigPair> own;
    std::vector<Mat> P1, P2;
    Mat pf(0, 2, CV_32S);
    for (const omni::RigPair& p : rig.pairs)
        if (p.camera1 == 0 && p.camera2 == 0) {
            own.push_back(p);
            P1.push_back(p.points1);
            P2.push_back(p.points2);
            pf.push_back(Mat(Matx<int, 1, 2>(p.frame1, p.frame2)));
        }
    const omni::RigCalibrationParams params;
    const omni::RigCalibration r = omni::calibrateRig({rig.cameras[0]}, own, params);
    // The same by hand: calibrateSequence from the view field, then bundleAdjustSequence.
    const omni::OmniCamera& v = rig.cameras[0].camera;
    omni::OmniCamera prior = omni::OmniCamera::fromViewField(v.center, v.radius, v.fov, v.scale);
    prior.width = v.width;
    prior.height = v.height;
    const omni::SequenceCalibration seq =
        omni::calibrateSequence(P1, P2, prior, omni::SEQUENCE_MEDIAN_RANSAC, pf, omni::SequenceParams());
    omni::BundleOptions bp; // bundleAdjustSequence's defaults: the rig's track rules are not a lone camera's
    bp.fovPrior = v.fov;
    const omni::BundleAdjustmentResult b = omni::bundleAdjustSequence(P1, P2, seq, pf, bp);
    EXPECT_EQ(r.cameras[0].camera.a, b.camera.a);
    EXPECT_EQ(r.cameras[0].camera.b, b.camera.b);
    EXPECT_EQ(r.cameras[0].rayAngleStdDev, b.rayAngleStdDev);
    EXPECT_TRUE(r.cameras[0].extrinsicKnown); // camera 0 is the rig
    for (int f = 0; f < spec.frames; ++f) {
        EXPECT_EQ(r.R_rw[f], b.R_cw[f]);
        EXPECT_EQ(r.t_rw[f], b.t_cw[f]);
    }
    EXPECT_EQ(r.finalRms, b.finalRms);
    EXPECT_LE(omni::maxRayAngleBetween(rig.truth[0], r.cameras[0].camera), 0.3);
}

TEST(Rig, BadInput)
{
    omni_test::RigSpec spec;
    spec.frames = 2;
    spec.numPoints = 400;
    const omni_test::SyntheticRig rig = omni_test::makeRig(spec);
    const omni::RigCalibrationParams params = paramsFor(rig, {});
    // A camera with no overlap and no frames of its own.
    std::vector<omni::RigCamera> five = rig.cameras;
    five.push_back(rig.cameras[0]);
    five.back().name = "lonely";
    omni_test::expectThrowsWith([&] { omni::calibrateRig(five, rig.pairs, params); }, "camera 'lonely' has no pair");
    // Images of different sizes within a camera.
    std::vector<omni::RigPair> pairs = rig.pairs;
    pairs[0].imageSize1 = Size(spec.size, spec.size);
    pairs[0].imageSize2 = Size(spec.size / 2, spec.size / 2);
    omni_test::expectThrowsWith([&] { omni::calibrateRig(rig.cameras, pairs, params); }, "every image of one camera must have one size");
    // A point outside its image.
    pairs = rig.pairs;
    pairs[1].points2 = pairs[1].points2.clone();
    pairs[1].points2.at<double>(0, 0) = spec.size + 10;
    omni_test::expectThrowsWith([&] { omni::calibrateRig(rig.cameras, pairs, params); }, "pairs[1].points2[0]");
    // A mask of another size.
    std::vector<omni::RigCamera> masked = rig.cameras;
    masked[2].mask = Mat::ones(10, 10, CV_8U);
    omni_test::expectThrowsWith([&] { omni::calibrateRig(masked, rig.pairs, params); }, "camera 'cam2': the mask is 10 x 10");
    // Indices, lengths, options.
    pairs = rig.pairs;
    pairs[0].camera2 = 7;
    omni_test::expectThrowsWith([&] { omni::calibrateRig(rig.cameras, pairs, params); }, "pairs[0] refers to camera");
    pairs = rig.pairs;
    pairs[0].points2 = pairs[0].points2.rowRange(0, 5).clone();
    omni_test::expectThrowsWith([&] { omni::calibrateRig(rig.cameras, pairs, params); }, "pairs[0] has");
    omni::RigCalibrationParams bad = params;
    bad.baseline = 0;
    omni_test::expectThrowsWith([&] { omni::calibrateRig(rig.cameras, rig.pairs, bad); }, "baseline must be a positive distance");
    bad = params;
    bad.lensModels = {"ds", "kb"};
    omni_test::expectThrowsWith([&] { omni::calibrateRig(rig.cameras, rig.pairs, bad); }, "lensModels has 2 entries");
    bad.lensModels = {"division", "fisheye", "division", "division"};
    omni_test::expectThrowsWith([&] { omni::calibrateRig(rig.cameras, rig.pairs, bad); }, "lens model 'fisheye'");
    omni_test::expectThrowsWith([&] { omni::calibrateRig({}, rig.pairs, params); }, "at least one camera");
    std::vector<omni::RigCamera> noSize = rig.cameras;
    noSize[0].camera.width = 0;
    omni_test::expectThrowsWith([&] { omni::calibrateRig(noSize, rig.pairs, params); }, "its image size");
}
