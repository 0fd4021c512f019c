#include "models/OdometryErrorModel.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using dpslam::models::OdometryErrorModel;
using dpslam::models::OdometryErrorOptions;

namespace {

struct Stats {
  double mean = 0, sd = 0;
};
Stats stats(const std::vector<double>& v) {
  Stats s;
  for (double x : v) s.mean += x;
  s.mean /= v.size();
  for (double x : v) s.sd += (x - s.mean) * (x - s.mean);
  s.sd = std::sqrt(s.sd / (v.size() - 1));
  return s;
}

// Tolerances: with N samples of a Gaussian of std sigma, the sample mean has std sigma/sqrt(N)
// and the sample std has std about sigma/sqrt(2N). Five of those is a false-failure chance
// below 1e-6 per check while still catching a 2 % error in sigma at N = 40000.
constexpr int kN = 40000;
void expectGaussian(const std::vector<double>& v, double mu, double sigma) {
  const Stats s = stats(v);
  EXPECT_NEAR(s.mean, mu, 5 * sigma / std::sqrt(kN));
  EXPECT_NEAR(s.sd, sigma, 5 * sigma / std::sqrt(2.0 * kN));
}

OdometryErrorOptions options() {
  OdometryErrorOptions o;
  o.rot_mu_rad_per_rad = 0.02;
  o.rot_sigma_rad_per_rad = 0.1;
  o.trans_mu_m_per_m = -0.03;
  o.trans_sigma_m_per_m = 0.08;
  o.drift_mu_rad_per_m = 0.01;
  o.drift_sigma_rad_per_m = 0.05;
  return o;
}

}  // namespace

TEST(OdometryErrorModel, RotationErrorMatchesEq13) {
  const OdometryErrorModel m(options());
  dpmap::Rng rng(1);
  const double d_alpha = 0.5;
  std::vector<double> err;
  for (int i = 0; i < kN; ++i) {
    const dpmap::Pose2 p = m.sample({0, 0, 0}, {0, 0, d_alpha}, rng);
    EXPECT_EQ(p.x_m, 0.0);  // no translation, no translation error (sigma grows with rho)
    err.push_back(p.theta_rad - d_alpha);
  }
  expectGaussian(err, 0.02 * d_alpha, 0.1 * d_alpha);
}

TEST(OdometryErrorModel, TranslationAndDriftErrorsMatchEq14) {
  const OdometryErrorModel m(options());
  dpmap::Rng rng(2);
  const double rho = 0.2;
  std::vector<double> trans, drift;
  for (int i = 0; i < kN; ++i) {
    // A straight step along x from a pose at (1, 1) heading +90 degrees.
    const dpmap::Pose2 p = m.sample({1, 1, M_PI / 2}, {rho, 0, 0}, rng);
    EXPECT_NEAR(p.x_m, 1.0, 1e-12);  // no rotation error for a step without rotation
    trans.push_back((p.y_m - 1.0) - rho);
    drift.push_back(p.theta_rad - M_PI / 2);
  }
  expectGaussian(trans, -0.03 * rho, 0.08 * rho);
  expectGaussian(drift, 0.01 * rho, 0.05 * rho);
}

TEST(OdometryErrorModel, ReverseStepIsNotAHalfTurn) {
  const OdometryErrorModel m(options());
  dpmap::Rng rng(3);
  std::vector<double> trans, heading;
  for (int i = 0; i < kN; ++i) {
    const dpmap::Pose2 p = m.sample({0, 0, 0}, {-0.1, 0, 0}, rng);
    trans.push_back(p.x_m + 0.1);
    heading.push_back(p.theta_rad);
  }
  // Signed distance -0.1: the systematic error scales with it, the noise with |rho|.
  expectGaussian(trans, -0.03 * -0.1, 0.08 * 0.1);
  expectGaussian(heading, 0.01 * -0.1, 0.05 * 0.1);
}

TEST(OdometryErrorModel, NoiseFreeModelComposesExactly) {
  const OdometryErrorModel m(OdometryErrorOptions{0, 0, 0, 0, 0, 0});
  dpmap::Rng rng(4);
  const dpmap::Pose2 from{1, 2, 0.3}, inc{0.1 * std::cos(0.05), 0.1 * std::sin(0.05), 0.05};
  const dpmap::Pose2 p = m.sample(from, inc, rng);
  const dpmap::Pose2 e = from.compose(inc);
  EXPECT_NEAR(p.x_m, e.x_m, 1e-15);
  EXPECT_NEAR(p.y_m, e.y_m, 1e-15);
  EXPECT_NEAR(p.theta_rad, e.theta_rad, 1e-15);
}

TEST(OdometryErrorModel, SameSeedSameSamples) {
  const OdometryErrorModel m(options());
  dpmap::Rng a(9), b(9);
  for (int i = 0; i < 100; ++i) {
    const dpmap::Pose2 p = m.sample({0, 0, 0}, {0.1, 0.01, 0.1}, a);
    const dpmap::Pose2 q = m.sample({0, 0, 0}, {0.1, 0.01, 0.1}, b);
    EXPECT_EQ(p.x_m, q.x_m);
    EXPECT_EQ(p.theta_rad, q.theta_rad);
  }
}

TEST(OdometryErrorModel, RejectsNegativeSigmaAndNaN) {
  OdometryErrorOptions o;
  o.trans_sigma_m_per_m = -0.1;
  EXPECT_THROW(OdometryErrorModel{o}, dpmap::InvalidArgument);
  const OdometryErrorModel m{OdometryErrorOptions{}};
  dpmap::Rng rng(1);
  EXPECT_THROW(m.sample({NAN, 0, 0}, {0, 0, 0}, rng), dpmap::InvalidArgument);
}
