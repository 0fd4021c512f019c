#pragma once
/// Hierarchical DP-SLAM (Eliazar & Parr, NIPS 2005, "Hierarchical Linear/Constant Time SLAM
/// Using Particle Filters for Dense Maps"; the two-level filter of DP-SLAM 0.1.1).
///
/// The low level is an ordinary DP-SLAM filter run over a short segment of the log from a fresh
/// map, its particles starting at the origin (the robot's pose at the end of the previous
/// segment). At the segment's end it is summarised by its particles' paths, in that frame, with
/// their weights. The high level is a second DP-SLAM filter over segments: its proposal draws
/// one of the segment's paths and composes it onto the high-level particle's pose, its weight
/// is how well the segment's scans placed along that path fit the particle's own map, and its
/// map update inserts those scans along the path. Both levels store their maps in DPMaps.

#include "dpmap/Models.h"
#include "dpmap/ParticleFilter.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <random>
#include <vector>

namespace dpmap {

/// One low-level particle's path over a segment.
struct SegmentPath {
  std::vector<Pose2> poses;  ///< the pose at each step of the segment, segment-start frame
  double log_weight = 0;     ///< the particle's normalised log weight at the segment's end
};

/// What the low level hands up for one segment: every particle's path, same length each.
struct SegmentSummary {
  std::vector<SegmentPath> paths;
  std::size_t steps() const { return paths.empty() ? 0 : paths.front().poses.size(); }
};

/// The global poses of a segment path started at `start` (world frame): start ⊕ poses[k].
inline std::vector<Pose2> composeSegment(const Pose2& start, const SegmentPath& path) {
  std::vector<Pose2> out;
  out.reserve(path.poses.size());
  for (const Pose2& p : path.poses) out.push_back(start.compose(p));
  return out;
}

/// Summarises a low-level filter that ran `steps` generations since it was created (from the
/// origin): each particle's path over those generations, read through its ancestry.
template <class Cell>
SegmentSummary summarizeSegment(const ParticleFilter<Cell>& low, std::size_t steps) {
  if (steps == 0 || low.generationCount() < steps)
    throw InvalidArgument("summarizeSegment: the low level ran fewer steps than the segment");
  const uint64_t first = low.generationCount() - steps + 1;
  SegmentSummary s;
  s.paths.resize(low.particles().size());
  for (std::size_t i = 0; i < low.particles().size(); ++i) {
    SegmentPath& sp = s.paths[i];
    sp.log_weight = low.particles()[i].log_weight;
    sp.poses.reserve(steps);
    for (const PathPoint& pp : low.path(i))
      if (pp.generation >= first) sp.poses.push_back(pp.pose);
    if (sp.poses.size() != steps)
      throw InvalidArgument("summarizeSegment: a particle's path misses generations");
  }
  return s;
}

/// How the high level proposes and scores a segment.
struct HighLevelOptions {
  std::size_t scan_stride = 1;       ///< score and insert every n-th scan of a segment
  double start_sigma_xy_m = 0;       ///< std of a perturbation of the segment's start position
  double start_sigma_theta_rad = 0;  ///< ... and of its start heading
  void validate() const {
    if (scan_stride == 0) throw InvalidArgument("HighLevelFilter: scan_stride must be >= 1");
    if (!(start_sigma_xy_m >= 0) || !(start_sigma_theta_rad >= 0) ||
        !std::isfinite(start_sigma_xy_m) || !std::isfinite(start_sigma_theta_rad))
      throw InvalidArgument("HighLevelFilter: start sigmas must be finite and >= 0");
  }
};

/// The high level: a DP-SLAM filter whose generations are segments. A proposal draws one of
/// the segment's low-level paths and places it at the particle's pose, optionally perturbed
/// (the segment's start is uncertain with respect to the high level's map: without the
/// perturbation the high level could only choose among the low level's paths, never correct
/// the drift they share).
template <class Cell>
class HighLevelFilter {
 public:
  HighLevelFilter(const FilterOptions& options, const Pose2& initial_pose)
      : pf_(options, initial_pose) {}

