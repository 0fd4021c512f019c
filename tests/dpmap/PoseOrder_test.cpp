// PoseOrder: the proposals' scoring order is a permutation that keeps poses close in space
// together, deterministic, with ties in index order.

#include "dpmap/PoseOrder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

namespace dpmap {
namespace {

bool isPermutation(const std::vector<std::size_t>& order, std::size_t n) {
  std::vector<std::size_t> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  std::vector<std::size_t> iota(n);
  std::iota(iota.begin(), iota.end(), 0);
  return sorted == iota;
}

// The group of each index, read in the order given; true when every group is one run.
bool groupsAreRuns(const std::vector<std::size_t>& order, const std::vector<int>& group) {
  std::vector<int> seen;
  for (std::size_t o = 0; o < order.size(); ++o) {
    const int g = group[order[o]];
    if (o > 0 && g == group[order[o - 1]]) continue;
    if (std::find(seen.begin(), seen.end(), g) != seen.end()) return false;
    seen.push_back(g);
  }
  return true;
}

TEST(PoseOrder, IsAPermutationForAnyPoses) {
  PoseOrder order;
  EXPECT_TRUE(order.of({}).empty());
  EXPECT_EQ(order.of({{1, 2, 3}}), std::vector<std::size_t>{0});
  Rng rng(7);
  for (std::size_t n : {2u, 17u, 1000u}) {
    std::vector<Pose2> poses(n);
    for (auto& p : poses)
      p = {1e4 * (rng.uniform() - 0.5), 1e-3 * rng.uniform(), 40 * (rng.uniform() - 0.5)};
    EXPECT_TRUE(isPermutation(order.of(poses), n)) << n;
  }
}

TEST(PoseOrder, EqualPosesKeepTheirIndexOrder) {
  constexpr double kPi = 3.14159265358979323846;
  PoseOrder order;
  const std::vector<Pose2> same(5, Pose2{3, -4, 1});
  EXPECT_EQ(order.of(same), (std::vector<std::size_t>{0, 1, 2, 3, 4}));
  // Headings a turn apart are the same heading.
  const std::vector<Pose2> turned{{0, 0, 0.5}, {0, 0, 0.5 + 2 * kPi}, {0, 0, 0.5 - 4 * kPi}};
  EXPECT_EQ(order.of(turned), (std::vector<std::size_t>{0, 1, 2}));
}

TEST(PoseOrder, KeepsClustersTogether) {
  // Eight tight clusters, one in each octant of (x, y, heading) space, their members
  // interleaved by index: each cluster must come out as one run.
  Rng rng(11);
  std::vector<Pose2> poses;
  std::vector<int> group;
  for (int i = 0; i < 800; ++i) {
    const int g = i % 8;
    poses.push_back({(g & 1 ? 10.0 : 0.0) + 0.01 * rng.uniform(),
                     (g & 2 ? 10.0 : 0.0) + 0.01 * rng.uniform(),
                     (g & 4 ? 3.0 : -3.0) + 0.01 * rng.uniform()});
    group.push_back(g);
  }
  PoseOrder order;
  const auto& o = order.of(poses);
  ASSERT_TRUE(isPermutation(o, poses.size()));
  EXPECT_TRUE(groupsAreRuns(o, group));
  // Two clusters at the same place that differ only in heading are told apart too.
  std::vector<Pose2> headings;
  std::vector<int> hgroup;
  for (int i = 0; i < 100; ++i) {
    headings.push_back({0.01 * rng.uniform(), 0.01 * rng.uniform(), i % 2 ? 2.0 : -2.0});
    hgroup.push_back(i % 2);
  }
  EXPECT_TRUE(groupsAreRuns(order.of(headings), hgroup));
}

TEST(PoseOrder, NeighboursInSpaceAreNeighboursInOrder) {
  // Poses on a fine grid in random index order: consecutive poses in the order are, on
  // average, about one grid step apart (a random order would be about a third of the side).
  Rng rng(3);
  std::vector<Pose2> poses;
  for (int i = 0; i < 64; ++i)
    for (int j = 0; j < 64; ++j) poses.push_back({0.01 * i, 0.01 * j, 0});
  for (std::size_t i = poses.size(); i > 1; --i)
    std::swap(poses[i - 1], poses[static_cast<std::size_t>(rng.uniform() * i)]);
  PoseOrder order;
  const auto& o = order.of(poses);
  double total = 0;
  for (std::size_t k = 1; k < o.size(); ++k)
    total +=
        std::hypot(poses[o[k]].x_m - poses[o[k - 1]].x_m, poses[o[k]].y_m - poses[o[k - 1]].y_m);
  EXPECT_LT(total / static_cast<double>(o.size() - 1), 0.02);
}

}  // namespace
}  // namespace dpmap
