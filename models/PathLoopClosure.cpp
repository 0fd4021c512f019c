#include "models/PathLoopClosure.h"

#include "models/Multiscan.h"
#include "models/PoseGraph2D.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <unordered_set>
#include <utility>

namespace dpslam::models {
namespace {

using dpmap::Pose2;
using Points = MultiscanPoints;

constexpr double kPi = 3.14159265358979323846;
constexpr double kAxisSigmaRad = 0.003;  ///< the least certainty of the start's axis
/// A reference cut short by the path's ends is used if it saw this share of the query.
constexpr double kMinCovered = 0.95;
constexpr double kViewSpacingM = 0.25;  ///< the reference's viewpoints for that test

Eigen::Matrix3d diagonalInformation(double sxy, double sth) {
  return Eigen::Vector3d(1 / (sxy * sxy), 1 / (sxy * sxy), 1 / (sth * sth)).asDiagonal();
}

/// The incremental pose graph over the keyframes: each keyframe joins with the path's
/// increment from the one before, is matched against earlier keyframes near its estimate, and
/// the graph is solved after every accepted closure, so that the next prediction starts from
/// the corrected past.
class LoopCloser {
 public:
  LoopCloser(const std::vector<Pose2>& path, const std::vector<Points>& points,
             const PathLoopClosureOptions& o)
      : path_(path),
        points_(points),
        o_(o),
        arc_(arcLengths(path)),
        kf_(keyframeSteps(arc_, o.keyframe_spacing_m)) {
    // A keyframe's short multiscan is matched inside the long one of another: at the right
    // pose all its readings can find theirs, and no pose is preferred for overlapping more.
    for (const std::size_t s : kf_)
      short_.push_back(multiscan(path, points, arc_, s, o.query_half_length_m, 2 * o.cell_m));
    fields_.resize(kf_.size());
    views_.resize(kf_.size());
  }

  PathLoopClosureResult run() {
    PathLoopClosureResult result;
    result.keyframes = kf_.size();
    graph_.addNode(path_[kf_[0]]);
    if (o_.rectilinear) {
      findWalls();
      addWallHeading(0);
    }
    for (std::size_t j = 1; j < kf_.size(); ++j) {
      addKeyframe(j);
      if (o_.rectilinear) addWallHeading(j);
      std::vector<PoseEdge> found;
      for (const std::size_t i : candidates(j)) {
        ++result.matches_tried;
        if (auto e = tryClosure(i, j)) found.push_back(*e);
      }
      const std::size_t accepted = confirmed(j, found);
      if (accepted == 0) continue;
      result.closures_accepted += accepted;
      result.closures_dropped += solveDroppingFalseClosures();
      last_closure_arc_ = arc_[kf_[j]];
    }
    result.closures_unconfirmed = unconfirmed_ + pending_.size();
    if (heading_factors_ > 0) {
      // The axis was held where the start's walls put it while the walls were matched to it;
      // now every wall and the path's increments from the start estimate it together.
      graph_.releaseAxis();
      graph_.optimize({30, 1e-6, 3.0});
    }
    result.rectilinear_share = wall_points_ > 0 ? axis_points_ / wall_points_ : 0;
    result.rectilinear_used = o_.rectilinear && heading_factors_ > 0 &&
                              result.rectilinear_share >= o_.rectilinear_min_share;
    result.rectilinear_keyframes = heading_factors_;
    result.rectilinear_axis_rad = std::fmod(graph_.axis() + 2 * kPi, kPi / 2);
    result.poses = result.closures_accepted > result.closures_dropped || result.rectilinear_used
                       ? followKeyframes(path_, arc_, kf_, graph_.poses())
                       : path_;
    return result;
  }

