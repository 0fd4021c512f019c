#include "dpmap/AncestryTree.h"

#include <algorithm>
#include <cassert>
#include <string>

namespace dpmap {

NodeId AncestryTree::allocate() {
  NodeId id;
  if (!free_.empty()) {
    id = free_.back();
    free_.pop_back();
  } else {
    if (nodes_.size() >= static_cast<std::size_t>(kNoNode))
      throw InvalidArgument("ancestry tree: too many nodes");
    id = static_cast<NodeId>(nodes_.size());
    nodes_.emplace_back();
  }
  AncestryNode& n = nodes_[id];
  n = AncestryNode{};
  n.serial = next_serial_++;
  n.alive = true;
  ++live_count_;
  return id;
}

void AncestryTree::release(NodeId id) {
  AncestryNode& n = nodes_[id];
  n.alive = false;
  n.children.clear();
  n.children.shrink_to_fit();
  n.cells.clear();
  n.cells.shrink_to_fit();
  n.path.clear();
  n.path.shrink_to_fit();
  free_.push_back(id);
  --live_count_;
}

NodeId AncestryTree::addRoot(const Pose2& pose) {
  requireFinite(pose, "AncestryTree::addRoot");
  if (root_ != kNoNode) throw InvalidArgument("AncestryTree::addRoot: the tree has a root");
  // The root is the prior (empty) map; it holds no trajectory point of its own.
  root_ = allocate();
  nodes_[root_].pose = pose;
  return root_;
}

NodeId AncestryTree::addChild(NodeId parent, const Pose2& pose, double log_weight,
                              uint64_t generation, uint64_t tag) {
  requireFinite(pose, "AncestryTree::addChild");
  if (std::isnan(log_weight)) throw InvalidArgument("AncestryTree::addChild: NaN weight");
  if (!valid(parent)) throw InvalidArgument("AncestryTree::addChild: invalid parent node");
  const NodeId id = allocate();  // may reallocate nodes_: take references afterwards
  AncestryNode& n = nodes_[id];
  n.parent = parent;
  n.pose = pose;
  n.log_weight = log_weight;
  n.generation = generation;
  n.path.push_back({generation, pose, tag});
  nodes_[parent].children.push_back(id);
  return id;
}

NodeId AncestryTree::addCopy(NodeId of) {
  if (!valid(of)) throw InvalidArgument("AncestryTree::addCopy: invalid node");
  const NodeId id = allocate();  // may reallocate nodes_: take references afterwards
  AncestryNode& n = nodes_[id];
  const AncestryNode& o = nodes_[of];
  n.parent = of;
  n.pose = o.pose;
  n.log_weight = o.log_weight;
  n.generation = o.generation;
  nodes_[of].children.push_back(id);
  return id;
}

void AncestryTree::detachFromParent(NodeId id) {
  const NodeId p = nodes_[id].parent;
  if (p == kNoNode) return;
  auto& ch = nodes_[p].children;
  ch.erase(std::find(ch.begin(), ch.end(), id));
}

void AncestryTree::deleteUpwards(NodeId id, const std::vector<char>& is_leaf,
                                 PruneListener& listener, PruneReport* report,
                                 std::vector<NodeId>& merge_candidates) {
  // Delete a childless non-particle node, then its parent if that became childless too.
  while (id != kNoNode && nodes_[id].children.empty() && !is_leaf[id]) {
    const NodeId parent = nodes_[id].parent;
    listener.onDelete(id, nodes_[id].cells);
    if (report) report->deleted.push_back(nodes_[id].serial);
    detachFromParent(id);
    if (id == root_) root_ = kNoNode;
    release(id);
    ++structure_version_;
    if (parent != kNoNode && nodes_[parent].children.size() == 1)
      merge_candidates.push_back(parent);
    id = parent;
  }
}

NodeId AncestryTree::mergeWithOnlyChild(NodeId parent, PruneListener& listener,
                                        PruneReport* report) {
  const NodeId child = nodes_[parent].children.front();
  // Keep the id whose cell list is longer, so the work is proportional to the shorter list
  // (small-into-large): a long-lived ancestor can own most of the map, and relabelling its
  // entries at every step would cost O(map) per step.
  const bool keep_parent = nodes_[parent].cells.size() >= nodes_[child].cells.size();
  const NodeId into = keep_parent ? parent : child;
  const NodeId from = keep_parent ? child : parent;
  listener.onMerge(from, into, /*from_is_child=*/from == child, nodes_[from].cells,
                   nodes_[into].cells);
  if (report)
    report->merged.push_back({nodes_[parent].serial, nodes_[child].serial, nodes_[into].serial});

  AncestryNode& p = nodes_[parent];
  AncestryNode& c = nodes_[child];
  // The merged node spans the parent's generations, then the child's: path = parent ++ child.
  p.path.insert(p.path.end(), c.path.begin(), c.path.end());
  if (keep_parent) {
    p.children = std::move(c.children);
    for (NodeId g : p.children) nodes_[g].parent = parent;
    p.pose = c.pose;
    p.log_weight = c.log_weight;
    p.generation = c.generation;
    release(child);
  } else {
    c.path = std::move(p.path);
    c.parent = p.parent;
    if (c.parent != kNoNode)
      std::replace(nodes_[c.parent].children.begin(), nodes_[c.parent].children.end(), parent,
                   child);
    if (root_ == parent) root_ = child;
    release(parent);
  }
  ++structure_version_;
  return into;
}

void AncestryTree::prune(const std::vector<NodeId>& old_leaves, std::vector<NodeId>& leaves,
                         PruneListener& listener, PruneReport* report) {
  if (leaf_slot_.size() < nodes_.size()) leaf_slot_.resize(nodes_.size(), -1);
  std::vector<char> is_leaf(nodes_.size(), 0);
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    if (!valid(leaves[i]) || !nodes_[leaves[i]].children.empty())
      throw InvalidArgument("AncestryTree::prune: a particle's node is not a live leaf");
    if (is_leaf[leaves[i]])
      throw InvalidArgument("AncestryTree::prune: two particles share a node");
    is_leaf[leaves[i]] = 1;
    leaf_slot_[leaves[i]] = static_cast<int64_t>(i);
  }

