#include "models/PathLoopClosure.h"

#include "models/OccupancyWorld.h"
#include "models/WallLines.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

using dpmap::Pose2;
using dpslam::models::closeLoops;
using dpslam::models::OccupancyWorld;

namespace {

constexpr double kPi = 3.14159265358979323846;
using Points = std::vector<std::vector<Eigen::Vector2f>>;

/// A ring corridor 2.2 m wide round a 9.6 x 5.6 m block, with boxes standing out of its walls
/// at irregular places (what a corridor's recesses and cabinets give a sonar to match).
OccupancyWorld ringCorridor() {
  OccupancyWorld w = OccupancyWorld::empty(0.05, -0.5, -0.5, 300, 220);
  w.fillRectangle(-0.15, -0.15, 14.15, 0.0);
  w.fillRectangle(-0.15, 10.0, 14.15, 10.15);
  w.fillRectangle(-0.15, -0.15, 0.0, 10.15);
  w.fillRectangle(14.0, -0.15, 14.15, 10.15);
  w.fillRectangle(2.2, 2.2, 11.8, 7.8);
  const double boxes[][4] = {{1.3, 0, 1.8, 0.35},    {4.9, 0, 5.2, 0.5},   {8.1, 0, 8.9, 0.3},
                             {13.6, 2.5, 14, 3.1},   {13.7, 6.0, 14, 6.3}, {10.2, 9.6, 10.9, 10},
                             {6.0, 9.5, 6.3, 10},    {2.5, 9.7, 3.4, 10},  {0, 7.1, 0.45, 7.5},
                             {0, 3.9, 0.3, 4.6},     {5.0, 7.8, 5.4, 8.1}, {9.0, 1.9, 9.8, 2.2},
                             {11.8, 4.4, 12.1, 4.9}, {2.0, 5.6, 2.2, 6.2}};
  for (const auto& b : boxes) w.fillRectangle(b[0], b[1], b[2], b[3]);
  return w;
}

/// The route along the corridor's centre, anticlockwise from (1.1, 1.1): 5 cm steps, turns on
/// the spot in 0.1 rad steps, for `metres` of travel.
std::vector<Pose2> route(double metres) {
  const double corners[4][2] = {{12.9, 1.1}, {12.9, 8.9}, {1.1, 8.9}, {1.1, 1.1}};
  std::vector<Pose2> poses{{1.1, 1.1, 0}};
  double travelled = 0;
  for (int c = 0; travelled < metres; c = (c + 1) % 4) {
    Pose2 p = poses.back();
    const double len = std::hypot(corners[c][0] - p.x_m, corners[c][1] - p.y_m);
    for (int k = 1; k <= static_cast<int>(std::round(len / 0.05)) && travelled < metres; ++k) {
      p = p.compose({0.05, 0, 0});
      poses.push_back(p);
      travelled += 0.05;
    }
    for (int k = 0; k < 16; ++k) {
      p = p.compose({0, 0, 0.5 * kPi / 16});
      poses.push_back(p);
    }
  }
  return poses;
}

/// A ring of 16 range readings at every pose (no noise), as points in the robot frame.
Points readings(const OccupancyWorld& w, const std::vector<Pose2>& poses) {
  Points out;
  for (const Pose2& p : poses) {
    std::vector<Eigen::Vector2f> ring;
    for (int k = 0; k < 16; ++k) {
      const double b = k * kPi / 8;
      const double r = w.castRay(p.x_m, p.y_m, p.theta_rad + b, 4.0);
      if (std::isfinite(r))
        ring.emplace_back(static_cast<float>(r * std::cos(b)), static_cast<float>(r * std::sin(b)));
    }
    out.push_back(ring);
  }
  return out;
}

/// `truth` dead-reckoned with a heading drift per metre and a turn 2 % too large.
std::vector<Pose2> drifted(const std::vector<Pose2>& truth, double drift_rad_per_m) {
  std::vector<Pose2> out{truth.front()};
  for (std::size_t t = 1; t < truth.size(); ++t) {
    Pose2 u = truth[t - 1].between(truth[t]);
    u.theta_rad += 0.02 * u.theta_rad + drift_rad_per_m * std::hypot(u.x_m, u.y_m);
    out.push_back(out.back().compose(u));
  }
  return out;
}

/// The default options, the rectilinear walls on or off.
dpslam::models::PathLoopClosureOptions walls(bool on) {
  dpslam::models::PathLoopClosureOptions o;
  o.rectilinear = on;
  return o;
}

double rmse(const std::vector<Pose2>& a, const std::vector<Pose2>& b) {
  double sum = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    sum += std::pow(a[i].x_m - b[i].x_m, 2) + std::pow(a[i].y_m - b[i].y_m, 2);
  return std::sqrt(sum / static_cast<double>(a.size()));
}

}  // namespace

