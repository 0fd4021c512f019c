// dpslam run CONFIG.ini [--set SECTION.key=value]... [--out DIR]
//
// Reads a log, runs DP-SLAM over it (app/RunPasses.h: the calibration passes, the last pass,
// the loop closure) and writes the map, the trajectories and the statistics.

#include "app/CommandArgs.h"
#include "app/Commands.h"
#include "app/Config.h"
#include "app/FileUtil.h"
#include "app/Json.h"
#include "app/LogReader.h"
#include "app/MapWriters.h"
#include "app/ProcStatus.h"
#include "app/RunLimits.h"
#include "app/RunOutputs.h"
#include "app/RunPasses.h"
#include "app/RunSupport.h"
#include "app/Signals.h"
#include "app/SimplemapWriter.h"
#include "app/SimulateConfig.h"
#include "app/TrajectoryIO.h"
#include "app/UpdateSteps.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace dpslam {
namespace fs = std::filesystem;

namespace {

const char* kRunHelp =
    R"(usage: dpslam run CONFIG.ini [--set SECTION.key=value]... [--out DIR]

Runs DP-SLAM on the log named in CONFIG.ini and writes, in the output folder:
  trajectory.tum           best final particle's whole path (through its ancestry); with
                           [loop_closure] enabled, that path with its loops closed
  trajectory_filtered.tum  best particle at each step, as it was then
  map.png, map_path.png    final map of the best particle; map_path.png adds trajectory.tum
                           (red) and the odometry the filter was given (blue: scan-matched
                           with [input] scan_matching = icp)
  map.gridmap.gz           MRPT COccupancyGridMap2D
  map.simplemap            MRPT CSimpleMap: one keyframe per filter step, at its pose in
                           trajectory.tum, with the step's observations as read from the log
                           (for simplemap-viewer, pf-localization, observations2map)
  map.pgm, map.yaml        ROS map_server map
  map.bt                   OctoMap of the map, cells extruded to [output] octomap_height_m
  stats.csv                per step: phase times, ESS, tree nodes, map entries, memory
  summary.json             totals, timings, peak memory, counts, seed
  config.ini               the effective configuration

options:
  --set SECTION.key=value  override one config value (repeatable)
  --out DIR                output folder (overrides [output] dir)
  --help                   this text

Config sections: [input] [filter] [motion] [sensor] [loop_closure] [output] [limits], and for
[filter] mode = hierarchical [hierarchy] [high_sensor]; see config/default.ini, which
documents every key. Relative paths in [input] are relative to the config file's folder.
)";

/// The map files, all refused together when the map cannot be exported.
const char* const kMapFiles[] = {"map.png", "map_path.png", "map.gridmap.gz", "map.simplemap",
                                 "map.pgm", "map.yaml",     "map.bt"};

