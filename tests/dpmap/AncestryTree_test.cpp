// Ancestry tree (thesis §4.1): the figure 19 example and the minimal-tree invariants.

#include "dpmap/DPMap.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace dpmap {
namespace {

using Map = DPMap<BinaryCell>;

Pose2 at(double x) {
  return {x, 0, 0};
}

void writeCell(Map& m, NodeId n, int x, BinaryCell::State s) {
  m.write(n, CellIndex{x, 0}).state = s;
}

TEST(AncestryTree, ThesisFigure19) {
  // Figure 19 (P = 3): particle 0 is the root; each generation adds three particles.
  // Generation 1: 1, 2, 3 from 0. Generation 2: 4, 5 from 1 and 6 from 3 (2 has no child).
  // Generation 3: 7, 8 from 5 and 9 from 6 (4 has no child). The thesis deletes 2 and 4 and
  // merges 3 and 6 with their only children 6 and 9; the map of 7 is 7's entries, then 5's,
  // then 1's. The thesis prunes only the previous generation, which leaves 1 with the single
  // child 5; the minimal tree required here (every inner node >= 2 children) also merges 1
  // with 5, so the lookup for 7 visits 7, then the merged 5+1 (5's entries win), then 0.
  Map m;
  AncestryTree& t = m.tree();
  const NodeId n0 = t.addRoot(at(0));
  writeCell(m, n0, 0, BinaryCell::kFree);  // cell 0: written by the root only
  std::vector<NodeId> g1 = {t.addChild(n0, at(1), 0, 1), t.addChild(n0, at(2), 0, 1),
                            t.addChild(n0, at(3), 0, 1)};
  for (NodeId n : g1) EXPECT_EQ(t.node(n).parent, n0);
  EXPECT_EQ(t.node(g1[0]).serial, 1u);
  EXPECT_EQ(t.node(g1[2]).serial, 3u);
  writeCell(m, g1[0], 1, BinaryCell::kOccupied);  // cell 1: 1 writes occupied
  writeCell(m, g1[0], 2, BinaryCell::kOccupied);  // cell 2: 1 occupied, later 5 free
  writeCell(m, g1[1], 1, BinaryCell::kFree);      // particle 2 disagrees; it will die
  std::vector<NodeId> leaves = g1;
  PruneReport r1;
  m.prune({n0}, leaves, &r1);
  EXPECT_TRUE(r1.deleted.empty());
  EXPECT_TRUE(r1.merged.empty());
  EXPECT_EQ(t.checkInvariants(leaves), "");

  // Generation 2.
  const NodeId n4 = t.addChild(leaves[0], at(4), 0, 2);
  const NodeId n5 = t.addChild(leaves[0], at(5), 0, 2);
  const NodeId n6 = t.addChild(leaves[2], at(6), 0, 2);
  writeCell(m, n5, 2, BinaryCell::kFree);
  writeCell(m, n5, 3, BinaryCell::kOccupied);  // cell 3: 5 occupied, later 7 free
  writeCell(m, n4, 4, BinaryCell::kOccupied);
  std::vector<NodeId> old = leaves;
  leaves = {n4, n5, n6};
  PruneReport r2;
  m.prune(old, leaves, &r2);
  EXPECT_EQ(r2.deleted, (std::vector<uint64_t>{2}));
  ASSERT_EQ(r2.merged.size(), 1u);
  EXPECT_EQ(r2.merged[0].parent, 3u);
  EXPECT_EQ(r2.merged[0].child, 6u);
  EXPECT_EQ(t.checkInvariants(leaves), "");
  EXPECT_EQ(t.size(), 5u);  // 0, 1, 4, 5, 3+6

  // Generation 3.
  const NodeId n7 = t.addChild(leaves[1], at(7), 0, 3);
  const NodeId n8 = t.addChild(leaves[1], at(8), 0, 3);
  const NodeId n9 = t.addChild(leaves[2], at(9), 0, 3);
  writeCell(m, n7, 3, BinaryCell::kFree);
  writeCell(m, n7, 5, BinaryCell::kOccupied);  // cell 5: 7 only
  old = leaves;
  leaves = {n7, n8, n9};
  PruneReport r3;
  m.prune(old, leaves, &r3);
  EXPECT_EQ(r3.deleted, (std::vector<uint64_t>{4}));
  ASSERT_EQ(r3.merged.size(), 2u);
  std::vector<std::pair<uint64_t, uint64_t>> merges;
  for (const auto& mg : r3.merged) merges.push_back({mg.parent, mg.child});
  std::sort(merges.begin(), merges.end());
  // 1 with its only remaining child 5, and 3 (already holding 6) with 9.
  EXPECT_EQ(merges[0], (std::pair<uint64_t, uint64_t>{1, 5}));
  EXPECT_EQ(merges[1].second, 9u);
  EXPECT_EQ(t.checkInvariants(leaves), "");
  EXPECT_EQ(t.size(), 5u);  // 0, 1+5, 7, 8, 3+6+9 = 2P-1

  // The chain visited by a lookup for particle 7: 7, the merged 5+1, the root.
  const NodeId p7 = leaves[0];
  const NodeId mid = t.node(p7).parent;
  ASSERT_NE(mid, kNoNode);
  EXPECT_EQ(t.node(mid).parent, t.root());
  EXPECT_EQ(t.depth(p7), 2u);
  // Entries: 7's own (cells 3, 5), then 5's over 1's (cell 2), then 1's (cell 1), root (0).
  m.prepareReads();
  auto state = [&](int x) {
    const BinaryCell* c = m.read(p7, CellIndex{x, 0});
    return c ? static_cast<int>(c->state) : -1;
  };
  EXPECT_EQ(state(0), BinaryCell::kFree);
  EXPECT_EQ(state(1), BinaryCell::kOccupied);  // 1's, not 2's (2 was deleted)
  EXPECT_EQ(state(2), BinaryCell::kFree);      // 5's entry won over 1's
  EXPECT_EQ(state(3), BinaryCell::kFree);      // 7's entry won over 5's
  EXPECT_EQ(state(4), -1);                     // written by 4 only, which died: unknown
  EXPECT_EQ(state(5), BinaryCell::kOccupied);
  EXPECT_EQ(state(6), -1);
  // Particle 9 (3+6+9) sees only the root's cell.
  EXPECT_EQ(m.read(leaves[2], CellIndex{0, 0})->state, BinaryCell::kFree);
  EXPECT_EQ(m.read(leaves[2], CellIndex{1, 0}), nullptr);
  // Deleted nodes left no entries: cells 1..5 hold 1+5's (1, 2, 3), 7's (3, 5), root's (0).
  EXPECT_EQ(m.entryCount(), 6u);
  // Paths survive merges: particle 9's path is the poses of 3, 6, 9.
  const auto path = t.pathOf(leaves[2]);
  ASSERT_EQ(path.size(), 3u);
  EXPECT_EQ(path[0].pose.x_m, 3);
  EXPECT_EQ(path[1].pose.x_m, 6);
  EXPECT_EQ(path[2].pose.x_m, 9);
  EXPECT_EQ(t.pathOf(p7).size(), 3u);  // 1, 5, 7
}

// Copies (particles drawn from one proposal): empty leaves under the node that holds the
// generation. They read its map, share its path, and prune like any other leaf.
TEST(AncestryTree, CopiesShareTheirNodesPathAndMap) {
  Map m;
  AncestryTree& t = m.tree();
  const NodeId root = t.addRoot(at(0));
  const NodeId a = t.addChild(root, at(1), -0.5, 1, 7);
  const NodeId b = t.addChild(root, at(2), -0.5, 1, 8);
  std::vector<NodeId> leaves = {t.addCopy(a), t.addCopy(a), t.addCopy(a), b};
  EXPECT_THROW(t.addCopy(12345), InvalidArgument);
  m.prune({root}, leaves);
  EXPECT_EQ(t.checkInvariants(leaves), "");
  EXPECT_EQ(t.size(), 6u);  // root, a with its three copies, b
  for (int i = 0; i < 3; ++i) {
    const AncestryNode& c = t.node(leaves[i]);
    EXPECT_EQ(c.parent, a);
    EXPECT_TRUE(c.path.empty());
    EXPECT_EQ(c.pose.x_m, 1);
    EXPECT_EQ(c.log_weight, -0.5);
    EXPECT_EQ(c.generation, 1u);
    const auto path = t.pathOf(leaves[i]);
    ASSERT_EQ(path.size(), 1u);
    EXPECT_EQ(path[0].pose.x_m, 1);
    EXPECT_EQ(path[0].tag, 7u);
  }
  writeCell(m, a, 3, BinaryCell::kOccupied);  // the shared node takes the generation's write
  writeCell(m, b, 3, BinaryCell::kFree);
  m.indexWrites();
  for (int i = 0; i < 3; ++i) EXPECT_EQ(m.read(leaves[i], CellIndex{3, 0})->state, 1);
  EXPECT_EQ(m.read(leaves[3], CellIndex{3, 0})->state, BinaryCell::kFree);

  // Generation 2: copy 0 dies, copy 1 has two children, copy 2 and b one each.
  const std::vector<NodeId> old = leaves;
  leaves = {t.addChild(old[1], at(4), 0, 2), t.addChild(old[1], at(5), 0, 2),
            t.addChild(old[2], at(6), 0, 2), t.addChild(old[3], at(7), 0, 2)};
  m.prune(old, leaves);
  EXPECT_EQ(t.checkInvariants(leaves), "");
  writeCell(m, leaves[2], 4, BinaryCell::kOccupied);
  m.indexWrites();
  const auto path = t.pathOf(leaves[2]);  // a's point, then its own
  ASSERT_EQ(path.size(), 2u);
  EXPECT_EQ(path[0].pose.x_m, 1);
  EXPECT_EQ(path[1].pose.x_m, 6);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(m.read(leaves[i], CellIndex{3, 0})->state, 1);
  EXPECT_EQ(m.read(leaves[2], CellIndex{4, 0})->state, 1);
  EXPECT_EQ(m.read(leaves[0], CellIndex{4, 0}), nullptr);
  EXPECT_EQ(m.read(leaves[3], CellIndex{3, 0})->state, BinaryCell::kFree);
}

TEST(AncestryTree, RejectsBadArguments) {
  AncestryTree t;
  EXPECT_THROW(t.addRoot({std::nan(""), 0, 0}), InvalidArgument);
  const NodeId r = t.addRoot({0, 0, 0});
  EXPECT_THROW(t.addRoot({0, 0, 0}), InvalidArgument);
  EXPECT_THROW(t.addChild(r, {0, std::numeric_limits<double>::infinity(), 0}, 0, 1),
               InvalidArgument);
  EXPECT_THROW(t.addChild(r, {0, 0, 0}, std::nan(""), 1), InvalidArgument);
  EXPECT_THROW(t.addChild(12345, {0, 0, 0}, 0, 1), InvalidArgument);
}

}  // namespace
}  // namespace dpmap
