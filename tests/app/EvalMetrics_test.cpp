// Metric functions against cases worked out by hand.

#include "app/EvalMetrics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace dpslam {
namespace {

constexpr double kDeg = M_PI / 180.0;

std::vector<StampedPose> line(int n, double step_m = 1.0, double dt_s = 1.0) {
  std::vector<StampedPose> p;
  for (int i = 0; i < n; ++i) p.push_back({100.0 + i * dt_s, {i * step_m, 0.0, 0.0}});
  return p;
}

TEST(EvalMetrics, ErrorStats) {
  const ErrorStats s = computeErrorStats({3, 1, 4, 2});
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.min, 1);
  EXPECT_DOUBLE_EQ(s.max, 4);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(30.0 / 4));
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(1.25));
  EXPECT_DOUBLE_EQ(computeErrorStats({5, 1, 2}).median, 2);
  const ErrorStats e = computeErrorStats({});
  EXPECT_EQ(e.count, 0u);
  EXPECT_TRUE(std::isnan(e.mean) && std::isnan(e.rmse) && std::isnan(e.median));
}

TEST(EvalMetrics, MatchesNearestStampWithinToleranceOneToOne) {
  std::vector<StampedPose> gt = {{0.0, {}}, {0.1, {}}, {0.2, {}}, {0.3, {}}};
  std::vector<StampedPose> est = {{0.0, {}}, {0.105, {}}, {0.2, {}}};
  EXPECT_EQ(matchByTimestamp(est, gt, 0.01).size(), 3u);
  const auto m = matchByTimestamp(est, gt, 0.001);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].est, 0u);
  EXPECT_EQ(m[1].est, 2u);
  EXPECT_EQ(m[1].gt, 2u);
  // Two estimates near the same gt pose: only the nearer keeps it.
  est = {{0.096, {}}, {0.101, {}}};
  const auto c = matchByTimestamp(est, gt, 0.01);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].est, 1u);
  EXPECT_EQ(c[0].gt, 1u);
  // Unsorted input is fine; nothing within tolerance gives no match.
  EXPECT_EQ(matchByTimestamp({{0.2, {}}, {0.0, {}}}, gt, 0.0).size(), 2u);
  EXPECT_TRUE(matchByTimestamp({{5.0, {}}}, gt, 0.01).empty());
  EXPECT_TRUE(matchByTimestamp({}, gt, 0.01).empty());
}

TEST(EvalMetrics, IdenticalTrajectoriesGiveZero) {
  std::vector<StampedPose> gt;
  for (int i = 0; i < 50; ++i)
    gt.push_back({i * 0.1, {std::cos(i * 0.2), std::sin(i * 0.3), dpmap::wrapAngle(i * 0.4)}});
  for (const bool align : {false, true}) {
    const AteResult a = computeAte(gt, gt, {0.01, align});
    EXPECT_EQ(a.matched, 50u);
    EXPECT_NEAR(a.translation_m.max, 0, 1e-12);
    EXPECT_NEAR(a.rotation_deg.max, 0, 1e-12);
  }
  const RpeResult r = computeRpe(gt, gt, {0.01, RpeDelta::Seconds, 0.5});
  EXPECT_EQ(r.pairs, 45u);
  EXPECT_NEAR(r.translation_m.max, 0, 1e-12);
  EXPECT_NEAR(r.rotation_deg.max, 0, 1e-12);
}

