// Scan-matched odometry: on laser scans simulated in a known room, refining biased wheel
// odometry with ICP must bring the cumulative path back near the truth.

#include "app/ScanMatching.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace dpslam {
namespace {

struct Box {
  double x0, y0, x1, y1;
};

/// Distance along (ox, oy) + t (dx, dy) to the nearest side of any box, or +inf.
double castRay(const std::vector<Box>& boxes, double ox, double oy, double dx, double dy) {
  double best = std::numeric_limits<double>::infinity();
  const auto hit = [&](double t, double u, double lo, double hi) {
    if (t > 1e-9 && u >= lo && u <= hi) best = std::min(best, t);
  };
  for (const Box& b : boxes) {
    if (std::abs(dx) > 1e-12) {
      for (const double x : {b.x0, b.x1}) {
        const double t = (x - ox) / dx;
        hit(t, oy + t * dy, b.y0, b.y1);
      }
    }
    if (std::abs(dy) > 1e-12) {
      for (const double y : {b.y0, b.y1}) {
        const double t = (y - oy) / dy;
        hit(t, ox + t * dx, b.x0, b.x1);
      }
    }
  }
  return best;
}

/// A 12 x 8 m room with two pillars: not symmetric, so scans pin the pose down.
const std::vector<Box> kRoom = {{0, 0, 12, 8}, {4, 2, 5, 3}, {8, 5, 8.6, 6.5}};

LaserScan scanAt(const dpmap::Pose2& p, const std::vector<Box>& world = kRoom) {
  LaserScan s;
  s.angle_min_rad = -M_PI / 2;
  s.angle_step_rad = M_PI / 180;
  s.max_range_m = 30;
  for (int i = 0; i < 181; ++i) {
    const double a = p.theta_rad + s.angle_min_rad + i * s.angle_step_rad;
    const double r = castRay(world, p.x_m, p.y_m, std::cos(a), std::sin(a));
    s.ranges_m.push_back(static_cast<float>(std::min(r, 30.0)));
    s.valid.push_back(r < 30.0);
  }
  return s;
}

/// The robot drives a loop inside the room; the wheel odometry over-reads distance by 6 %
/// and turns 4 % too little, so its path drifts away from the truth.
Log simulatedLog(std::vector<dpmap::Pose2>& truth) {
  Log log;
  log.path = "simulated";
  dpmap::Pose2 p{2.0, 1.2, 0.0}, odom = p;
  for (int t = 0; t < 120; ++t) {
    const double turn = (t % 30 >= 22) ? M_PI / 16 : 0.0;  // four 90-degree corners
    const dpmap::Pose2 u{0.12, 0.0, turn};
    if (t > 0) {
      p = p.compose(u);
      odom = odom.compose({u.x_m * 1.06, 0.0, u.theta_rad * 0.96});
    }
    truth.push_back(p);
    LogStep s;
    s.timestamp_s = t * 0.2;
    s.odometry = odom;
    s.has_laser = true;
    s.laser = scanAt(p);
    log.steps.push_back(s);
  }
  return log;
}

double finalError(const Log& log, const std::vector<dpmap::Pose2>& truth) {
  // Both start at the same pose, so the cumulative odometry is directly comparable.
  const dpmap::Pose2& a = log.steps.back().odometry;
  return std::hypot(a.x_m - truth.back().x_m, a.y_m - truth.back().y_m);
}

TEST(ScanMatching, RefinedOdometryFollowsTheTruth) {
  std::vector<dpmap::Pose2> truth;
  Log log = simulatedLog(truth);
  const double raw = finalError(log, truth);
  ASSERT_GT(raw, 0.5) << "the wheel odometry should drift in this scenario";
  const ScanMatchStats st = scanMatchOdometry(log, ScanMatchOptions{});
  const double refined = finalError(log, truth);
  EXPECT_GT(st.refined, 100u);
  EXPECT_EQ(st.skipped, 0u);
  EXPECT_LT(refined, raw / 5) << "raw odometry " << raw << " m, scan-matched " << refined << " m";
  double worst_heading = 0;
  for (std::size_t t = 0; t < truth.size(); ++t)
    worst_heading =
        std::max(worst_heading,
                 std::abs(dpmap::wrapAngle(log.steps[t].odometry.theta_rad - truth[t].theta_rad)));
  EXPECT_LT(worst_heading, 0.05);
  // Deterministic.
  std::vector<dpmap::Pose2> truth2;
  Log again = simulatedLog(truth2);
  scanMatchOdometry(again, ScanMatchOptions{});
  for (std::size_t t = 0; t < log.steps.size(); ++t) {
    EXPECT_EQ(again.steps[t].odometry.x_m, log.steps[t].odometry.x_m);
    EXPECT_EQ(again.steps[t].odometry.theta_rad, log.steps[t].odometry.theta_rad);
  }
}

TEST(ScanMatching, CorrectionsBeyondTheBoundKeepTheWheelOdometry) {
  std::vector<dpmap::Pose2> truth;
  Log log = simulatedLog(truth);
  const Log before = log;
  ScanMatchOptions o;
  o.max_correction_m = 1e-6;  // any real correction is refused
  o.max_correction_rad = 1e-6;
  const ScanMatchStats st = scanMatchOdometry(log, o);
  EXPECT_GT(st.rejected, 100u);
  EXPECT_NEAR(finalError(log, truth), finalError(before, truth), 0.01);
}

TEST(ScanMatching, StepsWithoutAScanKeepTheirIncrement) {
  std::vector<dpmap::Pose2> truth;
  Log log = simulatedLog(truth);
  for (auto& s : log.steps) s.has_laser = false;
  const Log before = log;
  const ScanMatchStats st = scanMatchOdometry(log, ScanMatchOptions{});
  EXPECT_EQ(st.refined + st.rejected, 0u);
  EXPECT_EQ(st.skipped, log.steps.size() - 1);
  for (std::size_t t = 0; t < log.steps.size(); ++t) {
    EXPECT_NEAR(log.steps[t].odometry.x_m, before.steps[t].odometry.x_m, 1e-9);
    EXPECT_NEAR(log.steps[t].odometry.y_m, before.steps[t].odometry.y_m, 1e-9);
  }
}

TEST(ScanMatching, OneStepIsRecoveredToTheMillimetre) {
  // Noise-free scans 12 cm apart, odometry 6 % long: point to line, the increment comes back
  // exact (point-to-point ICP on these 1-degree scans was off by about 1 cm).
  std::vector<dpmap::Pose2> truth;
  const Log log = simulatedLog(truth);
  Log two;
  two.steps = {log.steps[5], log.steps[6]};
  const dpmap::Pose2 tu = truth[5].between(truth[6]);
  const ScanMatchStats st = scanMatchOdometry(two, ScanMatchOptions{});
  EXPECT_EQ(st.refined, 1u);
  const dpmap::Pose2 mu = two.steps[0].odometry.between(two.steps[1].odometry);
  EXPECT_NEAR(mu.x_m, tu.x_m, 1e-3);
  EXPECT_NEAR(mu.y_m, tu.y_m, 1e-3);
  EXPECT_NEAR(mu.theta_rad, tu.theta_rad, 1e-3);
}

TEST(ScanMatching, ACorridorsAxisKeepsTheOdometrysTranslation) {
  // Two straight walls 2 m apart, longer than the laser's reach, with one shallow door recess:
  // a scan pins down the robot's distance to the walls and its heading well, and the axis
  // only through the recess's two edges. The odometry reads 16 cm ahead where the robot drove
  // 10 cm, 3 cm to the side and turned 0.02 rad; the match keeps the odometry's 16 cm along
  // the axis and takes the side step and the turn from the scans.
  const std::vector<Box> corridor = {
      {-60, 0, 60, 0.2}, {-60, 2.2, 5, 2.4}, {6, 2.2, 60, 2.4}, {4.9, 2.4, 6.1, 2.6}};
  const dpmap::Pose2 a{0, 1.2, 0}, b = a.compose({0.10, 0.03, 0.02});
  Log two;
  for (const dpmap::Pose2& p : {a, b}) {
    LogStep st;
    st.has_laser = true;
    st.laser = scanAt(p, corridor);
    two.steps.push_back(st);
  }
  two.steps[0].odometry = a;
  two.steps[1].odometry = a.compose({0.16, 0.0, 0.0});
  const ScanMatchStats st = scanMatchOdometry(two, ScanMatchOptions{});
  EXPECT_EQ(st.refined, 1u) << st.rejected << " rejected, " << st.skipped << " skipped";
  EXPECT_EQ(st.degenerate, 1u);
  const dpmap::Pose2 mu = two.steps[0].odometry.between(two.steps[1].odometry);
  EXPECT_NEAR(mu.x_m, 0.16, 2e-3);
  EXPECT_NEAR(mu.y_m, 0.03, 2e-3);
  EXPECT_NEAR(mu.theta_rad, 0.02, 1e-3);
  // In the room with pillars every direction is pinned down: nothing is kept from the odometry.
  std::vector<dpmap::Pose2> truth;
  Log room = simulatedLog(truth);
  EXPECT_EQ(scanMatchOdometry(room, ScanMatchOptions{}).degenerate, 0u);
}

}  // namespace
}  // namespace dpslam