 private:
  /// Keyframe j joins the graph where the path's increment from keyframe j - 1 puts it.
  void addKeyframe(std::size_t j) {
    const Pose2 step = path_[kf_[j - 1]].between(path_[kf_[j]]);
    const double d = arc_[kf_[j]] - arc_[kf_[j - 1]];
    graph_.addNode(graph_.poses()[j - 1].compose(step));
    graph_.addEdge(
        {j - 1, j, step,
         diagonalInformation(std::max(0.005, o_.path_sigma_xy_m_per_m * std::sqrt(d)),
                             std::max(0.002, o_.path_sigma_theta_rad_per_m * std::sqrt(d))),
         true});
  }

  /// Every keyframe's straight walls, and the building's axis: the rectilinear direction the
  /// walls of the path's first rectilinear_axis_from_m share most (the path has drifted least
  /// there), from the keyframes whose stretch of readings the path's start does not cut short.
  void findWalls() {
    walls_.resize(kf_.size());
    std::vector<double> angles, weights;
    for (std::size_t k = 0; k < kf_.size(); ++k) {
      walls_[k] = wallLines(
          multiscan(path_, points_, arc_, kf_[k], o_.walls_half_length_m, 2 * o_.cell_m), o_.walls);
      if ((arc_[kf_[k]] > o_.rectilinear_axis_from_m || !whole(k, o_.walls_half_length_m)) &&
          !angles.empty())
        continue;
      for (const WallLine& w : walls_[k]) {
        angles.push_back(path_[kf_[k]].theta_rad + w.angle_rad);
        weights.push_back(1 / (w.sigma_rad * w.sigma_rad));
      }
    }
    // The sum of the weights of the lines within `gate` of `around` (and the lines, if asked).
    const auto near = [&](double around, double gate, std::vector<double>* kept_angles,
                          std::vector<double>* kept_weights) {
      double sum = 0;
      for (std::size_t i = 0; i < angles.size(); ++i) {
        if (std::abs(rectilinearResidual(angles[i], around)) > gate) continue;
        sum += weights[i];
        if (kept_angles == nullptr) continue;
        kept_angles->push_back(angles[i]);
        kept_weights->push_back(weights[i]);
      }
      return sum;
    };
    // The mode: the line direction that most lines (by weight) lie within half the gate of;
    // then the mean of those within the gate, twice (a wall that is not along the axis, or
    // clutter taken for a line, would pull a plain mean off).
    double axis = 0, support = -1;
    for (const double candidate : angles) {
      const double sum = near(candidate, o_.rectilinear_gate_rad / 2, nullptr, nullptr);
      if (sum > support) {
        support = sum;
        axis = candidate;
      }
    }
    for (int pass = 0; pass < 2; ++pass) {
      std::vector<double> a, w;
      if (near(axis, o_.rectilinear_gate_rad, &a, &w) == 0) break;
      axis = rectilinearAxis(a, w);
    }
    const double info = near(axis, o_.rectilinear_gate_rad, nullptr, nullptr);
    // While the walls are matched to it, the axis stays near where the start's walls put it.
    graph_.setAxis(axis, std::max(info, 1 / (kAxisSigmaRad * kAxisSigmaRad)));
  }

  /// Keyframe j's walls along the axis (within the gate at the graph's estimate of its
  /// heading) set its heading: one edge between it and the graph's axis, holding the walls'
  /// mean residual. The graph is solved, so that the next keyframe's estimate starts from it.
  void addWallHeading(std::size_t j) {
    const double theta = graph_.poses()[j].theta_rad;
    double info = 0, pull = 0;
    for (const WallLine& w : walls_[j]) {
      wall_points_ += static_cast<double>(w.points);
      const double r = rectilinearResidual(theta + w.angle_rad, graph_.axis());
      if (std::abs(r) > o_.rectilinear_gate_rad) continue;
      axis_points_ += static_cast<double>(w.points);
      info += 1 / (w.sigma_rad * w.sigma_rad);
      pull += r / (w.sigma_rad * w.sigma_rad);
    }
    if (info == 0) return;
    // theta + angle - axis, the walls' mean residual r: the offset that leaves r at theta.
    graph_.addAxisHeading({j, pull / info - theta + graph_.axis(), info});
    ++heading_factors_;
    graph_.optimize({30, 1e-6, 3.0});
  }

