#pragma once
/// The ancestry tree of DP-SLAM (thesis §4.1, Eliazar & Parr 2003 §3.2).
///
/// Every particle is a leaf. A node stores only what its own sensor update wrote (the list of
/// cells it has entries in; the entries live in the ObservationMap). After every generation the
/// tree is made minimal: childless nodes that are not current particles are deleted
/// (recursively upwards) and every node with exactly one child is merged with that child, the
/// child's entries winning where both wrote a cell. Afterwards there are exactly P leaves, every
/// inner node has at least two children and there are at most 2P-1 nodes, whatever the number
/// of steps. Particles resampled from one proposal share its node: each is an empty leaf
/// under it (addCopy), so the generation's observation is written once for all of them.

#include "dpmap/Types.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace dpmap {

/// One pose of a particle's trajectory, kept by the node that represents that generation.
struct PathPoint {
  uint64_t generation = 0;
  Pose2 pose;
  uint64_t tag = 0;  ///< caller's data for the generation (hierarchical SLAM: the segment path)
};

struct AncestryNode {
  uint64_t serial = 0;      ///< unique creation number (ids are reused slots, serials are not)
  NodeId parent = kNoNode;  ///< kNoNode for the root
  std::vector<NodeId> children;
  Pose2 pose;               ///< pose of the latest generation the node represents (world frame)
  double log_weight = 0;    ///< log weight of the particle when the node was created
  uint64_t generation = 0;  ///< latest generation the node represents
  std::vector<CellIndex> cells;    ///< cells in which this node has an entry (may repeat)
  std::size_t repeated_cells = 0;  ///< how many items of `cells` are repeats (left by merges)
  std::vector<PathPoint> path;     ///< poses of the generations this node spans, oldest first
  bool alive = false;
};

/// Receives the map side of pruning: entries of deleted nodes must go, entries of merged
/// nodes must be combined. Implemented by DPMap for its ObservationMap.
class PruneListener {
 public:
  virtual ~PruneListener() = default;
  /// `node` is about to be deleted; remove its entries from `cells`.
  virtual void onDelete(NodeId node, const std::vector<CellIndex>& cells) = 0;
  /// The entries of `from` move to `into`. Where both have an entry, the entry of the child
  /// wins (`from_is_child` tells which of the two is the child). The listener appends the
  /// cells that `into` gains to `into_cells` (it may append cells `into` already lists, and
  /// then counts them in `repeated_cells`).
  virtual void onMerge(NodeId from, NodeId into, bool from_is_child,
                       const std::vector<CellIndex>& from_cells,
                       std::vector<CellIndex>& into_cells) = 0;
};

/// What one prune did, by node serial (for tests and statistics).
struct PruneReport {
  std::vector<uint64_t> deleted;
  struct Merge {
    uint64_t parent, child, survivor;
  };
  std::vector<Merge> merged;
};

class AncestryTree {
 public:
  AncestryTree() = default;
  AncestryTree(const AncestryTree&) = delete;
  AncestryTree& operator=(const AncestryTree&) = delete;

  /// Creates the root (generation 0). Only valid on an empty tree.
  NodeId addRoot(const Pose2& pose);
  /// Creates a new leaf under `parent` for generation `generation` with the given pose.
  NodeId addChild(NodeId parent, const Pose2& pose, double log_weight, uint64_t generation,
                  uint64_t tag = 0);
  /// Creates a new leaf under `of` that stands for the same generation: same pose, weight and
  /// generation, no path point of its own (the particle's path is `of`'s). Particles drawn
  /// from one proposal share `of`'s map and entries this way, each with a leaf of its own.
  NodeId addCopy(NodeId of);

  /// Makes the tree minimal. `leaves` holds the node of every current particle (one distinct
  /// leaf each); merged leaves are replaced by their survivor in place. `old_leaves` are the
  /// particles' nodes of the previous generation: the only nodes that may have become
  /// childless or single-child since the last prune. With `report`, records what was done.
  void prune(const std::vector<NodeId>& old_leaves, std::vector<NodeId>& leaves,
             PruneListener& listener, PruneReport* report = nullptr);

  const AncestryNode& node(NodeId id) const { return nodes_[id]; }
  AncestryNode& node(NodeId id) { return nodes_[id]; }
  bool valid(NodeId id) const { return id < nodes_.size() && nodes_[id].alive; }
  NodeId root() const { return root_; }
  std::size_t size() const { return live_count_; }
  /// Slots ever allocated (ids are < capacity()).
  std::size_t capacity() const { return nodes_.size(); }
  /// Number of times the structure changed (a node deleted or merged); used to know when
  /// derived indices are stale. Adding leaves does not count: it does not change any ancestry
  /// relation between existing nodes.
  uint64_t structureVersion() const { return structure_version_; }

  /// Approximate heap bytes of the tree (nodes, child lists, cell lists, paths).
  std::size_t memoryBytes() const {
    std::size_t b = nodes_.capacity() * sizeof(AncestryNode) + free_.capacity() * sizeof(NodeId);
    for (const auto& n : nodes_)
      b += n.children.capacity() * sizeof(NodeId) + n.cells.capacity() * sizeof(CellIndex) +
           n.path.capacity() * sizeof(PathPoint);
    return b;
  }

  /// The particle's whole path through its ancestry, oldest first.
  std::vector<PathPoint> pathOf(NodeId leaf) const;
  /// Number of ancestors of `id` (0 for the root).
  std::size_t depth(NodeId id) const;

  /// Checks the minimal-tree invariants for `leaves`; returns an empty string or what is wrong.
  std::string checkInvariants(const std::vector<NodeId>& leaves) const;

 private:
  NodeId allocate();
  void release(NodeId id);
  void detachFromParent(NodeId id);
  void deleteUpwards(NodeId id, const std::vector<char>& is_leaf, PruneListener& listener,
                     PruneReport* report, std::vector<NodeId>& merge_candidates);
  NodeId mergeWithOnlyChild(NodeId parent, PruneListener& listener, PruneReport* report);

  std::vector<AncestryNode> nodes_;
  std::vector<NodeId> free_;
  NodeId root_ = kNoNode;
  std::size_t live_count_ = 0;
  uint64_t next_serial_ = 0;
  uint64_t structure_version_ = 0;
  std::vector<int64_t> leaf_slot_;  // scratch: node id -> index in `leaves`, or -1
};

}  // namespace dpmap
