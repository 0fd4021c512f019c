#include "app/EvalMetrics.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <utility>

namespace dpslam {
namespace {

constexpr double kRadToDeg = 57.295779513082320876798;  // 180 / pi
constexpr double kPi = 3.14159265358979323846;

/// Indices of `poses` sorted by timestamp, and the sorted timestamps.
struct TimeIndex {
  std::vector<std::size_t> order;
  std::vector<double> t;

  explicit TimeIndex(const std::vector<StampedPose>& poses) : order(poses.size()) {
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return poses[a].t_s < poses[b].t_s; });
    t.reserve(order.size());
    for (std::size_t i : order) t.push_back(poses[i].t_s);
  }

  /// Index (into the poses) of the pose nearest to `q` within `tol`, or SIZE_MAX.
  std::size_t nearest(double q, double tol) const {
    const auto it = std::lower_bound(t.begin(), t.end(), q);
    std::size_t best = static_cast<std::size_t>(-1);
    double best_dt = tol;
    const auto k = static_cast<std::size_t>(it - t.begin());
    for (std::size_t j : {k - 1, k}) {  // k - 1 wraps to SIZE_MAX when k == 0
      if (j >= t.size()) continue;
      const double dt = std::abs(t[j] - q);
      if (dt <= best_dt && (best == static_cast<std::size_t>(-1) || dt < best_dt)) {
        best = order[j];
        best_dt = dt;
      }
    }
    return best;
  }
};

MeanStd meanStd(const std::vector<double>& v) {
  MeanStd r;
  if (v.empty()) return r;
  const double n = static_cast<double>(v.size());
  r.mean = std::accumulate(v.begin(), v.end(), 0.0) / n;
  double ss = 0;
  for (double x : v) ss += (x - r.mean) * (x - r.mean);
  r.std = std::sqrt(ss / n);
  return r;
}

double ratio(std::size_t num, std::size_t den) {
  return den ? static_cast<double>(num) / static_cast<double>(den) : ErrorStats::kNaN;
}

}  // namespace

ErrorStats computeErrorStats(std::vector<double> values) {
  ErrorStats s;
  s.count = values.size();
  if (values.empty()) return s;
  const MeanStd ms = meanStd(values);
  s.mean = ms.mean;
  s.std = ms.std;
  double sq = 0;
  for (double v : values) sq += v * v;
  s.rmse = std::sqrt(sq / static_cast<double>(values.size()));
  std::sort(values.begin(), values.end());
  s.min = values.front();
  s.max = values.back();
  const std::size_t h = values.size() / 2;
  s.median = values.size() % 2 ? values[h] : 0.5 * (values[h - 1] + values[h]);
  return s;
}

std::vector<PoseMatch> matchByTimestamp(const std::vector<StampedPose>& est,
                                        const std::vector<StampedPose>& gt, double tolerance_s) {
  const TimeIndex gt_index(gt);
  const TimeIndex est_index(est);
  constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  // For each ground-truth pose, the nearest estimated pose that chose it.
  std::vector<std::size_t> claimed_by(gt.size(), kNone);
  std::vector<std::size_t> choice(est.size(), kNone);
  for (std::size_t i : est_index.order) {
    const std::size_t g = gt_index.nearest(est[i].t_s, tolerance_s);
    if (g == kNone) continue;
    choice[i] = g;
    std::size_t& owner = claimed_by[g];
    if (owner == kNone || std::abs(est[i].t_s - gt[g].t_s) < std::abs(est[owner].t_s - gt[g].t_s))
      owner = i;
  }
  std::vector<PoseMatch> out;
  for (std::size_t i : est_index.order)
    if (choice[i] != kNone && claimed_by[choice[i]] == i) out.push_back({i, choice[i]});
  return out;
}

