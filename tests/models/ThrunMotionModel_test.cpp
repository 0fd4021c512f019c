#include "models/ThrunMotionModel.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using dpslam::models::ThrunMotionModel;
using dpslam::models::ThrunOptions;

namespace {
void meanSd(const std::vector<double>& v, double* mean, double* sd) {
  *mean = 0;
  for (double x : v) *mean += x / v.size();
  *sd = 0;
  for (double x : v) *sd += (x - *mean) * (x - *mean) / (v.size() - 1);
  *sd = std::sqrt(*sd);
}
}  // namespace

TEST(ThrunMotionModel, ZeroNoiseIsTheOdometry) {
  const ThrunMotionModel m(ThrunOptions{0, 0, 0, 0, 0, 0});
  dpmap::Rng rng(1);
  const dpmap::Pose2 from{1, 1, 0.3}, inc{0.2, 0.05, -0.4};
  const dpmap::Pose2 p = m.sample(from, inc, rng), e = from.compose(inc);
  EXPECT_NEAR(p.x_m, e.x_m, 1e-12);
  EXPECT_NEAR(p.y_m, e.y_m, 1e-12);
  EXPECT_NEAR(p.theta_rad, e.theta_rad, 1e-12);
}

TEST(ThrunMotionModel, ErrorsHaveTheConfiguredStd) {
  // alfa2 = 0 keeps rot1 exact for a straight step, so x = trans_d + add_xy * z exactly.
  ThrunOptions o{0.1, 0.0, 0.05, 0.0, 0.002, 0.001};
  const ThrunMotionModel m(o);
  dpmap::Rng rng(2);
  const int n = 40000;
  std::vector<double> x, phi;
  for (int i = 0; i < n; ++i) {
    x.push_back(m.sampleIncrement({0.4, 0, 0}, rng).x_m);
    phi.push_back(m.sampleIncrement({0, 0, 0.6}, rng).theta_rad);  // rot1 = 0, rot2 = 0.6
  }
  double mu, sd;
  // 5 standard errors (sigma/sqrt(n) for the mean, sigma/sqrt(2n) for the std): see
  // OdometryErrorModel_test.
  meanSd(x, &mu, &sd);
  const double sx = std::hypot(0.05 * 0.4, 0.002);
  EXPECT_NEAR(mu, 0.4, 5 * sx / std::sqrt(n));
  EXPECT_NEAR(sd, sx, 5 * sx / std::sqrt(2.0 * n));
  meanSd(phi, &mu, &sd);
  const double sp = std::hypot(0.1 * 0.6, 0.001);
  EXPECT_NEAR(mu, 0.6, 5 * sp / std::sqrt(n));
  EXPECT_NEAR(sd, sp, 5 * sp / std::sqrt(2.0 * n));
}

TEST(ThrunMotionModel, DeterministicForASeed) {
  const ThrunMotionModel m(ThrunOptions{});
  dpmap::Rng a(11), b(11);
  for (int i = 0; i < 50; ++i) {
    const dpmap::Pose2 p = m.sample({0, 0, 0}, {0.1, 0, 0.1}, a);
    const dpmap::Pose2 q = m.sample({0, 0, 0}, {0.1, 0, 0.1}, b);
    EXPECT_EQ(p.x_m, q.x_m);
    EXPECT_EQ(p.theta_rad, q.theta_rad);
  }
  ThrunOptions bad;
  bad.alfa3_trans_trans = -0.1;
  EXPECT_THROW(ThrunMotionModel{bad}, dpmap::InvalidArgument);
}
