#include "models/LaserSimulator.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace dpslam::models;

TEST(LaserSimulator, BeamsHitTheWallAtTheirGeometricDistance) {
  RobotDescription robot;
  robot.laser.enabled = true;
  robot.laser.beam_count = 181;
  robot.laser.max_range_m = 8.0;
  robot.laser.mount_x_m = 0.1;
  OccupancyWorld w = OccupancyWorld::empty(0.05, -10, -10, 400, 400);
  w.fillRectangle(3.0, -10, 3.2, 10);
  LaserNoiseOptions n;
  n.laser_sigma_m = 0;
  const LaserSimulator s(robot, n);
  dpmap::Rng rng(1);
  const LaserReading r = s.read(w, {0.0, 0.01, 0.0}, rng);
  ASSERT_EQ(r.ranges_m.size(), 181u);
  EXPECT_TRUE(r.valid[90]);
  EXPECT_NEAR(r.ranges_m[90], 2.9, 1e-5);  // from the laser at x = 0.1
  EXPECT_NEAR(r.ranges_m[90 + 30], 2.9 / std::cos(M_PI / 6), 1e-4);
  // Beams at -90 and +90 degrees run parallel to the wall: no return, max range.
  EXPECT_FALSE(r.valid[0]);
  EXPECT_FLOAT_EQ(r.ranges_m[0], 8.0f);
  robot.laser.enabled = false;
  EXPECT_THROW(LaserSimulator(robot, n), dpmap::InvalidArgument);
}
