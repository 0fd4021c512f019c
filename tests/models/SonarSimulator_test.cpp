#include "models/SonarSimulator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace dpslam::models;

namespace {
OccupancyWorld wallAtX(double x) {
  OccupancyWorld w = OccupancyWorld::empty(0.02, -6, -6, 600, 600);
  w.fillRectangle(x, -6, x + 0.1, 6);
  return w;
}
SonarNoiseOptions noNoise() {
  SonarNoiseOptions n;
  n.sonar_sigma_m = 0;
  n.sonar_no_return_prob = 0;
  return n;
}
}  // namespace

TEST(SonarSimulator, ReadsTheDistanceToAWall) {
  const RobotDescription robot;  // body radius 0.2, sonar 0 forward, 25 degree cone
  const SonarSimulator s(robot, noNoise());
  const OccupancyWorld w = wallAtX(2.0);
  dpmap::Rng rng(1);
  // Robot centre at x = 0.5 facing the wall: sensor at 0.7, wall at 2.0 (eq. 15: d + Rr).
  const SonarReading r = s.read(w, {0.5, 0.01, 0.0}, 0, rng);
  EXPECT_FALSE(r.no_return);
  EXPECT_NEAR(r.range_m, 1.3, 1e-9);
  // The sonar looking backwards sees nothing within 4 m.
  const SonarReading back = s.read(w, {0.5, 0.01, 0.0}, 8, rng);
  EXPECT_TRUE(back.no_return);
  EXPECT_DOUBLE_EQ(back.range_m, robot.sonar.sonar_max_range_m);
}

TEST(SonarSimulator, FindsAnObstacleInsideTheConeButOffTheAxis) {
  RobotDescription robot;
  OccupancyWorld w = OccupancyWorld::empty(0.02, -6, -6, 600, 600);
  // A small post 2 m ahead and 10 degrees left of the axis of sonar 0 (cone +-12.5 degrees).
  const double a = 10 * M_PI / 180;
  const double px = 0.2 + 2.0 * std::cos(a), py = 2.0 * std::sin(a);
  w.fillRectangle(px - 0.03, py - 0.03, px + 0.03, py + 0.03);
  const SonarSimulator cone(robot, noNoise());
  const double d = cone.trueRange(w, {0, 0, 0}, 0);
  EXPECT_NEAR(d, 2.0, 0.06);  // nearest face of the post
  // The same post is outside a narrow beam.
  robot.sonar.sonar_cone_aperture_rad = 10 * M_PI / 180;
  const SonarSimulator narrow(robot, noNoise());
  EXPECT_TRUE(std::isinf(narrow.trueRange(w, {0, 0, 0}, 0)));
  // And it is the nearest obstacle that counts: a wall behind the post does not hide it.
  w.fillRectangle(3.5, -6, 3.6, 6);
  EXPECT_NEAR(cone.trueRange(w, {0, 0, 0}, 0), d, 1e-12);
}

TEST(SonarSimulator, MaxAndMinRangeAsConfigured) {
  RobotDescription robot;
  robot.sonar.sonar_max_range_m = 1.0;
  robot.sonar.sonar_min_range_m = 0.3;
  const SonarSimulator s(robot, noNoise());
  dpmap::Rng rng(1);
  // Wall 1.3 m from the sensor: beyond max range.
  SonarReading r = s.read(wallAtX(2.0), {0.5, 0.01, 0}, 0, rng);
  EXPECT_TRUE(r.no_return);
  EXPECT_DOUBLE_EQ(r.range_m, 1.0);
  // Wall 0.1 m from the sensor: reported at the min range.
  r = s.read(wallAtX(2.0), {1.7, 0.01, 0}, 0, rng);
  EXPECT_FALSE(r.no_return);
  EXPECT_DOUBLE_EQ(r.range_m, 0.3);
}

TEST(SonarSimulator, NoReturnRateAndRangeNoiseAsConfigured) {
  const RobotDescription robot;
  SonarNoiseOptions n;  // thesis: sigma 0.053 m, 7.5 % lost echoes
  const SonarSimulator s(robot, n);
  const OccupancyWorld w = wallAtX(2.0);
  dpmap::Rng rng(42);
  const int N = 20000;
  int lost = 0;
  double sum = 0, sum2 = 0;
  int got = 0;
  for (int i = 0; i < N; ++i) {
    const SonarReading r = s.read(w, {0.5, 0.01, 0}, 0, rng);
    if (r.no_return) {
      ++lost;
      EXPECT_DOUBLE_EQ(r.range_m, 4.0);
      continue;
    }
    const double e = r.range_m - 1.3;
    sum += e;
    sum2 += e * e;
    ++got;
  }
  // Binomial: std of the rate sqrt(p (1-p) / N) = 0.0019; 5 of them is 0.0093.
  EXPECT_NEAR(static_cast<double>(lost) / N, 0.075, 0.0093);
  // Mean within 5 sigma/sqrt(n), std within 5 sigma/sqrt(2n) (see OdometryErrorModel_test).
  const double mean = sum / got, sd = std::sqrt(sum2 / got - mean * mean);
  EXPECT_NEAR(mean, 0.0, 5 * 0.053 / std::sqrt(got));
  EXPECT_NEAR(sd, 0.053, 5 * 0.053 / std::sqrt(2.0 * got));
}

TEST(SonarSimulator, RejectsBadNoiseOptions) {
  SonarNoiseOptions n;
  n.sonar_sigma_m = -0.01;
  EXPECT_THROW(SonarSimulator(RobotDescription{}, n), dpmap::InvalidArgument);
  n = SonarNoiseOptions{};
  n.sonar_no_return_prob = 1.5;
  EXPECT_THROW(SonarSimulator(RobotDescription{}, n), dpmap::InvalidArgument);
  RobotDescription r;
  r.sonar.sonar_count = 0;
  EXPECT_THROW(SonarSimulator(r, SonarNoiseOptions{}), dpmap::InvalidArgument);
}
