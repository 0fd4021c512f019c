#include "models/PoseGraph2D.h"

#include <Eigen/Cholesky>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <cmath>
#include <string>

namespace dpslam::models {
namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

/// The error of `e` at poses a (from) and b (to): the measured pose's departure from b seen
/// from a, in the measured pose's frame, and its Jacobians with respect to a and b.
Vec3 edgeError(const PoseEdge& e, const dpmap::Pose2& a, const dpmap::Pose2& b, Mat3* ja,
               Mat3* jb) {
  const double ca = std::cos(a.theta_rad), sa = std::sin(a.theta_rad);
  const double cz = std::cos(e.measured.theta_rad), sz = std::sin(e.measured.theta_rad);
  const double dx = b.x_m - a.x_m, dy = b.y_m - a.y_m;
  // b in a's frame, then its offset from the measurement in the measurement's frame.
  const double lx = ca * dx + sa * dy, ly = -sa * dx + ca * dy;
  const double ox = lx - e.measured.x_m, oy = ly - e.measured.y_m;
  const Vec3 err(cz * ox + sz * oy, -sz * ox + cz * oy,
                 dpmap::wrapAngle(b.theta_rad - a.theta_rad - e.measured.theta_rad));
  if (ja != nullptr) {
    Eigen::Matrix2d rz_t;
    rz_t << cz, sz, -sz, cz;
    Eigen::Matrix2d ra_t;
    ra_t << ca, sa, -sa, ca;
    const Eigen::Vector2d dra_t_d(-sa * dx + ca * dy, -ca * dx - sa * dy);  // dR_a^T/dθ · d
    ja->setZero();
    jb->setZero();
    ja->block<2, 2>(0, 0) = -rz_t * ra_t;
    ja->block<2, 1>(0, 2) = rz_t * dra_t_d;
    (*ja)(2, 2) = -1;
    jb->block<2, 2>(0, 0) = rz_t * ra_t;
    (*jb)(2, 2) = 1;
  }
  return err;
}

/// The Huber weight of an edge at Mahalanobis distance sqrt(chi2).
double huberWeight(double chi2, double k) {
  if (k <= 0) return 1;
  const double d = std::sqrt(chi2);
  return d <= k ? 1.0 : k / d;
}

}  // namespace

std::size_t PoseGraph2D::addNode(const dpmap::Pose2& initial) {
  dpmap::requireFinite(initial, "pose graph node");
  poses_.push_back(initial);
  return poses_.size() - 1;
}

std::size_t PoseGraph2D::addEdge(const PoseEdge& edge) {
  if (edge.from >= poses_.size() || edge.to >= poses_.size() || edge.from == edge.to)
    throw dpmap::InvalidArgument("pose graph edge " + std::to_string(edge.from) + " -> " +
                                 std::to_string(edge.to) + ": not two distinct nodes of " +
                                 std::to_string(poses_.size()));
  dpmap::requireFinite(edge.measured, "pose graph edge");
  const Eigen::LLT<Mat3> llt(edge.information);
  if (!edge.information.allFinite() || !edge.information.isApprox(edge.information.transpose()) ||
      llt.info() != Eigen::Success)
    throw dpmap::InvalidArgument("pose graph edge " + std::to_string(edge.from) + " -> " +
                                 std::to_string(edge.to) +
                                 ": information matrix is not symmetric positive definite");
  edges_.push_back(edge);
  return edges_.size() - 1;
}

std::size_t PoseGraph2D::addAxisHeading(const AxisHeadingEdge& edge) {
  if (edge.node >= poses_.size() || !std::isfinite(edge.offset_rad) ||
      !std::isfinite(edge.information) || edge.information <= 0)
    throw dpmap::InvalidArgument("pose graph axis heading at node " + std::to_string(edge.node) +
                                 ": not a node, or not a finite positive information");
  axis_edges_.push_back(edge);
  return axis_edges_.size() - 1;
}

double PoseGraph2D::chi2(std::size_t edge) const {
  const PoseEdge& e = edges_.at(edge);
  const Vec3 err = edgeError(e, poses_[e.from], poses_[e.to], nullptr, nullptr);
  return err.dot(e.information * err);
}

