// Filter updates after the robot moved ([filter] update_min_travel_m / update_min_rotation_rad):
// which steps are selected, how the selected steps leave the log, and the poses of the steps in
// between, against values worked out by hand.

#include "app/UpdateSteps.h"

#include <gtest/gtest.h>

#include <cmath>

namespace {

using dpmap::Pose2;
using dpslam::Log;
using dpslam::LogStep;

Log logOf(const std::vector<Pose2>& odometry) {
  Log log;
  log.path = "synthetic.log";
  for (std::size_t t = 0; t < odometry.size(); ++t) {
    LogStep s;
    s.timestamp_s = 100.0 + 0.1 * static_cast<double>(t);
    s.odometry = odometry[t];
    s.has_laser = true;
    s.laser.ranges_m.assign(3, static_cast<float>(t));
    s.laser.valid.assign(3, true);
    log.steps.push_back(s);
  }
  return log;
}

TEST(UpdateSteps, NoThresholdSelectsEveryStep) {
  const Log log = logOf({{0, 0, 0}, {0, 0, 0}, {0.01, 0, 0}});
  EXPECT_EQ(dpslam::selectUpdateSteps(log, {}), (std::vector<std::size_t>{0, 1, 2}));
  EXPECT_TRUE(dpslam::selectUpdateSteps(Log{}, {}).empty());
}

TEST(UpdateSteps, SelectsByDisplacementAndTurnFromTheLastSelectedStep) {
  // 0.07 m per step along x for 8 steps, then turns of 0.1 rad in place.
  std::vector<Pose2> odo;
  for (int i = 0; i <= 8; ++i) odo.push_back({0.07 * i, 0, 0});
  for (int i = 1; i <= 5; ++i) odo.push_back({0.56, 0, 0.1 * i});
  const Log log = logOf(odo);
  dpslam::UpdateThresholds u;
  u.min_travel_m = 0.2;
  // 0.21 m at step 3, 0.42 m at step 6; step 8 is 0.14 m from step 6: not selected.
  EXPECT_EQ(dpslam::selectUpdateSteps(log, u), (std::vector<std::size_t>{0, 3, 6}));
  u.min_rotation_rad = 0.25;
  // Turning: 0.3 rad at step 11 (from step 8's heading 0), then 0.2 rad by step 13: not yet.
  EXPECT_EQ(dpslam::selectUpdateSteps(log, u), (std::vector<std::size_t>{0, 3, 6, 11}));
  u.min_travel_m = 0;
  EXPECT_EQ(dpslam::selectUpdateSteps(log, u), (std::vector<std::size_t>{0, 11}));
}

TEST(UpdateSteps, DisplacementNotPathLength) {
  // Back and forth by 0.15 m: the path grows, the distance from step 0 never reaches 0.2 m.
  std::vector<Pose2> odo;
  for (int i = 0; i < 10; ++i) odo.push_back({i % 2 == 0 ? 0.0 : 0.15, 0, 0});
  dpslam::UpdateThresholds u;
  u.min_travel_m = 0.2;
  EXPECT_EQ(dpslam::selectUpdateSteps(logOf(odo), u), (std::vector<std::size_t>{0}));
  // The turn is measured wrapped: from 3.1 rad to -3.1 rad is 0.083 rad, not 6.2.
  u = {};
  u.min_rotation_rad = 0.1;
  EXPECT_EQ(dpslam::selectUpdateSteps(logOf({{0, 0, 3.1}, {0, 0, -3.1}}), u),
            (std::vector<std::size_t>{0}));
}

TEST(UpdateSteps, TakeStepsMovesTheSelectedScansAndNamesTheirSourceSteps) {
  Log log = logOf({{0, 0, 0}, {0.1, 0, 0}, {0.2, 0, 0}, {0.3, 0, 0}});
  const Log sub = dpslam::takeSteps(log, {0, 2});
  ASSERT_EQ(sub.steps.size(), 2u);
  EXPECT_EQ(sub.path, "synthetic.log");
  EXPECT_EQ(sub.steps[1].timestamp_s, log.steps[2].timestamp_s);
  EXPECT_EQ(sub.steps[1].laser.ranges_m, std::vector<float>(3, 2.0f));
  EXPECT_EQ(sub.sourceStep(0), 0u);
  EXPECT_EQ(sub.sourceStep(1), 2u);
  EXPECT_EQ(log.sourceStep(3), 3u);
  // The log keeps every step's odometry and timestamp, not the scans.
  ASSERT_EQ(log.steps.size(), 4u);
  EXPECT_DOUBLE_EQ(log.steps[3].odometry.x_m, 0.3);
  EXPECT_TRUE(log.steps[1].laser.ranges_m.empty());
  EXPECT_TRUE(log.steps[2].laser.ranges_m.empty());
}

TEST(UpdateSteps, SkippedStepsFollowTheOdometryFromTheLastSelectedEstimate) {
  // Odometry: straight along x in its own frame, turning 90 degrees at step 3.
  const Log log =
      logOf({{1, 1, 0}, {1.1, 1, 0}, {1.2, 1, 0}, {1.2, 1, M_PI / 2}, {1.2, 1.1, M_PI / 2}});
  const std::vector<std::size_t> sel{0, 2};
  // The filter's estimates at steps 0 and 2, in a map frame rotated by 90 degrees.
  const std::vector<dpslam::StampedPose> est{{100.0, {5, 5, M_PI / 2}},
                                             {100.2, {5, 5.3, M_PI / 2}}};
  const auto all = dpslam::fillSkippedSteps(log, sel, est, log.steps.size());
  ASSERT_EQ(all.size(), 5u);
  const double expect[5][3] = {{5, 5, M_PI / 2},
                               {5, 5.1, M_PI / 2},  // 0.1 m ahead of step 0, along +y here
                               {5, 5.3, M_PI / 2},  // the estimate itself
                               {5, 5.3, M_PI},      // turned in place
                               {4.9, 5.3, M_PI}};   // then 0.1 m ahead: along -x
  for (std::size_t t = 0; t < 5; ++t) {
    EXPECT_DOUBLE_EQ(all[t].t_s, log.steps[t].timestamp_s) << t;
    EXPECT_NEAR(all[t].pose.x_m, expect[t][0], 1e-12) << t;
    EXPECT_NEAR(all[t].pose.y_m, expect[t][1], 1e-12) << t;
    EXPECT_NEAR(std::abs(dpmap::wrapAngle(all[t].pose.theta_rad - expect[t][2])), 0, 1e-12) << t;
  }
  // A run stopped before selected step 1 covers the steps before it only.
  EXPECT_EQ(dpslam::fillSkippedSteps(log, sel, {est[0]}, 2).size(), 2u);
  EXPECT_EQ(dpslam::fillSkippedSteps(log, sel, est, 3).size(), 3u);
}

}  // namespace
