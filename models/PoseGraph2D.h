#pragma once
/// A planar pose graph and its least-squares solution (Lu & Milios 1997; Grisetti, Kümmerle,
/// Stachniss & Burgard 2010, "A tutorial on graph-based SLAM"): nodes are poses, each edge a
/// measured pose of one node in another's frame with its information matrix, and the solution
/// the poses that minimise the sum of the edges' squared Mahalanobis errors (Gauss-Newton on
/// the sparse normal equations, the first node held fixed).

#include "dpmap/Types.h"

#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace dpslam::models {

struct PoseEdge {
  std::size_t from = 0, to = 0;
  dpmap::Pose2 measured;        ///< pose `to` in the frame of pose `from`
  Eigen::Matrix3d information;  ///< inverse covariance of (x, y, theta) of `measured`
  bool enabled = true;          ///< a disabled edge takes no part in the solution
};

/// A heading measured against a direction the graph estimates with its poses (a building's
/// axis, from its walls): the error is theta(node) + offset - axis.
struct AxisHeadingEdge {
  std::size_t node = 0;
  double offset_rad = 0;
  double information = 1;  ///< inverse variance of the error
};

/// Options of PoseGraph2D::optimize.
struct PoseGraphSolveOptions {
  int max_iterations = 30;
  double tolerance = 1e-6;  ///< stop when no pose moves more than this (m, rad)
  /// Huber kernel on each edge's Mahalanobis distance: beyond it an edge's pull stops growing
  /// (<= 0: plain least squares).
  double huber_sigmas = 0;
};

class PoseGraph2D {
 public:
  /// Adds a node and returns its index.
  std::size_t addNode(const dpmap::Pose2& initial);
  /// Adds an edge between existing nodes; the information matrix must be symmetric positive
  /// definite. Returns its index.
  std::size_t addEdge(const PoseEdge& edge);

  /// Adds a heading edge against the graph's axis (estimated once the first such edge is in,
  /// starting from `axis_rad` as given by setAxis). Returns its index.
  std::size_t addAxisHeading(const AxisHeadingEdge& edge);
  /// The axis's starting value, held there by a prior of this information (1 / rad², > 0).
  void setAxis(double axis_rad, double information) {
    axis_rad_ = prior_axis_rad_ = axis_rad;
    axis_information_ = information;
  }
  /// From now on the axis has no prior: only the heading edges and the poses estimate it.
  void releaseAxis() { axis_information_ = 0; }
  double axis() const { return axis_rad_; }

  const std::vector<dpmap::Pose2>& poses() const { return poses_; }
  const std::vector<PoseEdge>& edges() const { return edges_; }
  void setEnabled(std::size_t edge, bool enabled) { edges_.at(edge).enabled = enabled; }

  /// The edge's squared Mahalanobis error at the current poses.
  double chi2(std::size_t edge) const;
  /// Sum of chi2 over the enabled edges.
  double totalChi2() const;

  /// Moves every node but the first to the least-squares solution; returns the iterations
  /// taken. Throws dpmap::InvalidArgument if the system is singular (a node no edge reaches).
  int optimize(const PoseGraphSolveOptions& options = {});

 private:
  std::vector<dpmap::Pose2> poses_;
  std::vector<PoseEdge> edges_;
  std::vector<AxisHeadingEdge> axis_edges_;
  double axis_rad_ = 0, prior_axis_rad_ = 0, axis_information_ = 1;
};

}  // namespace dpslam::models
