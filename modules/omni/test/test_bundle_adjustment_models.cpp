// Bundle adjustment in the lens models other than the paper's (BundleOptions::lensModel): from the division
// lens convertCamera fits to a double-sphere (TUM-VI-like), a Kannala-Brandt or a radial_poly (WoodScape) lens, and
// from perturbed poses, the adjustment in that model recovers the lens well below the division model's own error;
// "auto" keeps division on division data and picks a richer model on the others; the covariance of the model's
// parameters; bad model names.
#include "expect_error.hpp"
#include "opencv2/omni/bundle_adjustment.hpp"
#include "opencv2/omni/lens.hpp"

#include "omni_synthetic.hpp"
#include "sequence_synthetic.hpp"
#include "random_draws.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

using namespace cv;
using namespace cv::omni;
using namespace omni_test;

namespace {

/** Observations of one camera on a general path (makeSequence's Motion::General: a circle with pan, tilt and roll):
track id = point id, one noisy pixel per (frame, point) inside the view field and the image. */
struct Scene {
    OmniCamera camera;
    std::vector<Matx33d> R_cw;
    std::vector<Vec3d> t_cw;
    Mat frames, tracks, pixels;
};

Scene makeScene(const OmniCamera& cam, int numFrames, double sigma, uint64_t seed, int numPoints = 1200)
{
    // The general sequence's poses and points (its own division camera is not used).
    const Sequence seq = makeSequence(Motion::General, numFrames, 0.0, 0.0, seed, numPoints);
    Scene s;
    s.camera = cam;
    s.R_cw = seq.R_cw;
    s.t_cw = seq.t_cw;
    RNG rng(seed + 1000);
    std::vector<int> f, t;
    std::vector<Point2d> u;
    for (int fr = 0; fr < numFrames; ++fr)
        for (size_t i = 0; i < seq.world.size(); ++i) {
            const Vec3d Xc = s.R_cw[fr] * seq.world[i] + s.t_cw[fr];
            if (norm(Xc) < 0.3)
                continue;
            Point2d q;
            if (!cam.rayToPixel(Xc, q) || norm(q - cam.center) > cam.radius - 1.0)
                continue;
            if (cam.width > 0 && !(q.x >= 1 && q.y >= 1 && q.x <= cam.width - 1 && q.y <= cam.height - 1))
                continue;
            f.push_back(fr);
            t.push_back(static_cast<int>(i));
            u.push_back(q + omni_test::gaussianPoint(rng, sigma));
        }
    Mat(f, true).copyTo(s.frames);
    Mat(t, true).copyTo(s.tracks);
    Mat(u, true).reshape(1).copyTo(s.pixels);
    return s;
}

/** The true poses with those of frames >= 2 perturbed (about 1 degree and 5 cm; frames 0 and 1 fix the gauge). */
void perturbPoses(const Scene& s, uint64_t seed, std::vector<Matx33d>& R, std::vector<Vec3d>& t)
{
    RNG rng(seed);
    R = s.R_cw;
    t = s.t_cw;
    for (size_t f = 2; f < R.size(); ++f) {
        const Vec3d w = normalize(omni_test::gaussianVec3(rng, 1)) * (CV_PI / 180);
        const Vec3d C = -(R[f].t() * t[f]) + omni_test::gaussianVec3(rng, 0.05);
        R[f] = rotationFromAxisAngle(w) * R[f];
        t[f] = -(R[f] * C);
    }
}

/** A TUM-VI-like double-sphere lens (its camera 0, pixel centres at +0.5): 512 x 512, about 195 degrees. */
OmniCamera tumviCamera()
{
    return OmniCamera::fromModel("ds", {158.286, 158.274, 254.961 + 0.5, 256.889 + 0.5, -0.17213, 0.59312}, 512, 512,
                                 -1, 195.0);
}

/** A Kannala-Brandt lens of 190 degrees whose periphery the division model cannot follow. */
OmniCamera kbCamera()
{
    return OmniCamera::fromModel("kb", {250.0, 250.0, 400.5, 399.5, -0.05, 0.01, 0.0, 0.0}, 800, 800, -1, 190.0);
}

BundleAdjustmentResult adjustFromDivision(const Scene& s, const std::string& model, double& divisionFitErr,
                                          BundleOptions params = BundleOptions())
{
    OmniCamera division;
    divisionFitErr = convertCamera(s.camera, "division", division);
    std::vector<Matx33d> R;
    std::vector<Vec3d> t;
    perturbPoses(s, 7, R, t);
    params.lensModel = model;
    return bundleAdjustOmni(s.frames, s.tracks, s.pixels, division, R, t, params);
}

} // namespace