dpmap::Pose2 alignRigid2D(const std::vector<dpmap::Pose2>& src,
                          const std::vector<dpmap::Pose2>& dst) {
  if (src.size() != dst.size())
    throw std::invalid_argument("alignRigid2D: src and dst differ in size");
  if (src.empty()) return {};
  const double n = static_cast<double>(src.size());
  double sx = 0, sy = 0, dx = 0, dy = 0;
  for (std::size_t i = 0; i < src.size(); ++i) {
    sx += src[i].x_m;
    sy += src[i].y_m;
    dx += dst[i].x_m;
    dy += dst[i].y_m;
  }
  sx /= n, sy /= n, dx /= n, dy /= n;
  // Horn's closed form in 2D: the rotation maximising Σ q_i · R p_i of the centred points.
  double c = 0, s = 0;
  for (std::size_t i = 0; i < src.size(); ++i) {
    const double px = src[i].x_m - sx, py = src[i].y_m - sy;
    const double qx = dst[i].x_m - dx, qy = dst[i].y_m - dy;
    c += px * qx + py * qy;
    s += px * qy - py * qx;
  }
  const double theta = (c == 0 && s == 0) ? 0.0 : std::atan2(s, c);
  const double ct = std::cos(theta), st = std::sin(theta);
  return {dx - (ct * sx - st * sy), dy - (st * sx + ct * sy), theta};
}

AteResult computeAte(const std::vector<StampedPose>& est, const std::vector<StampedPose>& gt,
                     const AteOptions& options) {
  AteResult r;
  r.est_poses = est.size();
  r.gt_poses = gt.size();
  const auto matches = matchByTimestamp(est, gt, options.tolerance_s);
  r.matched = matches.size();
  if (options.align) {
    std::vector<dpmap::Pose2> src, dst;
    for (const auto& m : matches) {
      src.push_back(est[m.est].pose);
      dst.push_back(gt[m.gt].pose);
    }
    r.alignment = alignRigid2D(src, dst);
  }
  std::vector<double> et, er;
  for (const auto& m : matches) {
    // Without alignment use the pose as read (compose would re-wrap the angle, adding rounding).
    const dpmap::Pose2 e = options.align ? r.alignment.compose(est[m.est].pose) : est[m.est].pose;
    const dpmap::Pose2& g = gt[m.gt].pose;
    et.push_back(std::hypot(g.x_m - e.x_m, g.y_m - e.y_m));
    er.push_back(std::abs(dpmap::wrapAngle(g.theta_rad - e.theta_rad)) * kRadToDeg);
  }
  r.translation_m = computeErrorStats(std::move(et));
  r.rotation_deg = computeErrorStats(std::move(er));
  return r;
}

RpeResult computeRpe(const std::vector<StampedPose>& est, const std::vector<StampedPose>& gt,
                     const RpeOptions& options) {
  RpeResult r;
  const auto matches = matchByTimestamp(est, gt, options.tolerance_s);
  r.matched = matches.size();
  // Progress coordinate along the matched sequence: est time, or gt path length.
  std::vector<double> along(matches.size(), 0.0);
  double eps = 1e-6;  // timestamps are UNIX seconds: differences carry ~1e-7 s of rounding
  if (options.unit == RpeDelta::Seconds) {
    for (std::size_t i = 0; i < matches.size(); ++i) along[i] = est[matches[i].est].t_s;
  } else {
    eps = 1e-9;
    for (std::size_t i = 1; i < matches.size(); ++i) {
      const auto& a = gt[matches[i - 1].gt].pose;
      const auto& b = gt[matches[i].gt].pose;
      along[i] = along[i - 1] + std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
    }
  }
  std::vector<double> et, er;
  std::size_t j = 0;
  for (std::size_t i = 0; i < matches.size(); ++i) {
    if (j <= i) j = i + 1;
    while (j < matches.size() && along[j] - along[i] < options.delta - eps) ++j;
    if (j >= matches.size()) break;  // later i cannot find a partner either (along is monotone)
    const dpmap::Pose2 gt_rel = gt[matches[i].gt].pose.between(gt[matches[j].gt].pose);
    const dpmap::Pose2 est_rel = est[matches[i].est].pose.between(est[matches[j].est].pose);
    const dpmap::Pose2 e = gt_rel.between(est_rel);
    et.push_back(std::hypot(e.x_m, e.y_m));
    er.push_back(std::abs(e.theta_rad) * kRadToDeg);
  }
  r.pairs = et.size();
  r.translation_m = computeErrorStats(std::move(et));
  r.rotation_deg = computeErrorStats(std::move(er));
  return r;
}

