// dpslam run CONFIG.ini [--set SECTION.key=value]... [--out DIR]
//
// Reads a log, runs DP-SLAM over it and writes the map, the trajectories and the statistics.
// The loop below is the whole job: for every step, turn the odometry into an increment, bind
// the step's scan to the sensor model and hand both to ParticleFilter::processStep.

#include "app/Commands.h"
#include "app/Config.h"
#include "app/FileUtil.h"
#include "app/Json.h"
#include "app/LogReader.h"
#include "app/MapWriters.h"
#include "app/RunOutputs.h"
#include "app/RunSupport.h"
#include "app/Signals.h"
#include "app/SimulateConfig.h"
#include "app/TrajectoryIO.h"
#include "dpmap/ParticleFilter.h"
#include "models/SensorModels.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

namespace dpslam {
namespace fs = std::filesystem;

namespace {

const char* kRunHelp =
    R"(usage: dpslam run CONFIG.ini [--set SECTION.key=value]... [--out DIR]

Runs DP-SLAM on the log named in CONFIG.ini and writes, in the output folder:
  trajectory.tum           best final particle's whole path (through its ancestry)
  trajectory_filtered.tum  best particle at each step, as it was then
  map.png, map_path.png    final map of the best particle (and with the path drawn)
  map.gridmap.gz           MRPT COccupancyGridMap2D
  map.pgm, map.yaml        ROS map_server map
  map.bt                   OctoMap of the map, cells extruded to [output] octomap_height_m
  stats.csv                per step: phase times, ESS, tree nodes, map entries, memory
  summary.json             totals, timings, peak memory, counts, seed
  config.ini               the effective configuration

options:
  --set SECTION.key=value  override one config value (repeatable)
  --out DIR                output folder (overrides [output] dir)
  --help                   this text

Config sections: [input] [filter] [motion] [sensor] [output]; see config/default.ini, which
documents every key. Relative paths in [input] are relative to the config file's folder.
)";

struct RunArgs {
  std::string config;
  std::vector<std::string> overrides;
  std::string out;
};

RunArgs parseArgs(const Args& args) {
  RunArgs r;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kRunHelp, stdout);
      std::exit(0);
    } else if (a == "--set") {
      if (i + 1 >= args.size()) throw UserError("--set needs SECTION.key=value");
      r.overrides.push_back(args[++i]);
    } else if (a.rfind("--set=", 0) == 0) {
      r.overrides.push_back(a.substr(6));
    } else if (a == "--out") {
      if (i + 1 >= args.size()) throw UserError("--out needs a folder");
      r.out = args[++i];
    } else if (a.rfind("--", 0) == 0) {
      throw UserError("unknown option '" + a + "' (see dpslam run --help)");
    } else if (r.config.empty()) {
      r.config = a;
    } else {
      throw UserError("unexpected argument '" + a + "' (one CONFIG.ini expected)");
    }
  }
  if (r.config.empty()) throw UserError("missing CONFIG.ini (see dpslam run --help)");
  return r;
}

template <class Cell>
GridExport exportMap(const dpmap::DPMap<Cell>& map, dpmap::NodeId node, double res,
                     double export_res);

template <>
GridExport exportMap(const dpmap::DPMap<dpmap::BinaryCell>& map, dpmap::NodeId node, double res,
                     double export_res) {
  return exportGrid(map, res, export_res, [&](dpmap::CellIndex c) -> float {
    const dpmap::BinaryCell* v = map.read(node, c);
    return v ? (v->occupied() ? 1.0f : 0.0f) : -1.0f;
  });
}

template <>
GridExport exportMap(const dpmap::DPMap<dpmap::PenetrationCell>& map, dpmap::NodeId node,
                     double res, double export_res) {
  return exportGrid(map, res, export_res, [&](dpmap::CellIndex c) -> float {
    const dpmap::PenetrationCell* v = map.read(node, c);
    if (!v || v->d_m <= 0) return -1.0f;
    // Probability that a beam crossing the whole cell stops in it: 1 - exp(-res * h / d).
    return static_cast<float>(1.0 - std::exp(-res * v->h / v->d_m));
  });
}