TEST(BundleAdjustmentModels, DoubleSphereRecoveredFromTheDivisionLens)
{
    const Scene s = makeScene(tumviCamera(), 10, 0.3, 21);
    ASSERT_GT(s.frames.rows, 2000);
    double fitErr = 0;
    const BundleAdjustmentResult div = adjustFromDivision(s, "division", fitErr);
    const BundleAdjustmentResult ds = adjustFromDivision(s, "ds", fitErr);
    const double divErr = maxRayAngleBetween(s.camera, div.camera), dsErr = maxRayAngleBetween(s.camera, ds.camera);
    std::printf("TUM-VI ds: division fit %.3f deg, division BA %.3f deg (rms %.3f px), ds BA %.4f deg (rms %.3f px)\n",
                fitErr, divErr, div.finalRms, dsErr, ds.finalRms);
    EXPECT_EQ(ds.camera.model, "ds");
    EXPECT_GT(fitErr, 0.5); // the division model cannot hold this lens: the test means something
    EXPECT_GT(divErr, 1.0);
    EXPECT_LT(dsErr, 0.1); // from the true lens: 0.055 deg (10 frames, 0.3 px noise)
    EXPECT_LT(dsErr, 0.2 * fitErr);
    EXPECT_LT(ds.finalRms, 0.4);
    EXPECT_GT(ds.numInliers, 0.95 * s.frames.rows);
}

TEST(BundleAdjustmentModels, KannalaBrandtRecoveredFromTheDivisionLens)
{
    const Scene s = makeScene(kbCamera(), 10, 0.3, 22);
    ASSERT_GT(s.frames.rows, 2000);
    double fitErr = 0;
    const BundleAdjustmentResult div = adjustFromDivision(s, "division", fitErr);
    const BundleAdjustmentResult kb = adjustFromDivision(s, "kb", fitErr);
    const double divErr = maxRayAngleBetween(s.camera, div.camera), kbErr = maxRayAngleBetween(s.camera, kb.camera);
    std::printf("kb: division fit %.3f deg, division BA %.3f deg (rms %.3f px), kb BA %.4f deg (rms %.3f px)\n", fitErr,
                divErr, div.finalRms, kbErr, kb.finalRms);
    EXPECT_EQ(kb.camera.model, "kb");
    EXPECT_GT(fitErr, 0.5);
    EXPECT_GT(divErr, 0.5);
    EXPECT_LT(kbErr, 0.1);
    EXPECT_LT(kbErr, 0.2 * fitErr);
    EXPECT_LT(kb.finalRms, 0.4);
}

TEST(BundleAdjustmentModels, RadialPolyOfWoodScapeRecoveredFromTheDivisionLens)
{
    // WoodScape's front camera at 0.8 of its size: its principal point is relative to the image centre, so the
    // adjustment needs the camera's image size.
    const OmniCamera truth = OmniCamera::fromModel(
        "radial_poly", {339.749 * 0.8, -31.988 * 0.8, 48.275 * 0.8, -7.201 * 0.8, 3.942 * 0.8, -3.093 * 0.8, 1.0}, 1024,
        773, -1, 190.0);
    const Scene s = makeScene(truth, 10, 0.3, 25);
    double fitErr = 0;
    const BundleAdjustmentResult r = adjustFromDivision(s, "radial_poly", fitErr);
    const double err = maxRayAngleBetween(s.camera, r.camera);
    std::printf("WoodScape radial_poly: division fit %.3f deg, radial_poly BA %.4f deg (rms %.3f px)\n", fitErr, err,
                r.finalRms);
    EXPECT_EQ(r.camera.model, "radial_poly");
    EXPECT_GT(fitErr, 0.3);
    EXPECT_LT(err, 0.1);
    EXPECT_LT(err, 0.25 * fitErr);
    OmniCamera division;
    convertCamera(s.camera, "division", division);
    division.width = division.height = 0;
    BundleOptions p;
    p.lensModel = "radial_poly";
    expectThrowsWith([&] { bundleAdjustOmni(s.frames, s.tracks, s.pixels, division, s.R_cw, s.t_cw, p); },
                     "image size");
}

