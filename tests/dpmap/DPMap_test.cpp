// DP map against a naive oracle that keeps a full map copy per particle. This test is the
// definition of correct for the DP-Mapping core: every read of every live particle for every
// touched cell must equal the oracle's, after any sequence of resampling and writes.

#include "dpmap/DPMap.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

namespace dpmap {
namespace {

struct Scenario {
  std::size_t particles;
  int region;           // cells in [-region/2, region/2)^2 ...
  int writes_per_node;  // ... receive this many random writes per new node
  int generations;
  uint64_t seed;
  std::size_t threads = 1;  // > 1: prune and prepareReads spread their per-cell work
  // The filter's order: prune right after the new nodes are added, then write (a particle
  // that is its ancestor's only child then writes into the merged node's entries).
  bool prune_first = false;
};

// Random cell payload updates: binary overwrites, penetration accumulates.
void update(BinaryCell& c, Rng& rng) {
  c.state = (rng() & 1) ? BinaryCell::kOccupied : BinaryCell::kFree;
}
void update(PenetrationCell& c, Rng& rng) {
  c.d_m += static_cast<float>(rng.uniform());
  c.h += static_cast<float>(rng() % 2);
}

// MapView::readValuesOrSkip against the direct reads `want` (read() of each cell): a skipped
// cell must be known and transparent, every other answer equal to the direct one. Returns the
// number of skipped cells.
template <class Cell>
std::size_t checkSkippingReads(const MapView<Cell>& view, const std::vector<CellIndex>& cells,
                               const std::vector<const Cell*>& want, Rng& rng) {
  std::vector<Cell> values(cells.size());
  const std::unique_ptr<bool[]> known(new bool[cells.size()]);
  const std::unique_ptr<bool[]> skip(new bool[cells.size()]);
  for (std::size_t at = 0; at < cells.size();) {
    const std::size_t n = std::min<std::size_t>(cells.size() - at, 1 + rng() % 40);
    view.readValuesOrSkip(cells.data() + at, n, values.data() + at, known.get() + at,
                          skip.get() + at);
    at += n;
  }
  std::size_t skipped = 0;
  for (std::size_t k = 0; k < cells.size(); ++k) {
    const std::string where = "cell " + std::to_string(cells[k].x) + "," +
                              std::to_string(cells[k].y) + (skip[k] ? " (skipped)" : "");
    if (skip[k]) {
      ++skipped;
      EXPECT_TRUE(want[k] != nullptr && Cell::transparent(*want[k])) << where;
      if (!(want[k] != nullptr && Cell::transparent(*want[k]))) return skipped;
    } else {
      EXPECT_EQ(known[k], want[k] != nullptr) << where;
      EXPECT_TRUE(values[k] == (want[k] ? *want[k] : Cell{})) << where;
      if (known[k] != (want[k] != nullptr)) return skipped;
    }
  }
  return skipped;
}

template <class Cell>
void runOracle(const Scenario& s) {
  using Oracle = std::map<CellIndex, Cell>;
  Rng rng(s.seed);
  ThreadPool pool(s.threads);
  DPMap<Cell> m;
  if (s.threads > 1) m.setThreadPool(&pool);
  const NodeId root = m.tree().addRoot({0, 0, 0});
  std::vector<NodeId> leaves;
  std::vector<Oracle> oracle(s.particles);
  for (std::size_t i = 0; i < s.particles; ++i)
    leaves.push_back(m.tree().addChild(root, {0, 0, 0}, 0, 0));
  m.prune({root}, leaves);

  std::vector<CellIndex> touched;
  auto randomCell = [&]() {
    // Mostly a small region (many collisions between nodes and generations), sometimes a
    // far-away cell so the grid grows in every direction.
    if (rng() % 50 == 0)
      return CellIndex{static_cast<int32_t>(rng() % 4000) - 2000,
                       static_cast<int32_t>(rng() % 4000) - 2000};
    return CellIndex{static_cast<int32_t>(rng() % s.region) - s.region / 2,
                     static_cast<int32_t>(rng() % s.region) - s.region / 2};
  };
  std::map<CellIndex, bool> seen;
  ReadMemo<Cell> memo;
  std::size_t skips = 0;

  for (int g = 1; g <= s.generations; ++g) {
    // Random resampling: identity, uniform draws, or collapse onto a few ancestors.
    std::vector<std::size_t> anc(s.particles);
    const auto mode = rng() % 4;
    const std::size_t few = 1 + rng() % std::max<std::size_t>(1, s.particles / 3);
    for (std::size_t i = 0; i < s.particles; ++i)
      anc[i] = mode == 0 ? i : mode == 1 ? rng() % few : rng() % s.particles;

    std::vector<NodeId> next(s.particles);
    std::vector<Oracle> next_oracle(s.particles);
    for (std::size_t i = 0; i < s.particles; ++i) {
      next[i] = m.tree().addChild(leaves[anc[i]], {double(g), 0, 0}, 0, uint64_t(g));
      next_oracle[i] = oracle[anc[i]];
    }
    const std::vector<NodeId> old = leaves;
    if (s.prune_first) m.prune(old, next);
    // Writes node by node (how sensor models insert), or interleaved across nodes.
    std::vector<std::size_t> order;
    for (std::size_t i = 0; i < s.particles; ++i)
      for (int k = static_cast<int>(rng() % (s.writes_per_node + 1)); k > 0; --k)
        order.push_back(i);
    if (rng() % 2)
      for (std::size_t k = order.size(); k > 1; --k) std::swap(order[k - 1], order[rng() % k]);
    for (const std::size_t i : order) {
      const CellIndex c = randomCell();
      if (!seen.count(c)) {
        seen[c] = true;
        touched.push_back(c);
      }
      bool was_unknown = false;
      Cell& v = m.write(next[i], c, &was_unknown);
      // The new entry starts from what the particle inherited (or its own earlier write).
      auto it = next_oracle[i].find(c);
      ASSERT_EQ(was_unknown, it == next_oracle[i].end()) << "generation " << g;
      if (it != next_oracle[i].end()) {
        ASSERT_TRUE(v == it->second) << "generation " << g;
      }
      update(v, rng);
      next_oracle[i][c] = v;
    }
    leaves = next;
    oracle = next_oracle;
    if (s.prune_first) {
      if (rng() % 2) m.indexWrites();  // or left to the reads' own index refresh
    } else {
      m.prune(old, leaves);
    }
    ASSERT_EQ(m.tree().checkInvariants(leaves), "") << "generation " << g;
    ASSERT_LE(m.tree().size(), 2 * s.particles - 1);

    // Stale index (before prepareReads) falls back to the walk; then the indexed path.
    for (int pass = 0; pass < 2; ++pass) {
      if (pass == 1) m.prepareReads();
      memo.restart();  // the map changed
      for (std::size_t i = 0; i < s.particles; ++i) {
        for (const CellIndex c : touched) {
          const Cell* got = m.read(leaves[i], c);
          const auto it = oracle[i].find(c);
          if (it == oracle[i].end()) {
            ASSERT_EQ(got, nullptr)
                << "gen " << g << " particle " << i << " cell " << c.x << "," << c.y;
          } else {
            ASSERT_NE(got, nullptr) << "gen " << g << " particle " << i;
            ASSERT_TRUE(*got == it->second) << "gen " << g << " particle " << i;
          }
          // What sensor models read through: the node's read key, taken once per particle.
          ASSERT_EQ(NodeMapView<Cell>(m, leaves[i]).read(c), got) << "gen " << g;
          const Cell* walk = m.readByWalk(leaves[i], c);
          ASSERT_EQ(walk == nullptr, got == nullptr);
          if (walk) {
            ASSERT_TRUE(*walk == *got);
          }
        }
        // The batched read answers as read() does, for any split into calls; with cells
        // never written (in allocated tiles and beyond the grid) among the touched ones.
        std::vector<CellIndex> cells = touched;
        for (int k = 0; k < 8; ++k)
          cells.insert(cells.begin() + static_cast<std::ptrdiff_t>(rng() % (cells.size() + 1)),
                       k % 2 ? CellIndex{5000 + k, -5000} : randomCell());
        std::vector<const Cell*> many(cells.size(), nullptr);
        const NodeMapView<Cell> view(m, leaves[i]);
        for (std::size_t at = 0; at < cells.size();) {
          const std::size_t n = std::min<std::size_t>(cells.size() - at, 1 + rng() % 40);
          view.readMany(cells.data() + at, n, many.data() + at);
          at += n;
        }
        for (std::size_t k = 0; k < cells.size(); ++k)
          ASSERT_EQ(many[k], m.read(leaves[i], cells[k]))
              << "gen " << g << " particle " << i << " cell " << cells[k].x << "," << cells[k].y;
        // Through the memo all particles share (the filter's weighting), under the key of the
        // nearest node with entries (a leaf that wrote nothing reads its parent's): twice, the
        // second time mostly from the memo. Far cells alias in its 256 x 256 window.
        const NodeMapView<Cell> memo_view(m, m.sharedReadKey(leaves[i]), &memo);
        // readValues answers copies; readMany through such a view bypasses the memo.
        for (int again = 0; again < 2; ++again) {
          std::vector<Cell> values(cells.size());
          const std::unique_ptr<bool[]> known(new bool[cells.size()]);
          for (std::size_t at = 0; at < cells.size();) {
            const std::size_t n = std::min<std::size_t>(cells.size() - at, 1 + rng() % 40);
            memo_view.readValues(cells.data() + at, n, values.data() + at, known.get() + at);
            at += n;
          }
          for (std::size_t k = 0; k < cells.size(); ++k) {
            ASSERT_EQ(known[k], many[k] != nullptr)
                << "gen " << g << " particle " << i << " cell " << cells[k].x << "," << cells[k].y
                << ", memo " << again;
            ASSERT_TRUE(values[k] == (many[k] ? *many[k] : Cell{}))
                << "gen " << g << " particle " << i << " cell " << cells[k].x << "," << cells[k].y
                << ", memo " << again;
          }
          std::vector<const Cell*> direct(cells.size(), nullptr);
          memo_view.readMany(cells.data(), cells.size(), direct.data());
          ASSERT_EQ(direct, many) << "gen " << g << " particle " << i;
          // Skipping reads, with and without the memo, for any split into calls.
          const NodeMapView<Cell> plain_view(m, m.sharedReadKey(leaves[i]), nullptr);
          skips += checkSkippingReads(again ? memo_view : plain_view, cells, many, rng);
        }
      }
    }
  }
  // The summary must have let some reads skip (the oracle's penetration writes leave many
  // cells transparent); the binary cell has no transparent value.
  if (std::is_same_v<Cell, PenetrationCell>) {
    EXPECT_GT(skips, 0u);
  } else {
    EXPECT_EQ(skips, 0u);
  }
}

TEST(DPMapOracle, BinaryCellsSmallPopulation) {
  runOracle<BinaryCell>({3, 8, 6, 2000, 1});
}
TEST(DPMapOracle, BinaryCellsManyParticles) {
  runOracle<BinaryCell>({17, 12, 10, 600, 2});
}
TEST(DPMapOracle, PenetrationCells) {
  runOracle<PenetrationCell>({7, 10, 12, 1500, 3});
}
TEST(DPMapOracle, PenetrationCellsOneParticle) {
  runOracle<PenetrationCell>({1, 6, 5, 1000, 4});
}
TEST(DPMapOracle, PerCellWorkOnThreeThreads) {
  // Enough cells written and pruned per generation (>= 512) for the work to be split.
  runOracle<PenetrationCell>({17, 80, 120, 40, 5, 3});
  runOracle<BinaryCell>({9, 60, 150, 40, 6, 2});
}
TEST(DPMapOracle, SeveralSeeds) {
  for (uint64_t seed = 10; seed < 20; ++seed) runOracle<BinaryCell>({5, 6, 4, 300, seed});
}
TEST(DPMapOracle, PrunedBeforeTheWrites) {
  runOracle<BinaryCell>({3, 8, 6, 1000, 21, 1, true});
  runOracle<BinaryCell>({17, 12, 10, 300, 22, 1, true});
  runOracle<PenetrationCell>({7, 10, 12, 800, 23, 1, true});
  runOracle<PenetrationCell>({1, 6, 5, 500, 24, 1, true});
  runOracle<PenetrationCell>({17, 80, 120, 40, 25, 3, true});
}

// applyDeltas (how the filter writes recorded inserts): tile by tile, split across a pool's
// threads, with siblings sharing what their parent holds at a cell. Every particle's map must
// be the oracle's (deltas added in node order, each node's ops in its order), for any number of
// threads, over a region of many tiles.
// Deltas, some of which leave the inherited value unchanged (then no entry is needed): binary
// deltas mark occupied or not at all; a quarter of the penetration deltas add nothing.
BinaryCell randomDelta(BinaryCell*, Rng& rng) {
  return {(rng() & 1) ? BinaryCell::kOccupied : BinaryCell::kFree};
}
PenetrationCell randomDelta(PenetrationCell*, Rng& rng) {
  if (rng() % 4 == 0) return {0, 0};
  return {static_cast<float>(rng.uniform()), static_cast<float>(rng() % 2)};
}
bool sameValue(const BinaryCell& a, const BinaryCell& b) {
  return a.state == b.state;
}
bool sameValue(const PenetrationCell& a, const PenetrationCell& b) {
  return a.d_m == b.d_m && a.h == b.h;  // exact
}

template <class Cell>
void runDeltaOracle(std::size_t threads, uint64_t seed, bool prune_first = false,
                    std::size_t P = 12, int region = 90 /* 90 x 90 cells: ~36 tiles */,
                    int32_t far = 0 /* > 0: some far cells are (far, far) */) {
  using Oracle = std::map<CellIndex, Cell>;
  Rng rng(seed);
  ThreadPool pool(threads);
  DPMap<Cell> m;
  m.setThreadPool(&pool);
  const NodeId root = m.tree().addRoot({0, 0, 0});
  std::vector<NodeId> leaves;
  for (std::size_t i = 0; i < P; ++i) leaves.push_back(m.tree().addChild(root, {0, 0, 0}, 0, 0));
  m.prune({root}, leaves);
  std::vector<Oracle> oracle(P);
  std::map<CellIndex, bool> seen;
  std::vector<CellIndex> touched;
  std::size_t skips = 0;
  for (int g = 1; g <= 40; ++g) {
    // Ancestors sorted (as systematic resampling gives, siblings adjacent) or shuffled.
    std::vector<std::size_t> anc(P);
    const std::size_t few = 1 + rng() % 4;
    for (auto& a : anc) a = rng() % 3 == 0 ? rng() % P : rng() % few;
    if (rng() % 2) std::sort(anc.begin(), anc.end());
    std::vector<NodeId> next(P);
    std::vector<Oracle> next_oracle(P);
    std::vector<std::vector<DeltaOp<Cell>>> ops(P);
    // A ray-like walk per node from a shared start, so siblings touch the same cells, some
    // cells several times, and now and then a far cell that grows the grid.
    const int sx = static_cast<int>(rng() % region) - region / 2;
    const int sy = static_cast<int>(rng() % region) - region / 2;
    for (std::size_t i = 0; i < P; ++i) {
      next[i] = m.tree().addChild(leaves[anc[i]], {double(g), 0, 0}, 0, uint64_t(g));
      next_oracle[i] = oracle[anc[i]];
      int x = sx, y = sy;
      for (int k = static_cast<int>(rng() % 200); k > 0; --k) {
        x = std::clamp(x + static_cast<int>(rng() % 3) - 1, -region / 2, region / 2);
        y = std::clamp(y + static_cast<int>(rng() % 3) - 1, -region / 2, region / 2);
        CellIndex c{x, y};
        if (rng() % 300 == 0) c = {static_cast<int32_t>(rng() % 3000) - 1500, 7};
        if (far > 0 && rng() % 600 == 0) c = {far, far};
        const Cell d = randomDelta(static_cast<Cell*>(nullptr), rng);
        ops[i].push_back({c, static_cast<uint32_t>(i), d});
        Cell& v = next_oracle[i][c];  // Cell{} if the particle never saw c
        Cell::addDelta(v, d);
        if (!seen.count(c)) {
          seen[c] = true;
          touched.push_back(c);
        }
      }
    }
    const std::vector<NodeId> old = leaves;
    if (prune_first) {  // the filter's order: merged particles take their deltas in place
      m.prune(old, next);
      m.applyDeltas(next, ops, &pool);
      m.indexWrites();
    } else {
      m.applyDeltas(next, ops, &pool);
      m.prune(old, next);
    }
    leaves = next;
    oracle = next_oracle;
    ASSERT_EQ(m.tree().checkInvariants(leaves), "") << "generation " << g;
    m.prepareReads();
    std::size_t entries = 0;
    m.cells().forEachCell([&](CellIndex, const auto& slot) { entries += slot.entries.size(); });
    ASSERT_EQ(m.entryCount(), entries) << "generation " << g;
    if (P <= 16) {  // every link is the nearest earlier entry of an ancestor (O(entries^2) check)
      const auto isAncestor = [&](NodeId a, NodeId n) {
        for (n = m.tree().node(n).parent; n != kNoNode; n = m.tree().node(n).parent)
          if (n == a) return true;
        return false;
      };
      m.cells().forEachCell([&](CellIndex c, const auto& slot) {
        const auto& e = slot.entries;
        ASSERT_EQ(slot.sorted, e.size());
        for (uint32_t i = 0; i < e.size(); ++i) {
          uint32_t want = DPMap<Cell>::Grid::kNoUp;
          for (uint32_t j = i; j-- > 0;)
            if (isAncestor(e[j].node, e[i].node)) {
              want = j;
              break;
            }
          ASSERT_EQ(e[i].up, want)
              << "gen " << g << " cell " << c.x << "," << c.y << " entry " << i;
        }
      });
    }
    std::vector<const Cell*> many(touched.size());
    for (std::size_t i = 0; i < P; ++i) {
      NodeMapView<Cell>(m, leaves[i]).readMany(touched.data(), touched.size(), many.data());
      for (std::size_t k = 0; k < touched.size(); ++k) {
        const CellIndex c = touched[k];
        const Cell* got = m.read(leaves[i], c);
        const auto it = oracle[i].find(c);
        ASSERT_EQ(got != nullptr, it != oracle[i].end()) << "gen " << g << " particle " << i;
        if (got) {
          ASSERT_TRUE(sameValue(*got, it->second)) << "gen " << g << " particle " << i;
        }
        ASSERT_EQ(many[k], got) << "gen " << g << " particle " << i;
      }
      skips += checkSkippingReads(NodeMapView<Cell>(m, leaves[i]), touched, many, rng);
    }
  }
  EXPECT_GT(m.cells().tileCount(), 20u);  // the work was spread over many tiles
  if (std::is_same_v<Cell, PenetrationCell>) {
    EXPECT_GT(skips, 0u);
  } else {
    EXPECT_EQ(skips, 0u);
  }
}

TEST(DPMapOracle, AppliedDeltasOneThread) {
  runDeltaOracle<PenetrationCell>(1, 31);
  runDeltaOracle<BinaryCell>(1, 33);
}
TEST(DPMapOracle, AppliedDeltasTwoThreads) {
  runDeltaOracle<PenetrationCell>(2, 32);
  runDeltaOracle<BinaryCell>(2, 34);
}
TEST(DPMapOracle, AppliedDeltasFiveThreads) {
  for (uint64_t seed = 40; seed < 43; ++seed) {
    runDeltaOracle<PenetrationCell>(5, seed);
    runDeltaOracle<BinaryCell>(5, seed + 10);
  }
}
// Crowded cells (48 particles on 24 x 24 cells): cells hold far more than the 8 sorted entries
// above which applyDeltas searches a batch of ops ahead, merged particles write into their
// own entries through those searches, and cells grow (reallocate) between a batch's searches
// and its writes.
TEST(DPMapOracle, AppliedDeltasInCrowdedCells) {
  for (const bool prune_first : {true, false})
    for (const std::size_t threads : {1, 2}) {
      runDeltaOracle<PenetrationCell>(threads, 80 + threads, prune_first, 48, 24);
      runDeltaOracle<BinaryCell>(threads, 90 + threads, prune_first, 48, 24);
    }
}
// Ops of one step spread over more than 2^22 tiles (a cell 2,100 tiles away diagonally) are
// applied node by node instead of sorted by tile; the maps must be the same.
TEST(DPMapOracle, AppliedDeltasScatteredOverTheGrid) {
  runDeltaOracle<PenetrationCell>(2, 101, true, 12, 90, 2100 * 16);
  runDeltaOracle<BinaryCell>(1, 102, false, 12, 90, 2100 * 16);
}
// Bad calls are refused before anything is applied.
// A particle that wrote directly (write(), after the index was built) has its own entry in the
// cell's unsorted tail, not last: its deltas must go into that entry, found by the tail scan,
// both in a short cell and in one with more than 8 sorted entries (searched ahead).
TEST(DPMapDeltas, MergedNodeAddsToItsOwnEntryInTheTail) {
  for (const int sorted_siblings : {2, 12}) {
    DPMap<PenetrationCell> m;
    const NodeId root = m.tree().addRoot({0, 0, 0});
    const CellIndex c{3, 4};
    m.write(root, c) = {1.0f, 0.0f};
    std::vector<NodeId> others;
    for (int k = 0; k < sorted_siblings; ++k) {
      others.push_back(m.tree().addChild(root, {0, 0, 0}, 0, 1));
      m.write(others.back(), c) = {0.5f, static_cast<float>(k)};
    }
    const NodeId a = m.tree().addChild(root, {0, 0, 0}, 0, 1);
    const NodeId b = m.tree().addChild(root, {0, 0, 0}, 0, 1);
    m.prepareReads();  // the siblings' entries sorted; a and b indexed, without entries here
    m.write(a, c) = {2.0f, 1.0f};  // tail: a's entry, then b's
    m.write(b, c) = {3.0f, 0.0f};
    const std::size_t entries = m.entryCount();
    std::vector<std::vector<DeltaOp<PenetrationCell>>> ops(1);
    ops[0] = {{c, 0, {0.25f, 1.0f}}, {{9, 9}, 0, {1.0f, 0.0f}}};
    m.applyDeltas({a}, ops);
    EXPECT_EQ(m.entryCount(), entries + 1) << sorted_siblings;  // only (9, 9) is new
    m.prepareReads();
    ASSERT_NE(m.read(a, c), nullptr);
    EXPECT_EQ(m.read(a, c)->d_m, 2.25f) << sorted_siblings;
    EXPECT_EQ(m.read(a, c)->h, 2.0f) << sorted_siblings;
    EXPECT_EQ(m.read(b, c)->d_m, 3.0f);
    EXPECT_EQ(m.read(root, c)->d_m, 1.0f);
    for (std::size_t k = 0; k < others.size(); ++k)
      EXPECT_EQ(m.read(others[k], c)->h, static_cast<float>(k));
    ASSERT_NE(m.read(a, {9, 9}), nullptr);
    EXPECT_EQ(m.read(a, {9, 9})->d_m, 1.0f);
    EXPECT_EQ(m.read(b, {9, 9}), nullptr);
  }
}

TEST(DPMapDeltas, RefusesOpsOfAnotherNodeAndNonLeaves) {
  ThreadPool pool(2);
  DPMap<PenetrationCell> m;
  const NodeId root = m.tree().addRoot({0, 0, 0});
  const NodeId a = m.tree().addChild(root, {0, 0, 0}, 0, 1);
  const NodeId b = m.tree().addChild(root, {0, 0, 0}, 0, 1);
  using Op = DeltaOp<PenetrationCell>;
  std::vector<std::vector<Op>> ops(2);
  for (int k = 0; k < 3000; ++k) {  // enough for both lanes to check ops
    ops[0].push_back({{k % 50, k / 50}, 0, {1, 0}});
    ops[1].push_back({{k % 40, 3}, 1, {0.5f, 1}});
  }
  ops[1][2999].particle = 0;  // the last op of the second lane's node says the first node
  EXPECT_THROW(m.applyDeltas({a, b}, ops, &pool), InvalidArgument);
  ops[1][2999].particle = 1;
  EXPECT_THROW(m.applyDeltas({a, a}, ops, &pool), InvalidArgument);     // not distinct
  EXPECT_THROW(m.applyDeltas({root, b}, ops, &pool), InvalidArgument);  // not a leaf
  EXPECT_THROW(m.applyDeltas({a}, ops, &pool), InvalidArgument);        // sizes differ
  EXPECT_EQ(m.entryCount(), 0u);
  EXPECT_TRUE(m.tree().node(a).cells.empty());
  EXPECT_TRUE(m.tree().node(b).cells.empty());
  m.applyDeltas({a, b}, ops, &pool);
  m.prepareReads();
  ASSERT_NE(m.read(b, {7, 3}), nullptr);
  EXPECT_FLOAT_EQ(m.read(b, {7, 3})->h, 75.0f);  // 3000 / 40 ops on each of 40 cells
  EXPECT_EQ(m.read(a, {7, 3}) != nullptr, true);
}
TEST(DPMapOracle, AppliedDeltasAfterThePrune) {
  for (const std::size_t threads : {1, 2, 5}) {
    runDeltaOracle<PenetrationCell>(threads, 60 + threads, true);
    runDeltaOracle<BinaryCell>(threads, 70 + threads, true);
  }
}

TEST(DPMap, DeltasThatLeaveTheInheritedValueAddNoEntry) {
  // The binary model re-marks the cells its ancestry already holds occupied on every lap; such
  // a delta changes nothing, so the node reads the value through its ancestor and no entry is
  // stored. A delta on an unknown cell, or one that changes the value, is stored.
  DPMap<BinaryCell> m;
  const NodeId root = m.tree().addRoot({0, 0, 0});
  m.write(root, {0, 0}).state = BinaryCell::kOccupied;
  m.write(root, {1, 0}).state = BinaryCell::kFree;
  const NodeId a = m.tree().addChild(root, {0, 0, 0}, 0, 1);
  const NodeId b = m.tree().addChild(root, {0, 0, 0}, 0, 1);
  using Op = DeltaOp<BinaryCell>;
  const BinaryCell occ{BinaryCell::kOccupied}, none{BinaryCell::kFree};
  std::vector<std::vector<Op>> ops(2);
  ops[0] = {{{0, 0}, 0, occ}, {{1, 0}, 0, none}, {{0, 0}, 0, occ}};  // all unchanged
  ops[1] = {{{0, 0}, 1, none}, {{1, 0}, 1, none}, {{1, 0}, 1, occ}, {{2, 0}, 1, none}};
  m.applyDeltas({a, b}, ops);
  // b: (1,0) free -> occupied after an unchanged delta there; (2,0) unknown -> free.
  EXPECT_EQ(m.entryCount(), 4u);
  EXPECT_TRUE(m.tree().node(a).cells.empty());
  EXPECT_EQ(m.tree().node(b).cells.size(), 2u);
  m.prepareReads();
  EXPECT_TRUE(m.read(a, {0, 0})->occupied());
  EXPECT_FALSE(m.read(a, {1, 0})->occupied());
  EXPECT_EQ(m.read(a, {2, 0}), nullptr);
  EXPECT_TRUE(m.read(b, {0, 0})->occupied());
  EXPECT_TRUE(m.read(b, {1, 0})->occupied());
  ASSERT_NE(m.read(b, {2, 0}), nullptr);
  EXPECT_FALSE(m.read(b, {2, 0})->occupied());

  DPMap<PenetrationCell> p;
  const NodeId r = p.tree().addRoot({0, 0, 0});
  p.write(r, {0, 0}).d_m = 1;
  const NodeId c = p.tree().addChild(r, {0, 0, 0}, 0, 1);
  std::vector<std::vector<DeltaOp<PenetrationCell>>> pops(1);
  pops[0] = {{{0, 0}, 0, {0, 0}}, {{1, 0}, 0, {0, 0}}};  // adds nothing; an unknown cell
  p.applyDeltas({c}, pops);
  EXPECT_EQ(p.entryCount(), 2u);
  ASSERT_EQ(p.tree().node(c).cells.size(), 1u);
  EXPECT_EQ(p.tree().node(c).cells[0], (CellIndex{1, 0}));
}

TEST(DPMap, AppliedDeltasMustBelongToTheirNode) {
  DPMap<PenetrationCell> m;
  const NodeId root = m.tree().addRoot({0, 0, 0});
  const NodeId a = m.tree().addChild(root, {0, 0, 0}, 0, 1);
  std::vector<std::vector<DeltaOp<PenetrationCell>>> ops(1);
  ops[0].push_back({{0, 0}, 1, {1, 0}});  // says particle 1, but it is node a's list
  EXPECT_THROW(m.applyDeltas({a}, ops), InvalidArgument);
  // Only distinct leaves: no node's entries change under another node's reads.
  std::vector<std::vector<DeltaOp<PenetrationCell>>> two(2);
  two[1].push_back({{0, 0}, 1, {1, 0}});
  EXPECT_THROW(m.applyDeltas({a, a}, two), InvalidArgument);
  EXPECT_THROW(m.applyDeltas({root, a}, two), InvalidArgument);
  // A node whose children are empty leaves it does not write (the filter's copies) may write;
  // its copies then read what it wrote.
  const NodeId c1 = m.tree().addCopy(a), c2 = m.tree().addCopy(a);
  std::vector<std::vector<DeltaOp<PenetrationCell>>> one(1);
  one[0].push_back({{0, 0}, 0, {1, 0}});
  m.applyDeltas({a}, one);
  m.indexWrites();
  ASSERT_NE(m.read(c1, {0, 0}), nullptr);
  EXPECT_EQ(m.read(c2, {0, 0})->d_m, 1);
  EXPECT_THROW(m.applyDeltas({a, c1}, two), InvalidArgument);  // c1 would read a's changes
  // ... but not when a child has entries of its own, or children.
  m.write(c1, {5, 5}).d_m = 2;
  EXPECT_THROW(m.applyDeltas({a}, one), InvalidArgument);
  const NodeId b = m.tree().addChild(root, {0, 0, 0}, 0, 1);
  m.tree().addChild(m.tree().addCopy(b), {0, 0, 0}, 0, 2);
  EXPECT_THROW(m.applyDeltas({b}, one), InvalidArgument);
}

// One step of a random filter over binary cells: each particle gets a child of one of the
// first `parents` leaves (at random), which marks `writes` random cells of the side x side
// square occupied; then the prune.
void randomStep(DPMap<BinaryCell>& m, std::vector<NodeId>& leaves, std::size_t parents, int writes,
                int side, Rng& rng, int g) {
  std::vector<NodeId> next(leaves.size());
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    next[i] = m.tree().addChild(leaves[rng() % parents], {0, 0, 0}, 0, uint64_t(g));
    for (int k = 0; k < writes; ++k)
      m.write(next[i], {static_cast<int32_t>(rng() % side), static_cast<int32_t>(rng() % side)})
          .state = BinaryCell::kOccupied;
  }
  const auto old = leaves;
  leaves = next;
  m.prune(old, leaves);
}

TEST(DPMap, TreeAndEntryCountsStayBoundedOver10000Steps) {
  // With writes confined to M cells, a minimal tree has at most 2P-1 nodes and so at most
  // (2P-1) * M entries, whatever the number of steps.
  const std::size_t P = 20;
  const int side = 10;  // M = 100 cells
  Rng rng(7);
  DPMap<BinaryCell> m;
  const NodeId root = m.tree().addRoot({0, 0, 0});
  std::vector<NodeId> leaves;
  for (std::size_t i = 0; i < P; ++i) leaves.push_back(m.tree().addChild(root, {0, 0, 0}, 0, 0));
  m.prune({root}, leaves);
  std::size_t max_entries = 0;
  for (int g = 1; g <= 10000; ++g) {
    randomStep(m, leaves, P, 16, side, rng, g);
    ASSERT_LE(m.tree().size(), 2 * P - 1) << "step " << g;
    ASSERT_LE(m.entryCount(), (2 * P - 1) * side * side) << "step " << g;
    if (g % 1000 == 0) {
      ASSERT_EQ(m.tree().checkInvariants(leaves), "");
    }
    max_entries = std::max(max_entries, m.entryCount());
  }
  EXPECT_GT(max_entries, 0u);
  EXPECT_LE(m.cells().tileCount(), 1u);  // the 10 x 10 region lies in one 16 x 16 tile
}

// Every node's cell list names exactly the cells where it has an entry, and the prune's
// compaction leaves no list mostly repeats: the same lists, item for item, on one thread and on
// two (where the prune's per-cell work is spread over the pool).
std::vector<std::vector<CellIndex>> checkedCellLists(std::size_t threads) {
  const std::size_t P = 40;
  const int side = 16;
  Rng rng(11);
  ThreadPool pool(threads);
  DPMap<BinaryCell> m;
  if (threads > 1) m.setThreadPool(&pool);
  const NodeId root = m.tree().addRoot({0, 0, 0});
  std::vector<NodeId> leaves;
  for (std::size_t i = 0; i < P; ++i) leaves.push_back(m.tree().addChild(root, {0, 0, 0}, 0, 0));
  m.prune({root}, leaves);
  for (int g = 1; g <= 120; ++g) {
    // Every other step onto half the particles: chains of merges, whose entries meet in the
    // cells both wrote (repeats in the survivor's list, and lists to compact).
    randomStep(m, leaves, (g % 2) ? P / 2 : P, 60, side, rng, g);
    std::map<NodeId, std::set<std::pair<int32_t, int32_t>>> held;
    m.cells().forEachCell([&](CellIndex c, const auto& slot) {
      for (const auto& e : slot.entries) held[e.node].insert({c.x, c.y});
    });
    for (NodeId id = 0; id < m.tree().capacity(); ++id) {
      if (!m.tree().valid(id)) continue;
      const auto& list = m.tree().node(id).cells;
      std::set<std::pair<int32_t, int32_t>> listed;
      for (CellIndex c : list) listed.insert({c.x, c.y});
      EXPECT_EQ(listed, held[id]) << "node " << id << ", step " << g;
      const std::size_t repeats = list.size() - listed.size();
      EXPECT_TRUE(repeats < 16 || 2 * repeats < list.size())
          << "node " << id << " lists " << list.size() << " cells, " << repeats
          << " of them twice, step " << g;
    }
    if (::testing::Test::HasFailure()) return {};
  }
  std::vector<std::vector<CellIndex>> lists;
  for (NodeId id = 0; id < m.tree().capacity(); ++id)
    lists.push_back(m.tree().valid(id) ? m.tree().node(id).cells : std::vector<CellIndex>{});
  return lists;
}

TEST(DPMap, CellListsNameTheNodesEntriesOnAnyNumberOfThreads) {
  const auto one = checkedCellLists(1);
  const auto two = checkedCellLists(2);
  ASSERT_EQ(one.size(), two.size());
  for (std::size_t id = 0; id < one.size(); ++id) {
    ASSERT_EQ(one[id].size(), two[id].size()) << "node " << id;
    for (std::size_t k = 0; k < one[id].size(); ++k)
      ASSERT_TRUE(one[id][k].x == two[id][k].x && one[id][k].y == two[id][k].y) << "node " << id;
  }
}

TEST(DPMap, PrunedCellsGiveBackTheirRoom) {
  // A cell that many particles wrote holds their entries in a heap block; once the prune has
  // dropped most of them the block shrinks (at most 4x the entries left), so a long run's
  // memory follows the live entries rather than each cell's busiest step.
  DPMap<BinaryCell> m;
  const NodeId root = m.tree().addRoot({0, 0, 0});
  m.write(root, {0, 0}).state = BinaryCell::kOccupied;
  std::vector<NodeId> gen1;
  for (int i = 0; i < 12; ++i) {
    gen1.push_back(m.tree().addChild(root, {0, 0, 0}, 0, 1));
    m.write(gen1.back(), {0, 0}).state = (i % 2) ? BinaryCell::kFree : BinaryCell::kOccupied;
  }
  m.prune({root}, gen1);
  m.prepareReads();
  const auto* slot = m.cells().find({0, 0});
  ASSERT_NE(slot, nullptr);
  ASSERT_EQ(slot->entries.size(), 13u);  // the root's and the twelve particles'
  const std::size_t busy = slot->entries.capacity();
  ASSERT_GE(busy, 16u);
  // Every new particle descends from gen1[1]: the other eleven go, with their entries.
  std::vector<NodeId> gen2;
  for (int i = 0; i < 12; ++i) gen2.push_back(m.tree().addChild(gen1[1], {0, 0, 0}, 0, 2));
  m.prune(gen1, gen2);
  m.prepareReads();
  slot = m.cells().find({0, 0});
  ASSERT_NE(slot, nullptr);
  EXPECT_LE(slot->entries.size(), 2u);
  EXPECT_LE(slot->entries.capacity(), 4 * slot->entries.size()) << "was " << busy;
  for (const NodeId n : gen2) EXPECT_FALSE(m.read(n, {0, 0})->occupied());  // gen1[1]'s value
}

// The grid's summary: a cell every map sees as transparent (the root's entry and a particle's,
// both never stopped in) is skipped; once one particle's beam stops there it is read again, and
// each particle gets its own value.
TEST(DPMap, CellsTransparentInEveryMapAreSkippedUntilABeamStopsThere) {
  DPMap<PenetrationCell> m;
  const NodeId root = m.tree().addRoot({0, 0, 0});
  m.write(root, {3, 3}).d_m = 1.0f;      // transparent
  m.write(root, {4, 3}) = {1.0f, 1.0f};  // a beam stopped here
  std::vector<NodeId> leaves = {m.tree().addChild(root, {0, 0, 0}, 0, 1),
                                m.tree().addChild(root, {0, 0, 0}, 0, 1)};
  m.prune({root}, leaves);
  m.write(leaves[0], {3, 3}).d_m += 0.5f;  // still transparent, in one particle's own entry
  m.indexWrites();
  m.prepareReads();
  const std::vector<CellIndex> cells = {{3, 3}, {4, 3}, {5, 3}, {900, 900}};
  const auto readBoth = [&](NodeId leaf, std::vector<PenetrationCell>& values,
                            std::vector<char>& known, std::vector<char>& skip) {
    bool k[4] = {}, sk[4] = {};  // a skipped cell's known flag stays as it was
    values.assign(4, PenetrationCell{-1, -1});
    NodeMapView<PenetrationCell>(m, leaf).readValuesOrSkip(cells.data(), 4, values.data(), k, sk);
    known.assign(k, k + 4);
    skip.assign(sk, sk + 4);
  };
  std::vector<PenetrationCell> v;
  std::vector<char> known, skip;
  for (const NodeId leaf : leaves) {
    readBoth(leaf, v, known, skip);
    EXPECT_EQ(skip, (std::vector<char>{1, 0, 0, 0}));
    EXPECT_EQ(known, (std::vector<char>{0, 1, 0, 0}));
    EXPECT_TRUE((v[1] == PenetrationCell{1.0f, 1.0f}));
    EXPECT_TRUE((v[2] == PenetrationCell{}));
  }
  // Particle 1's beam stops in (3, 3): the summary withdraws the skip for every particle.
  std::vector<NodeId> next = {m.tree().addChild(leaves[0], {0, 0, 0}, 0, 2),
                              m.tree().addChild(leaves[1], {0, 0, 0}, 0, 2)};
  m.prune(leaves, next);
  m.write(next[1], {3, 3}).h += 1.0f;
  m.indexWrites();
  m.prepareReads();
  readBoth(next[0], v, known, skip);
  EXPECT_EQ(skip[0], 0);
  EXPECT_TRUE((v[0] == PenetrationCell{1.5f, 0.0f}));
  readBoth(next[1], v, known, skip);
  EXPECT_EQ(skip[0], 0);
  EXPECT_TRUE((v[0] == PenetrationCell{1.0f, 1.0f}));
}

TEST(DPMap, ReadOfUnwrittenRegionIsUnknown) {
  DPMap<BinaryCell> m;
  const NodeId root = m.tree().addRoot({0, 0, 0});
  m.write(root, {5, 5}).state = BinaryCell::kOccupied;
  m.prepareReads();
  EXPECT_EQ(m.read(root, {1000000, -1000000}), nullptr);
  EXPECT_EQ(m.read(root, {5, 6}), nullptr);
  ASSERT_NE(m.read(root, {5, 5}), nullptr);
  EXPECT_TRUE(m.read(root, {5, 5})->occupied());
  EXPECT_THROW(m.write(999, {0, 0}), InvalidArgument);
}

TEST(GridGeometry, ConvertsAndRejectsBadInput) {
  EXPECT_THROW(GridGeometry(-0.1), InvalidArgument);
  EXPECT_THROW(GridGeometry(0), InvalidArgument);
  EXPECT_THROW(GridGeometry(std::nan("")), InvalidArgument);
  const GridGeometry g(0.05);
  EXPECT_EQ(g.cellOf(0.0, 0.0), (CellIndex{0, 0}));
  EXPECT_EQ(g.cellOf(-0.01, 0.07), (CellIndex{-1, 1}));
  EXPECT_NEAR(g.centerX({2, 0}), 0.125, 1e-12);
  EXPECT_THROW(g.cellOf(1e12, 0), InvalidArgument);  // outside the int32 cell range
  EXPECT_THROW(g.cellOf(0, std::nan("")), InvalidArgument);
}

// cellOf floors without std::floor: the same cell as std::floor for any value, at the int32
// range's edges, integers and their neighbours, -0 and random values of every magnitude.
TEST(GridGeometry, CellOfIsFloorEverywhere) {
  const GridGeometry unit(1.0);
  const auto expectFloor = [&](double v) {
    const double f = std::floor(v);
    if (f >= -2147483648.0 && f <= 2147483647.0) {
      ASSERT_EQ(unit.cellOf(v, 0).x, static_cast<int32_t>(f)) << v;
      ASSERT_EQ(unit.cellOf(0, v).y, static_cast<int32_t>(f)) << v;
    } else {
      ASSERT_THROW(unit.cellOf(v, 0), InvalidArgument) << v;
      ASSERT_THROW(unit.cellOf(0, v), InvalidArgument) << v;
    }
  };
  for (const double v :
       {0.0, -0.0, 0.5, -0.5, 1.0, -1.0, 1e-300, -1e-300, 2147483647.0, 2147483647.999,
        2147483648.0, -2147483648.0, -2147483648.0000005, -2147483647.5, 4503599627370496.5, 1e300,
        -1e300, std::numeric_limits<double>::infinity(),
        -std::numeric_limits<double>::infinity()}) {
    expectFloor(v);
    expectFloor(std::nextafter(v, 1e308));
    expectFloor(std::nextafter(v, -1e308));
  }
  Rng rng(3);
  for (int i = 0; i < 200000; ++i) {
    const double v = (rng.uniform() - 0.5) * std::pow(2.0, static_cast<double>(rng() % 40));
    expectFloor(v);
    expectFloor(std::round(v));
  }
  EXPECT_THROW(unit.cellOf(0, -std::nan("")), InvalidArgument);
}

}  // namespace
}  // namespace dpmap