TEST(PathLoopClosure, ClosingTheRingTakesOutMostOfTheDrift) {
  const OccupancyWorld world = ringCorridor();
  const std::vector<Pose2> truth = route(52);
  const std::vector<Pose2> path = drifted(truth, 0.006);
  const auto result = closeLoops(path, readings(world, truth));
  const double before = rmse(path, truth), after = rmse(result.poses, truth);
  ASSERT_EQ(result.poses.size(), path.size());
  EXPECT_GT(before, 1.0);
  EXPECT_GE(result.closures_accepted - result.closures_dropped, 3u);
  EXPECT_LT(after, 0.25 * before) << "before " << before << " m, after " << after << " m";
}

TEST(PathLoopClosure, ConfirmedClosuresStillCloseTheRing) {
  // confirm_keyframes: a closure joins the graph once one found at a later keyframe agrees.
  // Round the ring every revisited keyframe matches its place, so the loop closes as well;
  // the first closures of each revisit wait for the next ones instead of joining at once.
  const OccupancyWorld world = ringCorridor();
  const std::vector<Pose2> truth = route(52);
  const std::vector<Pose2> path = drifted(truth, 0.006);
  dpslam::models::PathLoopClosureOptions o;
  o.confirm_keyframes = 5;
  const auto result = closeLoops(path, readings(world, truth), o);
  const auto at_once = closeLoops(path, readings(world, truth));
  const double before = rmse(path, truth), after = rmse(result.poses, truth);
  EXPECT_GE(result.closures_accepted - result.closures_dropped, 3u);
  EXPECT_LT(after, 0.25 * before) << "before " << before << " m, after " << after << " m";
  EXPECT_EQ(at_once.closures_unconfirmed, 0u);  // without confirmation nothing waits
}

TEST(PathLoopClosure, OneKeyframesMatchesDoNotConfirmEachOther) {
  // Round the ring, the path ending just as it reaches its start: one keyframe comes back,
  // and its query matches the neighbouring references there alike (3 closures at once). With
  // confirm_keyframes those wait for a later keyframe's, which never comes, so nothing joins
  // the graph (two matches of the same query used to confirm each other: 2 joined).
  const OccupancyWorld world = ringCorridor();
  // (The walls would straighten the path, so that more keyframes match: left out here.)
  const std::vector<Pose2> truth = route(38.5);
  const std::vector<Pose2> path = drifted(truth, 0.006);
  dpslam::models::PathLoopClosureOptions o = walls(false);
  const auto at_once = closeLoops(path, readings(world, truth), o);
  ASSERT_GE(at_once.closures_accepted, 2u) << "the last keyframe should match more than once";
  o.confirm_keyframes = 5;
  const auto result = closeLoops(path, readings(world, truth), o);
  EXPECT_EQ(result.closures_accepted, 0u);
  EXPECT_EQ(result.closures_unconfirmed, at_once.closures_accepted);
  EXPECT_EQ(result.poses.back().x_m, path.back().x_m);
}