TEST(BundleAdjustmentModels, AutoKeepsDivisionOnDivisionDataAndLeavesItOnOthers)
{
    const Scene sd = makeScene(sequenceCamera(), 10, 0.3, 23);
    double fitErr = 0;
    const BundleAdjustmentResult onDivision = adjustFromDivision(sd, "auto", fitErr);
    EXPECT_EQ(onDivision.camera.model, "division");
    EXPECT_LT(maxRayAngleBetween(sd.camera, onDivision.camera), 0.05);

    const Scene sds = makeScene(tumviCamera(), 10, 0.3, 21);
    const BundleAdjustmentResult onDs = adjustFromDivision(sds, "auto", fitErr);
    std::printf("auto on ds data: %s, %.4f deg\n", onDs.camera.model.c_str(),
                maxRayAngleBetween(sds.camera, onDs.camera));
    EXPECT_NE(onDs.camera.model, "division");
    EXPECT_LT(maxRayAngleBetween(sds.camera, onDs.camera), 0.1);

    const Scene skb = makeScene(kbCamera(), 10, 0.3, 22);
    const BundleAdjustmentResult onKb = adjustFromDivision(skb, "auto", fitErr);
    std::printf("auto on kb data: %s, %.4f deg\n", onKb.camera.model.c_str(),
                maxRayAngleBetween(skb.camera, onKb.camera));
    EXPECT_NE(onKb.camera.model, "division");
    EXPECT_LT(maxRayAngleBetween(skb.camera, onKb.camera), 0.1);
}

TEST(BundleAdjustmentModels, ParameterCovarianceOfTheModel)
{
    const Scene s = makeScene(tumviCamera(), 10, 0.3, 21);
    double fitErr = 0;
    const BundleAdjustmentResult r = adjustFromDivision(s, "ds", fitErr);
    ASSERT_EQ(r.lensParamCovariance.rows, 6);
    ASSERT_EQ(r.lensParamCovariance.cols, 6);
    for (int k = 0; k < 6; ++k) {
        for (int j = 0; j < 6; ++j)
            EXPECT_TRUE(std::isfinite(r.lensParamCovariance.at<double>(k, j)));
        if (k == 2 || k == 3) // the principal point is held without refineCenter
            EXPECT_EQ(r.lensParamCovariance.at<double>(k, k), 0.0);
        else
            EXPECT_GT(r.lensParamCovariance.at<double>(k, k), 0.0) << "parameter " << k;
    }
    EXPECT_TRUE(std::isfinite(r.rayAngleStdDev));
    EXPECT_GT(r.rayAngleStdDev, 0.0);
    // The error of the result is of the order of its standard deviation.
    EXPECT_LT(maxRayAngleBetween(s.camera, r.camera), 10 * r.rayAngleStdDev + 0.005);

    BundleOptions withCentre;
    withCentre.refineCenter = true;
    const BundleAdjustmentResult rc = adjustFromDivision(s, "ds", fitErr, withCentre);
    for (int k = 0; k < 6; ++k)
        EXPECT_GT(rc.lensParamCovariance.at<double>(k, k), 0.0) << "parameter " << k;
}

TEST(BundleAdjustmentModels, BadModelNames)
{
    const Scene s = makeScene(sequenceCamera(), 4, 0.5, 24, 200);
    for (const std::string name : {"fisheye", "KB", "division "}) {
        BundleOptions p;
        p.lensModel = name;
        expectThrowsWith([&] { bundleAdjustOmni(s.frames, s.tracks, s.pixels, s.camera, s.R_cw, s.t_cw, p); },
                         "'" + name + "'");
    }
    // The exact view angle is the division model's alone.
    BundleOptions exact;
    exact.lensModel = "kb";
    exact.fovPrior = 183;
    exact.fovPriorSigma = -1;
    expectThrowsWith([&] { bundleAdjustOmni(s.frames, s.tracks, s.pixels, s.camera, s.R_cw, s.t_cw, exact); },
                     "kb lens takes a soft prior");
}