TEST(EvalMetrics, ConstantOffset) {
  const auto gt = line(10);
  auto est = gt;
  for (auto& p : est) p.pose.x_m += 0.1, p.pose.y_m += 0.2;
  const AteResult a = computeAte(est, gt, {});
  const double e = std::sqrt(0.05);
  EXPECT_EQ(a.matched, 10u);
  EXPECT_NEAR(a.translation_m.rmse, e, 1e-12);
  EXPECT_NEAR(a.translation_m.mean, e, 1e-12);
  EXPECT_NEAR(a.translation_m.median, e, 1e-12);
  EXPECT_NEAR(a.translation_m.max, e, 1e-12);
  EXPECT_NEAR(a.translation_m.std, 0, 1e-12);
  EXPECT_NEAR(a.rotation_deg.max, 0, 1e-12);
  // Aligned, the offset disappears and is the alignment.
  const AteResult b = computeAte(est, gt, {0.01, true});
  EXPECT_NEAR(b.translation_m.max, 0, 1e-12);
  EXPECT_NEAR(b.alignment.x_m, -0.1, 1e-12);
  EXPECT_NEAR(b.alignment.y_m, -0.2, 1e-12);
  EXPECT_NEAR(b.alignment.theta_rad, 0, 1e-12);
  // A translation does not change relative poses.
  EXPECT_NEAR(computeRpe(est, gt, {}).translation_m.max, 0, 1e-12);
}