RelationsResult computeRelationsError(const std::vector<StampedPose>& traj,
                                      const std::vector<Relation>& relations,
                                      const RelationsOptions& options) {
  RelationsResult r;
  r.relations = relations.size();
  const TimeIndex index(traj);
  constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  std::vector<double> et, et2, er, er2;
  for (std::size_t k = 0; k < relations.size(); ++k) {
    const Relation& rel = relations[k];
    if (!(std::abs(rel.t2_s - rel.t1_s) < options.max_relation_dt_s)) {
      ++r.excluded_dt;
      continue;
    }
    const std::size_t a = index.nearest(rel.t1_s, options.tolerance_s);
    const std::size_t b = index.nearest(rel.t2_s, options.tolerance_s);
    if (a == kNone || b == kNone) {
      if (r.unmatched++ == 0) r.first_unmatched = k;
      continue;
    }
    const dpmap::Pose2 est_rel = traj[a].pose.between(traj[b].pose);
    // Kümmerle et al. 2009, eq. 2: δ_ij ⊖ δ*_ij; the translation norm is the same either way
    // round, the angle only changes sign.
    const dpmap::Pose2 e = rel.pose.between(est_rel);
    const double t = std::hypot(e.x_m, e.y_m);
    const double a_deg = std::abs(e.theta_rad) * kRadToDeg;
    et.push_back(t);
    et2.push_back(t * t);
    er.push_back(a_deg);
    er2.push_back(a_deg * a_deg);
  }
  r.used = et.size();
  r.translation_m = meanStd(et);
  r.translation_sq_m2 = meanStd(et2);
  r.rotation_deg = meanStd(er);
  r.rotation_sq_deg2 = meanStd(er2);
  if (!et.empty()) {
    r.max_translation_m = *std::max_element(et.begin(), et.end());
    r.max_rotation_deg = *std::max_element(er.begin(), er.end());
  }
  return r;
}

MapScore compareMaps(const OccupancyImage& est, const OccupancyImage& gt,
                     const std::vector<uint8_t>& reach, const std::vector<uint8_t>& in_view) {
  MapScore s;
  s.walls_facing_start = !reach.empty();
  s.walls_in_view = !in_view.empty();
  const auto faces = [&](int c, int r) {
    if (c < 0 || r < 0 || c >= gt.width || r >= gt.height) return false;
    const std::size_t i = gt.index(c, r);
    return reach.empty() ? gt.cells[i] == CellState::Free : reach[i] != 0;
  };
  const auto estAt = [&](double x, double y, int dc, int dr) {
    const int col = static_cast<int>(std::floor((x - est.origin_x_m) / est.resolution_m)) + dc;
    const int row_from_bottom =
        static_cast<int>(std::floor((y - est.origin_y_m) / est.resolution_m));
    return est.at(col, est.height - 1 - row_from_bottom + dr);
  };
  for (int r = 0; r < gt.height; ++r) {
    for (int c = 0; c < gt.width; ++c) {
      ++s.gt_cells;
      const CellState g = gt.at(c, r);
      const double x = gt.origin_x_m + (c + 0.5) * gt.resolution_m;
      const double y = gt.origin_y_m + (gt.height - r - 0.5) * gt.resolution_m;
      const CellState e = estAt(x, y, 0, 0);
      if (g != CellState::Unknown) ++s.gt_known;
      if (e != CellState::Unknown) ++s.est_known;
      if (g != CellState::Unknown && e != CellState::Unknown) {
        ++s.known_both;
        if (g == e) ++s.agree;
        const bool go = g == CellState::Occupied, eo = e == CellState::Occupied;
        if (go && eo) ++s.true_occupied;
        if (!go && eo) ++s.false_occupied;
        if (go && !eo) ++s.missed_occupied;
        if (!go && !eo) ++s.true_free;
      }
      if (g != CellState::Occupied) continue;
      const bool wall = faces(c - 1, r) || faces(c + 1, r) || faces(c, r - 1) || faces(c, r + 1);
      if (!wall) continue;
      if (!in_view.empty() && !in_view[gt.index(c, r)]) continue;
      ++s.walls;
      bool found = false;
      for (int dr = -1; dr <= 1 && !found; ++dr)
        for (int dc = -1; dc <= 1 && !found; ++dc)
          found = estAt(x, y, dc, dr) == CellState::Occupied;
      if (found) ++s.walls_recovered;
    }
  }
  s.agreement = ratio(s.agree, s.known_both);
  s.precision = ratio(s.true_occupied, s.true_occupied + s.false_occupied);
  s.recall = ratio(s.true_occupied, s.true_occupied + s.missed_occupied);
  s.wall_recovery = ratio(s.walls_recovered, s.walls);
  return s;
}