TEST(PathLoopClosure, ALoopThatClosesAsTheLogEndsIsClosed) {
  // Round the ring (39.2 m) and 1.5 m on: the path's start cuts the first keyframes' long
  // multiscans and its end the last ones', so the matches need the references that saw the
  // whole query. (Requiring whole references: RMSE 1.37 -> 0.30 m from 2 closures, the end
  // 1.98 -> 0.12 m; with them 0.035 m and 0.025 m.)
  const OccupancyWorld world = ringCorridor();
  const std::vector<Pose2> truth = route(40.7);
  const std::vector<Pose2> path = drifted(truth, 0.006);
  const auto result = closeLoops(path, readings(world, truth));
  ASSERT_EQ(result.poses.size(), path.size());
  const auto endError = [&](const std::vector<Pose2>& p) {
    return std::hypot(p.back().x_m - truth.back().x_m, p.back().y_m - truth.back().y_m);
  };
  const double before = endError(path), after = endError(result.poses);
  EXPECT_GT(before, 1.0);
  EXPECT_GE(result.closures_accepted - result.closures_dropped, 1u);
  EXPECT_LT(after, 0.04 * before) << "before " << before << " m, after " << after << " m";
  EXPECT_LT(rmse(result.poses, truth), 0.1 * rmse(path, truth));
}

TEST(PathLoopClosure, APathThatNeverComesBackIsLeftAsItIsWithoutTheWalls) {
  const OccupancyWorld world = ringCorridor();
  const std::vector<Pose2> truth = route(30);
  const std::vector<Pose2> path = drifted(truth, 0.006);
  const auto result = closeLoops(path, readings(world, truth), walls(false));
  EXPECT_EQ(result.closures_accepted, 0u);
  EXPECT_FALSE(result.rectilinear_used);
  ASSERT_EQ(result.poses.size(), path.size());
  for (std::size_t t = 0; t < path.size(); ++t) {
    EXPECT_EQ(result.poses[t].x_m, path[t].x_m);
    EXPECT_EQ(result.poses[t].theta_rad, path[t].theta_rad);
  }
}

TEST(PathLoopClosure, TheWallsOfARectilinearBuildingTakeOutAnOpenPathsHeadingDrift) {
  // 30 m round the ring, not back at the start: no loop closes, but every straight wall the
  // sonars see holds the heading modulo 90 degrees.
  const OccupancyWorld world = ringCorridor();
  const std::vector<Pose2> truth = route(30);
  const std::vector<Pose2> path = drifted(truth, 0.006);
  const auto result = closeLoops(path, readings(world, truth), walls(true));
  EXPECT_EQ(result.closures_accepted, 0u);
  EXPECT_TRUE(result.rectilinear_used);
  EXPECT_GT(result.rectilinear_share, 0.8);
  EXPECT_GT(result.rectilinear_keyframes, result.keyframes / 2);
  EXPECT_NEAR(dpslam::models::rectilinearResidual(result.rectilinear_axis_rad, 0), 0, 0.01);
  const double before = rmse(path, truth), after = rmse(result.poses, truth);
  EXPECT_GT(before, 0.8);
  EXPECT_LT(after, 0.12 * before) << "before " << before << " m, after " << after << " m";
  double heading = 0;  // mean absolute heading error: 0.13 rad before
  for (std::size_t t = 0; t < path.size(); ++t)
    heading += std::abs(dpmap::wrapAngle(result.poses[t].theta_rad - truth[t].theta_rad));
  EXPECT_LT(heading / static_cast<double>(path.size()), 0.01);
}

