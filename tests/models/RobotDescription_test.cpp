#include "models/RobotDescription.h"

#include <gtest/gtest.h>

#include <cmath>

using dpslam::models::RobotDescription;

TEST(RobotDescription, MagellanProRingIs16SonarsEvery22_5Degrees) {
  const RobotDescription r;
  r.validate();
  const auto poses = r.sonarPoses();
  ASSERT_EQ(poses.size(), 16u);
  for (size_t i = 0; i < poses.size(); ++i) {
    const double beta = dpmap::wrapAngle(i * 22.5 * M_PI / 180.0);
    EXPECT_NEAR(dpmap::wrapAngle(poses[i].theta_rad - beta), 0.0, 1e-12) << i;
    EXPECT_NEAR(std::hypot(poses[i].x_m, poses[i].y_m), r.body_radius_m, 1e-12);
    EXPECT_NEAR(std::atan2(poses[i].y_m, poses[i].x_m), poses[i].theta_rad, 1e-12);
  }
  // Sensor 4 looks left (+y), sensor 12 right.
  EXPECT_NEAR(poses[4].y_m, r.body_radius_m, 1e-12);
  EXPECT_NEAR(poses[12].y_m, -r.body_radius_m, 1e-12);
}

TEST(RobotDescription, RejectsImpossibleValues) {
  RobotDescription r;
  r.sonar.sonar_count = 0;
  EXPECT_THROW(r.validate(), dpmap::InvalidArgument);
  r = RobotDescription{};
  r.sonar.sonar_max_range_m = 0.0;
  EXPECT_THROW(r.validate(), dpmap::InvalidArgument);
  r = RobotDescription{};
  r.body_radius_m = -0.1;
  EXPECT_THROW(r.validate(), dpmap::InvalidArgument);
}

TEST(RobotDescription, LaserBeamsSpanTheFieldOfView) {
  RobotDescription r;
  r.laser.enabled = true;
  r.laser.beam_count = 181;
  r.laser.fov_rad = M_PI;
  EXPECT_NEAR(r.laserBeamAngle(0), -M_PI / 2, 1e-12);
  EXPECT_NEAR(r.laserBeamAngle(90), 0.0, 1e-12);
  EXPECT_NEAR(r.laserBeamAngle(180), M_PI / 2, 1e-12);
}
