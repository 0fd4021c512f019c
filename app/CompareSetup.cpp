#include "app/CompareSetup.h"

#include "app/SimulateConfig.h"

#include <algorithm>
#include <filesystem>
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

CompareSetup loadCompareSetup(const std::string& config_path,
                              const std::vector<std::string>& overrides,
                              const std::string& run_out) {
  CompareSetup c;
  c.config_path = config_path;
  Config cfg = Config::fromFile(config_path);
  for (const auto& o : overrides) cfg.applyOverride(o);

  // DP-SLAM: exactly what `dpslam run` reads.
  c.run = loadRunSettings(cfg, config_path);
  loadMotionModel(cfg, "motion");
  // MRPT: same seed and start pose as DP-SLAM unless [rbpf] says otherwise.
  if (!cfg.has("rbpf", "seed")) cfg.applyOverride("rbpf.seed=" + std::to_string(c.run.seed));
  if (!cfg.has("rbpf", "initial_pose")) cfg.applyOverride("rbpf.initial_pose=" + poseText(c.run));
  if (!cfg.hasSection("rbpf"))
    throw UserError(config_path + ": no [rbpf] section (MRPT's side of the comparison)");
  c.rbpf = loadRbpfSettings(cfg, config_path);
  const MrptRbpfSummary mrpt =
      describeMrptRbpf(c.rbpf.mrpt_ini_text, c.rbpf.mrpt_section,
                       c.rbpf.mrpt_config_path.empty() ? config_path : c.rbpf.mrpt_config_path);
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
  d << "; DP-SLAM's half of " << config_path << " (written by dpslam compare)\n\n";
  d << sectionBlock(cfg, "input", {{"log", log_abs}});
  for (const char* s : {"filter", "motion", "sensor"})
    if (cfg.hasSection(s)) d << sectionBlock(cfg, s, {});
  d << sectionBlock(cfg, "output", {{"dir", (fs::path(out) / "dpslam").string()}});
  c.dpslam_ini = d.str();

  std::ostringstream r;
  r << "; MRPT RBPF's half of " << config_path << " (written by dpslam compare)\n\n";
  r << sectionBlock(cfg, "input", {{"log", log_abs}});
  std::vector<std::pair<std::string, std::string>> rb = {
      {"dir", (fs::path(out) / "rbpf").string()}};
  if (!c.rbpf.mrpt_config_path.empty())
    rb.push_back({"mrpt_config", absolute(c.rbpf.mrpt_config_path)});
  r << sectionBlock(cfg, "rbpf", rb);
  if (c.rbpf.motion_section != "rbpf" && c.rbpf.motion_section != "input")
    r << sectionBlock(cfg, c.rbpf.motion_section, {});
  // With [rbpf] mrpt_config these sections hold only overrides of the file's keys.
  for (const auto& s : mrptSections(cfg, c.rbpf.mrpt_section)) r << sectionBlock(cfg, s, {});
  c.rbpf_ini = r.str();
  return c;
}

}  // namespace dpslam