TEST(PathLoopClosure, ARotatedBuildingsAxisIsFoundFromItsWalls) {
  // The same run with the world and the paths turned by 0.4 rad about the origin: the readings
  // in the robot's frame are the same, the axis is 0.4 rad and the drift comes out alike.
  const OccupancyWorld world = ringCorridor();
  const std::vector<Pose2> truth = route(30);
  const Points seen = readings(world, truth);
  const Pose2 turn{0, 0, 0.4};
  std::vector<Pose2> turned_truth, turned_path;
  for (const Pose2& p : truth) turned_truth.push_back(turn.compose(p));
  for (const Pose2& p : drifted(truth, 0.006)) turned_path.push_back(turn.compose(p));
  const auto result = closeLoops(turned_path, seen, walls(true));
  EXPECT_TRUE(result.rectilinear_used);
  EXPECT_NEAR(dpslam::models::rectilinearResidual(result.rectilinear_axis_rad, 0.4), 0, 0.01);
  EXPECT_LT(rmse(result.poses, turned_truth), 0.2 * rmse(turned_path, turned_truth));
}

TEST(PathLoopClosure, AHexagonalBuildingIsNotTakenForARectilinearOne) {
  // A ring corridor round a hexagonal block: its walls run at 0, 60 and 120 degrees, so two
  // thirds of them are 30 degrees off any rectilinear axis. The walls are not used and the
  // open path is left as it is.
  constexpr double kMid = 6, kHalfWidth = 1.0, kWall = 0.075;
  OccupancyWorld world = OccupancyWorld::empty(0.05, -10, -10, 400, 400);
  const auto vertex = [](double radius, int k) {
    const double a = kPi / 6 + k * kPi / 3;
    return Eigen::Vector2d(radius * std::cos(a), radius * std::sin(a));
  };
  for (const double radius : {kMid + kHalfWidth / std::cos(kPi / 6) + kWall,
                              kMid - kHalfWidth / std::cos(kPi / 6) - kWall})
    for (int k = 0; k < 6; ++k) {
      const Eigen::Vector2d a = vertex(radius, k), b = vertex(radius, k + 1);
      for (double f = 0; f <= 1; f += 0.002)
        for (double n = -kWall; n <= kWall; n += 0.025) {
          const Eigen::Vector2d d = (b - a).normalized(), at = a + f * (b - a);
          const Eigen::Vector2d q = at + n * Eigen::Vector2d(-d.y(), d.x());
          world.set(world.cellX(q.x()), world.cellY(q.y()), true);
        }
    }
  std::vector<Pose2> truth;
  for (int k = 0; k < 6 && truth.size() < 560; ++k) {
    const Eigen::Vector2d a = vertex(kMid, k), b = vertex(kMid, k + 1);
    const double heading = std::atan2(b.y() - a.y(), b.x() - a.x());
    if (truth.empty()) truth.push_back({a.x(), a.y(), heading});
    while (std::abs(dpmap::wrapAngle(heading - truth.back().theta_rad)) > 1e-9) {
      const double left = dpmap::wrapAngle(heading - truth.back().theta_rad);
      truth.push_back(truth.back().compose({0, 0, std::clamp(left, -0.1, 0.1)}));
    }
    for (int s = 1; s <= static_cast<int>(std::round((b - a).norm() / 0.05)); ++s)
      truth.push_back(truth.back().compose({0.05, 0, 0}));
  }
  const std::vector<Pose2> path = drifted(truth, 0.006);
  const auto result = closeLoops(path, readings(world, truth), walls(true));
  EXPECT_FALSE(result.rectilinear_used);
  EXPECT_LT(result.rectilinear_share, 0.5);
  EXPECT_EQ(result.closures_accepted, 0u);
  ASSERT_EQ(result.poses.size(), path.size());
  for (std::size_t t = 0; t < path.size(); t += 7) EXPECT_EQ(result.poses[t].x_m, path[t].x_m);
}

TEST(PathLoopClosure, NeedsAReadingSetPerPose) {
  EXPECT_THROW(closeLoops({{0, 0, 0}, {1, 0, 0}}, Points(1)), dpmap::InvalidArgument);
  EXPECT_EQ(closeLoops({}, {}).poses.size(), 0u);
}
