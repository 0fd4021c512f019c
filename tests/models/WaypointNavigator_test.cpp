#include "models/WaypointNavigator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace dpslam::models;

namespace {
std::vector<SonarReading> ring(double range) {
  return std::vector<SonarReading>(16, SonarReading{range, false});
}
}  // namespace

TEST(WaypointNavigator, VelocityLawOfEq1) {
  // Far away the speed tends to V_max, at the goal it is 0, and the sign follows delta.
  EXPECT_NEAR(WaypointNavigator::velocityLaw(1e6, 0.4, 1.25), 0.4, 1e-6);
  EXPECT_DOUBLE_EQ(WaypointNavigator::velocityLaw(0.0, 0.4, 1.25), 0.0);
  // |delta| = V_max: (1 - 1/2)^S.
  EXPECT_NEAR(WaypointNavigator::velocityLaw(0.4, 0.4, 1.0), 0.2, 1e-12);
  EXPECT_NEAR(WaypointNavigator::velocityLaw(-0.4, 0.4, 2.0), -0.1, 1e-12);
  // A higher sensitivity is slower (figure 9).
  EXPECT_LT(WaypointNavigator::velocityLaw(0.3, 0.4, 1.25),
            WaypointNavigator::velocityLaw(0.3, 0.4, 0.75));
}

TEST(WaypointNavigator, ObstacleTermsOfEq2To5) {
  EXPECT_DOUBLE_EQ(WaypointNavigator::normalisedDistance(0.05, 0.1, 0.8), 0.0);
  EXPECT_DOUBLE_EQ(WaypointNavigator::normalisedDistance(5.0, 0.1, 0.8), 1.0);
  EXPECT_NEAR(WaypointNavigator::normalisedDistance(0.45, 0.1, 0.8), 0.5, 1e-12);
  std::vector<double> d(16, 1.0);
  EXPECT_DOUBLE_EQ(WaypointNavigator::frontFactor(d, 0, 1.5), 1.0);
  d[0] = 0.5;  // (16 * 0.5 + 8 * 2) / 32 = 0.75
  EXPECT_NEAR(WaypointNavigator::frontFactor(d, 0, 1.5), std::pow(0.75, 1.5), 1e-12);
  EXPECT_DOUBLE_EQ(WaypointNavigator::angularProximity(std::vector<double>(16, 1.0), 0), 0.0);
  // Obstacle on the right (sensor 15 close): P > 0, turning left is favoured.
  std::vector<double> right(16, 1.0);
  right[15] = 0.0;
  EXPECT_NEAR(WaypointNavigator::angularProximity(right, 0), 8.0 / 15.0, 1e-12);
  // Driving backwards (front = 8), the travel-frame left is sensor 9.
  std::vector<double> rear(16, 1.0);
  rear[7] = 0.0;  // on the right of the backwards travel direction
  EXPECT_GT(WaypointNavigator::angularProximity(rear, 8), 0.0);
}

TEST(WaypointNavigator, TurnsInPlaceThenDrivesAndRespectsAccelerationLimits) {
  NavigationOptions o;
  o.allow_reverse = false;
  WaypointNavigator nav(o, {{0.0, 2.0}});  // 90 degrees to the left
  NavigationCommand c = nav.step({0, 0, 0}, ring(4.0), 0.1);
  EXPECT_DOUBLE_EQ(c.velocity.v_mps, 0.0);  // rotation task (table 1)
  EXPECT_GT(c.velocity.w_radps, 0.0);
  EXPECT_NEAR(c.velocity.w_radps, o.w_acc_max_radps2 * 0.1, 1e-12);  // acceleration limit
  // Facing the waypoint: translation with the speed ramping at acc_max.
  WaypointNavigator nav2(o, {{3.0, 0.0}});
  double v = 0;
  for (int i = 0; i < 5; ++i) {
    c = nav2.step({0, 0, 0}, ring(4.0), 0.1);
    EXPECT_NEAR(c.velocity.v_mps - v, o.acc_max_mps2 * 0.1, 1e-12);
    v = c.velocity.v_mps;
  }
  // A wall right in front (closer than P) stops the translation.
  c = nav2.step({0, 0, 0}, ring(0.05), 0.1);
  EXPECT_DOUBLE_EQ(c.velocity.v_mps, 0.0);
}

TEST(WaypointNavigator, ReversesToAWaypointBehind) {
  NavigationOptions o;
  WaypointNavigator nav(o, {{-1.0, 0.05}});
  NavigationCommand c;
  for (int i = 0; i < 5; ++i) c = nav.step({0, 0, 0}, ring(4.0), 0.1);
  EXPECT_TRUE(c.reverse);
  EXPECT_LT(c.velocity.v_mps, 0.0);
  o.allow_reverse = false;
  WaypointNavigator fwd(o, {{-1.0, 0.05}});
  c = fwd.step({0, 0, 0}, ring(4.0), 0.1);
  EXPECT_FALSE(c.reverse);
  EXPECT_DOUBLE_EQ(c.velocity.v_mps, 0.0);  // turns round instead
}

TEST(WaypointNavigator, ReachesTheWaypointsInOrder) {
  WaypointNavigator nav(NavigationOptions{}, {{0.05, 0.0}, {1.0, 0.0}});
  NavigationCommand c = nav.step({0, 0, 0}, {}, 0.1);
  EXPECT_TRUE(c.reached_waypoint);
  EXPECT_EQ(c.waypoint_index, 1u);
  c = nav.step({0.95, 0, 0}, {}, 0.1);
  EXPECT_TRUE(c.finished);
  EXPECT_THROW(WaypointNavigator(NavigationOptions{}, {{NAN, 0}}), dpmap::InvalidArgument);
}