  /// The search window round a prediction: it grows with the travel since the last closure.
  double windowXy(std::size_t j) const {
    return std::clamp(o_.window_xy_per_m * (arc_[kf_[j]] - last_closure_arc_), o_.window_xy_min_m,
                      o_.window_xy_max_m);
  }
  double windowTheta(std::size_t j) const {
    return std::clamp(o_.window_theta_per_m * (arc_[kf_[j]] - last_closure_arc_),
                      o_.window_theta_min_rad, o_.window_theta_max_rad);
  }

  /// Whether keyframe k's multiscan of half length `half` is whole: the path's ends cut it
  /// short otherwise, and a short reference draws a match into its extent.
  bool whole(std::size_t k, double half) const {
    return arc_[kf_[k]] >= half && arc_.back() - arc_[kf_[k]] >= half;
  }
  /// Whether keyframes i < j can be matched, and whether i's short multiscan goes inside j's
  /// long one (the path's start cuts i's short) rather than j's inside i's. Where the path's
  /// ends cut both ways (a loop that closes near the start of the log and near its end), a
  /// cut reference is still used if it saw the whole query: nearly all the query's readings,
  /// placed by the current estimate, lie within the reference's reading range of its path.
  std::pair<bool, bool> orientation(std::size_t i, std::size_t j) const {
    if (whole(i, o_.multiscan_half_length_m) && whole(j, o_.query_half_length_m))
      return {true, false};
    if (whole(j, o_.multiscan_half_length_m) && whole(i, o_.query_half_length_m))
      return {true, true};
    const Pose2 j_in_i = graph_.poses()[i].between(graph_.poses()[j]);
    if (covered(i, short_[j], j_in_i)) return {true, false};
    if (covered(j, short_[i], graph_.poses()[j].between(graph_.poses()[i]))) return {true, true};
    return {false, false};
  }

  /// Whether keyframe `ref`'s long multiscan saw `query`'s readings at `pose` (in ref's frame).
  bool covered(std::size_t ref, const Points& query, const Pose2& pose) const {
    const View& v = view(ref);
    if (query.empty() || v.sensors.empty()) return false;
    const float c = static_cast<float>(std::cos(pose.theta_rad));
    const float sn = static_cast<float>(std::sin(pose.theta_rad));
    const float r2 = v.reach_m * v.reach_m;
    std::size_t inside = 0;
    for (const Eigen::Vector2f& q : query) {
      const Eigen::Vector2f p(static_cast<float>(pose.x_m) + c * q.x() - sn * q.y(),
                              static_cast<float>(pose.y_m) + sn * q.x() + c * q.y());
      for (const Eigen::Vector2f& at : v.sensors)
        if ((p - at).squaredNorm() <= r2) {
          ++inside;
          break;
        }
    }
    return static_cast<double>(inside) >= kMinCovered * static_cast<double>(query.size());
  }

  /// Where keyframe k's long multiscan was read from (its steps' poses in k's frame, one per
  /// kViewSpacingM of path) and how far its readings reached.
  struct View {
    Points sensors;
    float reach_m = 0;
  };
  const View& view(std::size_t k) const {
    if (!views_[k]) {
      auto v = std::make_unique<View>();
      const std::size_t s = kf_[k];
      double last = -1e9;
      for (std::size_t t = 0; t < path_.size(); ++t) {
        if (std::abs(arc_[t] - arc_[s]) > o_.multiscan_half_length_m) continue;
        for (const Eigen::Vector2f& q : points_[t]) v->reach_m = std::max(v->reach_m, q.norm());
        if (arc_[t] - last < kViewSpacingM) continue;
        last = arc_[t];
        const Pose2 rel = path_[s].between(path_[t]);
        v->sensors.emplace_back(static_cast<float>(rel.x_m), static_cast<float>(rel.y_m));
      }
      views_[k] = std::move(v);
    }
    return *views_[k];
  }
  bool matchable(std::size_t k) const { return short_[k].size() >= o_.min_points; }

