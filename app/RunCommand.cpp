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

template <class Cell, class MakeSensor>
double runFilter(const RunSettings& s, const Log& log, const dpmap::MotionModel& motion,
                 MakeSensor&& make_sensor, const std::string& out_dir, Json& summary) {
  using Clock = std::chrono::steady_clock;
  const auto t_start = Clock::now();
  const std::clock_t cpu_start = std::clock();
  dpmap::Rng rng(s.seed);
  const dpmap::Pose2 start =
      s.initial_pose_from_odometry ? log.steps.front().odometry : s.initial_pose;
  dpmap::ParticleFilter<Cell> pf(s.filter, start);

  std::ostringstream stats;
  stats << "step,timestamp_s,predict_s,weight_s,resample_s,write_s,prune_s,step_s,ess,"
           "resampled,tree_nodes,map_entries,rss_mb\n";
  std::vector<StampedPose> filtered;
  filtered.reserve(log.steps.size());
  Progress progress(log.steps.size(), s.progress);
  RunCounters counters;
  const dpmap::Pose2* prev_odom = nullptr;
  for (std::size_t t = 0; t < log.steps.size(); ++t) {
    const LogStep& step = log.steps[t];
    const dpmap::Pose2 u = prev_odom ? prev_odom->between(step.odometry) : dpmap::Pose2{0, 0, 0};
    prev_odom = &step.odometry;
    const models::RangeScanData scan = toScan(step, s, counters);
    const auto sensor = make_sensor(scan);
    const dpmap::StepStats st = pf.processStep(u, motion, *sensor, rng);
    const double step_s = st.predict_s + st.weight_s + st.resample_s + st.write_s + st.prune_s;
    filtered.push_back({step.timestamp_s, pf.particles()[pf.bestParticle()].pose});
    char line[320];
    std::snprintf(
        line, sizeof line, "%zu,%.9f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%d,%zu,%zu,%.1f\n", t,
        step.timestamp_s, st.predict_s, st.weight_s, st.resample_s, st.write_s, st.prune_s, step_s,
        st.ess, st.resampled ? 1 : 0, st.tree_nodes, st.map_entries, residentMegabytes());
    stats << line;
    counters.resampled += st.resampled ? 1 : 0;
    progress.update(t + 1);
  }
  progress.finish();
  const double wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  const double cpu_s = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;

  // The smoothed answer: the best final particle's whole path through its ancestry.
  const std::size_t best = pf.bestParticle();
  const auto path = pf.path(best);
  std::vector<StampedPose> smoothed;
  for (const auto& pp : path)
    if (pp.generation >= 1 && pp.generation <= log.steps.size())
      smoothed.push_back({log.steps[pp.generation - 1].timestamp_s, pp.pose});

  const GridExport grid =
      exportMap(pf.map(), pf.particles()[best].node, s.resolution_m, s.export_resolution_m);
  std::vector<dpmap::Pose2> path_poses, odom_poses;
  for (const auto& p : smoothed) path_poses.push_back(p.pose);
  for (const auto& st : log.steps)
    odom_poses.push_back(start.compose(log.steps.front().odometry.between(st.odometry)));

  const auto out = [&](const char* name) { return (fs::path(out_dir) / name).string(); };
  writeTum(out("trajectory.tum"), smoothed);
  writeTum(out("trajectory_filtered.tum"), filtered);
  writeMapPng(out("map.png"), grid);
  writeMapWithPathPng(out("map_path.png"), grid, path_poses, &odom_poses);
  writeGridmapGz(out("map.gridmap.gz"), grid);
  writePgmYaml(out("map.pgm"), out("map.yaml"), grid);
  writeOctomapBt(out("map.bt"), grid, s.octomap_height_m);
  writeFileAtomic(out("stats.csv"), stats.str());

  summary.set("completed", true);
  summary.set("steps", log.steps.size());
  summary.set("particles", s.filter.particles);
  summary.set("proposals_per_particle", s.filter.proposals_per_particle);
  summary.set("sensor_model", s.sensor_model);
  summary.set("sensor", s.sensor);
  summary.set("resolution_m", s.resolution_m);
  summary.set("seed", s.seed);
  summary.set("threads", s.filter.threads);
  summary.set("wall_time_s", wall_s);
  summary.set("cpu_time_s", cpu_s);
  summary.set("time_per_step_s", wall_s / static_cast<double>(log.steps.size()));
  summary.set("peak_rss_mb", peakResidentMegabytes());
  summary.set("resampling_steps", counters.resampled);
  summary.set("final_tree_nodes", pf.map().tree().size());
  summary.set("final_map_entries", pf.map().entryCount());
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
  input.set("beams", counters.beams);
  summary.set("input", input);
  return wall_s;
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
  double wall_s = 0;
  if (s.sensor_model == "thesis-binary") {
    wall_s = runFilter<dpmap::BinaryCell>(
        s, log, *motion,
        [&](const models::RangeScanData& scan) {
          return std::make_unique<models::ThesisBinarySonarModel>(s.thesis, scan);
        },
        s.out_dir, summary);
  } else {
    wall_s = runFilter<dpmap::PenetrationCell>(
        s, log, *motion,
        [&](const models::RangeScanData& scan) {
          return std::make_unique<models::PenetrationModel>(s.penetration, scan);
        },
        s.out_dir, summary);
  }
  writeFileAtomic((fs::path(s.out_dir) / "config.ini").string(), cfg.effectiveIni());
  writeFileAtomic((fs::path(s.out_dir) / "summary.json").string(), summary.dump());
  std::fprintf(stderr, "dpslam run: %zu steps, %zu particles, %.2f s, peak %.1f MB -> %s\n",
               log.steps.size(), s.filter.particles, wall_s, peakResidentMegabytes(),
               s.out_dir.c_str());
  return 0;
}

}  // namespace dpslam
