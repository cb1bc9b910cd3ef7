// KeyframeSelector on synthetic fisheye sequences (a division lens of 183 degrees, written out in
// synthetic_images.hpp) of a random panorama (fixed seeds), and keyframePairs / KeyframeVocabulary of
// keyframe_overlap.hpp.
#include "expect_error.hpp"
#include "keyframe_overlap.hpp"
#include "opencv2/omni/keyframes.hpp"
#include "synthetic_images.hpp"

#include <gtest/gtest.h>
#include <opencv2/features2d.hpp>

#include <algorithm>
#include <cstdio>
#include <map>
#include <vector>

using namespace cv;
using namespace cv::omni;
using namespace omni_test;

namespace {

const Size kSize(320, 320);
const double kFov = 183.0;

TestLens lens() { return TestLens::make(Point2d(160, 160), 150, kFov, -0.2); }

OmniCamera cameraOf(const TestLens& L)
{
    OmniCamera c(L.a, L.b, L.c, L.radius, kFov, L.scale);
    return c;
}

/** Frame k of a turntable, `degPerFrame` about the vertical axis, 8-bit BGR. */
Mat turntableFrame(int k, double degPerFrame, uint64_t seed = 7)
{
    static std::map<uint64_t, Mat> panos;
    static std::map<std::pair<uint64_t, double>, Mat> frames;  // rendered once per angle
    if (!panos.count(seed))
        panos[seed] = randomPanorama(Size(1440, 720), seed, 3000);
    const std::pair<uint64_t, double> key(seed, degPerFrame * k);
    if (!frames.count(key)) {
        Mat f = renderFisheye(kSize, lens(), equirectTexture(panos[seed]), rotY(degPerFrame * k), 2), u8;
        f.convertTo(u8, CV_8UC3, 255.0);
        frames[key] = u8;
    }
    return frames[key];
}

} // namespace

TEST(Keyframes, turntable_steps_by_the_angle_on_the_sphere)
{
    // 1 degree per frame, a keyframe every 4 degrees of median ray displacement. For a rotation of phi about an
    // axis, a ray at angle alpha to the axis moves by about phi sin(alpha): the median over the field of view lies
    // between half and all of phi, so the median displacement per frame since the keyframe is in (0.5, 1] deg.
    KeyframeParams p;
    p.minAngle = 4.0;
    KeyframeSelector sel(cameraOf(lens()), p);
    std::vector<KeyframeDecision> ds;
    const int n = 30;
    int last = 0;
    for (int k = 0; k < n; ++k) {
        ds.push_back(sel.add(turntableFrame(k, 1.0)));
        const KeyframeDecision& d = ds.back();
        EXPECT_EQ(d.frame, k);
        if (k == 0) {
            EXPECT_TRUE(d.keyframe);
            EXPECT_STREQ(d.reason, "first");
            EXPECT_GT(d.detected, 100);
            continue;
        }
        const double perFrame = d.medianAngle / (k - last);
        EXPECT_GT(perFrame, 0.5) << "frame " << k;
        EXPECT_LT(perFrame, 1.02) << "frame " << k;
        EXPECT_GT(d.tracked, 0.5 * d.detected) << "frame " << k;  // no track lost to a 1-degree step
        if (d.keyframe) {
            EXPECT_STREQ(d.reason, "angle") << "frame " << k;
            EXPECT_GE(d.medianAngle, p.minAngle);
            last = k;
        } else {
            EXPECT_LT(d.medianAngle, p.minAngle);
        }
    }
    const std::vector<int>& keys = sel.keyframes();
    std::printf("keyframes:");
    for (int k : keys)
        std::printf(" %d", k);
    std::printf("\n");
    // between 4 and 8 frames apart (4 to 8 degrees), so 30 frames give 4 to 8 keyframes, evenly
    ASSERT_GE(keys.size(), 4u);
    ASSERT_LE(keys.size(), 8u);
    for (size_t i = 1; i < keys.size(); ++i) {
        EXPECT_GE(keys[i] - keys[i - 1], 4);
        EXPECT_LE(keys[i] - keys[i - 1], 8);
    }
    EXPECT_EQ(sel.frames(), n);

    // Deterministic: the same frames give the same keyframes.
    KeyframeSelector again(cameraOf(lens()), p);
    for (int k = 0; k < n; ++k)
        again.add(turntableFrame(k, 1.0));
    EXPECT_EQ(again.keyframes(), keys);

    // A larger step takes fewer keyframes.
    p.minAngle = 8.0;
    KeyframeSelector coarse(cameraOf(lens()), p);
    for (int k = 0; k < n; ++k)
        coarse.add(turntableFrame(k, 1.0));
    EXPECT_LT(coarse.keyframes().size(), keys.size());
    EXPECT_GE(coarse.keyframes().size(), 2u);
}

