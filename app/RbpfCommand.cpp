// dpslam rbpf CONFIG.ini [--log LOG] [--set SECTION.key=value]... [--out DIR]
//
// MRPT's stock RBPF-SLAM (CMetricMapBuilderRBPF) on a log read by the same readLog as
// `dpslam run`, writing the same kinds of output (TUM trajectories with the input's timestamps,
// map, stats.csv, summary.json). `dpslam compare` runs it in a child process.

#include "app/CommandArgs.h"
#include "app/Commands.h"
#include "app/Config.h"
#include "app/FileUtil.h"
#include "app/Json.h"
#include "app/LogReader.h"
#include "app/MapWriters.h"
#include "app/ProcStatus.h"
#include "app/Rbpf.h"
#include "app/RbpfMrpt.h"
#include "app/RunOutputs.h"
#include "app/RunSupport.h"
#include "app/SimplemapWriter.h"
#include "app/TrajectoryIO.h"

#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/maps/CMultiMetricMap.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/maps/CSimpleMap.h>
#include <mrpt/poses/CPose3DPDF.h>
#include <mrpt/poses/CPosePDFGaussian.h>
#include <mrpt/random/RandomGenerators.h>
#include <mrpt/serialization/CArchive.h>
#include <mrpt/system/COutputLogger.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <sstream>

