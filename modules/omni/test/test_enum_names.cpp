// The prefixed enumerators of the public headers, and the previous unprefixed names kept (deprecated) for one
// release: the old names must still compile, have the enum's type and equal the new ones, and the new names
// must not clash with calib3d's under both using-directives.
#include "opencv2/omni.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include <type_traits>

using namespace cv;
using namespace cv::omni;

namespace {

// Unqualified under `using namespace cv; using namespace cv::omni;`: these would be ambiguous if the library still
// spelled them RANSAC / LMEDS.
static_assert(OMNI_RANSAC == 8 && OMNI_LMEDS == 4 && OMNI_LEAST_SQUARES == 0, "OpenCV's calib3d values");
static_assert(int(OMNI_RANSAC) == int(cv::RANSAC) && int(OMNI_LMEDS) == int(cv::LMEDS), "calib3d's values");
static_assert(UNDISTORT_PERSPECTIVE == 1 && UNDISTORT_EQUIRECTANGULAR == 2 && UNDISTORT_CUBEMAP == 3, "modes");

#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
#endif
static_assert(std::is_same_v<decltype(cv::omni::RANSAC), OmniEstimationMethod>, "same enum");
static_assert(cv::omni::RANSAC == OMNI_RANSAC && cv::omni::LMEDS == OMNI_LMEDS &&
                  cv::omni::LEAST_SQUARES == OMNI_LEAST_SQUARES,
              "deprecated estimation methods equal the new ones");
static_assert(std::is_same_v<decltype(cv::omni::PERSPECTIVE), UndistortMode>, "same enum");
static_assert(cv::omni::PERSPECTIVE == UNDISTORT_PERSPECTIVE && cv::omni::EQUIRECTANGULAR == UNDISTORT_EQUIRECTANGULAR &&
                  cv::omni::CUBEMAP == UNDISTORT_CUBEMAP,
              "deprecated undistortion modes equal the new ones");

TEST(EnumNames, DeprecatedNamesStillWork)
{
    const OmniCamera cam = OmniCamera::fromViewField(Point2d(32, 32), 30.0, 183.0);
    Mat a1, a2, b1, b2;
    initUndistortMap(cam, cv::omni::PERSPECTIVE, Size(16, 12), a1, a2);
    initUndistortMap(cam, UNDISTORT_PERSPECTIVE, Size(16, 12), b1, b2);
    EXPECT_EQ(norm(a1, b1, NORM_INF), 0.0);
    EXPECT_EQ(norm(a2, b2, NORM_INF), 0.0);

    // The old method name is accepted where the new one is (the call reaches the argument checks).
    OmniCamera out;
    EXPECT_THROW(findOmniEssential(Mat(), Mat(), cam, out, cv::omni::RANSAC), cv::Exception);
    EXPECT_THROW(findEssentialWithLens(Mat(), Mat(), cam, cv::omni::LEAST_SQUARES), cv::Exception);
}
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

TEST(EnumNames, TypedParametersRejectUnknownValues)
{
    const OmniCamera cam = OmniCamera::fromViewField(Point2d(32, 32), 30.0, 183.0);
    Mat m1, m2;
    EXPECT_THROW(initUndistortMap(cam, UndistortMode(0), Size(16, 12), m1, m2), cv::Exception);
    EXPECT_THROW(cubemapFaceRotation(CubemapFace(-1)), cv::Exception);
    BundleAdjustmentParams ba;
    EXPECT_EQ(ba.loss, BA_LOSS_HUBER);
    OmniMotionSelection sel;
    EXPECT_EQ(sel.motion, OMNI_MOTION_GENERAL);
    SequenceCalibration sc;
    EXPECT_EQ(sc.approach, SEQUENCE_MEDIAN_RANSAC);
}

} // namespace
