#include "app/RunPasses.h"

#include "app/CalibrationPasses.h"
#include "app/ProcStatus.h"
#include "app/RunLimits.h"
#include "app/Signals.h"
#include "models/OdometryErrorModel.h"
#include "models/PathLoopClosure.h"
#include "models/SensorModels.h"
#include "models/SonarConeModel.h"

#include <algorithm>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace dpslam {

namespace {

/// Each step's readings with an echo, as points in the robot frame.
using ScanPoints = std::vector<std::vector<Eigen::Vector2f>>;
ScanPoints scanPoints(const Log& log, const RunSettings& s) {
  ScanPoints points(log.steps.size());
  RunCounters unused;
  for (std::size_t t = 0; t < log.steps.size(); ++t)
    for (const models::RangeBeam& b : toScan(log.steps[t], s, unused).beams)
      if (!b.no_return) {
        const dpmap::Pose2 end = b.origin.compose({b.range_m, 0, 0});
        points[t].emplace_back(static_cast<float>(end.x_m), static_cast<float>(end.y_m));
      }
  return points;
}

/// `s` with one particle and one proposal in flat mode: the map written along a given path.
RunSettings singleParticle(const RunSettings& s) {
  RunSettings one = s;
  one.filter.particles = 1;
  one.filter.proposals_per_particle = 1;
  one.filter.prescore_keep = 0;
  one.mode = "flat";
  one.sensor_opts.cone.arc_posterior = true;
  one.scan_match_mixture = 0;  // the path is given: no proposal follows the scan match
  return one;
}

Json loopClosureSummary(const models::PathLoopClosureResult& closed) {
  Json lc = Json::object();
  lc.set("keyframes", closed.keyframes);
  lc.set("matches_tried", closed.matches_tried);
  lc.set("closures_accepted", closed.closures_accepted);
  lc.set("closures_dropped", closed.closures_dropped);
  lc.set("closures_unconfirmed", closed.closures_unconfirmed);
  lc.set("rectilinear_walls", closed.rectilinear_used);
  lc.set("rectilinear_keyframes", closed.rectilinear_keyframes);
  lc.set("rectilinear_share", closed.rectilinear_share);
  lc.set("rectilinear_axis_rad", closed.rectilinear_axis_rad);
  lc.set("applied", closed.closures_accepted > closed.closures_dropped || closed.rectilinear_used);
  return lc;
}

template <class Cell>
RunOutput runMode(const RunSettings& s, const Log& log, const dpmap::MotionModel& motion,
                  const SensorFactory<Cell>& make_sensor, MapBounds& bounds, Progress& progress,
                  const std::function<void(const std::string&)>& write_stats) {
  const double no_return_trace_m =
      SensorSettings::of(s.sensor_model, 0.0, s.sensor_opts.penetration.no_return_trace_m,
                         s.sensor_opts.cone.no_return_free_m);
  // The memory check keeps room for one more step (as much as the most a step took so far)
  // and for the map export, so that a run stopped at the limit can still write its map.
  double rss_mb = residentMegabytes(), step_growth_mb = 0;
  RunHooks hooks;
  hooks.before_step = [&](std::size_t t, const std::vector<dpmap::Particle>& particles,
                          const dpmap::Pose2& u, const models::RangeScanData& scan) {
    if (StopSignals::received() != 0) return std::string("signal");
    const std::string at = log.path + ": step " + std::to_string(log.sourceStep(t)) + ": ";
    const double limit_mb = s.limits.max_memory_mb;
    if (rss_mb > limit_mb)
      return at + "the run uses " + megabytes(rss_mb) +
             ", more than [limits] max_memory_mb = " + megabytes(limit_mb);
    const double export_mb = exportMemoryMb(bounds, s.export_resolution_m);
    if (rss_mb + step_growth_mb + export_mb > limit_mb)
      return at + "the run uses " + megabytes(rss_mb) + ";" +
             (step_growth_mb > 0 ? " one more step (up to " + megabytes(step_growth_mb) +
                                       ", the most a step took so far) and"
                                 : "") +
             " the map export (" + megabytes(export_mb) +
             ") would take it over [limits] max_memory_mb = " + megabytes(limit_mb);
    const double reach_m = scanReach(scan, no_return_trace_m);
    const std::string why = bounds.checkStep(particles, u, reach_m);
    bounds.beginStep(reach_m);  // the motion model's proposals are checked against it too
    return why.empty() ? why : at + why;
  };
  hooks.on_step = [&](std::size_t done) {
    const double now_mb = residentMegabytes();
    // The first step's growth includes the filter's own set-up: not a step's.
    if (done > 1) step_growth_mb = std::max(step_growth_mb, now_mb - rss_mb);
    rss_mb = now_mb;
    progress.update(done);
  };
  hooks.before_export = [&] {
    return exportMemoryProblem(bounds, s.export_resolution_m, s.limits, residentMegabytes());
  };
  hooks.write_stats = write_stats;
  const SensorFactory<Cell> bounded = [&](const models::RangeScanData& scan, bool high) {
    return std::unique_ptr<dpmap::SensorModel<Cell>>(
        std::make_unique<BoundedSensorModel<Cell>>(make_sensor(scan, high), bounds));
  };
  const BoundedMotionModel bounded_motion(motion, bounds);
  RunOutput r = s.mode == "hierarchical"
                    ? runHierarchical<Cell>(s, log, bounded_motion, bounded, hooks)
                    : runFlat<Cell>(s, log, bounded_motion, bounded, hooks);
  progress.finish();
  return r;
}

/// One run of the filter over `pass_log` with the settings `ps` and the motion model
/// `motion`, its stats rows to `write_stats`.
RunOutput runFilterPass(const RunSettings& ps, const dpmap::MotionModel& motion,
                        const Log& pass_log, MapBounds& bounds, Progress& progress,
                        const std::function<void(const std::string&)>& write_stats) {
  RunOutput out;
  if (ps.sensor_model == SensorModelKind::kThesisBinary) {
    out = runMode<dpmap::BinaryCell>(
        ps, pass_log, motion,
        [&](const models::RangeScanData& scan,
            bool high) -> std::unique_ptr<dpmap::SensorModel<dpmap::BinaryCell>> {
          return std::make_unique<models::ThesisBinarySonarModel>(
              high ? ps.high_sensor_opts.thesis : ps.sensor_opts.thesis, scan);
        },
        bounds, progress, write_stats);
  } else {
    out = runMode<dpmap::PenetrationCell>(
        ps, pass_log, motion,
        [&](const models::RangeScanData& scan,
            bool high) -> std::unique_ptr<dpmap::SensorModel<dpmap::PenetrationCell>> {
          if (ps.sensor_model == SensorModelKind::kSonarCone)
            return std::make_unique<models::SonarConeModel>(
                high ? ps.high_sensor_opts.cone : ps.sensor_opts.cone, scan);
          return std::make_unique<models::PenetrationModel>(
              high ? ps.high_sensor_opts.penetration : ps.sensor_opts.penetration, scan);
        },
        bounds, progress, write_stats);
  }
  return out;
}

/// `path` with its loops closed (PathLoopClosure) by the steps' readings `points`
/// (scanPoints), or as it is if none holds.
std::vector<StampedPose> closedPath(const RunSettings& s, const ScanPoints& points,
                                    const std::vector<StampedPose>& path) {
  const models::PathLoopClosureResult closed =
      models::closeLoops(posesOf(path), points, s.loop_closure_opts);
  std::vector<StampedPose> out = path;
  for (std::size_t i = 0; i < out.size() && i < closed.poses.size(); ++i)
    out[i].pose = closed.poses[i];
  return out;
}

/// [loop_closure]: the path straightened by its matched multiscans, and the map written again
/// along it (or along the filter's path, if no closure held) by one particle that follows it
/// exactly, each reading's arc shared by the cells' posteriors (SonarConeOptions::
/// arc_posterior). `r` is the last pass, over all of `run_log`; `run_log`'s odometry is left
/// on the path. `points`: the steps' readings (scanPoints).
void closeLoopsAndRemap(const RunSettings& s, const ScanPoints& points, Log& run_log,
                        MapBounds& bounds, RunOutput& r) {
  const models::PathLoopClosureResult closed =
      models::closeLoops(posesOf(r.smoothed), points, s.loop_closure_opts);
  setOdometryPoses(run_log, closed.poses);
  Progress map_progress(run_log.steps.size(), s.progress);
  const models::OdometryErrorModel exact(models::OdometryErrorOptions{0, 0, 0, 0, 0, 0});
  RunOutput mapped = runFilterPass(singleParticle(s), exact, run_log, bounds, map_progress,
                                   [](const std::string&) {});
  if (mapped.steps_done == run_log.steps.size()) {
    r.smoothed = std::move(mapped.smoothed);
    r.grid = std::move(mapped.grid);
    r.export_refused = std::move(mapped.export_refused);
    r.wall_s += mapped.wall_s;
    r.cpu_s += mapped.cpu_s;
  }
  r.summary.set("loop_closure", loopClosureSummary(closed));
}

}  // namespace