  /// The earlier keyframes, a loop back along the path, nearest to keyframe j's estimate.
  std::vector<std::size_t> candidates(std::size_t j) const {
    std::vector<std::pair<double, std::size_t>> near;
    const Pose2& pj = graph_.poses()[j];
    const double reach = windowXy(j) + o_.multiscan_half_length_m - o_.query_half_length_m;
    for (std::size_t i = 0; i < j && arc_[kf_[j]] - arc_[kf_[i]] >= o_.min_loop_length_m; ++i) {
      if (!matchable(i) || !matchable(j) || !orientation(i, j).first) continue;
      const Pose2& pi = graph_.poses()[i];
      const double dist = std::hypot(pi.x_m - pj.x_m, pi.y_m - pj.y_m);
      if (dist <= reach) near.emplace_back(dist, i);
    }
    std::sort(near.begin(), near.end());
    std::vector<std::size_t> out;
    for (const auto& [dist, i] : near)
      if (out.size() < o_.candidates_per_keyframe) out.push_back(i);
    return out;
  }

  /// The match field over keyframe k's long multiscan, made the first time k is a reference.
  const MatchField& field(std::size_t k) {
    if (!fields_[k])
      fields_[k] = std::make_unique<MatchField>(
          multiscan(path_, points_, arc_, kf_[k], o_.multiscan_half_length_m, 2 * o_.cell_m),
          o_.cell_m, o_.match_sigma_m);
    return *fields_[k];
  }

  /// Matches keyframes i < j, the short multiscan of one inside the long one of the other
  /// (j's inside i's unless the path's ends cut i's short): the closure, if the match stands
  /// out.
  std::optional<PoseEdge> tryClosure(std::size_t i, std::size_t j) {
    const auto [usable, flipped] = orientation(i, j);
    if (!usable) return std::nullopt;
    const std::size_t ref = flipped ? j : i, query = flipped ? i : j;
    const Pose2 guess = graph_.poses()[ref].between(graph_.poses()[query]);
    const Match m =
        correlativeMatch(field(ref), short_[query], guess, windowXy(j), windowTheta(j), o_.cell_m);
    if (m.score < o_.min_score || m.coarse_score - m.rival_score < o_.min_margin)
      return std::nullopt;
    return PoseEdge{ref, query, m.pose, m.covariance.inverse(), true};
  }

  /// Whether closures a and b say the same of where the two stretches of path lie against
  /// each other: a's match carried along the path to b's keyframes puts b's reference where
  /// the graph has it, within the tolerance.
  bool agree(const PoseEdge& a, const PoseEdge& b) const {
    // Each closure as the later keyframe's pose in the earlier one's frame.
    struct Span {
      std::size_t early, late;
      Pose2 late_in_early;
    };
    const auto span = [](const PoseEdge& e) {
      return e.from < e.to ? Span{e.from, e.to, e.measured}
                           : Span{e.to, e.from, e.measured.between(Pose2{0, 0, 0})};
    };
    const Span sa = span(a), sb = span(b);
    const auto& p = graph_.poses();
    const Pose2 via_a = sa.late_in_early.compose(p[sa.late].between(p[sb.late]))
                            .compose(sb.late_in_early.between(Pose2{0, 0, 0}));
    const Pose2 off = p[sa.early].between(p[sb.early]).between(via_a);
    return std::hypot(off.x_m, off.y_m) <= o_.confirm_xy_m &&
           std::abs(off.theta_rad) <= o_.confirm_theta_rad;
  }