/// Writes the outputs of the steps done into `out_dir` (each through a temporary file, small
/// per-step outputs first, then the maps) and fills the summary. A map output that a limit
/// refuses is left out and named in the summary's "outputs_not_written" with the reason;
/// returns those outputs' names and the first reason, or empty strings if none was refused.
/// `run_log` holds the steps the filter processed (the log itself without [filter]
/// update_min_*).
std::pair<std::string, std::string> writeOutputs(
    const RunSettings& s, const Log& log, const RunOutput& r, int signal, const MapBounds& bounds,
    StreamingOutputFile& stats, const std::string& out_dir, Json& summary, const Log& run_log) {
  const auto out = [&](const char* name) { return (fs::path(out_dir) / name).string(); };
  const std::size_t done = r.steps_done;
  stats.commit();
  StopSignals::removeOnAbort("");
  writeTum(out("trajectory_filtered.tum"), r.filtered);
  std::vector<std::pair<std::string, std::string>> not_written;
  if (done > 0) {
    writeTum(out("trajectory.tum"), r.smoothed);
    // Each export frees its buffers when written: each is checked against the memory in use
    // before the first.
    const double rss_mb = residentMegabytes();
    if (!r.export_refused.empty()) {
      for (const char* f : kMapFiles) not_written.emplace_back(f, r.export_refused);
    } else {
      const dpmap::Pose2 start = runStartPose(s, log);
      const std::vector<dpmap::Pose2> path_poses = posesOf(r.smoothed);
      std::vector<dpmap::Pose2> odom_poses;
      for (std::size_t i = 0; i < done; ++i)
        odom_poses.push_back(
            start.compose(log.steps.front().odometry.between(log.steps[i].odometry)));
      writeMapPng(out("map.png"), r.grid);
      writeMapWithPathPng(out("map_path.png"), r.grid, path_poses, &odom_poses);
      writeGridmapGz(out("map.gridmap.gz"), r.grid);
      // The filter's steps as MRPT keyframes; a virtual sonar is not the log's, so it stays out.
      writeSimplemap(out("map.simplemap"), run_log, r.smoothed, s.virtual_sonar.count == 0);
      writePgmYaml(out("map.pgm"), out("map.yaml"), r.grid);
      const auto occupied = std::count_if(r.grid.p_occupied.begin(), r.grid.p_occupied.end(),
                                          [](float p) { return p >= kOccupiedThreshold; });
      const std::string why =
          octomapMemoryProblem(static_cast<std::size_t>(occupied), r.grid.resolution_m,
                               s.octomap_height_m, s.limits, rss_mb);
      if (why.empty())
        writeOctomapBt(out("map.bt"), r.grid, s.octomap_height_m);
      else
        not_written.emplace_back("map.bt", out("map.bt") + ": " + why);
    }
  }

  const bool completed = done == log.steps.size() && not_written.empty();
  summary.set("completed", completed);
  summary.set("status", completed     ? "completed"
                        : signal != 0 ? "interrupted"
                                      : "stopped at a limit");
  if (signal != 0) summary.set("signal", StopSignals::name(signal));
  if (!completed && signal == 0)
    summary.set("error", !r.stop_reason.empty() ? r.stop_reason : not_written.front().second);
  std::pair<std::string, std::string> refused;
  if (!not_written.empty()) {
    Json nw = Json::object();
    for (const auto& [file, why] : not_written) {
      nw.set(file, why);
      refused.first += (refused.first.empty() ? "" : ", ") + file;
    }
    summary.set("outputs_not_written", nw);
    refused.second = not_written.front().second;
  }
  if (!log.steps.empty()) {
    const dpmap::Pose2 first = runStartPose(s, log);
    summary.set("initial_pose", Json::array({first.x_m, first.y_m, first.theta_rad}));
  }
  summary.set("initial_pose_from",
              s.initial_pose_from_odometry ? "the log's first odometry" : "[filter] initial_pose");
  summary.set("mode", s.mode);
  summary.set("steps", log.steps.size());
  summary.set("steps_completed", done);
  summary.set("particles", s.filter.particles);
  summary.set("proposals_per_particle", s.filter.proposals_per_particle);
  summary.set("prescore_keep", s.filter.prescore_keep);
  summary.set("proposal_selection", selectionName(s.filter.selection));
  summary.set("sensor_model", sensorModelName(s.sensor_model));
  summary.set("sensor", s.sensor);
  summary.set("resolution_m", s.sensor_opts.resolution_m);
  summary.set("seed", s.seed);
  summary.set("threads", s.filter.threads);
  summary.set("wall_time_s", r.wall_s);
  summary.set("cpu_time_s", r.cpu_s);
  summary.set("time_per_step_s", done > 0 ? r.wall_s / static_cast<double>(done) : 0.0);
  summary.set("peak_rss_mb", peakResidentMegabytes());
  summary.set("resampling_steps", r.counters.resampled);
  for (std::size_t i = 0; i < r.summary.keys().size(); ++i)
    summary.set(r.summary.keys()[i], r.summary.values()[i]);
  if (!r.smoothed.empty()) {
    const dpmap::Pose2& last = r.smoothed.back().pose;
    summary.set("final_pose", Json::array({last.x_m, last.y_m, last.theta_rad}));
  }
  Json input = Json::object();
  input.set("log", s.log_path);
  input.set("format", log.format);
  input.set("entries", log.stats.entries);
  input.set("max_range_readings", log.stats.max_range_readings);
  input.set("empty_frames", log.stats.empty_frames);
  input.set("skipped_entries", log.stats.skipped_entries);
  input.set("no_return_beams", r.counters.no_return_beams);
  input.set("beyond_range_limit", r.counters.beyond_range_limit);
  input.set("beams", r.counters.beams);
  summary.set("input", input);
  Json limits = Json::object();
  limits.set("max_range_m", s.limits.max_range_m);
  limits.set("max_odometry_jump_m", s.limits.max_odometry_jump_m);
  limits.set("max_map_cells", s.limits.max_map_cells);
  limits.set("max_memory_mb", s.limits.max_memory_mb);
  limits.set("map_cells", bounds.box().cells());
  summary.set("limits", limits);
  if (r.counters.beyond_range_limit > 0)
    std::fprintf(stderr,
                 "dpslam run: warning: %zu readings beyond [limits] max_range_m = %g m were "
                 "treated as no return\n",
                 r.counters.beyond_range_limit, s.limits.max_range_m);
  return refused;
}

}  // namespace