RunOutput runPasses(const RunSettings& s, const dpmap::MotionModel& motion, Log& run_log,
                    MapBounds& bounds, Progress& progress,
                    const std::function<void(const std::string&)>& write_stats) {
  RunOutput r;
  // [filter] calibration_passes: the runs before the last fit the odometry's systematic
  // errors to their paths; the last runs on the odometry corrected by the fit.
  const std::vector<dpmap::Pose2> raw_odometry = odometryPoses(run_log);
  models::OdometryBias bias;
  std::size_t passes_run = 0;
  bool stopped = false;
  double earlier_wall_s = 0, earlier_cpu_s = 0;  // the passes before the result's
  // The readings the loop closure matches: the log's, whatever odometry a pass runs on.
  const ScanPoints points = s.loop_closure ? scanPoints(run_log, s) : ScanPoints{};
  while (!stopped && passes_run + 1 < s.calibration_passes) {
    Progress first_progress(run_log.steps.size(), s.progress);
    std::vector<std::string> rows;  // stats.csv's, if this pass turns out to be the result
    RunOutput pass = runFilterPass(s, motion, run_log, bounds, first_progress,
                                   [&](const std::string& row) { rows.push_back(row); });
    ++passes_run;
    stopped = pass.steps_done < run_log.steps.size();
    if (stopped) {  // a signal or a limit: this pass is the result
      for (const std::string& row : rows) write_stats(row);
      r = std::move(pass);
    } else {
      earlier_wall_s += pass.wall_s;
      earlier_cpu_s += pass.cpu_s;
      bias = fitToPath(run_log, raw_odometry,
                       s.loop_closure ? closedPath(s, points, pass.smoothed) : pass.smoothed);
      setOdometryPoses(run_log, models::correctedOdometry(raw_odometry, bias));
    }
  }
  if (!stopped) {
    r = runFilterPass(s, motion, run_log, bounds, progress, write_stats);
    ++passes_run;
  }
  if (!stopped && s.loop_closure && r.steps_done == run_log.steps.size())
    closeLoopsAndRemap(s, points, run_log, bounds, r);
  setOdometryPoses(run_log, raw_odometry);  // the outputs show the odometry as read
  r.wall_s += earlier_wall_s;               // the run's time is every pass's
  r.cpu_s += earlier_cpu_s;
  Json calibration = Json::object();
  calibration.set("passes", passes_run);
  calibration.set("rot_per_rad", bias.rot_per_rad);
  calibration.set("drift_rad_per_m", bias.drift_rad_per_m);
  r.summary.set("odometry_calibration", calibration);
  return r;
}

}  // namespace dpslam
