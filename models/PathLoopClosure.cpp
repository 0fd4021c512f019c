#include "models/PathLoopClosure.h"

#include "models/PoseGraph2D.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <unordered_set>
#include <utility>

namespace dpslam::models {
namespace {

using dpmap::Pose2;
using Points = std::vector<Eigen::Vector2f>;

constexpr double kTurnTravelM = 0.2;  ///< a radian turned counts as this much travel
constexpr int kCoarse = 4;            ///< the coarse grid's cell is this many fine cells

/// Distance along the path at each step.
std::vector<double> arcLengths(const std::vector<Pose2>& path) {
  std::vector<double> arc(path.size(), 0.0);
  for (std::size_t t = 1; t < path.size(); ++t) {
    const Pose2 d = path[t - 1].between(path[t]);
    arc[t] = arc[t - 1] + std::hypot(d.x_m, d.y_m) + kTurnTravelM * std::abs(d.theta_rad);
  }
  return arc;
}

/// The steps that are keyframes: the first, then one every `spacing` along the path.
std::vector<std::size_t> keyframeSteps(const std::vector<double>& arc, double spacing) {
  std::vector<std::size_t> kf;
  if (arc.empty()) return kf;
  kf.push_back(0);
  for (std::size_t t = 1; t < arc.size(); ++t)
    if (arc[t] - arc[kf.back()] >= spacing) kf.push_back(t);
  return kf;
}

/// The readings of the steps within `half` of step s along the path, placed by the path in
/// step s's frame, one per cell of size `cell` (a multiscan).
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

/// A likelihood field over a keyframe's multiscan: at each cell, how well a reading there
/// matches the nearest reading of the multiscan, exp(-d² / 2σ²); and a coarse copy holding
/// the largest value of each block, for the first pass of the search.
class MatchField {
 public:
  MatchField(const Points& pts, double cell, double sigma) : cell_(cell) {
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

  /// Mean match of `pts` rotated by (c, s) and moved by (tx, ty).
  double score(const Points& pts, float c, float s, float tx, float ty, bool coarse) const {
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

 private:
  double cell_;
  float x0_ = 0, y0_ = 0;
  int nx_ = 0, ny_ = 0, cnx_ = 0, cny_ = 0;
  std::vector<float> fine_, coarse_;
};

struct Match {
  Pose2 pose;  ///< the newer keyframe in the older one's frame
  double score = 0;
  /// The best coarse match away from the best one (farther than kDistinctM): a match is only
  /// as good as its margin over it.
  double rival_score = 0;
  double coarse_score = 0;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
};

constexpr double kDistinctM = 0.6;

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
  static const double kTemperature = std::getenv("LC_T") ? std::atof(std::getenv("LC_T")) : 0.05;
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

Eigen::Matrix3d diagonalInformation(double sxy, double sth) {
  return Eigen::Vector3d(1 / (sxy * sxy), 1 / (sxy * sxy), 1 / (sth * sth)).asDiagonal();
}

/// Pose b blended into pose a by fraction f (positions and headings).
Pose2 blend(const Pose2& a, const Pose2& b, double f) {
  return {a.x_m + f * (b.x_m - a.x_m), a.y_m + f * (b.y_m - a.y_m),
          dpmap::wrapAngle(a.theta_rad + f * dpmap::wrapAngle(b.theta_rad - a.theta_rad))};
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

}  // namespace

PathLoopClosureResult closeLoops(const std::vector<Pose2>& path, const std::vector<Points>& points,
                                 const PathLoopClosureOptions& o) {
  if (points.size() != path.size())
    throw dpmap::InvalidArgument("closeLoops: a reading set per pose is needed");
  PathLoopClosureResult result;
  result.poses = path;
  if (path.size() < 2) return result;
  const std::vector<double> arc = arcLengths(path);
  const std::vector<std::size_t> kf = keyframeSteps(arc, o.keyframe_spacing_m);
  result.keyframes = kf.size();
  // Each keyframe's multiscan is matched, short, inside the longer ones of keyframes a loop
  // earlier: so at the right pose all its readings can find theirs, and no pose is preferred
  // for overlapping more.
  std::vector<Points> scans, refs;
  for (const std::size_t s : kf) {
    scans.push_back(multiscan(path, points, arc, s, o.query_half_length_m, 2 * o.cell_m));
    refs.push_back(multiscan(path, points, arc, s, o.multiscan_half_length_m, 2 * o.cell_m));
  }
  std::vector<std::unique_ptr<MatchField>> fields(kf.size());

  PoseGraph2D graph;
  std::vector<std::size_t> closures;  // edge indices
  graph.addNode(path[kf[0]]);
  double last_closure_arc = 0;
  for (std::size_t j = 1; j < kf.size(); ++j) {
    const Pose2 step = path[kf[j - 1]].between(path[kf[j]]);
    const double d = arc[kf[j]] - arc[kf[j - 1]];
    graph.addNode(graph.poses()[j - 1].compose(step));
    graph.addEdge(
        {j - 1, j, step,
         diagonalInformation(std::max(0.005, o.path_sigma_xy_m_per_m * std::sqrt(d)),
                             std::max(0.002, o.path_sigma_theta_rad_per_m * std::sqrt(d))),
         true});
    if (scans[j].size() < o.min_points) continue;
    // The earlier keyframes nearest to this one's estimate, a loop back along the path.
    const double since = std::min(arc[kf[j]] - last_closure_arc, arc[kf[j]]);
    const double wxy = std::clamp(o.window_xy_per_m * since, o.window_xy_min_m, o.window_xy_max_m);
    const double wth =
        std::clamp(o.window_theta_per_m * since, o.window_theta_min_rad, o.window_theta_max_rad);
    std::vector<std::pair<double, std::size_t>> near;
    const Pose2& pj = graph.poses()[j];
    for (std::size_t i = 0; i < j; ++i) {
      if (arc[kf[j]] - arc[kf[i]] < o.min_loop_length_m) break;
      // A reference cut short by the path's ends would draw a match into its extent.
      if (scans[i].size() < o.min_points || arc[kf[i]] < o.multiscan_half_length_m) continue;
      const Pose2& pi = graph.poses()[i];
      const double dist = std::hypot(pi.x_m - pj.x_m, pi.y_m - pj.y_m);
      if (dist <= wxy + 1.5) near.emplace_back(dist, i);
    }
    std::sort(near.begin(), near.end());
    if (near.size() > o.candidates_per_keyframe) near.resize(o.candidates_per_keyframe);
    bool accepted = false;
    for (const auto& [dist, i] : near) {
      if (!fields[i]) fields[i] = std::make_unique<MatchField>(refs[i], o.cell_m, o.match_sigma_m);
      ++result.matches_tried;
      const Match m =
          correlativeMatch(*fields[i], scans[j], graph.poses()[i].between(pj), wxy, wth, o.cell_m);
      if (std::getenv("DPSLAM_LC_DEBUG") != nullptr)
        std::fprintf(stderr,
                     "LC %zu %zu score %.3f coarse %.3f rival %.3f pose %.3f %.3f %.4f guess %.3f "
                     "%.3f %.4f sd %.3f %.3f %.4f w %.2f %.3f\n",
                     kf[i], kf[j], m.score, m.coarse_score, m.rival_score, m.pose.x_m, m.pose.y_m,
                     m.pose.theta_rad, graph.poses()[i].between(pj).x_m,
                     graph.poses()[i].between(pj).y_m, graph.poses()[i].between(pj).theta_rad,
                     std::sqrt(m.covariance(0, 0)), std::sqrt(m.covariance(1, 1)),
                     std::sqrt(m.covariance(2, 2)), wxy, wth);
      if (std::getenv("DPSLAM_LC_DUMP") != nullptr) {
        char name[64];
        std::snprintf(name, sizeof name, "/tmp/lcd/%zu_%zu.txt", kf[i], kf[j]);
        FILE* f = std::fopen(name, "w");
        for (const auto& p : refs[i]) std::fprintf(f, "r %f %f\n", p.x(), p.y());
        for (const auto& p : scans[j]) std::fprintf(f, "q %f %f\n", p.x(), p.y());
        std::fclose(f);
      }
      if (m.score < o.min_score || m.coarse_score - m.rival_score < o.min_margin) continue;
      // The other way round: keyframe i's short multiscan inside j's long one must land where
      // the match says. A match that slid a multiscan into the other's extent does not.
      if (!fields[j]) fields[j] = std::make_unique<MatchField>(refs[j], o.cell_m, o.match_sigma_m);
      const Pose2 back_guess = m.pose.between(Pose2{});
      const Match back = correlativeMatch(*fields[j], scans[i], back_guess, 2 * o.cell_m * kCoarse,
                                          0.07, o.cell_m);
      const Pose2 loop = m.pose.compose(back.pose);
      if (std::getenv("DPSLAM_LC_DEBUG") != nullptr)
        std::fprintf(stderr, "LCBACK %zu %zu score %.3f loop %.3f %.3f %.4f\n", kf[i], kf[j],
                     back.score, loop.x_m, loop.y_m, loop.theta_rad);
      if (std::getenv("LC_NOBACK") == nullptr &&
          (back.score < o.min_score || std::hypot(loop.x_m, loop.y_m) > o.max_disagreement_m ||
           std::abs(loop.theta_rad) > o.max_disagreement_rad))
        continue;
      closures.push_back(graph.addEdge({i, j, m.pose, m.covariance.inverse(), true}));
      accepted = true;
      ++result.closures_accepted;
    }
    if (!accepted) continue;
    graph.optimize({30, 1e-6, 3.0});
    for (const std::size_t e : closures)
      if (graph.edges()[e].enabled && graph.chi2(e) > o.max_closure_chi2) {
        graph.setEnabled(e, false);
        ++result.closures_dropped;
      }
    graph.optimize({30, 1e-6, 0.0});
    last_closure_arc = arc[kf[j]];
  }
  if (result.closures_accepted == result.closures_dropped) return result;
  result.poses = followKeyframes(path, arc, kf, graph.poses());
  return result;
}

}  // namespace dpslam::models
