#include "models/OdometryCalibration.h"
#include "models/OdometryErrorModel.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

using dpmap::Pose2;
using dpslam::models::correctedOdometry;
using dpslam::models::fitOdometryBias;
using dpslam::models::OdometryBias;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// Odometry of `laps` rounds of a 6 x 4 m rectangle: 5 cm steps on the straights, 0.1 rad
/// steps turning on the spot at the corners (left turns, as round a block).
std::vector<Pose2> rectangleOdometry(int laps) {
  std::vector<Pose2> poses{{0, 0, 0}};
  const auto step = [&](const Pose2& u) { poses.push_back(poses.back().compose(u)); };
  for (int lap = 0; lap < laps; ++lap)
    for (int side = 0; side < 4; ++side) {
      const int n = side % 2 == 0 ? 120 : 80;
      for (int i = 0; i < n; ++i) step({0.05, 0, 0});
      for (int i = 0; i < 16; ++i) step({0, 0, 0.5 * kPi / 16});
    }
  return poses;
}

/// The path the robot made: `odometry` corrected by `truth`, with independent heading noise
/// of `sigma` per step (a filter's own noise along its path).
std::vector<Pose2> madePath(const std::vector<Pose2>& odometry, const OdometryBias& truth,
                            double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<Pose2> path{odometry.front()};
  for (std::size_t i = 1; i < odometry.size(); ++i) {
    Pose2 u = truth.corrected(odometry[i - 1].between(odometry[i]));
    u.theta_rad += noise(rng);
    path.push_back(path.back().compose(u));
  }
  return path;
}

}  // namespace

TEST(OdometryCalibration, TheCorrectionIsTheThesisMotionModelsSystematicPart) {
  dpslam::models::OdometryErrorOptions o;
  o.rot_mu_rad_per_rad = -0.03;
  o.drift_mu_rad_per_m = 0.02;
  o.rot_sigma_rad_per_rad = o.trans_sigma_m_per_m = o.drift_sigma_rad_per_m = 0;
  const dpslam::models::OdometryErrorModel model(o);
  const OdometryBias bias{-0.03, 0.02};
  dpmap::Rng rng(3);
  for (const Pose2& u :
       {Pose2{0.1, 0.02, 0.3}, Pose2{-0.05, 0.01, -0.2}, Pose2{0, 0, 1.0}, Pose2{0.3, -0.1, 0}}) {
    const Pose2 want = model.sample({0, 0, 0}, u, rng), got = bias.corrected(u);
    EXPECT_NEAR(got.x_m, want.x_m, 1e-12);
    EXPECT_NEAR(got.y_m, want.y_m, 1e-12);
    EXPECT_NEAR(got.theta_rad, want.theta_rad, 1e-12);
  }
}

TEST(OdometryCalibration, CorrectedOdometryKeepsTheFirstPoseAndAZeroBiasChangesNothing) {
  std::vector<Pose2> odometry = rectangleOdometry(1);
  for (Pose2& p : odometry) p = Pose2{3, -2, 1}.compose(p);
  const std::vector<Pose2> same = correctedOdometry(odometry, {});
  ASSERT_EQ(same.size(), odometry.size());
  for (std::size_t i = 0; i < odometry.size(); ++i) {
    EXPECT_NEAR(same[i].x_m, odometry[i].x_m, 1e-9);
    EXPECT_NEAR(same[i].y_m, odometry[i].y_m, 1e-9);
    EXPECT_NEAR(dpmap::wrapAngle(same[i].theta_rad - odometry[i].theta_rad), 0, 1e-9);
  }
  const std::vector<Pose2> bent = correctedOdometry(odometry, {0.01, 0.005});
  EXPECT_EQ(bent.front().x_m, 3);
  EXPECT_EQ(bent.front().theta_rad, 1);
  // A lap turns 2 pi and travels 20 m: the heading ends 0.01 * 2 pi + 0.005 * 20 rad further.
  EXPECT_NEAR(dpmap::wrapAngle(bent.back().theta_rad - odometry.back().theta_rad),
              0.01 * 2 * kPi + 0.1, 1e-9);
}

TEST(OdometryCalibration, TheFitRecoversTheErrorsOfALoopFromANoisyPath) {
  const std::vector<Pose2> odometry = rectangleOdometry(4);
  for (const OdometryBias truth :
       {OdometryBias{-0.01, -0.005}, OdometryBias{0.02, 0.003}, OdometryBias{0, 0}}) {
    for (unsigned seed = 1; seed <= 3; ++seed) {
      const OdometryBias fit = fitOdometryBias(odometry, madePath(odometry, truth, 0.001, seed));
      // Standard errors: 0.001 rad of noise per step over 256 steps of 0.098 rad turned and
      // 1600 steps of 5 cm give 0.00064 / rad and 0.0005 / m; the bounds are four of them.
      EXPECT_NEAR(fit.rot_per_rad, truth.rot_per_rad, 0.0026) << seed;
      EXPECT_NEAR(fit.drift_rad_per_m, truth.drift_rad_per_m, 0.002) << seed;
    }
    const OdometryBias exact = fitOdometryBias(odometry, madePath(odometry, truth, 0, 1));
    EXPECT_NEAR(exact.rot_per_rad, truth.rot_per_rad, 1e-4);
    EXPECT_NEAR(exact.drift_rad_per_m, truth.drift_rad_per_m, 1e-5);
  }
}

TEST(OdometryCalibration, APathThatNeverTurnsLeavesTheRotationErrorAtZero) {
  std::vector<Pose2> odometry{{0, 0, 0}};
  for (int i = 0; i < 600; ++i) odometry.push_back(odometry.back().compose({0.05, 0, 0}));
  const OdometryBias fit = fitOdometryBias(odometry, madePath(odometry, {0.05, -0.004}, 0, 1));
  EXPECT_NEAR(fit.rot_per_rad, 0, 1e-9);
  EXPECT_NEAR(fit.drift_rad_per_m, -0.004, 1e-5);
  const OdometryBias none = fitOdometryBias({{0, 0, 0}}, {{1, 1, 1}});
  EXPECT_EQ(none.rot_per_rad, 0);
  EXPECT_EQ(none.drift_rad_per_m, 0);
}