/// How the loop ended. A stop (signal, limit) leaves a consistent filter: every output is
/// written for the steps completed.
struct RunOutcome {
  double wall_s = 0;
  std::size_t steps_done = 0;
  int signal = 0;            ///< the stop signal received, or 0
  std::string stop_message;  ///< why a limit stopped the run, or empty
};

template <class Cell, class MakeSensor>
RunOutcome runFilter(const RunSettings& s, const Log& log, const dpmap::MotionModel& motion,
                     MakeSensor&& make_sensor, const std::string& out_dir, Json& summary) {
  using Clock = std::chrono::steady_clock;
  const auto t_start = Clock::now();
  const std::clock_t cpu_start = std::clock();
  dpmap::Rng rng(s.seed);
  const dpmap::Pose2 start =
      s.initial_pose_from_odometry ? log.steps.front().odometry : s.initial_pose;
  dpmap::ParticleFilter<Cell> pf(s.filter, start);
  MapBounds bounds(s.limits.max_map_cells, s.resolution_m);
  const double no_return_trace_m =
      s.sensor_model == "penetration" ? s.penetration.no_return_trace_m : 0.0;

  std::ostringstream stats;
  stats << "step,timestamp_s,predict_s,weight_s,resample_s,write_s,prune_s,step_s,ess,"
           "resampled,tree_nodes,map_entries,rss_mb\n";
  std::vector<StampedPose> filtered;
  filtered.reserve(log.steps.size());
  Progress progress(log.steps.size(), s.progress);
  RunCounters counters;
  RunOutcome outcome;
  const auto out = [&](const char* name) { return (fs::path(out_dir) / name).string(); };
  const dpmap::Pose2* prev_odom = nullptr;
  double rss_mb = residentMegabytes();
  std::size_t t = 0;
  try {
    for (; t < log.steps.size(); ++t) {
      // Stops happen between steps, where the filter is whole.
      if ((outcome.signal = StopSignals::received()) != 0) break;
      const LogStep& step = log.steps[t];
      const std::string at = log.path + ": step " + std::to_string(t) + ": ";
      if (rss_mb > s.limits.max_memory_mb) {
        outcome.stop_message = at + "the run uses " + Json::number(std::round(rss_mb)) +
                               " MB, more than [limits] max_memory_mb = " +
                               Json::number(std::round(s.limits.max_memory_mb)) + " MB";
        break;
      }
      const dpmap::Pose2 u = prev_odom ? prev_odom->between(step.odometry) : dpmap::Pose2{0, 0, 0};
      const models::RangeScanData scan = toScan(step, s, counters);
      const std::string why =
          bounds.checkStep(pf.particles(), u, scanReach(scan, no_return_trace_m));
      if (!why.empty()) {
        outcome.stop_message = at + why;
        break;
      }
      prev_odom = &step.odometry;
      const auto sensor = make_sensor(scan);
      const BoundedSensorModel<Cell> bounded(*sensor, bounds);
      dpmap::StepStats st;
      try {
        st = pf.processStep(u, motion, bounded, rng);
      } catch (const std::exception& e) {
        throw UserError(at + e.what());
      }
      const double step_s = st.predict_s + st.weight_s + st.resample_s + st.write_s + st.prune_s;
      filtered.push_back({step.timestamp_s, pf.particles()[pf.bestParticle()].pose});
      rss_mb = residentMegabytes();
      char line[320];
      std::snprintf(
          line, sizeof line, "%zu,%.9f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%d,%zu,%zu,%.1f\n", t,
          step.timestamp_s, st.predict_s, st.weight_s, st.resample_s, st.write_s, st.prune_s,
          step_s, st.ess, st.resampled ? 1 : 0, st.tree_nodes, st.map_entries, rss_mb);
      stats << line;
      counters.resampled += st.resampled ? 1 : 0;
      progress.update(t + 1);
    }
  } catch (const std::exception& e) {
    // Failed inside a step: the filter is not whole, but the per-step outputs of the completed
    // steps are. Keep them, and say so; a second failure (disk full) must not hide the first.
    summary.set("status", "failed");
    summary.set("steps_completed", t);
    summary.set("error", e.what());
    try {
      writeFileAtomic(out("stats.csv"), stats.str());
      writeTum(out("trajectory_filtered.tum"), filtered);
      writeFileAtomic(out("summary.json"), summary.dump());
    } catch (const std::exception&) {
    }
    throw;
  }
  progress.finish();
  outcome.steps_done = t;
  outcome.wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  const double cpu_s = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  const std::size_t done = outcome.steps_done;

  // Small per-step outputs first, then the maps.
  writeFileAtomic(out("stats.csv"), stats.str());
  writeTum(out("trajectory_filtered.tum"), filtered);
  const std::size_t best = pf.bestParticle();
  std::vector<StampedPose> smoothed;
  if (done > 0) {
    // The smoothed answer: the best final particle's whole path through its ancestry.
    const auto path = pf.path(best);
    for (const auto& pp : path)
      if (pp.generation >= 1 && pp.generation <= done)
        smoothed.push_back({log.steps[pp.generation - 1].timestamp_s, pp.pose});
    writeTum(out("trajectory.tum"), smoothed);

    checkExportMemory(bounds, s.export_resolution_m, s.limits, residentMegabytes());
    const GridExport grid =
        exportMap(pf.map(), pf.particles()[best].node, s.resolution_m, s.export_resolution_m);
    std::vector<dpmap::Pose2> path_poses, odom_poses;
    for (const auto& p : smoothed) path_poses.push_back(p.pose);
    for (std::size_t i = 0; i < done; ++i)
      odom_poses.push_back(
          start.compose(log.steps.front().odometry.between(log.steps[i].odometry)));
    writeMapPng(out("map.png"), grid);
    writeMapWithPathPng(out("map_path.png"), grid, path_poses, &odom_poses);
    writeGridmapGz(out("map.gridmap.gz"), grid);
    writePgmYaml(out("map.pgm"), out("map.yaml"), grid);
    const auto occupied = std::count_if(grid.p_occupied.begin(), grid.p_occupied.end(),
                                        [](float p) { return p >= kOccupiedThreshold; });
    checkOctomapMemory(out("map.bt"), static_cast<std::size_t>(occupied), grid.resolution_m,
                       s.octomap_height_m, s.limits, residentMegabytes());
    writeOctomapBt(out("map.bt"), grid, s.octomap_height_m);
  }

  const bool completed = done == log.steps.size();
  summary.set("completed", completed);
  summary.set("status", completed             ? "completed"
                        : outcome.signal != 0 ? "interrupted"
                                              : "stopped at a limit");
  if (outcome.signal != 0) summary.set("signal", StopSignals::name(outcome.signal));
  if (!outcome.stop_message.empty()) summary.set("error", outcome.stop_message);
  summary.set("steps", log.steps.size());
  summary.set("steps_completed", done);
  summary.set("particles", s.filter.particles);
  summary.set("proposals_per_particle", s.filter.proposals_per_particle);
  summary.set("sensor_model", s.sensor_model);
  summary.set("sensor", s.sensor);
  summary.set("resolution_m", s.resolution_m);
  summary.set("seed", s.seed);
  summary.set("threads", s.filter.threads);
  summary.set("wall_time_s", outcome.wall_s);
  summary.set("cpu_time_s", cpu_s);
  summary.set("time_per_step_s", done > 0 ? outcome.wall_s / static_cast<double>(done) : 0.0);
  summary.set("peak_rss_mb", peakResidentMegabytes());
  summary.set("resampling_steps", counters.resampled);
  summary.set("final_tree_nodes", pf.map().tree().size());
  summary.set("final_map_entries", pf.map().entryCount());
  if (!smoothed.empty())
    summary.set("final_pose", Json::array({smoothed.back().pose.x_m, smoothed.back().pose.y_m,
                                           smoothed.back().pose.theta_rad}));
  Json input = Json::object();
  input.set("log", s.log_path);
  input.set("format", log.format);
  input.set("entries", log.stats.entries);
  input.set("max_range_readings", log.stats.max_range_readings);
  input.set("empty_frames", log.stats.empty_frames);
  input.set("skipped_entries", log.stats.skipped_entries);
  input.set("no_return_beams", counters.no_return_beams);
  input.set("beyond_range_limit", counters.beyond_range_limit);
  input.set("beams", counters.beams);
  summary.set("input", input);
  Json limits = Json::object();
  limits.set("max_range_m", s.limits.max_range_m);
  limits.set("max_odometry_jump_m", s.limits.max_odometry_jump_m);
  limits.set("max_map_cells", s.limits.max_map_cells);
  limits.set("max_memory_mb", s.limits.max_memory_mb);
  limits.set("map_cells", bounds.box().cells());
  summary.set("limits", limits);
  if (counters.beyond_range_limit > 0)
    std::fprintf(stderr,
                 "dpslam run: warning: %zu readings beyond [limits] max_range_m = %g m were "
                 "treated as no return\n",
                 counters.beyond_range_limit, s.limits.max_range_m);
  return outcome;
}

}  // namespace