  /// Keyframe j's closures `found` join the graph once confirmed: a closure found at one
  /// keyframe alone may be a place that only looks like another (a repeated corridor), so it
  /// waits until a closure at a later keyframe, within confirm_keyframes, agrees with it
  /// (Olson 2009: loop closures are accepted in mutually consistent groups). Once a loop is
  /// confirmed, its next closures join at once. Returns how many joined.
  std::size_t confirmed(std::size_t j, const std::vector<PoseEdge>& found) {
    const auto expired = std::remove_if(pending_.begin(), pending_.end(), [&](const Pending& q) {
      return q.keyframe + o_.confirm_keyframes < j;
    });
    unconfirmed_ += static_cast<std::size_t>(pending_.end() - expired);
    pending_.erase(expired, pending_.end());
    const bool in_loop = o_.confirm_keyframes == 0 ||
                         (!closures_.empty() && last_closure_kf_ + o_.confirm_keyframes >= j);
    std::size_t joined = 0;
    const auto join = [&](const PoseEdge& e) {
      closures_.push_back(graph_.addEdge(e));
      ++joined;
    };
    for (const PoseEdge& e : found) {
      if (in_loop) {
        join(e);
        continue;
      }
      bool agreed = false;
      // Only a closure found at an earlier keyframe confirms: two matches of one keyframe's
      // query against neighbouring references agree whatever the truth.
      for (auto q = pending_.begin(); q != pending_.end();)
        if (q->keyframe < j && agree(q->edge, e)) {
          join(q->edge);
          q = pending_.erase(q);
          agreed = true;
        } else {
          ++q;
        }
      if (agreed)
        join(e);
      else
        pending_.push_back({j, e});
    }
    if (joined > 0) last_closure_kf_ = j;
    return joined;
  }

  /// Solves the graph, drops the closures it cannot reconcile with the rest, solves again;
  /// returns how many it dropped.
  std::size_t solveDroppingFalseClosures() {
    graph_.optimize({30, 1e-6, 3.0});
    std::size_t dropped = 0;
    for (const std::size_t e : closures_)
      if (graph_.edges()[e].enabled && graph_.chi2(e) > o_.max_closure_chi2) {
        graph_.setEnabled(e, false);
        ++dropped;
      }
    graph_.optimize({30, 1e-6, 0.0});
    return dropped;
  }

  const std::vector<Pose2>& path_;
  const std::vector<Points>& points_;
  const PathLoopClosureOptions& o_;
  const std::vector<double> arc_;
  const std::vector<std::size_t> kf_;
  std::vector<Points> short_;  ///< each keyframe's short multiscan
  std::vector<std::unique_ptr<MatchField>> fields_;
  mutable std::vector<std::unique_ptr<View>> views_;
  PoseGraph2D graph_;
  std::vector<std::size_t> closures_;  ///< edge indices
  struct Pending {
    std::size_t keyframe;  ///< where it was found
    PoseEdge edge;
  };
  std::vector<Pending> pending_;  ///< closures found, not yet confirmed by a second
  std::size_t last_closure_kf_ = 0;
  std::size_t unconfirmed_ = 0;  ///< closures found that no later one confirmed
  double last_closure_arc_ = 0;
  std::vector<std::vector<WallLine>> walls_;  ///< each keyframe's straight walls
  double wall_points_ = 0, axis_points_ = 0;  ///< the walls' points, and those along the axis
  std::size_t heading_factors_ = 0;
};

}  // namespace

PathLoopClosureResult closeLoops(const std::vector<Pose2>& path, const std::vector<Points>& points,
                                 const PathLoopClosureOptions& options) {
  if (points.size() != path.size())
    throw dpmap::InvalidArgument("closeLoops: a reading set per pose is needed");
  if (path.size() < 2) return PathLoopClosureResult{path};
  PathLoopClosureResult closed = LoopCloser(path, points, options).run();
  // Without a single wall along the axis the run was the plain one already.
  if (!options.rectilinear || closed.rectilinear_used || closed.rectilinear_keyframes == 0)
    return closed;
  // The walls do not say the building is rectilinear: the path is closed without them.
  PathLoopClosureOptions without = options;
  without.rectilinear = false;
  PathLoopClosureResult plain = LoopCloser(path, points, without).run();
  plain.rectilinear_share = closed.rectilinear_share;
  plain.rectilinear_axis_rad = closed.rectilinear_axis_rad;
  return plain;
}

}  // namespace dpslam::models
