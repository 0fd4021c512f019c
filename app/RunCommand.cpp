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
#include "app/RunModes.h"
#include "app/RunSupport.h"
#include "app/SimulateConfig.h"
#include "app/TrajectoryIO.h"
#include "dpmap/ParticleFilter.h"
#include "models/SensorModels.h"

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
RunOutput runMode(const RunSettings& s, const Log& log, const dpmap::MotionModel& motion,
                  const SensorFactory<Cell>& make_sensor, Progress& progress) {
  const StepCallback on_step = [&](std::size_t done) { progress.update(done); };
  return s.mode == "hierarchical" ? runHierarchical<Cell>(s, log, motion, make_sensor, on_step)
                                  : runFlat<Cell>(s, log, motion, make_sensor, on_step);
}

/// Writes every output of a run into `out_dir` (each through a temporary file) and fills the
/// summary.
void writeOutputs(const RunSettings& s, const Log& log, const RunOutput& r,
                  const std::string& out_dir, Json& summary) {
  const dpmap::Pose2 start = runStartPose(s, log);
  std::vector<dpmap::Pose2> path_poses, odom_poses;
  for (const auto& p : r.smoothed) path_poses.push_back(p.pose);
  for (const auto& st : log.steps)
    odom_poses.push_back(start.compose(log.steps.front().odometry.between(st.odometry)));

  const auto out = [&](const char* name) { return (fs::path(out_dir) / name).string(); };
  writeTum(out("trajectory.tum"), r.smoothed);
  writeTum(out("trajectory_filtered.tum"), r.filtered);
  writeMapPng(out("map.png"), r.grid);
  writeMapWithPathPng(out("map_path.png"), r.grid, path_poses, &odom_poses);
  writeGridmapGz(out("map.gridmap.gz"), r.grid);
  writePgmYaml(out("map.pgm"), out("map.yaml"), r.grid);
  writeOctomapBt(out("map.bt"), r.grid, s.octomap_height_m);
  writeFileAtomic(out("stats.csv"), r.stats_csv);

  summary.set("completed", true);
  summary.set("mode", s.mode);
  summary.set("steps", log.steps.size());
  summary.set("particles", s.filter.particles);
  summary.set("proposals_per_particle", s.filter.proposals_per_particle);
  summary.set("sensor_model", s.sensor_model);
  summary.set("sensor", s.sensor);
  summary.set("resolution_m", s.sensor_opts.resolution_m);
  summary.set("seed", s.seed);
  summary.set("threads", s.filter.threads);
  summary.set("wall_time_s", r.wall_s);
  summary.set("cpu_time_s", r.cpu_s);
  summary.set("time_per_step_s", r.wall_s / static_cast<double>(log.steps.size()));
  summary.set("peak_rss_mb", peakResidentMegabytes());
  summary.set("resampling_steps", r.counters.resampled);
  for (std::size_t i = 0; i < r.summary.keys().size(); ++i)
    summary.set(r.summary.keys()[i], r.summary.values()[i]);
  const dpmap::Pose2& last = r.smoothed.back().pose;
  summary.set("final_pose", Json::array({last.x_m, last.y_m, last.theta_rad}));
  Json input = Json::object();
  input.set("log", s.log_path);
  input.set("format", log.format);
  input.set("entries", log.stats.entries);
  input.set("max_range_readings", log.stats.max_range_readings);
  input.set("empty_frames", log.stats.empty_frames);
  input.set("skipped_entries", log.stats.skipped_entries);
  input.set("no_return_beams", r.counters.no_return_beams);
  input.set("beams", r.counters.beams);
  summary.set("input", input);
}

}  // namespace

int runCommand(const Args& args) {
  const RunArgs a = parseArgs(args);
  Config cfg = Config::fromFile(a.config);
  for (const auto& o : a.overrides) cfg.applyOverride(o);
  RunSettings s = loadRunSettings(cfg, a.config);
  std::unique_ptr<dpmap::MotionModel> motion = loadMotionModel(cfg, "motion");
  cfg.requireAllKeysUsed();
  if (!a.out.empty()) s.out_dir = a.out;

  LogReadOptions ro;
  ro.max_steps = s.max_steps;
  ro.laser_max_range_m = s.laser_max_range_m;
  ro.sonar_max_range_m = s.sonar_max_range_m;
  Log log = readLog(s.log_path, s.format, ro);
  resolveSensor(s, log);  // "auto" -> sonar or laser; checks the log has that data

  ensureDirectory(s.out_dir);
  Json summary = Json::object();
  summary.set("completed", false);
  summary.set("config", a.config);
  Progress progress(log.steps.size(), s.progress);
  RunOutput result;
  if (s.sensor_model == "thesis-binary") {
    result = runMode<dpmap::BinaryCell>(
        s, log, *motion,
        [&](const models::RangeScanData& scan,
            bool high) -> std::unique_ptr<dpmap::SensorModel<dpmap::BinaryCell>> {
          return std::make_unique<models::ThesisBinarySonarModel>(
              high ? s.high_sensor_opts.thesis : s.sensor_opts.thesis, scan);
        },
        progress);
  } else {
    result = runMode<dpmap::PenetrationCell>(
        s, log, *motion,
        [&](const models::RangeScanData& scan,
            bool high) -> std::unique_ptr<dpmap::SensorModel<dpmap::PenetrationCell>> {
          return std::make_unique<models::PenetrationModel>(
              high ? s.high_sensor_opts.penetration : s.sensor_opts.penetration, scan);
        },
        progress);
  }
  progress.finish();
  writeOutputs(s, log, result, s.out_dir, summary);
  const double wall_s = result.wall_s;
  writeFileAtomic((fs::path(s.out_dir) / "config.ini").string(), cfg.effectiveIni());
  writeFileAtomic((fs::path(s.out_dir) / "summary.json").string(), summary.dump());
  std::fprintf(stderr, "dpslam run: %zu steps, %zu particles, %.2f s, peak %.1f MB -> %s\n",
               log.steps.size(), s.filter.particles, wall_s, peakResidentMegabytes(),
               s.out_dir.c_str());
  return 0;
}

}  // namespace dpslam