  /// One high-level generation over a segment. `scans[k]` observes step k of the segment
  /// (nullptr: no observation at that step); only every `scan_stride`-th step is scored and
  /// inserted. Each proposal draws path j with probability proportional to its weight; the
  /// path's index is kept as the tag of the node's PathPoint.
  StepStats processSegment(const SegmentSummary& seg,
                           const std::vector<const SensorModel<Cell>*>& scans,
                           std::size_t scan_stride, Rng& rng) {
    HighLevelOptions o;
    o.scan_stride = scan_stride;
    return processSegment(seg, scans, o, rng);
  }
  StepStats processSegment(const SegmentSummary& seg,
                           const std::vector<const SensorModel<Cell>*>& scans,
                           const HighLevelOptions& o, Rng& rng) {
    o.validate();
    const std::size_t scan_stride = o.scan_stride;
    const std::size_t L = seg.steps();
    if (L == 0 || scans.size() != L)
      throw InvalidArgument("HighLevelFilter: the segment's scans and paths disagree");
    for (const auto& p : seg.paths)
      if (p.poses.size() != L) throw InvalidArgument("HighLevelFilter: ragged segment paths");
    // Cumulative weights of the paths, for sampling one by inverse CDF.
    cdf_.resize(seg.paths.size());
    double acc = 0, max_lw = -INFINITY;
    for (const auto& p : seg.paths) max_lw = std::max(max_lw, p.log_weight);
    for (std::size_t j = 0; j < seg.paths.size(); ++j) {
      acc += std::exp(seg.paths[j].log_weight - max_lw);
      cdf_[j] = acc;
    }
    const auto scored = [&](std::size_t k) { return scans[k] && (k + 1) % scan_stride == 0; };
    bool deltas = true;
    for (std::size_t k = 0; k < L; ++k)
      if (scored(k)) deltas = deltas && scans[k]->insertsDeltas();
    return pf_.generation(
        [&](const Pose2& from, Rng& r, uint64_t& tag) {
          const double u = r.uniform() * acc;
          std::size_t j = static_cast<std::size_t>(std::upper_bound(cdf_.begin(), cdf_.end(), u) -
                                                   cdf_.begin());
          if (j >= cdf_.size()) j = cdf_.size() - 1;
          tag = j;
          Pose2 start = from;
          if (o.start_sigma_xy_m > 0 || o.start_sigma_theta_rad > 0) {
            std::normal_distribution<double> n(0.0, 1.0);
            const double dx = o.start_sigma_xy_m * n(r), dy = o.start_sigma_xy_m * n(r);
            const double dth = o.start_sigma_theta_rad * n(r);
            start = {from.x_m + dx, from.y_m + dy, wrapAngle(from.theta_rad + dth)};
          }
          return start.compose(seg.paths[j].poses.back());
        },
        [&](const Pose2&, const Pose2& pose, uint64_t tag, const MapView<Cell>& map) {
          double ll = 0;
          const SegmentPath& path = seg.paths[tag];
          const Pose2 start = startOf(pose, path);
          for (std::size_t k = 0; k < L; ++k)
            if (scored(k)) ll += scans[k]->logLikelihood(start.compose(path.poses[k]), map);
          return ll;
        },
        [&](const Pose2&, const Pose2& pose, uint64_t tag, MapUpdate<Cell>& update) {
          const SegmentPath& path = seg.paths[tag];
          const Pose2 start = startOf(pose, path);
          for (std::size_t k = 0; k < L; ++k)
            if (scored(k)) scans[k]->insert(start.compose(path.poses[k]), update);
        },
        deltas, rng);
  }

  const ParticleFilter<Cell>& filter() const { return pf_; }

  /// The (perturbed) start pose of a proposal: its end pose composed with the inverse of the
  /// path's last relative pose.
  static Pose2 startOf(const Pose2& end, const SegmentPath& path) {
    return end.compose(path.poses.back().between(Pose2{0, 0, 0}));
  }

 private:
  ParticleFilter<Cell> pf_;
  std::vector<double> cdf_;
};

}  // namespace dpmap
