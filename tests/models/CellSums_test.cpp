// CellSums against a naive ordered map: the same sums, in first-added order, across growth
// and reuse after clear().

#include "models/CellSums.h"

#include <gtest/gtest.h>

#include <map>
#include <random>
#include <vector>

namespace dpslam::models {
namespace {

TEST(CellSums, SumsPerCellInFirstAddedOrderLikeANaiveMap) {
  std::mt19937 rng(7);
  CellSums<double> sums;
  for (int round = 0; round < 6; ++round) {
    // Rounds alternate a few cells (many repeats) and many (growth past the first table).
    const int span = round % 2 == 0 ? 40 : 3000, adds = round % 2 == 0 ? 500 : 20000;
    std::uniform_int_distribution<int> coord(-span, span);
    std::map<dpmap::CellIndex, double> oracle;
    std::vector<dpmap::CellIndex> first_order;
    sums.clear();
    for (int i = 0; i < adds; ++i) {
      const dpmap::CellIndex c{coord(rng), coord(rng)};
      const double v = std::uniform_real_distribution<double>(-1, 1)(rng);
      if (oracle.emplace(c, 0.0).second) first_order.push_back(c);
      oracle[c] += v;
      sums.at(c) += v;
    }
    ASSERT_EQ(sums.items().size(), oracle.size()) << "round " << round;
    for (std::size_t i = 0; i < first_order.size(); ++i) {
      EXPECT_EQ(sums.items()[i].cell, first_order[i]);
      EXPECT_DOUBLE_EQ(sums.items()[i].sum, oracle[first_order[i]]);
    }
  }
  sums.clear();
  EXPECT_TRUE(sums.items().empty());
  EXPECT_EQ(sums.at({5, -5}), 0.0);  // a cleared cell starts again from zero
}

}  // namespace
}  // namespace dpslam::models
