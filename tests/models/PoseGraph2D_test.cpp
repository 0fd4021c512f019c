#include "models/PoseGraph2D.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using dpmap::Pose2;
using dpslam::models::PoseEdge;
using dpslam::models::PoseGraph2D;

namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Matrix3d information(double sxy, double sth) {
  return Eigen::Vector3d(1 / (sxy * sxy), 1 / (sxy * sxy), 1 / (sth * sth)).asDiagonal();
}

/// A circle of n poses of radius r, heading along it.
std::vector<Pose2> circle(int n, double r) {
  std::vector<Pose2> poses;
  for (int k = 0; k < n; ++k) {
    const double a = 2 * kPi * k / n;
    poses.push_back({r * std::sin(a), r - r * std::cos(a), dpmap::wrapAngle(a)});
  }
  return poses;
}

double worstError(const std::vector<Pose2>& a, const std::vector<Pose2>& b) {
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    worst = std::max(worst, std::hypot(a[i].x_m - b[i].x_m, a[i].y_m - b[i].y_m));
  return worst;
}

}  // namespace

TEST(PoseGraph2D, ExactEdgesTakeAPerturbedStartToTheTruth) {
  const std::vector<Pose2> truth = circle(12, 3.0);
  PoseGraph2D g;
  for (std::size_t i = 0; i < truth.size(); ++i)
    g.addNode(i == 0 ? truth[0]
                     : Pose2{truth[i].x_m + 0.3 * std::sin(3.0 * i), truth[i].y_m - 0.2,
                             truth[i].theta_rad + 0.1});
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const std::size_t j = (i + 1) % truth.size();
    g.addEdge({i, j, truth[i].between(truth[j]), information(0.05, 0.01), true});
  }
  ASSERT_GT(g.totalChi2(), 100.0);
  g.optimize();
  EXPECT_LT(worstError(g.poses(), truth), 1e-6);
  EXPECT_LT(g.totalChi2(), 1e-9);
}

TEST(PoseGraph2D, AClosureSpreadsTheDriftOfTheIncrementsOverTheLoop) {
  // Every increment turns 0.02 rad too much: the dead-reckoned circle does not close, by
  // 24 x 0.02 = 0.48 rad at its end. One exact closure from the last pose to the first.
  const std::vector<Pose2> truth = circle(24, 4.0);
  PoseGraph2D g;
  g.addNode(truth[0]);
  for (std::size_t i = 1; i < truth.size(); ++i) {
    Pose2 u = truth[i - 1].between(truth[i]);
    u.theta_rad += 0.02;
    g.addNode(g.poses()[i - 1].compose(u));
    g.addEdge({i - 1, i, u, information(0.05, 0.02), true});
  }
  const double before = worstError(g.poses(), truth);
  g.addEdge({truth.size() - 1, 0, truth.back().between(truth[0]), information(0.01, 0.002), true});
  g.optimize();
  const double after = worstError(g.poses(), truth);
  EXPECT_GT(before, 1.5);
  // The remaining error is the bias of the increments spread over the loop: a fraction of it.
  EXPECT_LT(after, 0.15 * before);
  EXPECT_NEAR(g.poses().back().between(g.poses()[0]).theta_rad,
              truth.back().between(truth[0]).theta_rad, 0.01);
}

TEST(PoseGraph2D, AHuberKernelLimitsTheDamageOfAFalseClosure) {
  const std::vector<Pose2> truth = circle(16, 3.0);
  const auto solve = [&](double huber) {
    PoseGraph2D g;
    for (const Pose2& p : truth) g.addNode(p);
    for (std::size_t i = 0; i + 1 < truth.size(); ++i)
      g.addEdge({i, i + 1, truth[i].between(truth[i + 1]), information(0.05, 0.01), true});
    // A closure 1.5 m and 0.5 rad wrong, as confident as the increments.
    Pose2 wrong = truth[8].between(truth[0]);
    wrong.x_m += 1.5;
    wrong.theta_rad += 0.5;
    g.addEdge({8, 0, wrong, information(0.05, 0.01), true});
    g.optimize({50, 1e-9, huber});
    return worstError(g.poses(), truth);
  };
  const double plain = solve(0), robust = solve(1.0);
  EXPECT_GT(plain, 0.5);
  EXPECT_LT(robust, 0.5 * plain);
}

TEST(PoseGraph2D, RefusesEdgesItCannotUse) {
  PoseGraph2D g;
  g.addNode({0, 0, 0});
  g.addNode({1, 0, 0});
  EXPECT_THROW(g.addEdge({0, 2, {1, 0, 0}, information(0.1, 0.1), true}), dpmap::InvalidArgument);
  EXPECT_THROW(g.addEdge({1, 1, {0, 0, 0}, information(0.1, 0.1), true}), dpmap::InvalidArgument);
  Eigen::Matrix3d singular = Eigen::Matrix3d::Zero();
  EXPECT_THROW(g.addEdge({0, 1, {1, 0, 0}, singular, true}), dpmap::InvalidArgument);
  EXPECT_THROW(g.addEdge({0, 1, {NAN, 0, 0}, information(0.1, 0.1), true}), dpmap::InvalidArgument);
  EXPECT_EQ(g.edges().size(), 0u);
}

TEST(PoseGraph2D, HeadingsAgainstTheAxisStraightenADriftingChain) {
  // A straight 10-node chain whose increments each turn 0.02 rad too far, and at every node but
  // the first a heading measured against the axis (the walls along x: theta + 0 - axis = 0).
  // Held at its prior the axis stays 0 and every heading is pulled to it; released, the axis
  // is what the headings and the chain from the fixed first node make of it.
  PoseGraph2D g;
  Pose2 p{0, 0, 0};
  g.addNode(p);
  for (std::size_t i = 1; i < 10; ++i) {
    const Pose2 u{1, 0, 0.02};
    p = p.compose(u);
    g.addNode(p);
    g.addEdge({i - 1, i, u, information(0.05, 0.01), true});
  }
  g.setAxis(0, 1e8);
  for (std::size_t i = 1; i < 10; ++i) g.addAxisHeading({i, 0, 1 / (0.005 * 0.005)});
  g.optimize({50, 1e-9, 0});
  EXPECT_NEAR(g.axis(), 0, 1e-5);
  for (std::size_t i = 1; i < 10; ++i) EXPECT_NEAR(g.poses()[i].theta_rad, 0, 0.01) << i;
  EXPECT_NEAR(g.poses()[9].y_m, 0, 0.15);  // dead reckoned: 0.9 m off
  g.releaseAxis();
  g.optimize({50, 1e-9, 0});
  // Only the chain from the fixed first node says where the axis is: the increments' excess
  // turn lifts it off 0 (by about one increment and a bit), and every heading goes with it.
  EXPECT_GT(g.axis(), 0.01);
  EXPECT_LT(g.axis(), 0.04);
  for (std::size_t i = 1; i < 10; ++i) EXPECT_NEAR(g.poses()[i].theta_rad, g.axis(), 0.01) << i;
  EXPECT_THROW(g.addAxisHeading({10, 0, 1}), dpmap::InvalidArgument);
  EXPECT_THROW(g.addAxisHeading({1, 0, 0}), dpmap::InvalidArgument);
  EXPECT_THROW(g.addAxisHeading({1, NAN, 1}), dpmap::InvalidArgument);
}