int runCommand(const Args& args) {
  const ConfigCommandArgs a = parseConfigCommandArgs(args, "run", kRunHelp);
  Config cfg = Config::fromFile(a.config);
  for (const auto& o : a.overrides) cfg.applyOverride(o);
  RunSetup setup = validateRunConfig(cfg, a.config);
  RunSettings& s = setup.settings;
  if (!a.out.empty()) s.out_dir = a.out;

  requireLogFile(s);  // an error naming the config key, not only the path
  Log log = readLog(s.log_path, s.format, logReadOptions(s));
  applyVirtualSonar(s, log);          // [input] virtual_sonar: sonar readings from the laser
  resolveSensor(s, log);              // "auto" -> sonar or laser; checks the log has that data
  checkOdometryJumps(log, s.limits);  // on the wheel odometry, before any scan matching
  const ScanMatchStats matched = !s.scan_matching           ? ScanMatchStats{}
                                 : s.scan_match_mixture > 0 ? addMatchedOdometry(log, s.scan_match)
                                                            : scanMatchOdometry(log, s.scan_match);

  // With [filter] update_min_*, the filter runs on the steps after which the robot moved; the
  // others follow the odometry (app/UpdateSteps.h).
  const std::vector<std::size_t> selected = selectUpdateSteps(log, s.updates);
  const bool every_step = selected.size() == log.steps.size();
  Log selected_log;
  if (!every_step) selected_log = takeSteps(log, selected);
  Log& run_log = every_step ? log : selected_log;

  // From here on a stop signal ends the run between two steps, keeping what was completed.
  const StopSignals signals;
  Json summary = Json::object();
  summary.set("completed", false);
  summary.set("status", "running");
  summary.set("config", a.config);
  if (s.scan_matching) {
    Json sm = Json::object();
    sm.set("method", s.scan_match_mixture > 0 ? "mixture" : "icp");
    if (s.scan_match_mixture > 0) sm.set("mixture_fraction", s.scan_match_mixture);
    sm.set("refined_steps", matched.refined);
    sm.set("degenerate_steps", matched.degenerate);
    sm.set("rejected_steps", matched.rejected);
    sm.set("skipped_steps", matched.skipped);
    summary.set("scan_matching", sm);
  }
  beginRunOutputs(s.out_dir, summary, cfg.effectiveIni());
  // The map bounds cover the finer of the two levels' grids.
  MapBounds bounds(s.limits.max_map_cells,
                   std::min(s.sensor_opts.resolution_m, s.high_sensor_opts.resolution_m));
  Progress progress(run_log.steps.size(), s.progress);
  RunOutput r;
  std::pair<std::string, std::string> refused;  // outputs a limit refused, and why
  try {
    // stats.csv grows by a row per step: streamed to its temporary, renamed with the others.
    StreamingOutputFile stats((fs::path(s.out_dir) / "stats.csv").string());
    StopSignals::removeOnAbort(stats.tempPath());
    r = runPasses(s, *setup.motion, run_log, bounds, progress,
                  [&](const std::string& text) { stats.write(text); });
    r.summary.set("filter_steps", r.steps_done);
    r.summary.set("update_min_travel_m", s.updates.min_travel_m);
    r.summary.set("update_min_rotation_rad", s.updates.min_rotation_rad);
    if (!every_step) {  // poses at every step of the log
      const std::size_t covered =
          r.steps_done < selected.size() ? selected[r.steps_done] : log.steps.size();
      r.filtered = fillSkippedSteps(log, selected, r.filtered, covered);
      r.smoothed = fillSkippedSteps(log, selected, r.smoothed, covered);
      r.steps_done = covered;
    }
    const int signal = r.stop_reason == "signal" ? StopSignals::received() : 0;
    refused = writeOutputs(s, log, r, signal, bounds, stats, s.out_dir, summary, run_log);
    writeFileAtomic((fs::path(s.out_dir) / "summary.json").string(), summary.dump());
  } catch (const std::exception& e) {
    StopSignals::removeOnAbort("");
    // An output could not be written (disk full, folder gone): summary.json must not claim
    // success. It said "running" since beginRunOutputs; say why it failed if the disk lets us.
    summary.set("completed", false);
    summary.set("status", "failed");
    if (!summary.find("error")) summary.set("error", e.what());
    // The log's steps the filter finished before the failure (a failure mid-run leaves r as
    // it was: the progress counts the filter's steps).
    std::size_t done = r.steps_done;
    if (done == 0 && progress.done() > 0)
      done = every_step ? progress.done() : selected[progress.done() - 1] + 1;
    summary.set("steps_completed", done);
    try {
      writeFileAtomic((fs::path(s.out_dir) / "summary.json").string(), summary.dump());
    } catch (const std::exception&) {
    }
    throw;
  }
  const std::string done =
      std::to_string(r.steps_done) + " of " + std::to_string(log.steps.size()) + " steps";
  const std::string not_written = refused.first.empty() ? "" : "; not written: " + refused.first;
  const int signal = r.stop_reason == "signal" ? StopSignals::received() : 0;
  if (signal != 0) {
    std::fprintf(stderr,
                 "dpslam run: interrupted by %s after %s; their results are in %s, marked "
                 "\"completed\": false in summary.json%s\n",
                 StopSignals::name(signal), done.c_str(), s.out_dir.c_str(), not_written.c_str());
    return StopSignals::exitCode(signal);
  }
  if (!r.stop_reason.empty())
    throw UserError(r.stop_reason + "; stopped after " + done + ", their results are in " +
                    s.out_dir + " (summary.json: \"completed\": false)" + not_written);
  if (!refused.first.empty())
    throw UserError(refused.second + "; not written: " + refused.first + "; the other outputs (" +
                    done + ") are in " + s.out_dir + " (summary.json: \"completed\": false)");
  std::fprintf(stderr, "dpslam run: %zu steps, %zu particles, %.2f s, peak %.1f MB -> %s\n",
               log.steps.size(), s.filter.particles, r.wall_s, peakResidentMegabytes(),
               s.out_dir.c_str());
  return 0;
}

}  // namespace dpslam