TEST(Keyframes, the_tracking_window_and_levels_may_change_between_frames)
{
    // The selector keeps each frame's Lucas-Kanade pyramid for the next frame; a pyramid built with another window
    // or another number of levels is built again, so that the tracks go on as with a new selector's settings.
    KeyframeParams p;
    p.minAngle = 50.0;  // no keyframe by the angle in these frames
    p.winSize = 15;
    p.maxLevel = 2;
    KeyframeSelector sel(cameraOf(lens()), p);
    const KeyframeDecision first = sel.add(turntableFrame(0, 1.0));
    ASSERT_GT(first.detected, 100);
    for (int k = 1; k <= 6; ++k) {
        if (k == 3) {
            KeyframeParams q = sel.params();
            q.winSize = 31;  // a wider window than the previous frame's pyramid has borders for
            q.maxLevel = 4;
            sel.setParams(q);
        }
        const KeyframeDecision d = sel.add(turntableFrame(k, 1.0));
        EXPECT_FALSE(d.keyframe) << "frame " << k;
        EXPECT_GT(d.tracked, 0.8 * first.detected) << "frame " << k;
        EXPECT_GT(d.medianAngle, 0.5 * k) << "frame " << k;
        EXPECT_LT(d.medianAngle, 1.02 * k) << "frame " << k;
    }
}

TEST(Keyframes, still_camera_gives_keyframes_only_by_the_frame_gap)
{
    const Mat still = turntableFrame(0, 0.0);
    KeyframeSelector none(cameraOf(lens()));
    for (int k = 0; k < 12; ++k) {
        const KeyframeDecision d = none.add(still);
        EXPECT_LT(d.medianAngle, 0.01);
    }
    EXPECT_EQ(none.keyframes(), std::vector<int>({0}));

    KeyframeParams p;
    p.maxFrameGap = 5;
    KeyframeSelector gap(cameraOf(lens()), p);
    for (int k = 0; k < 12; ++k) {
        const KeyframeDecision d = gap.add(still);
        if (k > 0 && d.keyframe) {
            EXPECT_STREQ(d.reason, "gap");
        }
    }
    EXPECT_EQ(gap.keyframes(), std::vector<int>({0, 5, 10}));
}

TEST(Keyframes, lost_tracks_make_a_keyframe)
{
    // Another scene (a cut in the video): the tracks do not come back through the forward-backward check.
    KeyframeSelector sel(cameraOf(lens()));
    sel.add(turntableFrame(0, 1.0, 7));
    sel.add(turntableFrame(1, 1.0, 7));
    const KeyframeDecision d = sel.add(turntableFrame(2, 1.0, 99));
    EXPECT_TRUE(d.keyframe);
    EXPECT_STREQ(d.reason, "tracks");
    EXPECT_EQ(sel.keyframes(), std::vector<int>({0, 2}));
}

TEST(Keyframes, the_mask_keeps_corners_off_the_masked_pixels)
{
    // Everything but a thin ring masked out: few corners, all tracked (a still image), none in the masked area.
    KeyframeParams p;
    p.mask = Mat(kSize, CV_8U, Scalar(0));
    p.mask(Rect(0, 0, 160, 320)).setTo(255);  // the left half usable
    KeyframeSelector sel(cameraOf(lens()), p);
    const KeyframeDecision d0 = sel.add(turntableFrame(0, 1.0));
    KeyframeSelector all(cameraOf(lens()));
    const KeyframeDecision a0 = all.add(turntableFrame(0, 1.0));
    EXPECT_GT(d0.detected, 20);
    EXPECT_LT(d0.detected, a0.detected);
}