TEST(EvalMetrics, Rotation) {
  // gt at (1,0), (2,0), (3,0) heading 0; est = the same rotated 90° about the origin.
  std::vector<StampedPose> gt, est;
  const dpmap::Pose2 rot{0, 0, M_PI / 2};
  for (int i = 1; i <= 3; ++i) {
    gt.push_back({double(i), {double(i), 0, 0}});
    est.push_back({double(i), rot.compose(gt.back().pose)});
  }
  const AteResult a = computeAte(est, gt, {});
  // |p − R p| = √2 |p|: errors √2, 2√2, 3√2.
  EXPECT_NEAR(a.translation_m.mean, 2 * std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(a.translation_m.median, 2 * std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(a.translation_m.max, 3 * std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(a.translation_m.rmse, std::sqrt(2.0 * 14.0 / 3.0), 1e-12);
  EXPECT_NEAR(a.rotation_deg.mean, 90, 1e-9);
  const AteResult b = computeAte(est, gt, {0.01, true});
  EXPECT_NEAR(b.alignment.theta_rad, -M_PI / 2, 1e-12);
  EXPECT_NEAR(b.alignment.x_m, 0, 1e-12);
  EXPECT_NEAR(b.alignment.y_m, 0, 1e-12);
  EXPECT_NEAR(b.translation_m.max, 0, 1e-12);
  EXPECT_NEAR(b.rotation_deg.max, 0, 1e-9);
  const RpeResult r = computeRpe(est, gt, {0.01, RpeDelta::Seconds, 1.0});
  EXPECT_EQ(r.pairs, 2u);
  EXPECT_NEAR(r.translation_m.max, 0, 1e-12);
  EXPECT_NEAR(r.rotation_deg.max, 0, 1e-9);
}

TEST(EvalMetrics, AlignmentRecoversARigidTransformLeastSquares) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0, 1), noise(0, 0.01);
  const dpmap::Pose2 T{1.5, -2.0, 2.5};
  std::vector<dpmap::Pose2> src, dst;
  for (int i = 0; i < 200; ++i) {
    src.push_back({n(rng), n(rng), 0});
    dpmap::Pose2 d = T.compose(src.back());
    d.x_m += noise(rng), d.y_m += noise(rng);
    dst.push_back(d);
  }
  const dpmap::Pose2 A = alignRigid2D(dst, src);  // the inverse
  const dpmap::Pose2 inv = dpmap::Pose2{T}.between(dpmap::Pose2{});
  EXPECT_NEAR(A.x_m, inv.x_m, 0.005);
  EXPECT_NEAR(A.y_m, inv.y_m, 0.005);
  EXPECT_NEAR(A.theta_rad, inv.theta_rad, 0.005);
  EXPECT_THROW(alignRigid2D(src, {}), std::invalid_argument);
}

TEST(EvalMetrics, RpeOverAKnownStep) {
  // gt moves 1 m/s along x; est overestimates the distance by 10 %.
  const auto gt = line(11);
  auto est = gt;
  for (auto& p : est) p.pose.x_m *= 1.1;
  const RpeResult s = computeRpe(est, gt, {0.01, RpeDelta::Seconds, 2.0});
  EXPECT_EQ(s.pairs, 9u);  // i = 0..8, j = i + 2
  EXPECT_NEAR(s.translation_m.mean, 0.2, 1e-12);
  EXPECT_NEAR(s.translation_m.max, 0.2, 1e-12);
  EXPECT_NEAR(s.rotation_deg.max, 0, 1e-12);
  const RpeResult m = computeRpe(est, gt, {0.01, RpeDelta::Metres, 3.0});
  EXPECT_EQ(m.pairs, 8u);  // 3 m of gt path: j = i + 3
  EXPECT_NEAR(m.translation_m.rmse, 0.3, 1e-12);
  // A step longer than the trajectory gives no pair.
  EXPECT_EQ(computeRpe(est, gt, {0.01, RpeDelta::Seconds, 11.0}).pairs, 0u);
  // Rotational drift: est turns 1° per second on the spot.
  auto spin = line(5, 0.0);
  auto drift = spin;
  for (std::size_t i = 0; i < drift.size(); ++i) drift[i].pose.theta_rad = double(i) * kDeg;
  const RpeResult r = computeRpe(drift, spin, {0.01, RpeDelta::Seconds, 1.0});
  EXPECT_EQ(r.pairs, 4u);
  EXPECT_NEAR(r.rotation_deg.mean, 1.0, 1e-9);
  EXPECT_NEAR(r.translation_m.max, 0, 1e-12);
}

TEST(EvalMetrics, RpeTimeStepToleratesStampRounding) {
  // UNIX stamps at 10 Hz: 0.1 s steps are not exact in binary.
  std::vector<StampedPose> gt;
  for (int i = 0; i < 30; ++i) gt.push_back({976052857.3 + i * 0.1, {i * 0.1, 0, 0}});
  EXPECT_EQ(computeRpe(gt, gt, {0.01, RpeDelta::Seconds, 1.0}).pairs, 20u);
}

TEST(EvalMetrics, RelationsErrorByHand) {
  // Trajectory: at t=1 the origin, at t=2 at (1, 0) heading 90°.
  const std::vector<StampedPose> traj = {{1.0, {0, 0, 0}}, {2.0, {1, 0, M_PI / 2}}};
  std::vector<Relation> rel(4);
  // True relative pose (1, 0.1, 90°): est misses 0.1 m sideways.
  rel[0] = {1.0, 2.0, {1, 0.1, M_PI / 2}, 1};
  // True (1, 0, 80°): 10° off, no translation error.
  rel[1] = {1.0, 2.0, {1, 0, 80 * kDeg}, 2};
  // A stamp not in the trajectory.
  rel[2] = {1.0, 2.5, {1, 0, 0}, 3};
  // Spans 5 s.
  rel[3] = {2.0, 7.0, {1, 0, 0}, 4};
  RelationsOptions opt;
  opt.max_relation_dt_s = 3.0;
  const RelationsResult r = computeRelationsError(traj, rel, opt);
  EXPECT_EQ(r.relations, 4u);
  EXPECT_EQ(r.used, 2u);
  EXPECT_EQ(r.unmatched, 1u);
  EXPECT_EQ(r.first_unmatched, 2u);
  EXPECT_EQ(r.excluded_dt, 1u);
  EXPECT_NEAR(r.translation_m.mean, 0.05, 1e-12);
  EXPECT_NEAR(r.translation_m.std, 0.05, 1e-12);
  EXPECT_NEAR(r.translation_sq_m2.mean, 0.005, 1e-12);
  EXPECT_NEAR(r.translation_sq_m2.std, 0.005, 1e-12);
  EXPECT_NEAR(r.rotation_deg.mean, 5, 1e-9);
  EXPECT_NEAR(r.rotation_deg.std, 5, 1e-9);
  EXPECT_NEAR(r.rotation_sq_deg2.mean, 50, 1e-7);
  EXPECT_NEAR(r.rotation_sq_deg2.std, 50, 1e-7);
  EXPECT_NEAR(r.max_translation_m, 0.1, 1e-12);
  EXPECT_NEAR(r.max_rotation_deg, 10, 1e-9);
  // Without the dt limit, the 5 s relation is looked up (and is unmatched: no pose at t=7).
  const RelationsResult all = computeRelationsError(traj, rel, {});
  EXPECT_EQ(all.excluded_dt, 0u);
  EXPECT_EQ(all.unmatched, 2u);
  // Tolerance: 2.0005 matches with 0.001, not with 0.0001.
  const std::vector<Relation> near = {{1.0, 2.0005, {1, 0, M_PI / 2}, 1}};
  EXPECT_EQ(computeRelationsError(traj, near, {0.001}).used, 1u);
  EXPECT_EQ(computeRelationsError(traj, near, {0.0001}).unmatched, 1u);
}

OccupancyImage grid(const std::vector<std::string>& rows, double res = 1.0, double ox = 0,
                    double oy = 0) {
  OccupancyImage g;
  g.height = int(rows.size());
  g.width = int(rows[0].size());
  g.resolution_m = res;
  g.origin_x_m = ox;
  g.origin_y_m = oy;
  for (const auto& r : rows)
    for (char c : r)
      g.cells.push_back(c == '#'   ? CellState::Occupied
                        : c == '.' ? CellState::Free
                                   : CellState::Unknown);
  return g;
}

TEST(EvalMetrics, MapScoreByHand) {
  const auto gt = grid({"####",  //
                        "#..#",  //
                        "#..#",  //
                        "####"});
  EXPECT_EQ(compareMaps(gt, gt).agreement, 1.0);
  const MapScore same = compareMaps(gt, gt);
  EXPECT_EQ(same.walls, 8u);  // the corners have no free 4-neighbour
  EXPECT_EQ(same.wall_recovery, 1.0);
  EXPECT_EQ(same.precision, 1.0);
  EXPECT_EQ(same.recall, 1.0);

  const auto est = grid({"??##",  //
                         "#.##",  //
                         "#...",  //
                         "?###"});
  const MapScore s = compareMaps(est, gt);
  EXPECT_EQ(s.gt_cells, 16u);
  EXPECT_EQ(s.gt_known, 16u);
  EXPECT_EQ(s.est_known, 13u);
  EXPECT_EQ(s.known_both, 13u);
  // Disagreements (col, row): (2, 1) est # gt ., (3, 2) est . gt #.
  EXPECT_EQ(s.agree, 11u);
  EXPECT_DOUBLE_EQ(s.agreement, 11.0 / 13.0);
  EXPECT_EQ(s.true_occupied, 8u);
  EXPECT_EQ(s.false_occupied, 1u);
  EXPECT_EQ(s.missed_occupied, 1u);
  EXPECT_EQ(s.true_free, 3u);
  EXPECT_DOUBLE_EQ(s.precision, 8.0 / 9.0);
  EXPECT_DOUBLE_EQ(s.recall, 8.0 / 9.0);
  // Every gt wall cell has an occupied est cell in its 3x3 block.
  EXPECT_EQ(s.walls_recovered, 8u);

  // An empty estimate recovers nothing; unknown everywhere means nothing known in both.
  const MapScore none = compareMaps(grid({"????", "????", "????", "????"}), gt);
  EXPECT_EQ(none.known_both, 0u);
  EXPECT_TRUE(std::isnan(none.agreement));
  EXPECT_EQ(none.walls_recovered, 0u);
}

TEST(EvalMetrics, MapScoreUsesOriginAndResolution) {
  // gt: 1 m cells, lower-left at (0, 0). A wall column at x ∈ [2, 3).
  const auto gt = grid({"..#.", "..#.", "..#."}, 1.0, 0, 0);
  // est at 0.5 m cells, lower-left at (1, 0): x ∈ [1, 4), y ∈ [0, 3); wall at x ∈ [2, 2.5).
  const auto est = grid({"..#...", "..#...", "..#...", "..#...", "..#...", "..#..."}, 0.5, 1, 0);
  const MapScore s = compareMaps(est, gt);
  // gt column 0 (x centre 0.5) is outside est: unknown.
  EXPECT_EQ(s.est_known, 9u);
  EXPECT_EQ(s.agree, 6u);  // columns 1 and 3 agree; the wall centre x = 2.5 falls in est free
  EXPECT_EQ(s.walls, 3u);
  EXPECT_EQ(s.walls_recovered, 3u);  // but within one est cell of it
  // Shifted 1.5 m further (est wall at x ∈ [3.5, 4)), the walls are not recovered.
  const auto far = grid({"..#...", "..#...", "..#...", "..#...", "..#...", "..#..."}, 0.5, 2.5, 0);
  EXPECT_EQ(compareMaps(far, gt).walls_recovered, 0u);
}

TEST(EvalMetrics, FreeSpaceOutsideTheWallsByHand) {
  // Two rooms: the robot's (left, x ∈ [1, 3)) and a closed one (right, x ∈ [4, 6)).
  const auto gt = grid({"#######",  //
                        "#..#..#",  //
                        "#..#..#",  //
                        "#######"});
  // Start at (1.5, 1.5): row 2, column 1 (rows count from the top, y from the bottom).
  const FreeOutsideScore same = freeSpaceOutside(gt, gt, 1.5, 1.5);
  EXPECT_TRUE(same.start_free);
  EXPECT_EQ(same.est_free, 8u);
  EXPECT_EQ(same.outside, 4u);  // the closed room's free cells are not reachable
  EXPECT_DOUBLE_EQ(same.share, 0.5);

  // An estimate that sees through the wall (3, *) and beyond the frame, shifted 1 m left:
  // est column c covers x ∈ [c - 1, c).
  const auto est = grid({"??????????",  //
                         "..........",  //
                         "?...??????",  //
                         "??????????"},
                        1.0, -1.0, 0.0);
  // Free cells: row 1 (y ∈ [2, 3)) x ∈ [-1, 9): 10 cells; row 2 (y ∈ [1, 2)) x ∈ [0, 3): 3.
  const FreeOutsideScore s = freeSpaceOutside(est, gt, 1.5, 1.5);
  EXPECT_EQ(s.est_free, 13u);
  // Inside the reachable room: x ∈ [1, 3) in both rows = 4 cells. Outside: x = -0.5 (outside
  // the image), 0.5 (frame wall), 3.5 (wall), 4.5 5.5 (closed room), 6.5 (wall), 7.5 8.5
  // (outside) in row 1 and x = 0.5 (wall) in row 2.
  EXPECT_EQ(s.outside, 9u);
  EXPECT_DOUBLE_EQ(s.share, 9.0 / 13.0);

  // From the closed room the left room is the one outside.
  EXPECT_EQ(freeSpaceOutside(gt, gt, 4.5, 2.5).outside, 4u);
  // A start in a wall gives no share (the reachable space is unknown).
  const FreeOutsideScore wall = freeSpaceOutside(gt, gt, 3.5, 1.5);
  EXPECT_FALSE(wall.start_free);
  EXPECT_TRUE(std::isnan(wall.share));
  // No free cell in the estimate: no share.
  EXPECT_TRUE(std::isnan(freeSpaceOutside(grid({"###"}), gt, 1.5, 1.5).share));
}

TEST(EvalMetrics, WallsFacingTheStartLeaveOutTheFarSideOfAWall) {
  // A room (x in [2, 4)) inside a one-cell wall, with free ground outside it all round.
  const auto gt = grid({"......",  //
                        ".####.",  //
                        ".#..#.",  //
                        ".#..#.",  //
                        ".####.",  //
                        "......"});
  // Every occupied cell faces the free ground outside.
  EXPECT_EQ(compareMaps(gt, gt).walls, 12u);
  // From inside the room only its 8 inner faces can be seen: the corners face outside only.
  const std::vector<uint8_t> reach = reachableFree(gt, 2.5, 2.5);
  ASSERT_EQ(reach.size(), gt.cells.size());
  EXPECT_EQ(std::count(reach.begin(), reach.end(), 1), 4);
  const MapScore inside = compareMaps(gt, gt, reach);
  EXPECT_TRUE(inside.walls_facing_start);
  EXPECT_EQ(inside.walls, 8u);
  EXPECT_EQ(inside.walls_recovered, 8u);
  // An estimate holding only the room's left wall recovers the left wall's faces, and the
  // rows above and below it (within one cell) but nothing on the right.
  const auto left = grid({"??????",  //
                          "?#????",  //
                          "?#????",  //
                          "?#????",  //
                          "?#????",  //
                          "??????"});
  EXPECT_EQ(compareMaps(left, gt, reach).walls_recovered, 4u);  // (1,2) (1,3) (2,1) (2,4)
  // From outside, the room's inner faces are out of sight.
  EXPECT_EQ(compareMaps(gt, gt, reachableFree(gt, 0.5, 0.5)).walls, 12u);
  // A start in a wall has no reachable space.
  EXPECT_TRUE(reachableFree(gt, 1.5, 1.5).empty());
}

TEST(EvalMetrics, WallsInViewAreTheOnesAPathCouldSee) {
  // Two rooms side by side (x in [1, 4) and [5, 8)), 1 m cells, a wall between them.
  const auto gt = grid({"#########",  //
                        "#...#...#",  //
                        "#...#...#",  //
                        "#...#...#",  //
                        "#########"});
  const std::vector<uint8_t> all = reachableFree(gt, 2.5, 2.5);
  // From the left room's centre with a long range: its own 12 faces (the corners are hit
  // too, along the diagonals, but have no free 4-neighbour), never the right room's.
  const std::vector<uint8_t> left = wallsInView(gt, {{2.5, 2.5, 0}}, 10.0);
  ASSERT_EQ(left.size(), gt.cells.size());
  const MapScore seen = compareMaps(gt, gt, all, left);
  EXPECT_TRUE(seen.walls_in_view);
  EXPECT_EQ(seen.walls, 12u);
  EXPECT_EQ(compareMaps(gt, gt, all).walls, 12u);  // the right room is not reachable either
  // The right room's faces are in view from there; the wall between the rooms faces both.
  const std::vector<uint8_t> right = wallsInView(gt, {{6.5, 2.5, 0}}, 10.0);
  EXPECT_EQ(compareMaps(gt, gt, {}, right).walls, 12u);
  EXPECT_EQ(compareMaps(gt, gt, {}, wallsInView(gt, {{2.5, 2.5, 0}, {6.5, 2.5, 0}}, 10.0)).walls,
            21u);
  // A range of 1.55 m from the left room's centre reaches the middle cell of each side only
  // (1.5 m away; the others are 1.58 m).
  EXPECT_EQ(compareMaps(gt, gt, all, wallsInView(gt, {{2.5, 2.5, 0}}, 1.55)).walls, 4u);
  EXPECT_EQ(compareMaps(gt, gt, all, wallsInView(gt, {{2.5, 2.5, 0}}, 1.4)).walls, 0u);
  // An estimate holding the left wall only: its 3 faces and, within one cell, the first
  // faces of the top and bottom walls.
  const auto est = grid({"?????????",  //
                         "#????????",  //
                         "#????????",  //
                         "#????????",  //
                         "?????????"});
  EXPECT_EQ(compareMaps(est, gt, all, left).walls_recovered, 5u);  // + (1, 0) and (1, 4)
}

}  // namespace
}  // namespace dpslam
