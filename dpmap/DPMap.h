#pragma once
/// DP-Mapping (Eliazar & Parr 2003): P maps without copies. An AncestryTree says which nodes
/// make up a particle's map; an ObservationMap holds, per cell, the value each node wrote. The
/// map of a particle at a cell is the value of its nearest ancestor (itself included) that
/// wrote the cell, or "unknown".
///
/// Reads use an ancestry index (pre-order intervals of the tree, rebuilt in O(nodes) only after
/// the tree's structure changed): node a is an ancestor of b iff pre(a) <= pre(b) < end(a), so
/// the nearest writing ancestor is found in one pass over the cell's entries, without walking
/// the ancestry. Nodes added since the last rebuild (the new generation) are found by walking
/// up to the first indexed ancestor.

#include "dpmap/AncestryTree.h"
#include "dpmap/Cells.h"
#include "dpmap/Models.h"
#include "dpmap/ObservationMap.h"

#include <cassert>
#include <cstddef>
#include <utility>
#include <vector>

namespace dpmap {

template <class Cell>
class DPMap final : private PruneListener {
 public:
  using Entries = typename ObservationMap<Cell>::Entries;

  DPMap() = default;
  DPMap(const DPMap&) = delete;
  DPMap& operator=(const DPMap&) = delete;

  AncestryTree& tree() { return tree_; }
  const AncestryTree& tree() const { return tree_; }
  const ObservationMap<Cell>& cells() const { return grid_; }

  /// The value of `node`'s map at `c`: the entry of its nearest ancestor-or-self that wrote c,
  /// or nullptr for unknown. Thread-safe against other reads once `prepareReads()` was called
  /// after the last structural change.
  const Cell* read(NodeId node, CellIndex c) const {
    const Entries* e = grid_.find(c);
    if (!e || e->empty()) return nullptr;
    // Nodes newer than the index: check their own entries while walking up.
    while (node != kNoNode && !isIndexed(node)) {
      if (const auto* own = ObservationMap<Cell>::findEntry(*e, node)) return &own->value;
      node = tree_.node(node).parent;
    }
    if (node == kNoNode) return nullptr;
    if (!indexFresh()) return readByWalk(node, *e);
    const uint32_t p = pre_[node];
    const Cell* best = nullptr;
    uint32_t best_pre = 0;
    for (const auto& en : *e) {
      if (!isIndexed(en.node)) continue;
      const uint32_t a = pre_[en.node];
      // Ancestor test by interval; among ancestors, the deepest has the largest pre-order.
      if (a <= p && p < end_[en.node] && (!best || a >= best_pre)) {
        best = &en.value;
        best_pre = a;
      }
    }
    return best;
  }

  /// The same answer by walking the ancestry (O(depth * entries)); the reference for tests.
  const Cell* readByWalk(NodeId node, CellIndex c) const {
    const Entries* e = grid_.find(c);
    return (e && !e->empty()) ? readByWalk(node, *e) : nullptr;
  }

  /// The node's own entry at c, created as a copy of the inherited value (or Cell{} if the
  /// cell is unknown to the node, then *was_unknown = true). Appends c to the node's cell list.
  Cell& write(NodeId node, CellIndex c, bool* was_unknown = nullptr) {
    if (!tree_.valid(node)) throw InvalidArgument("DPMap::write: invalid node");
    Entries& e = grid_.at(c);
    // While a fresh node writes its scan with no other node writing in between (how sensor
    // models insert), its entry in a cell, if any, is the cell's last one: no scan needed.
    if (node != writer_) {
      ++write_epoch_;
      writer_ = node;
    }
    if (start_epoch_.size() <= node) start_epoch_.resize(tree_.capacity(), 0);
    if (tree_.node(node).cells.empty()) start_epoch_[node] = write_epoch_;
    if (start_epoch_[node] == write_epoch_) {
      if (!e.empty() && e.back().node == node) {
        if (was_unknown) *was_unknown = false;
        return e.back().value;
      }
    } else if (auto* own = ObservationMap<Cell>::findEntry(e, node)) {
      if (was_unknown) *was_unknown = false;
      return own->value;
    }
    const NodeId parent = tree_.node(node).parent;
    const Cell* inherited = parent == kNoNode ? nullptr : read(parent, c);
    if (was_unknown) *was_unknown = inherited == nullptr;
    e.push_back({node, inherited ? *inherited : Cell{}});
    tree_.node(node).cells.push_back(c);
    ++entry_count_;
    return e.back().value;
  }