int runCommand(const Args& args) {
  const RunArgs a = parseArgs(args);
  Config cfg = Config::fromFile(a.config);
  for (const auto& o : a.overrides) cfg.applyOverride(o);
  RunSetup setup = validateRunConfig(cfg, a.config);
  RunSettings& s = setup.settings;
  if (!a.out.empty()) s.out_dir = a.out;

  LogReadOptions ro;
  ro.max_steps = s.max_steps;
  ro.laser_max_range_m = s.laser_max_range_m;
  ro.sonar_max_range_m = s.sonar_max_range_m;
  ro.max_memory_mb = s.limits.max_memory_mb;
  Log log = readLog(s.log_path, s.format, ro);
  resolveSensor(s, log);  // "auto" -> sonar or laser; checks the log has that data
  checkOdometryJumps(log, s.limits);

  // From here on a stop signal ends the run between two steps, keeping what was completed.
  const StopSignals signals;
  Json summary = Json::object();
  summary.set("completed", false);
  summary.set("status", "running");
  summary.set("config", a.config);
  beginRunOutputs(s.out_dir, summary, cfg.effectiveIni());
  RunOutcome r;
  try {
    if (s.sensor_model == "thesis-binary") {
      r = runFilter<dpmap::BinaryCell>(
          s, log, *setup.motion,
          [&](const models::RangeScanData& scan) {
            return std::make_unique<models::ThesisBinarySonarModel>(s.thesis, scan);
          },
          s.out_dir, summary);
    } else {
      r = runFilter<dpmap::PenetrationCell>(
          s, log, *setup.motion,
          [&](const models::RangeScanData& scan) {
            return std::make_unique<models::PenetrationModel>(s.penetration, scan);
          },
          s.out_dir, summary);
    }
    writeFileAtomic((fs::path(s.out_dir) / "summary.json").string(), summary.dump());
  } catch (const std::exception& e) {
    // An output could not be written (disk full, folder gone): summary.json must not claim
    // success. It said "running" since beginRunOutputs; say why it failed if the disk lets us.
    summary.set("completed", false);
    summary.set("status", "failed");
    if (!summary.find("error")) summary.set("error", e.what());
    try {
      writeFileAtomic((fs::path(s.out_dir) / "summary.json").string(), summary.dump());
    } catch (const std::exception&) {
    }
    throw;
  }
  const std::string done =
      std::to_string(r.steps_done) + " of " + std::to_string(log.steps.size()) + " steps";
  if (r.signal != 0) {
    std::fprintf(stderr,
                 "dpslam run: interrupted by %s after %s; their results are in %s, marked "
                 "\"completed\": false in summary.json\n",
                 StopSignals::name(r.signal), done.c_str(), s.out_dir.c_str());
    return StopSignals::exitCode(r.signal);
  }
  if (!r.stop_message.empty())
    throw UserError(r.stop_message + "; stopped after " + done + ", their results are in " +
                    s.out_dir + " (summary.json: \"completed\": false)");
  std::fprintf(stderr, "dpslam run: %zu steps, %zu particles, %.2f s, peak %.1f MB -> %s\n",
               log.steps.size(), s.filter.particles, r.wall_s, peakResidentMegabytes(),
               s.out_dir.c_str());
  return 0;
}

}  // namespace dpslam