double PoseGraph2D::totalChi2() const {
  double sum = 0;
  for (std::size_t i = 0; i < edges_.size(); ++i)
    if (edges_[i].enabled) sum += chi2(i);
  return sum;
}

int PoseGraph2D::optimize(const PoseGraphSolveOptions& options) {
  const std::size_t n = poses_.size();
  if (n < 2) return 0;
  // The axis, when a heading is measured against it, is one more unknown after the poses.
  const bool with_axis = !axis_edges_.empty();
  const auto axis_at = static_cast<int>(3 * n);
  const auto dim = static_cast<Eigen::Index>(3 * n + (with_axis ? 1 : 0));
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver;
  int iteration = 0;
  while (iteration < options.max_iterations) {
    ++iteration;
    std::vector<Eigen::Triplet<double>> h;
    Eigen::VectorXd b = Eigen::VectorXd::Zero(dim);
    for (const PoseEdge& e : edges_) {
      if (!e.enabled) continue;
      Mat3 ja, jb;
      const Vec3 err = edgeError(e, poses_[e.from], poses_[e.to], &ja, &jb);
      const Mat3 omega =
          huberWeight(err.dot(e.information * err), options.huber_sigmas) * e.information;
      const Mat3 blocks[2][2] = {{ja.transpose() * omega * ja, ja.transpose() * omega * jb},
                                 {jb.transpose() * omega * ja, jb.transpose() * omega * jb}};
      const std::size_t at[2] = {3 * e.from, 3 * e.to};
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 2; ++c)
          for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
              h.emplace_back(static_cast<int>(at[r]) + i, static_cast<int>(at[c]) + j,
                             blocks[r][c](i, j));
      b.segment<3>(static_cast<Eigen::Index>(at[0])) += ja.transpose() * omega * err;
      b.segment<3>(static_cast<Eigen::Index>(at[1])) += jb.transpose() * omega * err;
    }
    for (const AxisHeadingEdge& e : axis_edges_) {
      const double err = dpmap::wrapAngle(poses_[e.node].theta_rad + e.offset_rad - axis_rad_);
      const double w = huberWeight(err * err * e.information, options.huber_sigmas) * e.information;
      const int at = static_cast<int>(3 * e.node + 2);
      h.emplace_back(at, at, w);
      h.emplace_back(at, axis_at, -w);
      h.emplace_back(axis_at, at, -w);
      h.emplace_back(axis_at, axis_at, w);
      b(at) += w * err;
      b(axis_at) -= w * err;
    }
    if (with_axis) {
      h.emplace_back(axis_at, axis_at, axis_information_);
      b(axis_at) += axis_information_ * dpmap::wrapAngle(axis_rad_ - prior_axis_rad_);
    }
    for (int i = 0; i < 3; ++i) h.emplace_back(i, i, 1e12);  // the first node is the gauge
    Eigen::SparseMatrix<double> hm(dim, dim);
    hm.setFromTriplets(h.begin(), h.end());
    solver.compute(hm);
    if (solver.info() != Eigen::Success)
      throw dpmap::InvalidArgument("pose graph: the system is singular (a node no edge reaches)");
    const Eigen::VectorXd dx = solver.solve(-b);
    if (solver.info() != Eigen::Success || !dx.allFinite())
      throw dpmap::InvalidArgument("pose graph: the system is singular (a node no edge reaches)");
    for (std::size_t i = 1; i < n; ++i) {
      dpmap::Pose2& p = poses_[i];
      p.x_m += dx(static_cast<Eigen::Index>(3 * i));
      p.y_m += dx(static_cast<Eigen::Index>(3 * i + 1));
      p.theta_rad = dpmap::wrapAngle(p.theta_rad + dx(static_cast<Eigen::Index>(3 * i + 2)));
    }
    if (with_axis) axis_rad_ = dpmap::wrapAngle(axis_rad_ + dx(axis_at));
    if (dx.lpNorm<Eigen::Infinity>() < options.tolerance) break;
  }
  return iteration;
}

}  // namespace dpslam::models
