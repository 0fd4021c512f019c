#include "models/MrptGaussianMotionModel.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using dpslam::models::MrptGaussianMotionModel;
using dpslam::models::MrptGaussianOptions;

TEST(MrptGaussianMotionModel, SamplesHaveMrptsMeanAndCovariance) {
  const MrptGaussianMotionModel m(MrptGaussianOptions{});
  const dpmap::Pose2 inc{0.3, 0.02, 0.2};
  double cov[9];
  m.covariance(inc, cov);
  // MRPT's diagonal std before the Jacobian: xy = 0.01 + 0.01 * |t| + a2 * |phi| > 0.
  ASSERT_GT(cov[0], 0);
  ASSERT_GT(cov[8], 0);
  dpmap::Rng rng(5);
  const int n = 40000;
  double mean[3] = {0, 0, 0}, c[9] = {0};
  std::vector<dpmap::Pose2> s;
  for (int i = 0; i < n; ++i) s.push_back(m.sample({0, 0, 0}, inc, rng));
  for (const auto& p : s) {
    mean[0] += p.x_m / n;
    mean[1] += p.y_m / n;
    mean[2] += p.theta_rad / n;
  }
  for (const auto& p : s) {
    const double d[3] = {p.x_m - mean[0], p.y_m - mean[1], p.theta_rad - mean[2]};
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) c[3 * r + k] += d[r] * d[k] / (n - 1);
  }
  // From the origin the sample is the increment itself. Tolerance: 5 standard errors
  // (sigma / sqrt(n) for means, sigma^2 * sqrt(2 / n) for variances, sigma_r sigma_k / sqrt(n)
  // for covariances).
  EXPECT_NEAR(mean[0], inc.x_m, 5 * std::sqrt(cov[0] / n));
  EXPECT_NEAR(mean[1], inc.y_m, 5 * std::sqrt(cov[4] / n));
  EXPECT_NEAR(mean[2], inc.theta_rad, 5 * std::sqrt(cov[8] / n));
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) {
      const double sr = std::sqrt(cov[4 * r]), sk = std::sqrt(cov[4 * k]);
      EXPECT_NEAR(c[3 * r + k], cov[3 * r + k], 5 * sr * sk * std::sqrt(2.0 / n)) << r << k;
    }
}

TEST(MrptGaussianMotionModel, DeterministicForASeedAndComposesWithTheStart) {
  const MrptGaussianMotionModel m(MrptGaussianOptions{});
  dpmap::Rng a(3), b(3), c(3);
  const dpmap::Pose2 from{1, 2, M_PI / 2}, inc{0.5, 0, 0};
  const dpmap::Pose2 p = m.sample(from, inc, a), q = m.sample(from, inc, b);
  EXPECT_EQ(p.x_m, q.x_m);
  EXPECT_EQ(p.y_m, q.y_m);
  const dpmap::Pose2 o = m.sample({0, 0, 0}, inc, c);
  const dpmap::Pose2 e = from.compose(o);
  EXPECT_NEAR(p.x_m, e.x_m, 1e-12);
  EXPECT_NEAR(p.y_m, e.y_m, 1e-12);
  MrptGaussianOptions bad;
  bad.a1 = -1;
  EXPECT_THROW(MrptGaussianMotionModel{bad}, dpmap::InvalidArgument);
}
