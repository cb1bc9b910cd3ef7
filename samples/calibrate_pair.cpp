// calibrate_pair: the paper's algorithm on two fisheye images of a rigid scene (Micusik and Pajdla, CVPR 2003,
// section 4): the lens model (a, b) and the relative motion of the camera, from the images alone.
//
//   calibrate_pair image1.png image2.png [fov_deg=183]
//   e.g. build/bin/calibrate_pair build/demo/render/images/000000.png build/demo/render/images/000001.png 183
#include "cli_parse.hpp"     // the tools' strict numbers (modules/omni/tools)
#include "image_limits.hpp"  // the checks of an image file before it is decoded

#include <opencv2/imgcodecs.hpp>
#include <opencv2/omni.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <iostream>

int main(int argc, char** argv)
{
    if (argc < 3 || argc > 4) {
        std::cerr << "usage: calibrate_pair image1 image2 [fov_deg=183]\n";
        return 2;
    }
    try {
        // The lens's nominal view angle: the only prior.
        const double fov = argc > 3 ? cvomni::tools::parseNumber(argv[3], "fov_deg") : 183.0;
        cvomni::tools::checkRange(fov, "fov_deg", 0, 360, true, true, "degrees");
        cv::Mat images[2];
        for (int k = 0; k < 2; ++k)
            images[k] = cvomni::tools::decodeImageFile(argv[1 + k], cvomni::tools::kDefaultMaxImagePixels, cv::IMREAD_COLOR,
                                                       "", "the sample's pixel limit");
        const cv::Mat img1 = images[0], img2 = images[1];
        // One lens, one resolution: the view field of the first image is that of the second.
        if (img1.size() != img2.size()) {
            std::cerr << "error: the images differ in size: " << argv[1] << " is " << img1.cols << "x" << img1.rows
                      << " but " << argv[2] << " is " << img2.cols << "x" << img2.rows
                      << "; both must come from one camera at one resolution\n";
            return 1;
        }

        // Step 1: the view field (the circle the lens illuminates) gives the centre and the radius R; with the
        // nominal field of view it gives the starting lens a0 = theta_m / R, b0 = 0.
        const cv::omni::ViewField vf = cv::omni::detectViewField(img1);
        const cv::omni::OmniCamera camera0 = vf.camera(fov);
        std::printf("view field: centre (%.2f, %.2f), radius %.2f px\n", vf.center.x, vf.center.y, vf.radius);

        // Correspondences: RootSIFT inside the view field, ratio test and mutual check, best matches first. The
        // features are kept for the guided matching below.
        cv::omni::MatchFeaturesParams mp;
        mp.center = vf.center;
        mp.radius = vf.radius;
        mp.affine = vf.affine;
        const cv::omni::ImageFeatures f1 = cv::omni::detectFeatures(img1, mp), f2 = cv::omni::detectFeatures(img2, mp);
        cv::Mat points1, points2;
        int n = cv::omni::matchFeatures(f1, f2, points1, points2, cv::noArray(), mp);
        std::printf("%d matches\n", n);
        if (n < 15) {
            std::cerr << "too few matches for the 15-point model\n";
            return 1;
        }

        // Steps 2-4: 9-point RANSAC with the field-of-view prior, then 15-point RANSAC for (a, b), the essential
        // matrix from all inliers, refined. The inlier threshold is estimated from the matches (THRESHOLD_AUTO: 3 times
        // their noise scale, reported in info); a number of pixels instead is used as given. The nominal view angle is also a soft
        // prior of the refinement, good to about a degree (as omni_calibrate's --fov-sigma 1): two views leave the
        // scale of theta weakly observed, and a small rotation (a turntable's 10 degrees) can end tens of degrees
        // off at the rim without it.
        const cv::omni::RobustOptions robust; // OMNI_RANSAC, THRESHOLD_AUTO, confidence 0.999, seed 0
        cv::omni::RefineOptions refine;
        refine.fovPriorSigma = 1.0;
        cv::omni::OmniCamera camera;
        cv::Mat inliers;
        cv::omni::OmniEssentialInfo info;
        cv::Mat E = cv::omni::findOmniEssential(points1, points2, camera0, camera, robust, refine, inliers, &info);
        if (E.empty()) {
            std::cerr << "no lens and essential matrix found\n";
            return 1;
        }

        // Guided matching: the features matched again along the epipolar curves of this first estimate (within 3
        // noise scales), then the estimate again from those matches (more of them, and fewer wrong ones).
        cv::Mat g1, g2;
        const int guided = cv::omni::guidedMatchFeatures(f1, f2, camera, E, info.noiseSigma, g1, g2);
        std::printf("guided matching: %d matches (first estimate: %d inliers)\n", guided, info.numInliers);
        if (guided >= std::max(15, info.numInliers)) {
            cv::omni::OmniCamera again;
            cv::omni::OmniEssentialInfo againInfo;
            cv::Mat againInliers;
            const cv::Mat E2 =
                cv::omni::findOmniEssential(g1, g2, camera0, again, robust, refine, againInliers, &againInfo);
            if (!E2.empty()) {
                E = E2;
                camera = again;
                info = againInfo;
                inliers = againInliers;
                points1 = g1;
                points2 = g2;
                n = guided;
            }
        }
        std::printf("noise of the matches %.3f px, inlier threshold %.3f px\n", info.noiseSigma, info.threshold);

        // The motion X2 = R X1 + t (|t| = 1) of the four decompositions of E whose points lie in front of both
        // cameras, for rays that may point backwards (theta > 90 degrees).
        cv::Mat R, t;
        const int good = cv::omni::recoverOmniPose(E, points1, points2, camera, R, t, inliers);

        // How well the two views determine the lens: first-order standard deviations from the inliers.
        const cv::omni::OmniLensUncertainty u =
            cv::omni::omniLensUncertainty(points1, points2, camera, R, t, inliers, refine.fovPriorSigma);
        std::printf("lens: a = %.5f, b = %.5f, view angle %.2f +- %.2f deg at the radius (theta within +- %.2f deg "
                    "over the view field, one standard deviation)\n",
                    camera.a, camera.b, camera.fov, u.fovStdDev, u.rayAngleStdDev);
        for (double frac : {0.25, 0.5, 0.75, 1.0})
            std::printf("  theta(%.2f R) = %.2f deg\n", frac, camera.theta(frac * camera.radius) * 180.0 / CV_PI);
        std::cout << "R =\n" << R << "\nt = " << t.t() << "\n" << good << " of " << n << " matches are inliers\n";
    } catch (const cv::Exception& e) {
        std::cerr << "error: " << e.err << "\n";
        return 1;
    }
    return 0;
}
