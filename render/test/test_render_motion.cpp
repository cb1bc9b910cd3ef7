// The motions of the paper's experiments, checked through the poses they produce (X_cam = R_cw X + t_cw).
#include "motion.hpp"

#include <gtest/gtest.h>

using namespace cvomni::render;

namespace {

cv::Vec3d axisOf(const Pose& p) { return p.R_cw.t() * cv::Vec3d(0, 0, 1); }

double angleDeg(const cv::Vec3d& a, const cv::Vec3d& b)
{
    return std::atan2(cv::norm(a.cross(b)), a.dot(b)) * 180 / CV_PI;
}

void expectRotation(const cv::Matx33d& R)
{
    EXPECT_LT(cv::norm(cv::Mat(R * R.t() - cv::Matx33d::eye())), 1e-12);
    EXPECT_NEAR(cv::determinant(R), 1.0, 1e-12);
}

} // namespace

TEST(RenderMotion, TurntableCentresOnACircleAndTheCameraTurnsWithTheTable)
{
    MotionSettings s;
    s.frames = 36;
    s.step = 10;
    s.turntableRadius = 0.25;
    const auto poses = makeTrajectory(s);
    ASSERT_EQ(poses.size(), 36u);
    for (size_t k = 0; k < poses.size(); ++k) {
        expectRotation(poses[k].R_cw);
        const cv::Vec3d C = poses[k].center();
        EXPECT_NEAR(std::hypot(C[0], C[2]), 0.25, 1e-12);
        EXPECT_NEAR(C[1], 0, 1e-12);
        // radial axis: along the radius, horizontal
        EXPECT_LT(angleDeg(axisOf(poses[k]), cv::Vec3d(C[0], 0, C[2])), 1e-9);
        const size_t j = (k + 1) % poses.size();
        // relative rotation between consecutive frames: 10 degrees about the vertical
        const cv::Matx33d Rrel = poses[j].R_cw * poses[k].R_cw.t();
        EXPECT_NEAR(std::acos((cv::trace(Rrel) - 1) / 2) * 180 / CV_PI, 10.0, 1e-9);
        const cv::Vec3d dC = poses[j].center() - C;
        EXPECT_NEAR(cv::norm(dC), 2 * 0.25 * std::sin(5 * CV_PI / 180), 1e-12);
    }
    s.axis = "up";
    for (const auto& p : makeTrajectory(s))
        EXPECT_LT(angleDeg(axisOf(p), cv::Vec3d(0, -1, 0)), 1e-9);
    s.axis = "tangent";
    const auto t = makeTrajectory(s);
    EXPECT_LT(angleDeg(axisOf(t[0]), t[1].center() - t[0].center()), 5.0 + 1e-9); // chord vs tangent: half a step
}

TEST(RenderMotion, SideIsPerpendicularAndForwardAlongTheAxis)
{
    MotionSettings s;
    s.type = MotionType::Side;
    s.frames = 5;
    s.step = 0.05;
    s.heading = 30;
    auto poses = makeTrajectory(s);
    for (size_t k = 1; k < poses.size(); ++k) {
        const cv::Vec3d d = poses[k].center() - poses[k - 1].center();
        EXPECT_NEAR(cv::norm(d), 0.05, 1e-12);
        EXPECT_NEAR(angleDeg(d, axisOf(poses[k])), 90.0, 1e-9);
        EXPECT_LT(cv::norm(cv::Mat(poses[k].R_cw - poses[0].R_cw)), 1e-12);
    }
    EXPECT_NEAR(angleDeg(axisOf(poses[0]), cv::Vec3d(0, 0, 1)), 30.0, 1e-9);
    // Centred on the origin by default.
    EXPECT_LT(cv::norm(poses[0].center() + poses[4].center()), 1e-12);
    s.type = MotionType::Forward;
    poses = makeTrajectory(s);
    for (size_t k = 1; k < poses.size(); ++k)
        EXPECT_LT(angleDeg(poses[k].center() - poses[k - 1].center(), axisOf(poses[k])), 1e-9);
}

TEST(RenderMotion, UShapeHasTwoRightAngleTurnsAndTheHeadingFollowsThePath)
{
    MotionSettings s;
    s.type = MotionType::UShape;
    s.frames = 13;
    s.step = 0.1;
    const auto poses = makeTrajectory(s);
    ASSERT_EQ(poses.size(), 13u);
    int turns = 0;
    for (size_t k = 1; k < poses.size(); ++k) {
        const double turn = angleDeg(axisOf(poses[k]), axisOf(poses[k - 1]));
        if (turn > 1e-6) {
            EXPECT_NEAR(turn, 90.0, 1e-9);
            ++turns;
        } else {
            // on a leg: moving along the optical axis by one step
            const cv::Vec3d d = poses[k].center() - poses[k - 1].center();
            EXPECT_NEAR(cv::norm(d), 0.1, 1e-12);
            EXPECT_LT(angleDeg(d, axisOf(poses[k])), 1e-9);
        }
        EXPECT_NEAR(poses[k].center()[1], 0, 1e-12); // planar
    }
    EXPECT_EQ(turns, 2);
    // The U: the last leg comes back antiparallel to the first.
    EXPECT_NEAR(angleDeg(axisOf(poses.front()), axisOf(poses.back())), 180.0, 1e-9);
}

TEST(RenderMotion, RefusesNonsense)
{
    MotionSettings s;
    s.frames = 0;
    EXPECT_THROW(makeTrajectory(s), cv::Exception);
    s.frames = 3;
    s.axis = "0,0,0";
    EXPECT_THROW(makeTrajectory(s), cv::Exception);
    s.axis = "radial";
    s.step = std::nan("");
    EXPECT_THROW(makeTrajectory(s), cv::Exception);
}
