#include "app/ScanMatching.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace dpslam {

namespace {

struct Point {
  double x, y;
};

/// A scan's valid readings in the robot frame, in beam order; `normal_*` is the unit normal of
/// the surface through each point's neighbours (zero where the point has none close by).
struct ScanPoints {
  std::vector<Point> p;
  std::vector<Point> normal;
  // A coarse bucket grid over the points for nearest-neighbour queries.
  double cell = 0.25;
  int32_t gx0 = 0, gy0 = 0, gw = 0, gh = 0;
  std::vector<std::vector<uint32_t>> buckets;
};

constexpr double kNeighbourGapM = 0.3;  // neighbouring readings closer than this: one surface

bool scanPoints(const LogStep& step, const ScanMatchOptions& o, ScanPoints& s) {
  s.p.clear();
  s.normal.clear();
  if (!step.has_laser) return false;
  const LaserScan& l = step.laser;
  std::vector<bool> gap_before;
  bool have_last = false;
  for (std::size_t i = 0; i < l.ranges_m.size(); ++i) {
    const double r = l.ranges_m[i];
    if (!l.valid[i] || !(r > 0) || r > o.max_point_range_m) {
      have_last = false;
      continue;
    }
    const double a = l.angle_min_rad + static_cast<double>(i) * l.angle_step_rad;
    const dpmap::Pose2 q = l.sensor_pose.compose({r * std::cos(a), r * std::sin(a), 0});
    gap_before.push_back(!have_last);
    s.p.push_back({q.x_m, q.y_m});
    have_last = true;
  }
  const std::size_t n = s.p.size();
  s.normal.assign(n, {0, 0});
  const auto close = [&](std::size_t a, std::size_t b) {
    return std::hypot(s.p[a].x - s.p[b].x, s.p[a].y - s.p[b].y) < kNeighbourGapM;
  };
  for (std::size_t i = 0; i < n; ++i) {
    const bool prev = i > 0 && !gap_before[i] && close(i - 1, i);
    const bool next = i + 1 < n && !gap_before[i + 1] && close(i, i + 1);
    if (!prev && !next) continue;
    const Point& a = s.p[prev ? i - 1 : i];
    const Point& b = s.p[next ? i + 1 : i];
    const double tx = b.x - a.x, ty = b.y - a.y, len = std::hypot(tx, ty);
    if (len > 1e-9) s.normal[i] = {-ty / len, tx / len};
  }
  if (n < o.min_points) return false;
  double x0 = s.p[0].x, y0 = s.p[0].y, x1 = x0, y1 = y0;
  for (const Point& q : s.p) {
    x0 = std::min(x0, q.x);
    y0 = std::min(y0, q.y);
    x1 = std::max(x1, q.x);
    y1 = std::max(y1, q.y);
  }
  s.gx0 = static_cast<int32_t>(std::floor(x0 / s.cell));
  s.gy0 = static_cast<int32_t>(std::floor(y0 / s.cell));
  s.gw = static_cast<int32_t>(std::floor(x1 / s.cell)) - s.gx0 + 1;
  s.gh = static_cast<int32_t>(std::floor(y1 / s.cell)) - s.gy0 + 1;
  s.buckets.assign(static_cast<std::size_t>(s.gw) * static_cast<std::size_t>(s.gh), {});
  for (uint32_t i = 0; i < n; ++i) {
    if (s.normal[i].x == 0 && s.normal[i].y == 0) continue;  // only points on a surface
    const int32_t gx = static_cast<int32_t>(std::floor(s.p[i].x / s.cell)) - s.gx0;
    const int32_t gy = static_cast<int32_t>(std::floor(s.p[i].y / s.cell)) - s.gy0;
    s.buckets[static_cast<std::size_t>(gy) * s.gw + gx].push_back(i);
  }
  return true;
}

/// The reference point nearest (x, y) within `max_d`, or -1.
long nearest(const ScanPoints& ref, double x, double y, double max_d) {
  const int32_t gx = static_cast<int32_t>(std::floor(x / ref.cell)) - ref.gx0;
  const int32_t gy = static_cast<int32_t>(std::floor(y / ref.cell)) - ref.gy0;
  const int32_t k = static_cast<int32_t>(std::ceil(max_d / ref.cell));
  long best = -1;
  double best_d2 = max_d * max_d;
  for (int32_t j = std::max(0, gy - k); j <= std::min(ref.gh - 1, gy + k); ++j)
    for (int32_t i = std::max(0, gx - k); i <= std::min(ref.gw - 1, gx + k); ++i)
      for (const uint32_t idx : ref.buckets[static_cast<std::size_t>(j) * ref.gw + i]) {
        const double dx = ref.p[idx].x - x, dy = ref.p[idx].y - y, d2 = dx * dx + dy * dy;
        if (d2 < best_d2) {
          best_d2 = d2;
          best = idx;
        }
      }
  return best;
}

struct MatchResult {
  dpmap::Pose2 pose;
  double matched_fraction = 0;
  /// The translation's information: the weakest direction's share of the strongest's (0 when
  /// nothing constrains it), and that direction.
  double ratio = 0;
  Eigen::Vector2d weak{1, 0};
  bool pinned = false;  ///< some direction of the translation is constrained at all
};

/// Point-to-line ICP (Gauss-Newton on the distances of `cur`'s points, moved by the pose, to
/// the tangent lines of their nearest `ref` points), from `guess`. The pose is `cur`'s frame
/// in `ref`'s.
MatchResult align(const ScanPoints& ref, const ScanPoints& cur, const dpmap::Pose2& guess) {
  MatchResult r;
  dpmap::Pose2 x = guess;
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (int it = 0; it < 60; ++it) {
    // Pairs up to 0.5 m apart at first, 0.15 m once converging.
    const double max_d = it < 10 ? 0.5 : 0.15;
    const double c = std::cos(x.theta_rad), s = std::sin(x.theta_rad);
    H.setZero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    std::size_t pairs = 0;
    for (const Point& q : cur.p) {
      const double px = x.x_m + c * q.x - s * q.y, py = x.y_m + s * q.x + c * q.y;
      const long k = nearest(ref, px, py, max_d);
      if (k < 0) continue;
      const Point& n = ref.normal[static_cast<std::size_t>(k)];
      const Point& m = ref.p[static_cast<std::size_t>(k)];
      const double res = n.x * (px - m.x) + n.y * (py - m.y);
      const Eigen::Vector3d J(n.x, n.y, n.x * (-s * q.x - c * q.y) + n.y * (c * q.x - s * q.y));
      H += J * J.transpose();
      g += J * res;
      ++pairs;
    }
    if (pairs < 10) return r;
    const Eigen::Vector3d d = H.ldlt().solve(-g);
    if (!d.allFinite()) return r;
    x = {x.x_m + d(0), x.y_m + d(1), dpmap::wrapAngle(x.theta_rad + d(2))};
    if (it >= 10 && std::abs(d(0)) + std::abs(d(1)) < 1e-5 && std::abs(d(2)) < 1e-6) break;
  }
  // Quality: the share of points lying on a reference surface; and how well each direction of
  // the translation is pinned down (a featureless corridor leaves its axis free).
  const double c = std::cos(x.theta_rad), s = std::sin(x.theta_rad);
  std::size_t on = 0;
  for (const Point& q : cur.p) {
    const double px = x.x_m + c * q.x - s * q.y, py = x.y_m + s * q.x + c * q.y;
    const long k = nearest(ref, px, py, 0.15);
    if (k < 0) continue;
    const Point& n = ref.normal[static_cast<std::size_t>(k)];
    const Point& m = ref.p[static_cast<std::size_t>(k)];
    on += std::abs(n.x * (px - m.x) + n.y * (py - m.y)) < 0.05;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(H.topLeftCorner<2, 2>());
  const double ev_min = es.eigenvalues()(0), ev_max = es.eigenvalues()(1);
  r.pose = x;
  r.matched_fraction = static_cast<double>(on) / static_cast<double>(cur.p.size());
  r.pinned = ev_max > 0;
  r.ratio = r.pinned ? std::max(0.0, ev_min) / ev_max : 0;
  r.weak = es.eigenvectors().col(0);
  return r;
}

/// Each step's odometry increment, refined by the scan match where it holds (the first is
/// unused).
std::vector<dpmap::Pose2> matchedIncrements(const Log& log, const ScanMatchOptions& o,
                                            ScanMatchStats& st) {
  std::vector<dpmap::Pose2> increments(log.steps.size());
  if (log.steps.size() < 2) return increments;
  ScanPoints prev, cur;
  bool prev_ok = scanPoints(log.steps[0], o, prev);
  for (std::size_t t = 1; t < log.steps.size(); ++t) {
    const dpmap::Pose2 u = log.steps[t - 1].odometry.between(log.steps[t].odometry);
    increments[t] = u;
    const bool cur_ok = scanPoints(log.steps[t], o, cur);
    if (prev_ok && cur_ok) {
      const MatchResult m = align(prev, cur, u);
      dpmap::Pose2 v = m.pose;
      // Along a weakly constrained direction the match's translation is whatever the points'
      // sampling made it: the odometry's is kept there.
      const bool degenerate = m.ratio < o.degenerate_ratio;
      if (degenerate && v.isFinite()) {
        const double along = (v.x_m - u.x_m) * m.weak.x() + (v.y_m - u.y_m) * m.weak.y();
        v.x_m -= along * m.weak.x();
        v.y_m -= along * m.weak.y();
      }
      const double dt = std::hypot(v.x_m - u.x_m, v.y_m - u.y_m);
      const double da = std::abs(dpmap::wrapAngle(v.theta_rad - u.theta_rad));
      if (v.isFinite() && m.pinned && m.matched_fraction >= o.min_goodness &&
          dt <= o.max_correction_m && da <= o.max_correction_rad) {
        increments[t] = v;
        ++st.refined;
        st.degenerate += degenerate;
      } else {
        ++st.rejected;
      }
    } else {
      ++st.skipped;
    }
    std::swap(prev, cur);
    prev_ok = cur_ok;
  }
  return increments;
}

}  // namespace

ScanMatchStats scanMatchOdometry(Log& log, const ScanMatchOptions& o) {
  ScanMatchStats st;
  const std::vector<dpmap::Pose2> increments = matchedIncrements(log, o, st);
  for (std::size_t t = 1; t < log.steps.size(); ++t)
    log.steps[t].odometry = log.steps[t - 1].odometry.compose(increments[t]);
  return st;
}

ScanMatchStats addMatchedOdometry(Log& log, const ScanMatchOptions& o) {
  ScanMatchStats st;
  const std::vector<dpmap::Pose2> increments = matchedIncrements(log, o, st);
  for (std::size_t t = 0; t < log.steps.size(); ++t)
    log.steps[t].matched_odometry =
        t == 0 ? log.steps[0].odometry : log.steps[t - 1].matched_odometry->compose(increments[t]);
  return st;
}

}  // namespace dpslam
