#include "app/Rbpf.h"

#include "app/FileUtil.h"
#include "app/Json.h"
#include "app/MrptConfigCheck.h"
#include "app/MrptObservations.h"

#include <mrpt/bayes/CParticleFilter.h>
#include <mrpt/config/CConfigFileMemory.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/maps/TMetricMapInitializer.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CObservationRange.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/poses/CPose3D.h>
#include <mrpt/system/datetime.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

namespace dpslam {

std::vector<std::string> mrptSections(const Config& cfg, const std::string& section) {
  std::vector<std::string> out;
  for (const auto& s : cfg.sections())
    if (s == section || s.rfind(section + "_", 0) == 0) out.push_back(s);
  return out;
}

std::string sectionsText(const Config& cfg, const std::vector<std::string>& sections) {
  std::ostringstream os;
  for (const auto& s : sections) os << "[" << s << "]\n" << cfg.sectionText(s) << "\n";
  return os.str();
}

std::string mrptErrorMessage(const std::exception& e) {
  // MRPT's exceptions are "==== MRPT exception ====\nMessage: <what>\nLocation: ...\n<trace>".
  const std::string w = e.what();
  const auto m = w.find("Message:");
  std::string msg = m == std::string::npos ? w : w.substr(m + 8);
  const auto nl = msg.find('\n');
  if (nl != std::string::npos) msg = msg.substr(0, nl);
  const auto b = msg.find_first_not_of(' ');
  return b == std::string::npos ? std::string("unknown MRPT error") : msg.substr(b);
}

MrptRbpfSummary describeMrptRbpf(const std::string& ini_text, const std::string& section,
                                 const std::string& origin, const MrptKeyNames& names) {
  MrptCheckedConfig ini(ini_text, origin, names);
  if (!ini.sectionExists(section))
    throw UserError(origin + ": no [" + section + "] section (MRPT rbpf-slam configuration)");
  mrpt::bayes::CParticleFilter::TParticleFilterOptions pf;
  mrpt::maps::TSetOfMetricMapInitializers maps;
  try {
    pf.loadFromConfigFile(ini, section);
    maps.loadFromConfigFile(ini, section);
  } catch (const std::exception& e) {
    if (!ini.firstError().empty()) throw UserError(ini.firstError());
    throw UserError(origin + " [" + section +
                    "]: MRPT rejects the RBPF configuration: " + mrptErrorMessage(e));
  }
  if (!ini.firstError().empty()) throw UserError(ini.firstError());
  // rbpf-slam skips this many log entries; dpslam's readers start at the first step.
  const int rawlog_offset = ini.read_int(section, "rawlog_offset", 0);
  if (!ini.firstError().empty()) throw UserError(ini.firstError());
  if (rawlog_offset != 0)
    throw UserError(ini.where(section, "rawlog_offset") +
                    ": dpslam rbpf reads the log from its first entry (give 0, and cut the log "
                    "with MRPT's rawlog-edit instead)");
  MrptRbpfSummary d;
  d.particles = pf.sampleSize;
  d.resolution_m = gridResolution(maps);
  d.pf_algorithm = static_cast<int>(pf.PF_algorithm);
  for (const auto& m : maps) {
    const auto* g = dynamic_cast<const mrpt::maps::COccupancyGridMap2D::TMapDefinition*>(m.get());
    if (!g || !(g->resolution > 0)) continue;
    const double cells = std::ceil((g->max_x - g->min_x) / g->resolution) *
                         std::ceil((g->max_y - g->min_y) / g->resolution);
    d.map_bytes_per_particle +=
        std::max(cells, 1.0) * sizeof(mrpt::maps::COccupancyGridMap2D::cellType);
  }
  d.map_bytes_per_particle += 1024;  // the particle's own records, its path's first pose
  return d;
}

void checkRbpfMemory(const MrptRbpfSummary& mrpt, const RunLimits& limits,
                     const std::string& where_particles) {
  const double mb =
      static_cast<double>(mrpt.particles) * mrpt.map_bytes_per_particle / (1024.0 * 1024.0);
  if (mb > limits.max_memory_mb)
    throw UserError(where_particles + ": " + std::to_string(mrpt.particles) +
                    " particles, each with its own copy of the maps, need at least " +
                    Json::number(std::round(mb)) + " MB, more than [limits] max_memory_mb = " +
                    Json::number(std::round(limits.max_memory_mb)) + " MB");
}

double gridResolution(const mrpt::maps::TSetOfMetricMapInitializers& maps) {
  for (const auto& m : maps) {
    const auto* g = dynamic_cast<const mrpt::maps::COccupancyGridMap2D::TMapDefinition*>(m.get());
    if (g) return g->resolution;
  }
  return 0;
}

namespace {

mrpt::obs::CActionRobotMovement2D::TMotionModelOptions loadMotion(Config& cfg, const std::string& s,
                                                                  std::string& model) {
  using Opt = mrpt::obs::CActionRobotMovement2D::TMotionModelOptions;
  Opt o;
  if (!cfg.hasSection(s))
    throw UserError(cfg.origin() + ": [rbpf] motion_section names [" + s +
                    "], which the file does not have");
  model = cfg.getString(s, "model", "mrpt_gaussian");
  if (model != "mrpt_gaussian" && model != "thrun")
    throw UserError(cfg.where(s, "model") + ": '" + model +
                    "': MRPT's RBPF takes the odometry models mrpt_gaussian or thrun (point "
                    "[rbpf] motion_section to a section with one of them)");
  if (model == "mrpt_gaussian") {
    o.modelSelection = mrpt::obs::CActionRobotMovement2D::mmGaussian;
    auto& g = o.gaussianModel;
    g.a1 = cfg.getDouble(s, "a1", g.a1, 0, 10);
    g.a2 = cfg.getDouble(s, "a2", g.a2, 0, 10);
    g.a3 = cfg.getDouble(s, "a3", g.a3, 0, 10);
    g.a4 = cfg.getDouble(s, "a4", g.a4, 0, 10);
    g.minStdXY = cfg.getDouble(s, "min_std_xy_m", g.minStdXY, 0, 10);
    g.minStdPHI = cfg.getDouble(s, "min_std_phi_rad", g.minStdPHI, 0, 10);
  } else {
    o.modelSelection = mrpt::obs::CActionRobotMovement2D::mmThrun;
    auto& t = o.thrunModel;
    t.alfa1_rot_rot = static_cast<float>(cfg.getDouble(s, "alfa1_rot_rot", t.alfa1_rot_rot, 0, 10));
    t.alfa2_rot_trans =
        static_cast<float>(cfg.getDouble(s, "alfa2_rot_trans", t.alfa2_rot_trans, 0, 10));
    t.alfa3_trans_trans =
        static_cast<float>(cfg.getDouble(s, "alfa3_trans_trans", t.alfa3_trans_trans, 0, 10));
    t.alfa4_trans_rot =
        static_cast<float>(cfg.getDouble(s, "alfa4_trans_rot", t.alfa4_trans_rot, 0, 10));
    t.additional_std_XY =
        static_cast<float>(cfg.getDouble(s, "additional_std_xy_m", t.additional_std_XY, 0, 10));
    t.additional_std_phi =
        static_cast<float>(cfg.getDouble(s, "additional_std_phi_rad", t.additional_std_phi, 0, 10));
  }
  return o;
}

}  // namespace

void ignoreSectionsNotForRbpf(Config& cfg) {
  // As `dpslam compare` does: MRPT starts with DP-SLAM's seed and pose unless [rbpf] says.
  for (const char* key : {"seed", "initial_pose"})
    if (!cfg.has("rbpf", key) && cfg.has("filter", key))
      cfg.applyOverride(std::string("rbpf.") + key + "=" + cfg.getString("filter", key, ""), false);
  const std::string motion = cfg.has("rbpf", "motion_section")
                                 ? cfg.getString("rbpf", "motion_section", "")
                                 : std::string("motion");
  for (const char* sec : {"filter", "motion", "sensor", "output", "hierarchy", "high_sensor",
                          "groundtruth", "compare"})
    if (cfg.hasSection(sec) && sec != motion) cfg.markSectionUsed(sec);
}

RbpfSettings loadRbpfSettings(Config& cfg, const std::string& config_path) {
  RbpfSettings s;
  s.mrpt_section = cfg.getString("rbpf", "mrpt_section", "MappingApplication");
  if (s.mrpt_section.empty()) throw UserError(cfg.where("rbpf", "mrpt_section") + ": empty");
  s.mrpt_config_path = cfg.getString("rbpf", "mrpt_config", "");
  // A stock rbpf-slam INI names its log in the MRPT section (relative to the INI's folder).
  const bool log_from_mrpt_section = !cfg.has("input", "log") && s.mrpt_config_path.empty() &&
                                     cfg.has(s.mrpt_section, "rawlog_file");
  if (log_from_mrpt_section)
    cfg.applyOverride("input.log=" + cfg.getString(s.mrpt_section, "rawlog_file", ""), false);
  if (!cfg.has("input", "log"))
    throw UserError(cfg.origin() + ": no log: give --log LOG, [input] log, or [" + s.mrpt_section +
                    "] rawlog_file");
  loadInputSettings(cfg, config_path, s.run);
  if (log_from_mrpt_section) s.run.log_given_by = cfg.where(s.mrpt_section, "rawlog_file");
  loadInitialPose(cfg, "rbpf", s.run);
  s.run.limits = loadRunLimits(cfg);
  s.seed = static_cast<uint64_t>(cfg.getInt("rbpf", "seed", 1, 0, 4294967295L));
  s.split_sonar = cfg.getBool("rbpf", "split_sonar", true);
  const bool motion_named = cfg.has("rbpf", "motion_section");
  s.motion_section = cfg.getString("rbpf", "motion_section", "motion");
  // Without a motion section (a stock MRPT INI has none): MRPT's default Gaussian model.
  if (motion_named || cfg.hasSection(s.motion_section))
    s.motion = loadMotion(cfg, s.motion_section, s.motion_model);
  s.run.out_dir = cfg.getString(
      "rbpf", "dir", "out/" + std::filesystem::path(config_path).stem().string() + "-rbpf");
  s.run.progress = cfg.getChoice("rbpf", "progress", "auto", {"auto", "bar", "lines", "off"});

  const auto secs = mrptSections(cfg, s.mrpt_section);
  for (const auto& sec : secs)
    for (const auto& key : cfg.keys(sec)) s.mrpt_key_names[{sec, key}] = cfg.where(sec, key);
  if (!s.mrpt_config_path.empty()) {
    const std::filesystem::path p(s.mrpt_config_path);
    if (p.is_relative())
      s.mrpt_config_path =
          (std::filesystem::path(config_path).parent_path() / p).lexically_normal().string();
    Config::fromFile(s.mrpt_config_path);  // readable and well-formed (errors name the line)
    s.mrpt_ini_text = readFileMaybeGz(s.mrpt_config_path);
    // Keys of this config's MRPT sections (e.g. --set MappingApplication.sampleSize=40, or a
    // batch parameter) override the file's, key by key.
    if (!secs.empty()) {
      mrpt::config::CConfigFileMemory merged(s.mrpt_ini_text);
      for (const auto& sec : secs)
        for (const auto& key : cfg.keys(sec)) merged.write(sec, key, cfg.getString(sec, key, ""));
      for (const auto& sec : secs) cfg.markSectionUsed(sec);
      merged.getContent(s.mrpt_ini_text);
    }
  } else {
    for (const auto& sec : secs) cfg.markSectionUsed(sec);
    s.mrpt_ini_text = sectionsText(cfg, secs);
  }
  // Let MRPT check it now, so a bad value stops the run before the log is read (dpslam-rbpf
  // then loads the rest of the options, the map-PDF's prediction settings, the same way).
  const std::string origin = s.mrpt_config_path.empty() ? cfg.origin() : s.mrpt_config_path;
  const MrptRbpfSummary mrpt =
      describeMrptRbpf(s.mrpt_ini_text, s.mrpt_section, origin, s.mrpt_key_names);
  const auto named = s.mrpt_key_names.find({s.mrpt_section, "sampleSize"});
  checkRbpfMemory(mrpt, s.run.limits,
                  named != s.mrpt_key_names.end()
                      ? named->second
                      : origin + " [" + s.mrpt_section + "] sampleSize");
  return s;
}

mrpt::obs::CSensoryFrame toSensoryFrame(const LogStep& step, const std::string& sensor,
                                        bool split_sonar) {
  using namespace mrpt::obs;
  CSensoryFrame sf;
  const auto stamp = mrpt::Clock::fromDouble(step.timestamp_s);
  if (sensor == "laser") {
    if (!step.has_laser || step.laser.ranges_m.empty()) return sf;
    sf.insert(toMrptLaserScan(step.laser, step.timestamp_s));
    return sf;
  }
  if (!step.has_sonar) return sf;
  const SonarScan& s = step.sonar;
  CObservationRange::Ptr ring;
  const auto newObs = [&] {
    auto o = CObservationRange::Create();
    o->timestamp = stamp;
    o->sensorLabel = "SONAR";
    o->minSensorDistance = static_cast<float>(s.min_range_m);
    o->maxSensorDistance = static_cast<float>(s.max_range_m);
    o->sensorConeApperture = static_cast<float>(s.cone_aperture_rad);
    return o;
  };
  for (std::size_t i = 0; i < s.beams.size(); ++i) {
    const SonarBeam& b = s.beams[i];
    const bool no_return =
        b.no_return || !(b.range_m > s.min_range_m) || b.range_m >= s.max_range_m;
    if (no_return) continue;
    CObservationRange::TMeasurement m;
    m.sensorID = static_cast<int32_t>(i);
    m.sensorPose =
        mrpt::math::TPose3D(b.sensor_pose.x_m, b.sensor_pose.y_m, 0, b.sensor_pose.theta_rad, 0, 0);
    m.sensedDistance = static_cast<float>(b.range_m);
    if (split_sonar) {
      auto o = newObs();
      o->sensedData.push_back(m);
      sf.insert(o);
    } else {
      if (!ring) ring = newObs();
      ring->sensedData.push_back(m);
    }
  }
  if (ring) sf.insert(ring);
  return sf;
}

mrpt::obs::CActionCollection toActions(const dpmap::Pose2& u, double timestamp_s,
                                       const RbpfSettings& s) {
  mrpt::obs::CActionRobotMovement2D act;
  act.timestamp = mrpt::Clock::fromDouble(timestamp_s);
  act.computeFromOdometry(mrpt::poses::CPose2D(u.x_m, u.y_m, u.theta_rad), s.motion);
  mrpt::obs::CActionCollection acts;
  acts.insert(act);
  return acts;
}

GridExport exportMrptGrid(const mrpt::maps::COccupancyGridMap2D& grid) {
  GridExport g;
  g.resolution_m = grid.getResolution();
  g.origin_x_m = grid.getXMin();
  g.origin_y_m = grid.getYMin();
  g.width = static_cast<int>(grid.getSizeX());
  g.height = static_cast<int>(grid.getSizeY());
  g.p_occupied.resize(static_cast<std::size_t>(g.width) * static_cast<std::size_t>(g.height));
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const float free = grid.getCell(x, y);
      g.p_occupied[static_cast<std::size_t>(y) * static_cast<std::size_t>(g.width) +
                   static_cast<std::size_t>(x)] =
          std::fabs(free - 0.5f) < 1e-3f ? -1.0f : 1.0f - free;
    }
  return g;
}

}  // namespace dpslam