namespace dpslam {
namespace fs = std::filesystem;

namespace {

const char* kRbpfHelp =
    R"(usage: dpslam rbpf CONFIG.ini [--log LOG] [--set SECTION.key=value]... [--out DIR]

Runs MRPT's stock RBPF-SLAM (mrpt::slam::CMetricMapBuilderRBPF) on a log, read exactly as
'dpslam run' reads it, and writes in the output folder:
  trajectory.tum           most likely particle's path at the end; between two filter
                           updates (MRPT updates only after insertion/localize distances)
                           its poses are carried forward by the odometry
  trajectory_filtered.tum  the particles' mean at each step, as it was then
  map.png, map_path.png    MRPT's map of the most likely particle (and with the path)
  map.gridmap.gz           that COccupancyGridMap2D, serialized by MRPT
  map.simplemap            MRPT CSimpleMap: one keyframe per step, at its pose in
                           trajectory.tum, with the step's observations as read from the log
                           (as 'dpslam run' writes it)
  map.pgm, map.yaml        ROS map_server map
  stats.csv                per step: time, whether the filter ran, resident memory
  summary.json             totals, timings, peak memory, particles, resolution
  config.ini               the effective configuration and the MRPT text used

CONFIG.ini is either a stock MRPT rbpf-slam INI, as MRPT's rbpf-slam reads it
(e.g. /usr/share/mrpt/config_files/rbpf-slam/gridmapping_optimal_sampling.ini; the log
is --log, or its [MappingApplication] rawlog_file relative to the INI's folder), or a
dpslam config with the sections below; a 'dpslam compare' config runs as it is (the
sections only DP-SLAM or the comparison read are left to them). Every key of MRPT's
sections must be one MRPT's RBPF or its rbpf-slam application reads, and every value
must parse as the type MRPT reads it as: an error names the key.

This is the baseline half of 'dpslam compare'; it is usable on its own.

config sections:
  [input]    as for 'dpslam run' (log, format, sensor, max_steps, laser/sonar_max_range_m);
             scan_matching is accepted (a compare config's [input] is shared) but not used:
             MRPT reads the log's own odometry (its PF_algorithm decides any scan matching)
  [rbpf]     mrpt_section    section of the MRPT rbpf-slam config (MappingApplication);
                             it and its '<section>_*' sections go to MRPT's own loader
             mrpt_config     a separate MRPT rbpf-slam INI instead (relative to CONFIG.ini);
                             keys of '<section>*' sections in CONFIG.ini override its keys
             seed            seeds MRPT's random generator ([filter] seed, else 1)
             initial_pose    odometry | zero | 'x y theta' ([filter] initial_pose, else
                             odometry)
             motion_section  section with the odometry model of MRPT's actions (motion;
                             without it MRPT's default Gaussian model):
                             model = mrpt_gaussian (a1 a2 a3 a4 min_std_xy_m
                             min_std_phi_rad) or thrun (alfa1_rot_rot alfa2_rot_trans
                             alfa3_trans_trans alfa4_trans_rot additional_std_xy_m
                             additional_std_phi_rad); MRPT's defaults where absent
             split_sonar     one CObservationRange per sonar (true); false hands MRPT the
                             ring as one observation (inserted along the first sonar only)
             dir, progress   output folder; auto | bar | lines | off
  [limits]   max_memory_mb (as for 'dpslam run'): a configuration whose particles' maps
             would not fit is refused before the run, and once its resident memory
             exceeds it the run stops there, writes every output of the steps done
             (summary.json: "completed": false, "status": "stopped at a limit") and
             exits with an error; max_range_m and the others are read
             but only 'dpslam run' applies them
options:
  --log LOG                the log (overrides [input] log and rawlog_file)
  --set SECTION.key=value  override one config value (repeatable)
  --out DIR                output folder (overrides [rbpf] dir)
  --help                   this text
)";

dpmap::Pose2 toPose2(const mrpt::math::TPose3D& p) {
  return {p.x, p.y, p.yaw};
}

const char* pfAlgorithmName(mrpt::bayes::CParticleFilter::TParticleFilterAlgorithm a) {
  switch (a) {
    case mrpt::bayes::CParticleFilter::pfStandardProposal:
      return "pfStandardProposal";
    case mrpt::bayes::CParticleFilter::pfAuxiliaryPFStandard:
      return "pfAuxiliaryPFStandard";
    case mrpt::bayes::CParticleFilter::pfOptimalProposal:
      return "pfOptimalProposal";
    case mrpt::bayes::CParticleFilter::pfAuxiliaryPFOptimal:
      return "pfAuxiliaryPFOptimal";
  }
  return "unknown";
}

/// What the filter loop leaves: the per-step rows and estimates, and its counts.
struct RbpfRun {
  std::string stats_csv;
  std::vector<StampedPose> filtered;  ///< the particles' mean, carried by odometry in between
  std::vector<std::size_t> anchors;   ///< the steps at which the filter ran (its path grew)
  std::size_t observations = 0, inserted = 0;
  std::size_t done = 0;     ///< steps run
  std::string stop_reason;  ///< why it stopped before the end ([limits] max_memory_mb)
};

/// Feeds every step of the log to MRPT's builder, one action and sensory frame each.
RbpfRun runFilter(mrpt::slam::CMetricMapBuilderRBPF& builder, const Log& log, const RbpfSettings& s,
                  const dpmap::Pose2& start) {
  using Clock = std::chrono::steady_clock;
  const double max_memory_mb = s.run.limits.max_memory_mb;
  const auto pathLength = [&] {
    return builder.mapPDF.m_particles.empty() ? std::size_t{0}
                                              : builder.mapPDF.m_particles[0].d->robotPath.size();
  };
  RbpfRun r;
  std::ostringstream stats;
  stats << "step,timestamp_s,step_s,observations,filter_updated,map_inserted,rss_mb\n";
  std::vector<StampedPose>& filtered = r.filtered;
  std::vector<std::size_t>& anchors = r.anchors;
  const std::size_t initial_path = pathLength();
  std::size_t last_path = initial_path;
  dpmap::Pose2 pf_pose = start;  // particles' mean after the last filter update
  std::size_t pf_step = 0;       // the step of that update (its odometry anchors pf_pose)
  std::size_t &observations = r.observations, &inserted = r.inserted;
  Progress progress(log.steps.size(), s.run.progress);
  double rss_mb = residentMegabytes();
  for (std::size_t t = 0; t < log.steps.size(); ++t) {
    const LogStep& step = log.steps[t];
    // As `dpslam run`: MRPT's maps grow as the robot explores, and each particle has its own.
    if (rss_mb > max_memory_mb) {
      r.stop_reason =
          log.path + ": step " + std::to_string(log.sourceStep(t)) + ": the run uses " +
          Json::number(std::round(rss_mb)) +
          " MB, more than [limits] max_memory_mb = " + Json::number(std::round(max_memory_mb)) +
          " MB";
      break;
    }
    const dpmap::Pose2 u = t ? log.steps[t - 1].odometry.between(step.odometry) : dpmap::Pose2{};
    mrpt::obs::CActionCollection acts = toActions(u, step.timestamp_s, s);
    mrpt::obs::CSensoryFrame sf = toSensoryFrame(step, s.run.sensor, s.split_sonar);
    observations += sf.size();
    const auto t0 = Clock::now();
    builder.processActionObservation(acts, sf);
    const double step_s = std::chrono::duration<double>(Clock::now() - t0).count();
    const bool ran = pathLength() != last_path;
    if (ran) {
      last_path = pathLength();
      anchors.push_back(t);
      mrpt::poses::CPose3D mean;
      builder.getCurrentPoseEstimation()->getMean(mean);
      pf_pose = {mean.x(), mean.y(), mean.yaw()};
      pf_step = t;
    }
    inserted += builder.m_statsLastIteration.observationsInserted;
    // Between filter updates MRPT only accumulates odometry: carry the estimate forward by it.
    filtered.push_back(
        {step.timestamp_s, pf_pose.compose(log.steps[pf_step].odometry.between(step.odometry))});
    char line[200];
    std::snprintf(line, sizeof line, "%zu,%.9f,%.6g,%zu,%d,%d,%.1f\n", t, step.timestamp_s, step_s,
                  sf.size(), ran ? 1 : 0, builder.m_statsLastIteration.observationsInserted ? 1 : 0,
                  rss_mb = residentMegabytes());
    stats << line;
    progress.update(t + 1);
    r.done = t + 1;
  }
  progress.finish();
  r.stats_csv = stats.str();
  return r;
}

/// trajectory.tum: the most likely particle's path, one pose per filter update, each step in
/// between placed by the odometry from the update before it.
std::vector<StampedPose> smoothedPath(const mrpt::slam::CMetricMapBuilderRBPF& builder,
                                      const Log& log, const std::vector<std::size_t>& anchors,
                                      const dpmap::Pose2& start, std::size_t done) {
  // The most likely particle's path: one pose per filter update, after the initial pose
  // (MRPT's path starts with the initial pose when it has one more entry than updates).
  std::deque<mrpt::math::TPose3D> path;
  builder.getCurrentMostLikelyPath(path);
  std::vector<std::size_t> path_steps;
  if (path.size() == anchors.size() + 1) {
    path_steps.push_back(0);
  } else if (path.size() != anchors.size()) {
    throw std::runtime_error("MRPT's path has " + std::to_string(path.size()) + " poses for " +
                             std::to_string(anchors.size()) + " filter updates");
  }
  path_steps.insert(path_steps.end(), anchors.begin(), anchors.end());
  std::vector<StampedPose> smoothed;
  smoothed.reserve(done);
  std::size_t k = 0;
  for (std::size_t t = 0; t < done; ++t) {
    while (k + 1 < path_steps.size() && path_steps[k + 1] <= t) ++k;
    if (path_steps.empty()) {
      smoothed.push_back({log.steps[t].timestamp_s,
                          start.compose(log.steps[0].odometry.between(log.steps[t].odometry))});
      continue;
    }
    const std::size_t at = path_steps[k] <= t ? path_steps[k] : 0;
    const dpmap::Pose2 base = path_steps[k] <= t ? toPose2(path[k]) : start;
    smoothed.push_back({log.steps[t].timestamp_s,
                        base.compose(log.steps[at].odometry.between(log.steps[t].odometry))});
  }
  return smoothed;
}

/// summary.json of a finished (or stopped) run.
Json rbpfSummary(const std::string& config_path, const RbpfSettings& s,
                 const mrpt::slam::CMetricMapBuilderRBPF::TConstructionOptions& opts,
                 const Log& log, const RbpfRun& run, const std::vector<StampedPose>& smoothed,
                 double wall_s, double cpu_s) {
  std::string sonar_mode = "n/a";
  if (s.run.sensor == "sonar")
    sonar_mode = s.split_sonar ? "one CObservationRange per sonar"
                               : "one CObservationRange per ring (MRPT inserts the first sonar)";
  Json summary = Json::object();
  summary.set("completed", true)
      .set("method", "mrpt-rbpf")
      .set("config", config_path)
      .set("steps", log.steps.size())
      .set("particles", mrptParticleCount(opts))
      .set("pf_algorithm", pfAlgorithmName(opts.PF_options.PF_algorithm))
      .set("resolution_m", mrptGridResolution(opts))
      .set("sensor", s.run.sensor)
      .set("sonar_observations", sonar_mode)
      .set("motion_model", s.motion_model)
      .set("seed", s.seed)
      .set("wall_time_s", wall_s)
      .set("cpu_time_s", cpu_s)
      .set("steps_completed", run.done)
      .set("time_per_step_s", run.done ? wall_s / static_cast<double>(run.done) : 0.0)
      .set("peak_rss_mb", peakResidentMegabytes())
      .set("filter_updates", run.anchors.size())
      .set("map_insertions", run.inserted)
      .set("observations", run.observations);
  if (!run.stop_reason.empty())
    summary.set("completed", false)
        .set("status", "stopped at a limit")
        .set("error", run.stop_reason);
  if (!smoothed.empty())
    summary.set("final_pose", Json::array({smoothed.back().pose.x_m, smoothed.back().pose.y_m,
                                           smoothed.back().pose.theta_rad}));
  Json input = Json::object();
  input.set("log", s.run.log_path)
      .set("format", log.format)
      .set("entries", log.stats.entries)
      .set("max_range_readings", log.stats.max_range_readings)
      .set("empty_frames", log.stats.empty_frames)
      .set("skipped_entries", log.stats.skipped_entries);
  summary.set("input", input);
  return summary;
}

}  // namespace

int rbpfCommand(const Args& args) {
  const ConfigCommandArgs a = parseConfigCommandArgs(args, "rbpf", kRbpfHelp);
  Config cfg = Config::fromFile(a.config);
  for (const auto& o : a.overrides) cfg.applyOverride(o);
  if (!a.log.empty()) cfg.applyOverride("input.log=" + fs::absolute(a.log).string());
  ignoreSectionsNotForRbpf(cfg);
  RbpfSettings s = loadRbpfSettings(cfg, a.config);
  cfg.requireAllKeysUsed();
  if (!a.out.empty()) s.run.out_dir = a.out;
  auto opts = loadMrptRbpfOptions(s.mrpt_ini_text, s.mrpt_section,
                                  s.mrpt_config_path.empty() ? a.config : s.mrpt_config_path,
                                  s.mrpt_key_names);
  opts.verbosity_level = mrpt::system::LVL_ERROR;  // MRPT's INFO lines would flood stderr

  if (!a.log.empty()) s.run.log_given_by = "--log";
  requireLogFile(s.run);
  Log log = readLog(s.run.log_path, s.run.format, logReadOptions(s.run));
  applyVirtualSonar(s.run, log);
  resolveSensor(s.run, log);
  ensureDirectory(s.run.out_dir);
  lockOutputFolder(s.run.out_dir);

  using Clock = std::chrono::steady_clock;
  const auto t_start = Clock::now();
  const std::clock_t cpu_start = std::clock();
  mrpt::random::getRandomGenerator().randomize(static_cast<uint32_t>(s.seed));

  const dpmap::Pose2 start =
      s.run.initial_pose_from_odometry ? log.steps.front().odometry : s.run.initial_pose;
  mrpt::slam::CMetricMapBuilderRBPF builder(opts);
  builder.setVerbosityLevel(mrpt::system::LVL_ERROR);
  {
    mrpt::poses::CPosePDFGaussian x0(mrpt::poses::CPose2D(start.x_m, start.y_m, start.theta_rad));
    builder.initialize(mrpt::maps::CSimpleMap(), &x0);
  }

  const RbpfRun run = runFilter(builder, log, s, start);
  const double wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  const double cpu_s = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;

  const std::vector<StampedPose> smoothed =
      smoothedPath(builder, log, run.anchors, start, run.done);
  const mrpt::maps::CMultiMetricMap* mm = builder.getCurrentlyBuiltMetricMap();
  auto grid = mm ? mm->mapByClass<mrpt::maps::COccupancyGridMap2D>() : nullptr;
  if (!grid)
    throw UserError(a.config + " [" + s.mrpt_section +
                    "]: the MRPT configuration builds no occupancy grid (occupancyGrid_count = 0)");
  const GridExport g = exportMrptGrid(*grid);

  const std::vector<dpmap::Pose2> path_poses = posesOf(smoothed);
  std::vector<dpmap::Pose2> odom_poses;
  for (std::size_t t = 0; t < run.done; ++t)
    odom_poses.push_back(start.compose(log.steps.front().odometry.between(log.steps[t].odometry)));
  const auto out = [&](const char* name) { return (fs::path(s.run.out_dir) / name).string(); };
  writeTum(out("trajectory.tum"), smoothed);
  writeTum(out("trajectory_filtered.tum"), run.filtered);
  writeMapPng(out("map.png"), g);
  writeMapWithPathPng(out("map_path.png"), g, path_poses, &odom_poses);
  writePgmYaml(out("map.pgm"), out("map.yaml"), g);
  writeViaTemp(out("map.gridmap.gz"), [&](const std::string& tmp) {
    mrpt::io::CFileGZOutputStream f(tmp);
    auto arch = mrpt::serialization::archiveFrom(f);
    arch << *grid;
  });
  // Every step as an MRPT keyframe at its trajectory.tum pose, as `dpslam run` writes it (a
  // virtual sonar is not the log's, so it stays out).
  writeSimplemap(out("map.simplemap"), log, smoothed, s.run.virtual_sonar.count == 0);
  writeFileAtomic(out("stats.csv"), run.stats_csv);

  const Json summary = rbpfSummary(a.config, s, opts, log, run, smoothed, wall_s, cpu_s);
  writeFileAtomic(out("config.ini"),
                  cfg.effectiveIni() +
                      "\n; MRPT rbpf-slam text given to "
                      "MRPT's loader:\n" +
                      (s.mrpt_config_path.empty() ? std::string() : s.mrpt_ini_text));
  writeFileAtomic(out("summary.json"), summary.dump());
  if (!run.stop_reason.empty())
    throw UserError(run.stop_reason + "; stopped after " + std::to_string(run.done) +
                    " steps, their results are in " + s.run.out_dir);
  std::fprintf(
      stderr,
      "dpslam rbpf: %zu steps, %zu particles, %zu filter updates, %.2f s, peak %.1f MB -> %s\n",
      log.steps.size(), mrptParticleCount(opts), run.anchors.size(), wall_s,
      peakResidentMegabytes(), s.run.out_dir.c_str());
  return 0;
}

}  // namespace dpslam
