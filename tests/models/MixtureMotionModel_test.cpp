#include "models/MixtureMotionModel.h"
#include "models/ThrunMotionModel.h"

#include <gtest/gtest.h>

#include <cmath>

using dpslam::models::MixtureMotionModel;
using dpslam::models::ThrunMotionModel;
using dpslam::models::ThrunOptions;

TEST(MixtureMotionModel, DrawsTheGivenShareRoundTheAlternativeIncrement) {
  // A base model with little noise: each sample lies next to the increment it was drawn round,
  // 0.5 m ahead (odometry) or 0.3 m ahead and 0.2 m to the left (the scan match).
  const ThrunMotionModel base(ThrunOptions{0.001, 0.001, 0.001, 0.001, 0.001, 0.0005});
  const dpmap::Pose2 from{2, -1, 0.5}, odometry{0.5, 0, 0}, matched{0.3, 0.2, 0.1};
  for (const double fraction : {0.0, 0.3, 1.0}) {
    const MixtureMotionModel mixed(base, matched, fraction);
    dpmap::Rng rng(7);
    const int n = 20000;
    int near_matched = 0, near_odometry = 0;
    for (int i = 0; i < n; ++i) {
      const dpmap::Pose2 p = from.between(mixed.sample(from, odometry, rng));
      if (std::hypot(p.x_m - matched.x_m, p.y_m - matched.y_m) < 0.02) ++near_matched;
      if (std::hypot(p.x_m - odometry.x_m, p.y_m - odometry.y_m) < 0.02) ++near_odometry;
    }
    EXPECT_EQ(near_matched + near_odometry, n) << fraction;
    EXPECT_NEAR(static_cast<double>(near_matched) / n, fraction, 0.015) << fraction;
  }
}

TEST(MixtureMotionModel, SameStreamSameSamples) {
  const ThrunMotionModel base(ThrunOptions{});
  const MixtureMotionModel mixed(base, {0.3, 0.1, 0.05}, 0.5);
  dpmap::Rng a(3), b(3);
  for (int i = 0; i < 100; ++i) {
    const dpmap::Pose2 p = mixed.sample({0, 0, 0}, {0.4, 0, 0}, a);
    const dpmap::Pose2 q = mixed.sample({0, 0, 0}, {0.4, 0, 0}, b);
    EXPECT_EQ(p.x_m, q.x_m);
    EXPECT_EQ(p.theta_rad, q.theta_rad);
  }
}