std::vector<uint8_t> reachableFree(const OccupancyImage& gt, double x_m, double y_m) {
  const int c0 = static_cast<int>(std::floor((x_m - gt.origin_x_m) / gt.resolution_m));
  const int r0 =
      gt.height - 1 - static_cast<int>(std::floor((y_m - gt.origin_y_m) / gt.resolution_m));
  if (gt.at(c0, r0) != CellState::Free) return {};
  std::vector<uint8_t> reach(gt.cells.size(), 0);
  std::vector<std::pair<int, int>> stack = {{c0, r0}};
  reach[gt.index(c0, r0)] = 1;
  while (!stack.empty()) {
    const auto [c, r] = stack.back();
    stack.pop_back();
    const int dc[4] = {1, -1, 0, 0}, dr[4] = {0, 0, 1, -1};
    for (int k = 0; k < 4; ++k) {
      const int nc = c + dc[k], nr = r + dr[k];
      if (gt.at(nc, nr) != CellState::Free || reach[gt.index(nc, nr)]) continue;
      reach[gt.index(nc, nr)] = 1;
      stack.push_back({nc, nr});
    }
  }
  return reach;
}

std::vector<uint8_t> wallsInView(const OccupancyImage& gt, const std::vector<dpmap::Pose2>& poses,
                                 double range_m) {
  std::vector<uint8_t> seen(gt.cells.size(), 0);
  if (!(range_m > 0) || !std::isfinite(range_m)) return seen;
  const double step = gt.resolution_m / 4;
  const int rays = 1440;  // every quarter degree: 1.7 cm apart at 4 m
  const dpmap::Pose2* last = nullptr;
  for (const dpmap::Pose2& p : poses) {
    if (!p.isFinite()) continue;
    if (last && std::hypot(p.x_m - last->x_m, p.y_m - last->y_m) < gt.resolution_m) continue;
    last = &p;
    for (int k = 0; k < rays; ++k) {
      const double a = 2 * kPi * k / rays, dx = std::cos(a), dy = std::sin(a);
      for (double u = 0;; u += step) {  // up to the range itself
        const double t = std::min(u, range_m);
        const double x = p.x_m + t * dx, y = p.y_m + t * dy;
        const int col = static_cast<int>(std::floor((x - gt.origin_x_m) / gt.resolution_m));
        const int row =
            gt.height - 1 - static_cast<int>(std::floor((y - gt.origin_y_m) / gt.resolution_m));
        const CellState c = gt.at(col, row);
        if (c == CellState::Free) {
          if (t >= range_m) break;
          continue;
        }
        if (c == CellState::Occupied) seen[gt.index(col, row)] = 1;
        break;
      }
    }
  }
  return seen;
}

FreeOutsideScore freeSpaceOutside(const OccupancyImage& est, const OccupancyImage& gt,
                                  double start_x_m, double start_y_m) {
  FreeOutsideScore s;
  const auto cellOf = [&](double x, double y, int& col, int& row) {
    col = static_cast<int>(std::floor((x - gt.origin_x_m) / gt.resolution_m));
    row = gt.height - 1 - static_cast<int>(std::floor((y - gt.origin_y_m) / gt.resolution_m));
    return col >= 0 && row >= 0 && col < gt.width && row < gt.height;
  };
  std::vector<uint8_t> reach = reachableFree(gt, start_x_m, start_y_m);
  s.start_free = !reach.empty();
  if (reach.empty()) reach.assign(gt.cells.size(), 0);
  for (int r = 0; r < est.height; ++r)
    for (int c = 0; c < est.width; ++c) {
      if (est.at(c, r) != CellState::Free) continue;
      ++s.est_free;
      const double x = est.origin_x_m + (c + 0.5) * est.resolution_m;
      const double y = est.origin_y_m + (est.height - r - 0.5) * est.resolution_m;
      int gc = 0, gr = 0;
      const bool inside = cellOf(x, y, gc, gr);
      if (!inside || !reach[gt.index(gc, gr)]) ++s.outside;
    }
  if (s.start_free) s.share = ratio(s.outside, s.est_free);
  return s;
}

}  // namespace dpslam
