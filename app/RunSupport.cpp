#include "app/RunSupport.h"

#include "app/FileUtil.h"
#include "app/Json.h"
#include "app/LogReader.h"
#include "app/SimulateConfig.h"
#include "app/VirtualSonar.h"

#include <unistd.h>
#include <cstdio>
#include <filesystem>

namespace dpslam {
namespace fs = std::filesystem;

const char* selectionName(dpmap::FilterOptions::Selection s) {
  return s == dpmap::FilterOptions::Selection::kPool ? "pool" : "per_particle";
}

const char* sensorModelName(SensorModelKind k) {
  switch (k) {
    case SensorModelKind::kThesisBinary:
      return "thesis-binary";
    case SensorModelKind::kPenetration:
      return "penetration";
    case SensorModelKind::kSonarCone:
      return "sonar-cone";
  }
  return "penetration";
}

SensorModelKind parseSensorModel(const std::string& name) {
  for (const SensorModelKind k :
       {SensorModelKind::kThesisBinary, SensorModelKind::kPenetration, SensorModelKind::kSonarCone})
    if (name == sensorModelName(k)) return k;
  throw dpmap::InvalidArgument("unknown sensor model '" + name + "'");
}

namespace {
dpmap::FilterOptions::Selection parseSelection(const std::string& name) {
  return name == "per_particle" ? dpmap::FilterOptions::Selection::kPerParticle
                                : dpmap::FilterOptions::Selection::kPool;
}
std::string relativeTo(const std::string& config_path, const std::string& p) {
  if (p.empty() || fs::path(p).is_absolute()) return p;
  return (fs::path(config_path).parent_path() / p).lexically_normal().string();
}
}  // namespace

SensorSettings loadSensorSettings(Config& cfg, const std::string& sec, SensorModelKind model,
                                  const SensorSettings& d) {
  // Every model's keys are read (and checked) whichever model is selected, so that switching
  // [sensor] model with --set keeps a config valid; keys shared by models mean the same.
  SensorSettings o = d;
  o.resolution_m = cfg.getDouble(sec, "resolution_m", d.resolution_m, 1e-4, 100);
  // A key shared by models defaults to the selected model's value (thesis-binary has no cone
  // rays, unknown opacity or outliers: it takes penetration's, unused).
  const double sigma = cfg.getDouble(
      sec, "sigma_m", d.of(model, d.thesis.sigma_m, d.penetration.sigma_m, d.cone.sigma_m), 1e-6,
      100);
  const int rays = static_cast<int>(cfg.getInt(
      sec, "cone_rays",
      d.of(model, d.penetration.cone_rays, d.penetration.cone_rays, d.cone.cone_rays), 1, 64));
  const double unknown =
      cfg.getDouble(sec, "unknown_stop_per_m",
                    d.of(model, d.penetration.unknown_stop_per_m, d.penetration.unknown_stop_per_m,
                         d.cone.unknown_stop_per_m),
                    1e-6, 1e6);
  const double outlier =
      cfg.getDouble(sec, "outlier_probability",
                    d.of(model, d.penetration.outlier_probability,
                         d.penetration.outlier_probability, d.cone.outlier_probability),
                    0, 0.999);

  o.thesis.resolution_m = o.resolution_m;
  o.thesis.window_cells =
      static_cast<int>(cfg.getInt(sec, "window_cells", d.thesis.window_cells, 0, 1000));
  o.thesis.sigma_m = sigma;

  auto& p = o.penetration;
  const auto& q = d.penetration;
  p.resolution_m = o.resolution_m;
  p.sigma_m = sigma;
  p.unknown_stop_per_m = unknown;
  p.outlier_probability = outlier;
  p.beam_stride = static_cast<std::size_t>(
      cfg.getInt(sec, "beam_stride", static_cast<long>(q.beam_stride), 1, 10000));
  p.prescore_beam_stride = static_cast<std::size_t>(
      cfg.getInt(sec, "prescore_beam_stride", static_cast<long>(q.prescore_beam_stride), 1, 10000));
  p.cone_rays = rays;
  p.trace_margin_sigmas = cfg.getDouble(sec, "trace_margin_sigmas", q.trace_margin_sigmas, 0, 20);
  p.no_return_trace_m = cfg.getDouble(sec, "no_return_trace_m", q.no_return_trace_m, 0, 1e4);

  auto& c = o.cone;
  c.resolution_m = o.resolution_m;
  c.sigma_m = sigma;
  c.cone_rays = rays;
  c.unknown_stop_per_m = unknown;
  c.outlier_probability = outlier;
  c.max_insert_rays =
      static_cast<int>(cfg.getInt(sec, "max_insert_rays", d.cone.max_insert_rays, 1, 1024));
  c.free_margin_sigmas = cfg.getDouble(sec, "free_margin_sigmas", d.cone.free_margin_sigmas, 0, 20);
  c.no_return_free_m = cfg.getDouble(sec, "no_return_free_m", d.cone.no_return_free_m, 0, 1e4);
  c.insert_max_outlier_posterior =
      cfg.getDouble(sec, "insert_max_outlier_posterior", d.cone.insert_max_outlier_posterior, 0, 1);
  return o;
}

LogReadOptions logReadOptions(const RunSettings& s) {
  LogReadOptions ro;
  ro.max_steps = s.max_steps;
  ro.laser_max_range_m = s.laser_max_range_m;
  ro.sonar_max_range_m = s.sonar_max_range_m;
  ro.max_memory_mb = s.limits.max_memory_mb;
  return ro;
}

void loadInputSettings(Config& cfg, const std::string& config_path, RunSettings& s) {
  s.log_path = relativeTo(config_path, cfg.requireString("input", "log"));
  s.log_given_by = cfg.where("input", "log");
  s.format = cfg.getChoice("input", "format", "auto", {"auto", "rawlog", "carmen", "dpslam"});
  s.max_steps = static_cast<std::size_t>(cfg.getInt("input", "max_steps", 0, 0, 1L << 40));
  s.sensor = cfg.getChoice("input", "sensor", "auto", {"auto", "sonar", "laser"});
  s.laser_max_range_m = cfg.getDouble("input", "laser_max_range_m", 0, 0, 1e4);
  s.sonar_max_range_m = cfg.getDouble("input", "sonar_max_range_m", 0, 0, 1e4);
  s.virtual_sonar.count = static_cast<std::size_t>(cfg.getInt("input", "virtual_sonar", 0, 0, 360));
  s.virtual_sonar.cone_rad =
      cfg.getDouble("input", "virtual_sonar_cone_rad", s.virtual_sonar.cone_rad, 0, 3.15);
  s.virtual_sonar.max_range_m =
      cfg.getDouble("input", "virtual_sonar_max_range_m", s.virtual_sonar.max_range_m, 0.01, 1e4);
  if (s.virtual_sonar.count > 0) {
    if (s.sensor == "laser")
      throw UserError(cfg.where("input", "virtual_sonar") +
                      ": virtual sonar readings need [input] sensor = sonar or auto");
    s.sensor = "sonar";
  }
  const std::string matching =
      cfg.getChoice("input", "scan_matching", "off", {"off", "icp", "mixture"});
  s.scan_matching = matching != "off";
  const double mixture = cfg.getDouble("input", "scan_match_mixture_fraction", 0.5, 0, 1);
  s.scan_match_mixture = matching == "mixture" ? mixture : 0;
  const ScanMatchOptions d;
  s.scan_match.max_correction_m =
      cfg.getDouble("input", "scan_match_max_correction_m", d.max_correction_m, 0, 100);
  s.scan_match.max_correction_rad =
      cfg.getDouble("input", "scan_match_max_correction_rad", d.max_correction_rad, 0, 3.15);
  s.scan_match.min_goodness =
      cfg.getDouble("input", "scan_match_min_goodness", d.min_goodness, 0, 1);
  s.scan_match.degenerate_ratio =
      cfg.getDouble("input", "scan_match_degenerate_ratio", d.degenerate_ratio, 0, 1);
}

void requireLogFile(const RunSettings& s) {
  try {
    ::close(openRegularFile(s.log_path));  // the same words as the readers would use
  } catch (const UserError& e) {
    if (s.log_given_by.empty()) throw;
    throw UserError(s.log_given_by + ": " + e.what());
  }
}

void loadInitialPose(Config& cfg, const std::string& section, RunSettings& s) {
  // The map frame: the first odometry reading, the origin, or a given pose (e.g. the start
  // pose of a simulation, so the trajectory is in the ground truth's frame).
  const std::string ip = cfg.getString(section, "initial_pose", "odometry");
  s.initial_pose_from_odometry = ip == "odometry";
  s.initial_pose = {};
  if (!s.initial_pose_from_odometry && ip != "zero") {
    const auto v = cfg.getDoubleList(section, "initial_pose", {});
    if (v.size() != 3)
      throw UserError(cfg.where(section, "initial_pose") +
                      ": expected odometry, zero, or three numbers 'x_m y_m theta_rad'");
    s.initial_pose = {v[0], v[1], v[2]};
  }
}

RunSettings loadRunSettings(Config& cfg, const std::string& config_path) {
  RunSettings s;
  loadInputSettings(cfg, config_path, s);

  // Every default is dpmap::FilterOptions's own.
  const dpmap::FilterOptions fd;
  const auto count = [&](const char* key, std::size_t def, long lo, long hi) {
    return static_cast<std::size_t>(cfg.getInt("filter", key, static_cast<long>(def), lo, hi));
  };
  s.filter.particles = count("particles", fd.particles, 1, 10000000);
  s.filter.proposals_per_particle =
      count("proposals_per_particle", fd.proposals_per_particle, 1, 1000);
  s.filter.resampling = dpmap::parseResamplingScheme(
      cfg.getChoice("filter", "resampling", dpmap::toString(fd.resampling),
                    {"multinomial", "systematic", "stratified", "residual"}));
  s.filter.resample_ess_fraction =
      cfg.getDouble("filter", "resample_ess_fraction", fd.resample_ess_fraction, 0, 1);
  s.filter.threads = count("threads", fd.threads, 0, 1024);
  // likelihood_power = auto: tempered at every step from the effective sample size.
  const double auto_fraction =
      cfg.getDouble("filter", "adaptive_power_ess_fraction", fd.kAutoPowerEssFraction, 0.01, 0.99);
  if (cfg.getString("filter", "likelihood_power", "1") == "auto") {
    s.filter.likelihood_power = 1;
    s.filter.adaptive_power_ess_fraction = auto_fraction;
  } else {
    s.filter.likelihood_power = cfg.getDouble("filter", "likelihood_power", fd.likelihood_power,
                                              fd.min_likelihood_power, 1);
  }
  s.filter.write_batch_deltas = count("write_batch_deltas", fd.write_batch_deltas, 0, 1L << 40);
  s.filter.prescore_keep = count("prescore_keep", fd.prescore_keep, 0,
                                 static_cast<long>(s.filter.proposals_per_particle));
  s.filter.prescore_per_particle =
      cfg.getBool("filter", "prescore_per_particle", fd.prescore_per_particle);
  s.filter.selection = parseSelection(cfg.getChoice(
      "filter", "proposal_selection", selectionName(fd.selection), {"pool", "per_particle"}));
  s.seed = static_cast<uint64_t>(cfg.getInt("filter", "seed", 1, 0, (1L << 62)));
  loadInitialPose(cfg, "filter", s);

  s.mode = cfg.getChoice("filter", "mode", "flat", {"flat", "hierarchical"});
  s.updates.min_travel_m = cfg.getDouble("filter", "update_min_travel_m", 0, 0, 1000);
  s.updates.min_rotation_rad = cfg.getDouble("filter", "update_min_rotation_rad", 0, 0, 6.3);
  s.calibration_passes =
      static_cast<std::size_t>(cfg.getInt("filter", "calibration_passes", 1, 1, 10));
  s.loop_closure = cfg.getBool("loop_closure", "enabled", false);
  s.loop_closure_opts.min_score =
      cfg.getDouble("loop_closure", "min_score", s.loop_closure_opts.min_score, 0.01, 1);
  s.loop_closure_opts.min_margin =
      cfg.getDouble("loop_closure", "min_margin", s.loop_closure_opts.min_margin, 0, 1);
  s.loop_closure_opts.confirm_keyframes = static_cast<std::size_t>(
      cfg.getInt("loop_closure", "confirm_keyframes",
                 static_cast<long>(s.loop_closure_opts.confirm_keyframes), 0, 100));
  s.loop_closure_opts.rectilinear =
      cfg.getChoice("loop_closure", "rectilinear_walls",
                    s.loop_closure_opts.rectilinear ? "auto" : "off", {"auto", "off"}) == "auto";
  s.sensor_model = parseSensorModel(cfg.getChoice("sensor", "model", "penetration",
                                                  {"thesis-binary", "penetration", "sonar-cone"}));
  SensorSettings defaults;
  defaults.resolution_m = defaults.defaultResolution(s.sensor_model);
  s.sensor_opts = loadSensorSettings(cfg, "sensor", s.sensor_model, defaults);

  // The high level of hierarchical mode (read in either mode, so that switching the mode with
  // --set keeps the config valid). DP-SLAM 0.1.1: 40-step segments.
  s.segment_steps =
      static_cast<std::size_t>(cfg.getInt("hierarchy", "segment_steps", 40, 1, 1000000));
  s.scan_stride = static_cast<std::size_t>(cfg.getInt("hierarchy", "scan_stride", 1, 1, 1000000));
  s.seed_steps = static_cast<std::size_t>(cfg.getInt("hierarchy", "seed_steps",
                                                     static_cast<long>(s.segment_steps / 2), 0,
                                                     static_cast<long>(s.segment_steps)));
  s.high_start_sigma_xy_m = cfg.getDouble("hierarchy", "start_sigma_xy_m", 0.05, 0, 100);
  s.high_start_sigma_theta_rad =
      cfg.getDouble("hierarchy", "start_sigma_theta_rad", 0.0175, 0, 3.2);
  s.high_filter = s.filter;
  s.high_filter.particles = static_cast<std::size_t>(
      cfg.getInt("hierarchy", "particles", static_cast<long>(s.filter.particles), 1, 10000000));
  s.high_filter.proposals_per_particle =
      static_cast<std::size_t>(cfg.getInt("hierarchy", "proposals_per_particle", 1, 1, 1000));
  s.high_filter.resample_ess_fraction =
      cfg.getDouble("hierarchy", "resample_ess_fraction", s.filter.resample_ess_fraction, 0, 1);
  s.high_filter.selection =
      parseSelection(cfg.getChoice("hierarchy", "proposal_selection",
                                   selectionName(s.filter.selection), {"pool", "per_particle"}));
  // Pre-scoring is the low level's ([filter]): the high level has no quick score of a segment.
  s.high_filter.prescore_keep = 0;
  // A segment's scans are weighed together: the high level's power is its own (default 1).
  s.high_filter.likelihood_power = cfg.getDouble("hierarchy", "likelihood_power", 1, 0.001, 1);
  s.high_filter.prescore_per_particle = false;
  s.high_sensor_opts = loadSensorSettings(cfg, "high_sensor", s.sensor_model, s.sensor_opts);

  s.out_dir = cfg.getString("output", "dir", "out/" + fs::path(config_path).stem().string());
  s.export_resolution_m = cfg.getDouble("output", "export_resolution_m", 0, 0, 100);
  s.octomap_height_m = cfg.getDouble("output", "octomap_height_m", 0.5, 0.001, 100);
  s.progress = cfg.getChoice("output", "progress", "auto", {"auto", "bar", "lines", "off"});
  s.limits = loadRunLimits(cfg);
  return s;
}

RunSetup validateRunConfig(Config& cfg, const std::string& config_path) {
  RunSetup r;
  r.settings = loadRunSettings(cfg, config_path);
  r.motion = loadMotionModel(cfg, "motion");
  cfg.requireAllKeysUsed();
  RunSettings& s = r.settings;
  try {
    s.filter.validate();
    // The sensor models check their options on construction.
    const models::RangeScanData empty;
    if (s.sensor_model == SensorModelKind::kThesisBinary) {
      models::ThesisBinarySonarModel(s.sensor_opts.thesis, empty);
      models::ThesisBinarySonarModel(s.high_sensor_opts.thesis, empty);
    } else if (s.sensor_model == SensorModelKind::kSonarCone) {
      models::SonarConeModel(s.sensor_opts.cone, empty);
      models::SonarConeModel(s.high_sensor_opts.cone, empty);
    } else {
      models::PenetrationModel(s.sensor_opts.penetration, empty);
      models::PenetrationModel(s.high_sensor_opts.penetration, empty);
    }
  } catch (const dpmap::InvalidArgument& e) {
    throw UserError(cfg.origin() + ": " + e.what());
  }
  if (!s.initial_pose_from_odometry) {
    // The grid's cell indices are int32: the start must be well inside that range.
    const double reach =
        2e9 * std::min(s.sensor_opts.resolution_m, s.high_sensor_opts.resolution_m);
    if (!(std::abs(s.initial_pose.x_m) < reach && std::abs(s.initial_pose.y_m) < reach))
      throw UserError(cfg.where("filter", "initial_pose") +
                      ": the position is too far from the origin for the map's cell indices "
                      "at this resolution");
  }
  const double map_res = std::min(s.sensor_opts.resolution_m, s.high_sensor_opts.resolution_m);
  if (s.export_resolution_m > 0 && s.export_resolution_m < map_res * (1 - 1e-9)) {
    throw UserError(cfg.where("output", "export_resolution_m") + ": " +
                    Json::number(s.export_resolution_m) + " m is finer than the map's cells (" +
                    Json::number(map_res) +
                    " m): an export cannot add detail (0 = the map's cells)");
  }
  checkFilterMemory(s.filter, s.limits, cfg.where("filter", "particles"));
  if (s.mode == "hierarchical") {
    s.high_filter.validate();
    checkFilterMemory(s.high_filter, s.limits, cfg.where("hierarchy", "particles"));
  }
  return r;
}

void applyVirtualSonar(const RunSettings& s, Log& log) {
  if (s.virtual_sonar.count == 0) return;
  std::size_t laser = 0;
  for (const auto& st : log.steps) laser += st.has_laser;
  if (laser == 0)
    throw UserError(log.path + ": [input] virtual_sonar needs laser scans, the log has none");
  addVirtualSonar(log, s.virtual_sonar);
}

void resolveSensor(RunSettings& s, const Log& log) {
  std::size_t sonar = 0, laser = 0;
  for (const auto& st : log.steps) {
    sonar += st.has_sonar;
    laser += st.has_laser;
  }
  if (s.sensor == "auto") s.sensor = laser >= sonar && laser > 0 ? "laser" : "sonar";
  const std::size_t n = s.sensor == "laser" ? laser : sonar;
  if (n == 0) throw UserError(log.path + ": the log has no " + s.sensor + " data ([input] sensor)");
  if (s.sensor_model != SensorModelKind::kPenetration && s.sensor != "sonar")
    throw UserError(log.path + ": [sensor] model = " + sensorModelName(s.sensor_model) +
                    " needs sonar data, the log has " + s.sensor);
  if (s.scan_matching && s.sensor != "laser")
    throw UserError(log.path + ": [input] scan_matching = icp needs laser data, the run uses " +
                    s.sensor);
}

models::RangeScanData toScan(const LogStep& step, const RunSettings& s, RunCounters& counters) {
  models::RangeScanData scan;
  const double cap = s.limits.max_range_m;
  // A reading the log calls valid but that lies beyond the cap is no return, counted apart.
  const auto beyond = [&](double r, bool no_return) {
    const bool b = !no_return && !(r < cap);
    counters.beyond_range_limit += b;
    return b;
  };
  if (s.sensor == "sonar") {
    if (!step.has_sonar) return scan;
    scan.max_range_m = std::min(step.sonar.max_range_m, cap);
    scan.cone_aperture_rad = step.sonar.cone_aperture_rad;
    for (const auto& b : step.sonar.beams) {
      bool no_return = b.no_return || !(b.range_m > step.sonar.min_range_m) ||
                       b.range_m >= step.sonar.max_range_m;
      no_return = beyond(b.range_m, no_return) || no_return;
      scan.beams.push_back({b.sensor_pose, b.range_m, no_return});
      ++counters.beams;
      counters.no_return_beams += no_return;
    }
  } else {
    if (!step.has_laser) return scan;
    const LaserScan& l = step.laser;
    scan.max_range_m = std::min(l.max_range_m, cap);
    for (std::size_t i = 0; i < l.ranges_m.size(); ++i) {
      const double a = l.angle_min_rad + static_cast<double>(i) * l.angle_step_rad;
      bool no_return = !l.valid[i] || !(l.ranges_m[i] > 0) || l.ranges_m[i] >= l.max_range_m;
      no_return = beyond(l.ranges_m[i], no_return) || no_return;
      scan.beams.push_back({l.sensor_pose.compose({0, 0, a}), l.ranges_m[i], no_return});
      ++counters.beams;
      counters.no_return_beams += no_return;
    }
  }
  return scan;
}

Progress::Progress(std::size_t total, const std::string& mode) : total_(total) {
  off_ = mode == "off";
  bar_ = mode == "bar" || (mode == "auto" && ::isatty(2));
  start_ = last_ = std::chrono::steady_clock::now();
}

void Progress::update(std::size_t done) {
  done_ = done;
  if (off_ || total_ == 0) return;
  const auto now = std::chrono::steady_clock::now();
  const double el = std::chrono::duration<double>(now - start_).count();
  const double rate = el > 0 ? static_cast<double>(done) / el : 0;
  const double eta = rate > 0 ? static_cast<double>(total_ - done) / rate : 0;
  if (bar_) {
    if (done != total_ && std::chrono::duration<double>(now - last_).count() < 0.1) return;
    last_ = now;
    const int width = 30;
    const int fill = static_cast<int>(width * done / total_);
    std::fprintf(stderr, "\r[%.*s%*s] %zu/%zu steps  %.1f steps/s  ETA %.0f s   ", fill,
                 "##############################", width - fill, "", done, total_, rate, eta);
  } else if (done >= next_line_ || done == total_) {
    std::fprintf(stderr, "dpslam run: %zu/%zu steps (%.0f%%), %.1f steps/s, ETA %.0f s\n", done,
                 total_, 100.0 * done / total_, rate, eta);
    next_line_ = done + std::max<std::size_t>(1, total_ / 10);
  }
}

void Progress::finish() {
  if (bar_ && !off_) std::fputc('\n', stderr);
}

}  // namespace dpslam
