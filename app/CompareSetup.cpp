#include "app/CompareSetup.h"

#include "app/LogReader.h"
#include "app/SimulateConfig.h"

#include <algorithm>
#include <filesystem>
#include <optional>
#include <sstream>

namespace dpslam {
namespace fs = std::filesystem;

std::string sectionBlock(const Config& cfg, const std::string& section,
                         const std::vector<std::pair<std::string, std::string>>& set,
                         const std::vector<std::string>& drop) {
  std::ostringstream os;
  os << "[" << section << "]\n";
  std::vector<std::string> done;
  for (const auto& k : cfg.keys(section)) {
    if (std::find(drop.begin(), drop.end(), k) != drop.end()) continue;
    const auto it =
        std::find_if(set.begin(), set.end(), [&](const auto& kv) { return kv.first == k; });
    if (it != set.end()) {
      os << k << " = " << it->second << "\n";
      done.push_back(k);
      continue;
    }
    // sectionText gives "key = value" lines; pick this key's.
    std::istringstream in(cfg.sectionText(section));
    std::string line;
    while (std::getline(in, line)) {
      const auto eq = line.find(" = ");
      if (eq != std::string::npos && line.substr(0, eq) == k) {
        os << line << "\n";
        break;
      }
    }
  }
  for (const auto& kv : set)
    if (std::find(done.begin(), done.end(), kv.first) == done.end())
      os << kv.first << " = " << kv.second << "\n";
  return os.str() + "\n";
}

namespace {

std::string absolute(const std::string& p) {
  return p.empty() ? p : fs::absolute(p).lexically_normal().string();
}

std::string poseText(const RunSettings& s) {
  if (s.initial_pose_from_odometry) return "odometry";
  std::ostringstream os;
  os.precision(17);
  os << s.initial_pose.x_m << " " << s.initial_pose.y_m << " " << s.initial_pose.theta_rad;
  return os.str();
}

}  // namespace

namespace {

// The sections of a `dpslam run` config (config/default.ini).
const std::vector<std::string> kRunSections = {"input",  "filter",       "motion",
                                               "sensor", "loop_closure", "output",
                                               "limits", "hierarchy",    "high_sensor"};

bool isRunSection(const std::string& s) {
  return std::find(kRunSections.begin(), kRunSections.end(), s) != kRunSections.end();
}

std::string overrideSection(const std::string& o) {
  const auto dot = o.find('.');
  return dot == std::string::npos ? std::string() : o.substr(0, dot);
}

}  // namespace

CompareSetup loadCompareSetup(const std::string& config_path,
                              const std::vector<std::string>& overrides,
                              const std::string& run_out) {
  CompareSetup c;
  c.config_path = config_path;
  Config cfg = Config::fromFile(config_path);
  // [compare] dpslam_config: DP-SLAM's half is that `dpslam run` config, unchanged but for the
  // overrides of its sections; the compare file then holds no run section itself.
  std::string dpslam_path;
  if (cfg.has("compare", "dpslam_config")) {
    dpslam_path = cfg.getString("compare", "dpslam_config", "");
    if (dpslam_path.empty()) throw UserError(cfg.where("compare", "dpslam_config") + ": empty");
    if (fs::path(dpslam_path).is_relative())
      dpslam_path = (fs::path(config_path).parent_path() / dpslam_path).lexically_normal().string();
    std::error_code ec;
    if (!fs::is_regular_file(dpslam_path, ec))
      throw UserError(cfg.where("compare", "dpslam_config") + ": " + dpslam_path +
                      ": no such file");
    for (const auto& s : cfg.sections())
      if (isRunSection(s))
        throw UserError(config_path + " [" + s + "]: with [compare] dpslam_config the run " +
                        "sections come from " + dpslam_path + " (override them with --set)");
  }
  std::optional<Config> dcfg_own;
  if (!dpslam_path.empty()) dcfg_own.emplace(Config::fromFile(dpslam_path));
  Config& dcfg = dcfg_own ? *dcfg_own : cfg;  // the config DP-SLAM's sections are read from
  for (const auto& o : overrides)
    (dcfg_own && isRunSection(overrideSection(o)) ? dcfg : cfg).applyOverride(o);
  const std::string& run_path = dcfg_own ? dpslam_path : config_path;

  // DP-SLAM: exactly what `dpslam run` reads.
  if (dcfg_own) {
    c.run = validateRunConfig(dcfg, run_path).settings;
  } else {
    c.run = loadRunSettings(cfg, config_path);
    loadMotionModel(cfg, "motion");
  }
  if (dcfg_own) {
    // MRPT reads the same [input] (the log by absolute path: the run config's folder is not
    // this file's).
    std::istringstream in(dcfg.sectionText("input"));
    std::string line;
    while (std::getline(in, line)) {
      const auto eq = line.find(" = ");
      if (eq == std::string::npos) continue;
      const std::string k = line.substr(0, eq);
      cfg.applyOverride(
          "input." + k + "=" + (k == "log" ? absolute(c.run.log_path) : line.substr(eq + 3)),
          false);
    }
  }
  // MRPT: same seed and start pose as DP-SLAM unless [rbpf] says otherwise.
  if (!cfg.has("rbpf", "seed")) cfg.applyOverride("rbpf.seed=" + std::to_string(c.run.seed), false);
  if (!cfg.has("rbpf", "initial_pose"))
    cfg.applyOverride("rbpf.initial_pose=" + poseText(c.run), false);
  if (!cfg.hasSection("rbpf"))
    throw UserError(config_path + ": no [rbpf] section (MRPT's side of the comparison)");
  c.rbpf = loadRbpfSettings(cfg, config_path);
  const MrptRbpfSummary mrpt =
      describeMrptRbpf(c.rbpf.mrpt_ini_text, c.rbpf.mrpt_section,
                       c.rbpf.mrpt_config_path.empty() ? config_path : c.rbpf.mrpt_config_path,
                       c.rbpf.mrpt_key_names);
  c.rbpf_particles = mrpt.particles;
  c.rbpf_resolution_m = mrpt.resolution_m;
  if (!(c.rbpf_resolution_m > 0))
    throw UserError(config_path + " [" + c.rbpf.mrpt_section +
                    "]: the MRPT configuration builds no occupancy grid (occupancyGrid_count)");
  c.mrpt_pf_algorithm = std::to_string(mrpt.pf_algorithm);

  c.gt = loadGroundTruth(cfg, config_path);
  c.title = cfg.getString("compare", "title", fs::path(config_path).stem().string());
  c.out_dir = cfg.getString("compare", "dir", "out/" + fs::path(config_path).stem().string());
  cfg.requireAllKeysUsed();

  const std::string out = run_out.empty() ? c.out_dir : run_out;
  const std::string log_abs = absolute(c.run.log_path);
  std::ostringstream d;
  d << "; DP-SLAM's half of " << config_path;
  if (dcfg_own) d << ": " << dpslam_path << " with the overrides";
  d << " (written by dpslam compare)\n\n";
  d << sectionBlock(dcfg, "input", {{"log", log_abs}});
  if (dcfg_own) {
    for (const auto& s : dcfg.sections())
      if (s != "input" && s != "output") d << sectionBlock(dcfg, s, {});
  } else {
    for (const char* s : {"filter", "motion", "sensor"})
      if (cfg.hasSection(s)) d << sectionBlock(cfg, s, {});
  }
  d << sectionBlock(dcfg, "output", {{"dir", (fs::path(out) / "dpslam").string()}});
  c.dpslam_ini = d.str();

  std::ostringstream r;
  r << "; MRPT RBPF's half of " << config_path << " (written by dpslam compare)\n\n";
  r << sectionBlock(dcfg, "input", {{"log", log_abs}});
  std::vector<std::pair<std::string, std::string>> rb = {
      {"dir", (fs::path(out) / "rbpf").string()}};
  if (!c.rbpf.mrpt_config_path.empty())
    rb.push_back({"mrpt_config", absolute(c.rbpf.mrpt_config_path)});
  r << sectionBlock(cfg, "rbpf", rb);
  if (dcfg.hasSection("limits")) r << sectionBlock(dcfg, "limits", {});  // max_memory_mb
  if (c.rbpf.motion_section != "rbpf" && c.rbpf.motion_section != "input")
    r << sectionBlock(cfg, c.rbpf.motion_section, {});
  // With [rbpf] mrpt_config these sections hold only overrides of the file's keys.
  for (const auto& s : mrptSections(cfg, c.rbpf.mrpt_section)) r << sectionBlock(cfg, s, {});
  c.rbpf_ini = r.str();
  return c;
}

Log readCompareLog(const CompareSetup& c, RunSettings& run) {
  run = c.run;
  Log log = readLog(c.run.log_path, c.run.format, logReadOptions(c.run));
  applyVirtualSonar(run, log);
  resolveSensor(run, log);
  return log;
}

std::vector<StampedPose> deadReckoning(const Log& log, const RunSettings& run) {
  std::vector<StampedPose> odom;
  if (log.steps.empty()) return odom;
  const dpmap::Pose2 start =
      run.initial_pose_from_odometry ? log.steps.front().odometry : run.initial_pose;
  for (const auto& st : log.steps)
    odom.push_back(
        {st.timestamp_s, start.compose(log.steps.front().odometry.between(st.odometry))});
  return odom;
}

}  // namespace dpslam