  /// Rebuilds the ancestry index if the tree's structure changed. Call before parallel reads.
  void prepareReads() const {
    if (indexFresh()) return;
    const std::size_t n = tree_.capacity();
    pre_.assign(n, 0);
    end_.assign(n, 0);
    stamp_.assign(n, 0);
    ++epoch_;
    if (epoch_ == 0) epoch_ = 1;
    uint32_t counter = 0;
    // Iterative pre-order DFS from the root.
    std::vector<std::pair<NodeId, std::size_t>> stack;
    if (tree_.root() != kNoNode) stack.push_back({tree_.root(), 0});
    while (!stack.empty()) {
      auto& [id, next_child] = stack.back();
      if (next_child == 0) {
        pre_[id] = counter++;
        stamp_[id] = epoch_;
      }
      const auto& ch = tree_.node(id).children;
      if (next_child < ch.size()) {
        const NodeId c = ch[next_child++];
        stack.push_back({c, 0});
      } else {
        end_[id] = counter;
        stack.pop_back();
      }
    }
    index_version_ = tree_.structureVersion();
    index_valid_ = true;
  }

  /// Makes the tree minimal (see AncestryTree::prune) and keeps the cells consistent.
  void prune(const std::vector<NodeId>& old_leaves, std::vector<NodeId>& leaves,
             PruneReport* report = nullptr) {
    // Merges move entries anywhere in a cell: no node may use the fast path across a prune.
    ++write_epoch_;
    writer_ = kNoNode;
    tree_.prune(old_leaves, leaves, *this, report);
  }

  /// Approximate heap bytes of the tree, the grid and the read index.
  std::size_t memoryBytes() const {
    return tree_.memoryBytes() + grid_.memoryBytes() +
           (pre_.capacity() + end_.capacity() + stamp_.capacity()) * sizeof(uint32_t);
  }

  /// Total number of entries in the observation map.
  std::size_t entryCount() const { return entry_count_; }

 private:
  bool indexFresh() const { return index_valid_ && index_version_ == tree_.structureVersion(); }
  bool isIndexed(NodeId n) const { return n < stamp_.size() && stamp_[n] == epoch_; }

  const Cell* readByWalk(NodeId node, const Entries& e) const {
    for (NodeId n = node; n != kNoNode; n = tree_.node(n).parent)
      if (const auto* own = ObservationMap<Cell>::findEntry(e, n)) return &own->value;
    return nullptr;
  }

  void onDelete(NodeId node, const std::vector<CellIndex>& cells) override {
    for (CellIndex c : cells) {
      const bool erased = ObservationMap<Cell>::eraseEntry(grid_.at(c), node);
      (void)erased;
      assert(erased);
      --entry_count_;
    }
  }

  void onMerge(NodeId from, NodeId into, bool from_is_child,
               const std::vector<CellIndex>& from_cells,
               std::vector<CellIndex>& into_cells) override {
    for (CellIndex c : from_cells) {
      Entries& e = grid_.at(c);
      auto* src = ObservationMap<Cell>::findEntry(e, from);
      assert(src);
      if (auto* dst = ObservationMap<Cell>::findEntry(e, into)) {
        if (from_is_child) dst->value = src->value;  // the child's entry wins
        ObservationMap<Cell>::eraseEntry(e, from);
        --entry_count_;
      } else {
        src->node = into;
        into_cells.push_back(c);
      }
    }
  }

  AncestryTree tree_;
  ObservationMap<Cell> grid_;
  NodeId writer_ = kNoNode;            // node of the last write()
  uint64_t write_epoch_ = 1;           // +1 whenever the writer changes or the tree is pruned
  std::vector<uint64_t> start_epoch_;  // epoch in which a fresh node began writing
  std::size_t entry_count_ = 0;
  // Ancestry index (mutable: rebuilt lazily by const readers' preparation step).
  mutable std::vector<uint32_t> pre_, end_, stamp_;
  mutable uint32_t epoch_ = 0;
  mutable uint64_t index_version_ = 0;
  mutable bool index_valid_ = false;
};

/// MapView of one particle, for sensor models.
template <class Cell>
class NodeMapView final : public MapView<Cell> {
 public:
  NodeMapView(const DPMap<Cell>& map, NodeId node) : map_(map), node_(node) {}
  const Cell* read(CellIndex c) const override { return map_.read(node_, c); }

 private:
  const DPMap<Cell>& map_;
  NodeId node_;
};

/// MapUpdate of one new node, for sensor models.
template <class Cell>
class NodeMapUpdate final : public MapUpdate<Cell> {
 public:
  NodeMapUpdate(DPMap<Cell>& map, NodeId node) : map_(map), node_(node) {}
  Cell& cell(CellIndex c, bool* was_unknown = nullptr) override {
    return map_.write(node_, c, was_unknown);
  }

 private:
  DPMap<Cell>& map_;
  NodeId node_;
};

}  // namespace dpmap
