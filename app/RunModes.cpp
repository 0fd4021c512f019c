#include "app/RunModes.h"

#include "app/ProcStatus.h"
#include "app/RunLimits.h"
#include "dpmap/Hierarchy.h"
#include "dpmap/ParticleFilter.h"
#include "models/MixtureMotionModel.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <future>
#include <optional>
#include <string>

namespace dpslam {

namespace {

using Clock = std::chrono::steady_clock;

/// The length over which a cell's stopping probability is exported: the cell for a laser; for
/// the sonar cone model the sonar's own resolution, two sigmas, since its stops spread over
/// that depth (a wall one cell thick holds a share of each reading's stop, not all of it).
double exportStopLength(const RunSettings& s, const SensorSettings& sensor) {
  return s.sensor_model == SensorModelKind::kSonarCone
             ? std::max(sensor.resolution_m, 2 * sensor.cone.sigma_m)
             : sensor.resolution_m;
}

template <class Cell>
GridExport exportMap(const dpmap::DPMap<Cell>& map, dpmap::NodeId node, double res,
                     double export_res, double stop_length_m);

template <>
GridExport exportMap(const dpmap::DPMap<dpmap::BinaryCell>& map, dpmap::NodeId node, double res,
                     double export_res, double) {
  return exportGrid(map, res, export_res, [&](dpmap::CellIndex c) -> float {
    const dpmap::BinaryCell* v = map.read(node, c);
    return v ? (v->occupied() ? 1.0f : 0.0f) : -1.0f;
  });
}

template <>
GridExport exportMap(const dpmap::DPMap<dpmap::PenetrationCell>& map, dpmap::NodeId node,
                     double res, double export_res, double stop_length_m) {
  return exportGrid(map, res, export_res, [&](dpmap::CellIndex c) -> float {
    const dpmap::PenetrationCell* v = map.read(node, c);
    if (!v || v->d_m <= 0) return -1.0f;
    // Probability that a beam crossing stop_length_m of the cell's kind stops there:
    // 1 - exp(-length * h / d) (the whole cell for a laser).
    return static_cast<float>(1.0 - std::exp(-stop_length_m * v->h / v->d_m));
  });
}

const char* kStatsHeader =
    "step,timestamp_s,predict_s,weight_s,resample_s,write_s,prune_s,step_s,ess,resampled,"
    "tree_nodes,map_entries,rss_mb,level,likelihood_power,common_ancestor_age\n";

std::string statsRow(std::size_t step, double t_s, const dpmap::StepStats& st, const char* level) {
  const double step_s = st.predict_s + st.weight_s + st.resample_s + st.write_s + st.prune_s;
  char line[360];
  std::snprintf(line, sizeof line,
                "%zu,%.9f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%d,%zu,%zu,%.1f,%s,%.6g,%llu\n", step,
                t_s, st.predict_s, st.weight_s, st.resample_s, st.write_s, st.prune_s, step_s,
                st.ess, st.resampled ? 1 : 0, st.tree_nodes, st.map_entries, residentMegabytes(),
                level, st.likelihood_power,
                static_cast<unsigned long long>(st.common_ancestor_age));
  return line;
}

/// The odometry increment of step t in the robot frame (zero for the first step).
dpmap::Pose2 increment(const Log& log, std::size_t t) {
  return t == 0 ? dpmap::Pose2{0, 0, 0} : log.steps[t - 1].odometry.between(log.steps[t].odometry);
}

/// The matched increment of step t ([input] scan_matching = mixture), or none.
std::optional<dpmap::Pose2> matchedIncrement(const RunSettings& s, const Log& log, std::size_t t) {
  if (s.scan_match_mixture <= 0 || t == 0 || !log.steps[t - 1].matched_odometry ||
      !log.steps[t].matched_odometry)
    return std::nullopt;
  return log.steps[t - 1].matched_odometry->between(*log.steps[t].matched_odometry);
}

/// Step t's motion model: `motion`, or with [input] scan_matching = mixture the mixture of it
/// round the odometry and round the scan-matched increment.
std::optional<models::MixtureMotionModel> mixtureAt(const RunSettings& s, const Log& log,
                                                    std::size_t t,
                                                    const dpmap::MotionModel& motion) {
  const std::optional<dpmap::Pose2> v = matchedIncrement(s, log, t);
  if (!v) return std::nullopt;
  return models::MixtureMotionModel(motion, *v, s.scan_match_mixture);
}

/// Runs one filter step; a failure inside it becomes a UserError naming the log and the step.
/// A refused step (StepRefused, thrown before the filter changed) stays a StepRefused.
template <class F>
dpmap::StepStats guardedStep(const Log& log, std::size_t t, F&& f) {
  try {
    return f();
  } catch (const StepRefused& e) {
    throw StepRefused(log.path + ": step " + std::to_string(log.sourceStep(t)) + ": " + e.what());
  } catch (const std::exception& e) {
    throw UserError(log.path + ": step " + std::to_string(log.sourceStep(t)) + ": " + e.what());
  }
}

double cpuSeconds(std::clock_t since) {
  return static_cast<double>(std::clock() - since) / CLOCKS_PER_SEC;
}

}  // namespace

dpmap::Pose2 runStartPose(const RunSettings& s, const Log& log) {
  return s.initial_pose_from_odometry ? log.steps.front().odometry : s.initial_pose;
}

template <class Cell>
RunOutput runFlat(const RunSettings& s, const Log& log, const dpmap::MotionModel& motion,
                  const SensorFactory<Cell>& make_sensor, const RunHooks& hooks) {
  const auto t_start = Clock::now();
  const std::clock_t cpu_start = std::clock();
  RunOutput out;
  dpmap::Rng rng(s.seed);
  dpmap::ParticleFilter<Cell> pf(s.filter, runStartPose(s, log));
  hooks.write_stats(kStatsHeader);
  out.filtered.reserve(log.steps.size());
  for (std::size_t t = 0; t < log.steps.size(); ++t) {
    const LogStep& step = log.steps[t];
    const dpmap::Pose2 u = increment(log, t);
    const models::RangeScanData scan = toScan(step, s, out.counters);
    // Stops happen between steps, where the filter is whole.
    out.stop_reason = hooks.before_step(t, pf.particles(), u, scan);
    if (!out.stop_reason.empty()) break;
    const auto sensor = make_sensor(scan, false);
    const auto mixture = mixtureAt(s, log, t, motion);
    const dpmap::MotionModel& step_motion = mixture ? *mixture : motion;
    dpmap::StepStats st;
    try {
      st = guardedStep(log, t, [&] { return pf.processStep(u, step_motion, *sensor, rng); });
    } catch (const StepRefused& e) {  // the filter is as it was after the last step
      out.stop_reason = e.what();
      break;
    }
    out.filtered.push_back({step.timestamp_s, pf.particles()[pf.bestParticle()].pose});
    hooks.write_stats(statsRow(log.sourceStep(t), step.timestamp_s, st, "flat"));
    out.counters.resampled += st.resampled ? 1 : 0;
    out.steps_done = t + 1;
    hooks.on_step(t + 1);
  }
  out.wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  out.cpu_s = cpuSeconds(cpu_start);

  // The smoothed answer: the best final particle's whole path through its ancestry.
  const std::size_t best = pf.bestParticle();
  for (const auto& pp : pf.path(best))
    if (pp.generation >= 1 && pp.generation <= out.steps_done)
      out.smoothed.push_back({log.steps[pp.generation - 1].timestamp_s, pp.pose});
  if (out.steps_done > 0 && hooks.before_export) out.export_refused = hooks.before_export();
  if (out.steps_done > 0 && out.export_refused.empty())
    out.grid = exportMap(pf.map(), pf.particles()[best].node, s.sensor_opts.resolution_m,
                         s.export_resolution_m, exportStopLength(s, s.sensor_opts));
  out.summary.set("final_tree_nodes", pf.map().tree().size());
  out.summary.set("final_map_entries", pf.map().entryCount());
  return out;
}

template <class Cell>
RunOutput runHierarchical(const RunSettings& s, const Log& log, const dpmap::MotionModel& motion,
                          const SensorFactory<Cell>& make_sensor, const RunHooks& hooks) {
  const auto t_start = Clock::now();
  const std::clock_t cpu_start = std::clock();
  RunOutput out;
  const std::size_t T = log.steps.size(), L = s.segment_steps;
  const std::size_t segments = (T + L - 1) / L;
  // One seed drives both levels: each segment's low-level filter and the high level draw from
  // their own streams, so running the levels concurrently does not change the result.
  const dpmap::Rng base(s.seed);
  dpmap::Rng high_rng = base.fork(0);
  const dpmap::Pose2 start = runStartPose(s, log);
  dpmap::HighLevelFilter<Cell> high(s.high_filter, start);

  // Per segment: the low level's summary, the scans (kept for the high level and for the
  // final path), and the low level's best pose at each step (segment frame).
  struct SegmentData {
    std::size_t first = 0;
    dpmap::SegmentSummary summary;
    std::vector<models::RangeScanData> scans;
    std::vector<dpmap::Pose2> low_best;
  };
  std::vector<SegmentData> segs(segments);
  std::vector<dpmap::Pose2> high_best_end(segments);  // best high-level pose after segment k
  std::string high_stats;  // one row per segment, written after the low level's
  hooks.write_stats(kStatsHeader);

  // The high level of segment k runs on its own thread while the low level does segment k+1.
  std::future<void> high_job;
  std::size_t high_resampled = 0;
  const auto runHigh = [&](std::size_t k) {
    SegmentData& d = segs[k];
    std::vector<std::unique_ptr<dpmap::SensorModel<Cell>>> models;
    std::vector<const dpmap::SensorModel<Cell>*> ptrs;
    for (const auto& scan : d.scans) {
      models.push_back(scan.beams.empty() ? nullptr : make_sensor(scan, true));
      ptrs.push_back(models.back().get());
    }
    dpmap::HighLevelOptions ho;
    ho.scan_stride = s.scan_stride;
    if (k > 0) {  // the first segment starts at the known initial pose
      ho.start_sigma_xy_m = s.high_start_sigma_xy_m;
      ho.start_sigma_theta_rad = s.high_start_sigma_theta_rad;
    }
    const std::size_t last = d.first + d.summary.steps() - 1;
    const dpmap::StepStats st =
        guardedStep(log, last, [&] { return high.processSegment(d.summary, ptrs, ho, high_rng); });
    const auto& hp = high.filter().particles();
    high_best_end[k] = hp[high.filter().bestParticle()].pose;
    high_resampled += st.resampled ? 1 : 0;
    high_stats += statsRow(log.sourceStep(last), log.steps[last].timestamp_s, st, "high");
  };

  // DP-SLAM 0.1.1 starts each segment's map with the previous segment's last scans, placed
  // relative to its end (the new origin) along one low-level path: here the path of the
  // highest low-level weight; right after a resampling (every step with K > 1 and the pool
  // selection) the weights are equal and that is the first particle, a draw from the low
  // level's posterior. 0.1.1's own choice, the best proposal of the segment's last step
  // (ParticleFilter::bestParticle), measured worse (Intel 0.135 against 0.065 m).
  const auto seed = [&](const SegmentData& prev, dpmap::ParticleFilter<Cell>& low) {
    const auto& paths = prev.summary.paths;
    const auto best =
        std::max_element(paths.begin(), paths.end(),
                         [](const auto& a, const auto& b) { return a.log_weight < b.log_weight; });
    if (best == paths.end()) return;
    const std::size_t n = best->poses.size();
    const dpmap::Pose2 end = best->poses.back();
    low.insertShared([&](dpmap::MapUpdate<Cell>& update) {
      for (std::size_t i = n - std::min(n, s.seed_steps); i < n; ++i)
        if (!prev.scans[i].beams.empty())
          make_sensor(prev.scans[i], false)->insert(end.between(best->poses[i]), update);
    });
  };

  std::size_t done_segments = 0;
  // The high level's particles as of its last finished segment (it may be running now).
  std::vector<dpmap::Particle> high_particles = high.filter().particles();
  for (std::size_t k = 0; k < segments && out.stop_reason.empty(); ++k) {
    SegmentData& d = segs[k];
    d.first = k * L;
    const std::size_t n = std::min(L, T - d.first);
    dpmap::Rng low_rng = base.fork(k + 1);
    dpmap::ParticleFilter<Cell> low(s.filter, dpmap::Pose2{0, 0, 0});
    if (k > 0 && s.seed_steps > 0) seed(segs[k - 1], low);
    d.scans.reserve(n);  // the sensor models keep references to the scans
    std::size_t i = 0;
    for (; i < n; ++i) {
      const std::size_t t = d.first + i;
      const LogStep& step = log.steps[t];
      const dpmap::Pose2 u = increment(log, t);
      models::RangeScanData scan = toScan(step, s, out.counters);
      out.stop_reason = hooks.before_step(t, high_particles, u, scan);
      if (!out.stop_reason.empty()) break;
      d.scans.push_back(std::move(scan));
      const auto sensor = make_sensor(d.scans.back(), false);
      // The first step of a segment moves from the previous segment's last pose (the origin).
      const auto mixture = mixtureAt(s, log, t, motion);
      const dpmap::MotionModel& step_motion = mixture ? *mixture : motion;
      dpmap::StepStats st;
      try {
        st = guardedStep(log, t, [&] { return low.processStep(u, step_motion, *sensor, low_rng); });
      } catch (const StepRefused& e) {  // the low level is as it was after the last step
        d.scans.pop_back();
        out.stop_reason = e.what();
        break;
      }
      d.low_best.push_back(low.particles()[low.bestParticle()].pose);
      hooks.write_stats(statsRow(log.sourceStep(t), step.timestamp_s, st, "low"));
      out.counters.resampled += st.resampled ? 1 : 0;
      out.steps_done = t + 1;
      hooks.on_step(t + 1);
    }
    if (i == 0) break;  // stopped before the segment's first step
    d.summary = dpmap::summarizeSegment(low, i);
    if (high_job.valid()) {
      high_job.get();  // segment k-1's high level
      high_particles = high.filter().particles();
    }
    high_job = std::async(std::launch::async, runHigh, k);
    done_segments = k + 1;
  }
  if (high_job.valid()) high_job.get();
  out.wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  out.cpu_s = cpuSeconds(cpu_start);

  // The smoothed path: the final best high-level particle's segments, each refined by the
  // low-level path it drew (the PathPoint's tag), composed onto the previous segment's end.
  const auto& hpf = high.filter();
  const std::size_t best = hpf.bestParticle();
  for (const auto& pp : hpf.path(best)) {
    if (pp.generation < 1 || pp.generation > done_segments) continue;
    const SegmentData& d = segs[pp.generation - 1];
    const dpmap::SegmentPath& sp = d.summary.paths.at(pp.tag);
    // The segment's (possibly perturbed) start, recovered from the node's end pose.
    const auto poses =
        dpmap::composeSegment(dpmap::HighLevelFilter<Cell>::startOf(pp.pose, sp), sp);
    for (std::size_t i = 0; i < poses.size(); ++i)
      out.smoothed.push_back({log.steps[d.first + i].timestamp_s, poses[i]});
  }
  // The filtered estimate: the best high-level pose at the segment's start composed with the
  // low level's best pose at the step.
  for (std::size_t k = 0; k < done_segments; ++k) {
    const dpmap::Pose2 origin = k == 0 ? start : high_best_end[k - 1];
    for (std::size_t i = 0; i < segs[k].low_best.size(); ++i)
      out.filtered.push_back(
          {log.steps[segs[k].first + i].timestamp_s, origin.compose(segs[k].low_best[i])});
  }
  if (out.steps_done > 0 && hooks.before_export) out.export_refused = hooks.before_export();
  if (out.steps_done > 0 && out.export_refused.empty())
    out.grid = exportMap(hpf.map(), hpf.particles()[best].node, s.high_sensor_opts.resolution_m,
                         s.export_resolution_m, exportStopLength(s, s.high_sensor_opts));
  hooks.write_stats(high_stats);
  out.summary.set("final_tree_nodes", hpf.map().tree().size());
  out.summary.set("final_map_entries", hpf.map().entryCount());
  out.summary.set("segments", done_segments);
  out.summary.set("segment_steps", L);
  out.summary.set("seed_steps", s.seed_steps);
  out.summary.set("high_level_particles", s.high_filter.particles);
  out.summary.set("high_level_proposals_per_particle", s.high_filter.proposals_per_particle);
  out.summary.set("high_level_proposal_selection", selectionName(s.high_filter.selection));
  out.summary.set("high_level_resampling_steps", high_resampled);
  return out;
}

template RunOutput runFlat<dpmap::BinaryCell>(const RunSettings&, const Log&,
                                              const dpmap::MotionModel&,
                                              const SensorFactory<dpmap::BinaryCell>&,
                                              const RunHooks&);
template RunOutput runFlat<dpmap::PenetrationCell>(const RunSettings&, const Log&,
                                                   const dpmap::MotionModel&,
                                                   const SensorFactory<dpmap::PenetrationCell>&,
                                                   const RunHooks&);
template RunOutput runHierarchical<dpmap::BinaryCell>(const RunSettings&, const Log&,
                                                      const dpmap::MotionModel&,
                                                      const SensorFactory<dpmap::BinaryCell>&,
                                                      const RunHooks&);
template RunOutput runHierarchical<dpmap::PenetrationCell>(
    const RunSettings&, const Log&, const dpmap::MotionModel&,
    const SensorFactory<dpmap::PenetrationCell>&, const RunHooks&);

}  // namespace dpslam