TEST(Keyframes, bad_input_is_refused_with_a_message)
{
    KeyframeParams p;
    p.minAngle = 0;
    expectThrowsWith([&] { KeyframeSelector s(cameraOf(lens()), p); }, "minAngle must be in (0, 180)");
    p = KeyframeParams();
    p.minTrackedFraction = 1.0;
    expectThrowsWith([&] { KeyframeSelector s(cameraOf(lens()), p); }, "minTrackedFraction must be in [0, 1)");
    p = KeyframeParams();
    p.winSize = 4;
    expectThrowsWith([&] { KeyframeSelector s(cameraOf(lens()), p); }, "winSize must be odd");

    KeyframeSelector sel(cameraOf(lens()));
    expectThrowsWith([&] { sel.add(Mat()); }, "the image is empty");
    expectThrowsWith([&] { sel.add(Mat(10, 10, CV_8UC2, Scalar(0))); }, "1, 3 or 4 channels");
    sel.add(turntableFrame(0, 1.0));
    expectThrowsWith([&] { sel.add(Mat(100, 120, CV_8UC3, Scalar(0))); }, "is 120x100 but the first was 320x320");
    p = KeyframeParams();
    p.mask = Mat(10, 10, CV_8U, Scalar(255));
    KeyframeSelector masked(cameraOf(lens()), p);
    expectThrowsWith([&] { masked.add(turntableFrame(0, 1.0)); }, "the mask is 10x10 but the frames are 320x320");

    // float input in [0, 1] is taken as the 8-bit image scaled
    KeyframeSelector f(cameraOf(lens()));
    Mat fl;
    turntableFrame(0, 1.0).convertTo(fl, CV_32FC3, 1.0 / 255.0);
    EXPECT_GT(f.add(fl).detected, 100);
}

TEST(KeyframeOverlap, pairs_up_to_the_gap_then_the_most_similar_earlier_ones)
{
    // Five keyframes; 4 looks like 0 (a loop), 3 like nothing earlier.
    auto g = [](float a, float b, float c) {
        Mat m = (Mat_<float>(1, 3) << a, b, c);
        return Mat(m / norm(m));
    };
    const std::vector<Mat> globals = {g(1, 0, 0), g(0, 1, 0), g(0, 1, 0.2f), g(0, 0, 1), g(1, 0.1f, 0)};
    const std::vector<Vec2i> pairs = cv::omni::detail::keyframePairs(globals, 1, 2, 0.5);
    // Loop candidates are i < j - 1: (0, 2) 0, (0, 3) 0, (1, 3) 0, (0, 4) 0.995, (1, 4) 0.0995, (2, 4) 0.098;
    // only (0, 4) reaches 0.5.
    EXPECT_EQ(pairs, std::vector<Vec2i>({{0, 1}, {1, 2}, {2, 3}, {3, 4}, {0, 4}}));
    // no loop candidates: the gap pairs only
    EXPECT_EQ(cv::omni::detail::keyframePairs(globals, 2, 0, 0.5),
              std::vector<Vec2i>({{0, 1}, {1, 2}, {2, 3}, {3, 4}, {0, 2}, {1, 3}, {2, 4}}));
}

TEST(KeyframeOverlap, the_bag_of_words_finds_the_same_view_again)
{
    // Keyframes 0, 1, 2 of a turntable (0, 40, 80 degrees) and keyframe 3 back at 2 degrees: 3 is most like 0.
    Ptr<SIFT> sift = SIFT::create(800);
    std::vector<Mat> desc;
    for (double deg : {0.0, 40.0, 80.0, 2.0}) {
        std::vector<KeyPoint> kp;
        Mat d;
        sift->detectAndCompute(turntableFrame(1, deg), noArray(), kp, d);
        desc.push_back(d);
    }
    cv::omni::detail::KeyframeVocabulary voc;
    voc.train(desc, 64, 20000, 1);
    EXPECT_EQ(voc.words(), 64);
    std::vector<Mat> globals;
    for (const Mat& d : desc)
        globals.push_back(voc.describe(d));
    const double s30 = globals[3].dot(globals[0]), s31 = globals[3].dot(globals[1]), s32 = globals[3].dot(globals[2]);
    std::printf("similarity of the last keyframe to 0, 1, 2: %.3f %.3f %.3f\n", s30, s31, s32);
    EXPECT_GT(s30, s31);
    EXPECT_GT(s30, s32);
    EXPECT_NEAR(norm(globals[0]), 1.0, 1e-5);
    const std::vector<Vec2i> pairs = cv::omni::detail::keyframePairs(globals, 1, 1, 0.0);
    EXPECT_EQ(pairs.back(), Vec2i(0, 3));
    expectThrowsWith([&] { voc.train({Mat(10, 128, CV_8U, Scalar(1))}, 64, 20000, 1); }, "10 descriptors for 64 words");
}
