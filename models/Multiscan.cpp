#include "models/Multiscan.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_set>

namespace dpslam::models {

using dpmap::Pose2;
using Points = MultiscanPoints;

namespace {
constexpr double kTurnTravelM = 0.2;  ///< a radian turned counts as this much travel
constexpr int kCoarse = 4;            ///< the coarse grid's cell is this many fine cells
constexpr double kDistinctM = 0.6;

/// Pose b blended into pose a by fraction f (positions and headings).
Pose2 blend(const Pose2& a, const Pose2& b, double f) {
  return {a.x_m + f * (b.x_m - a.x_m), a.y_m + f * (b.y_m - a.y_m),
          dpmap::wrapAngle(a.theta_rad + f * dpmap::wrapAngle(b.theta_rad - a.theta_rad))};
}
}  // namespace

std::vector<double> arcLengths(const std::vector<Pose2>& path) {
  std::vector<double> arc(path.size(), 0.0);
  for (std::size_t t = 1; t < path.size(); ++t) {
    const Pose2 d = path[t - 1].between(path[t]);
    arc[t] = arc[t - 1] + std::hypot(d.x_m, d.y_m) + kTurnTravelM * std::abs(d.theta_rad);
  }
  return arc;
}

std::vector<std::size_t> keyframeSteps(const std::vector<double>& arc, double spacing) {
  std::vector<std::size_t> kf;
  if (arc.empty()) return kf;
  kf.push_back(0);
  for (std::size_t t = 1; t < arc.size(); ++t)
    if (arc[t] - arc[kf.back()] >= spacing) kf.push_back(t);
  return kf;
}

Points multiscan(const std::vector<Pose2>& path, const std::vector<Points>& points,
                 const std::vector<double>& arc, std::size_t s, double half, double cell) {
  Points out;
  std::unordered_set<int64_t> seen;
  const auto keep = [&](const Eigen::Vector2f& p) {
    const auto cx = static_cast<int64_t>(std::floor(p.x() / cell));
    const auto cy = static_cast<int64_t>(std::floor(p.y() / cell));
    if (seen.insert(cx * 1000003 + cy).second) out.push_back(p);
  };
  std::size_t lo = s, hi = s;
  while (lo > 0 && arc[s] - arc[lo - 1] <= half) --lo;
  while (hi + 1 < path.size() && arc[hi + 1] - arc[s] <= half) ++hi;
  for (std::size_t t = lo; t <= hi; ++t) {
    const Pose2 rel = path[s].between(path[t]);
    const float c = static_cast<float>(std::cos(rel.theta_rad));
    const float sn = static_cast<float>(std::sin(rel.theta_rad));
    for (const Eigen::Vector2f& q : points[t])
      keep({static_cast<float>(rel.x_m) + c * q.x() - sn * q.y(),
            static_cast<float>(rel.y_m) + sn * q.x() + c * q.y()});
  }
  return out;
}

MatchField::MatchField(const Points& pts, double cell, double sigma) : cell_(cell) {
  const double reach = 3 * sigma;
  Eigen::Vector2f lo(1e9f, 1e9f), hi(-1e9f, -1e9f);
  for (const auto& p : pts) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  x0_ = lo.x() - reach;
  y0_ = lo.y() - reach;
  nx_ = static_cast<int>(std::ceil((hi.x() + reach - x0_) / cell)) + 1;
  ny_ = static_cast<int>(std::ceil((hi.y() + reach - y0_) / cell)) + 1;
  fine_.assign(static_cast<std::size_t>(nx_) * ny_, 0.0f);
  const int r = static_cast<int>(std::ceil(reach / cell));
  for (const auto& p : pts) {
    const int cx = static_cast<int>((p.x() - x0_) / cell);
    const int cy = static_cast<int>((p.y() - y0_) / cell);
    for (int y = std::max(0, cy - r); y <= std::min(ny_ - 1, cy + r); ++y)
      for (int x = std::max(0, cx - r); x <= std::min(nx_ - 1, cx + r); ++x) {
        const double dx = x0_ + (x + 0.5) * cell - p.x(), dy = y0_ + (y + 0.5) * cell - p.y();
        const auto v = static_cast<float>(std::exp(-(dx * dx + dy * dy) / (2 * sigma * sigma)));
        float& f = fine_[static_cast<std::size_t>(y) * nx_ + x];
        f = std::max(f, v);
      }
  }
  cnx_ = nx_ / kCoarse + 1;
  cny_ = ny_ / kCoarse + 1;
  coarse_.assign(static_cast<std::size_t>(cnx_) * cny_, 0.0f);
  for (int y = 0; y < ny_; ++y)
    for (int x = 0; x < nx_; ++x) {
      float& c = coarse_[static_cast<std::size_t>(y / kCoarse) * cnx_ + x / kCoarse];
      c = std::max(c, fine_[static_cast<std::size_t>(y) * nx_ + x]);
    }
}

double MatchField::score(const Points& pts, float c, float s, float tx, float ty,
                         bool coarse) const {
  const float inv = static_cast<float>(1.0 / (coarse ? cell_ * kCoarse : cell_));
  const std::vector<float>& g = coarse ? coarse_ : fine_;
  const int nx = coarse ? cnx_ : nx_, ny = coarse ? cny_ : ny_;
  double sum = 0;
  for (const auto& p : pts) {
    const float wx = c * p.x() - s * p.y() + tx - x0_, wy = s * p.x() + c * p.y() + ty - y0_;
    const int x = static_cast<int>(std::floor(wx * inv)),
              y = static_cast<int>(std::floor(wy * inv));
    if (x >= 0 && y >= 0 && x < nx && y < ny) sum += g[static_cast<std::size_t>(y) * nx + x];
  }
  return sum / static_cast<double>(pts.size());
}

/// Correlative search (Olson 2009) for the pose of multiscan `query` in `field`'s frame, within
/// (±wxy, ±wxy, ±wth) of `guess`: a coarse pass over the whole window, then a fine one round
/// the best coarse pose. The covariance is that of the window's poses weighted by how well
/// each matches, so a corridor, which matches equally well all along, constrains only across.
Match correlativeMatch(const MatchField& field, const Points& query, const Pose2& guess, double wxy,
                       double wth, double cell) {
  const double coarse_step = cell * kCoarse, th_step = 0.035;
  struct Eval {
    double dx, dy, dth, score;
  };
  std::vector<Eval> evals;
  Eval best{0, 0, 0, -1};
  const int nth = static_cast<int>(std::ceil(wth / th_step));
  const int nxy = static_cast<int>(std::ceil(wxy / coarse_step));
  for (int k = -nth; k <= nth; ++k) {
    const double th = guess.theta_rad + k * th_step;
    const auto c = static_cast<float>(std::cos(th)), s = static_cast<float>(std::sin(th));
    for (int iy = -nxy; iy <= nxy; ++iy)
      for (int ix = -nxy; ix <= nxy; ++ix) {
        const double tx = guess.x_m + ix * coarse_step, ty = guess.y_m + iy * coarse_step;
        const Eval e{
            ix * coarse_step, iy * coarse_step, k * th_step,
            field.score(query, c, s, static_cast<float>(tx), static_cast<float>(ty), true)};
        evals.push_back(e);
        if (e.score > best.score) best = e;
      }
  }
  // Weighted covariance of the coarse window (a temperature of a few hundredths of the mean
  // match: what a few dozen independent readings would give).
  constexpr double kTemperature = 0.05;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  double wsum = 0;
  for (const Eval& e : evals) {
    const double w = std::exp((e.score - best.score) / kTemperature);
    const Eigen::Vector3d v(e.dx, e.dy, e.dth);
    mean += w * v;
    second += w * v * v.transpose();
    wsum += w;
  }
  mean /= wsum;
  double rival = 0;
  for (const Eval& e : evals)
    if (std::hypot(e.dx - best.dx, e.dy - best.dy) > kDistinctM) rival = std::max(rival, e.score);
  Eigen::Matrix3d cov = second / wsum - mean * mean.transpose();
  // The fine pass round the best coarse pose.
  Match m;
  m.score = -1;
  const double fine_th = 0.00875;
  for (int k = -4; k <= 4; ++k) {
    const double th = guess.theta_rad + best.dth + k * fine_th;
    const auto c = static_cast<float>(std::cos(th)), s = static_cast<float>(std::sin(th));
    for (int iy = -kCoarse; iy <= kCoarse; ++iy)
      for (int ix = -kCoarse; ix <= kCoarse; ++ix) {
        const double tx = guess.x_m + best.dx + ix * cell, ty = guess.y_m + best.dy + iy * cell;
        const double sc =
            field.score(query, c, s, static_cast<float>(tx), static_cast<float>(ty), false);
        if (sc > m.score) {
          m.score = sc;
          m.pose = {tx, ty, dpmap::wrapAngle(th)};
        }
      }
  }
  // The coarse grid cannot show less spread than its own step.
  const double min_xy = coarse_step / 2, min_th = th_step / 2;
  cov(0, 0) += min_xy * min_xy;
  cov(1, 1) += min_xy * min_xy;
  cov(2, 2) += min_th * min_th;
  m.covariance = cov;
  m.rival_score = rival;
  m.coarse_score = best.score;
  return m;
}

/// Every step of `path` moved with its keyframes: each step placed from the keyframes before
/// and after it by its increment from each in the old path, blended by its place between them.
std::vector<Pose2> followKeyframes(const std::vector<Pose2>& path, const std::vector<double>& arc,
                                   const std::vector<std::size_t>& kf,
                                   const std::vector<Pose2>& moved) {
  std::vector<Pose2> out(path.size());
  std::size_t k = 0;
  for (std::size_t t = 0; t < path.size(); ++t) {
    while (k + 1 < kf.size() && kf[k + 1] <= t) ++k;
    const Pose2 from_a = moved[k].compose(path[kf[k]].between(path[t]));
    if (k + 1 >= kf.size()) {
      out[t] = from_a;
      continue;
    }
    const Pose2 from_b = moved[k + 1].compose(path[kf[k + 1]].between(path[t]));
    const double span = arc[kf[k + 1]] - arc[kf[k]];
    out[t] = blend(from_a, from_b, span > 0 ? (arc[t] - arc[kf[k]]) / span : 0.0);
  }
  return out;
}

}  // namespace dpslam::models