  // 1. Delete the old generation's childless nodes, recursively upwards.
  std::vector<NodeId> candidates;
  for (NodeId id : old_leaves)
    if (valid(id)) deleteUpwards(id, is_leaf, listener, report, candidates);
  // 2. Merge every node with exactly one child into that child. Only old leaves (one child
  //    when resampled once) and parents that lost children can be single-child nodes.
  for (NodeId id : old_leaves)
    if (valid(id) && nodes_[id].children.size() == 1) candidates.push_back(id);
  for (NodeId id : candidates) {
    while (valid(id) && nodes_[id].children.size() == 1) {
      const NodeId child = nodes_[id].children.front();
      const int64_t slot = leaf_slot_[child];
      const NodeId survivor = mergeWithOnlyChild(id, listener, report);
      if (leaf_slot_.size() < nodes_.size()) leaf_slot_.resize(nodes_.size(), -1);
      if (slot >= 0) {  // the child was a particle: it now lives in the survivor
        leaves[static_cast<std::size_t>(slot)] = survivor;
        leaf_slot_[child] = -1;
        leaf_slot_[survivor] = slot;
      }
      id = survivor;
    }
  }
  for (NodeId id : leaves) leaf_slot_[id] = -1;
}

std::vector<PathPoint> AncestryTree::pathOf(NodeId leaf) const {
  if (!valid(leaf)) throw InvalidArgument("AncestryTree::pathOf: invalid node");
  std::vector<NodeId> chain;
  for (NodeId n = leaf; n != kNoNode; n = nodes_[n].parent) chain.push_back(n);
  std::vector<PathPoint> out;
  for (auto it = chain.rbegin(); it != chain.rend(); ++it)
    out.insert(out.end(), nodes_[*it].path.begin(), nodes_[*it].path.end());
  return out;
}

std::size_t AncestryTree::depth(NodeId id) const {
  std::size_t d = 0;
  for (NodeId n = nodes_[id].parent; n != kNoNode; n = nodes_[n].parent) ++d;
  return d;
}

std::string AncestryTree::checkInvariants(const std::vector<NodeId>& leaves) const {
  const std::size_t P = leaves.size();
  std::vector<char> is_leaf(nodes_.size(), 0);
  for (NodeId l : leaves) {
    if (!valid(l)) return "a particle's node is not alive";
    if (!nodes_[l].children.empty()) return "a particle's node has children";
    if (is_leaf[l]) return "two particles share a node";
    is_leaf[l] = 1;
  }
  std::size_t live = 0, leaf_count = 0;
  for (NodeId id = 0; id < nodes_.size(); ++id) {
    const AncestryNode& n = nodes_[id];
    if (!n.alive) continue;
    ++live;
    if (n.children.empty()) {
      ++leaf_count;
      if (!is_leaf[id]) return "node " + std::to_string(n.serial) + " is a leaf but no particle";
    } else if (n.children.size() < 2 && P > 0) {
      return "inner node " + std::to_string(n.serial) + " has a single child";
    }
    for (NodeId c : n.children)
      if (!valid(c) || nodes_[c].parent != id) return "broken parent/child link";
    if (n.parent == kNoNode && id != root_) return "a second root";
  }
  if (live != live_count_) return "live node count is wrong";
  if (leaf_count != P) return "number of leaves differs from number of particles";
  if (P > 0 && live > 2 * P - 1) return "more than 2P-1 nodes";
  return {};
}

}  // namespace dpmap
