#include "app/Evaluation.h"

#include "app/EvalIO.h"
#include "app/FileUtil.h"
#include "app/Relations.h"

#include <cmath>
#include <filesystem>
#include <sstream>

namespace dpslam {
namespace fs = std::filesystem;

namespace {

constexpr double kRadToDeg = 57.295779513082320876798;

std::string existingRelative(Config& cfg, const std::string& config_path, const std::string& key) {
  std::string p = cfg.getString("groundtruth", key, "");
  if (p.empty()) return p;
  if (fs::path(p).is_relative())
    p = (fs::path(config_path).parent_path() / p).lexically_normal().string();
  std::error_code ec;  // e.g. a name too long for the file system: no such file, no throw
  if (!fs::is_regular_file(p, ec))
    throw UserError(cfg.where("groundtruth", key) + ": " + p + ": no such file");
  return p;
}

}  // namespace

GroundTruth loadGroundTruth(Config& cfg, const std::string& config_path) {
  GroundTruth g;
  g.trajectory = existingRelative(cfg, config_path, "trajectory");
  g.relations = existingRelative(cfg, config_path, "relations");
  g.map = existingRelative(cfg, config_path, "map");
  if (cfg.has("groundtruth", "final_pose")) {
    const auto v = cfg.getDoubleList("groundtruth", "final_pose", {});
    if (v.size() != 3)
      throw UserError(cfg.where("groundtruth", "final_pose") +
                      ": expected three numbers 'x_m y_m theta_rad'");
    g.has_final_pose = true;
    g.final_pose = {v[0], v[1], v[2]};
  }
  if (!g.map.empty()) {
    g.map_resolution_m = cfg.getDouble("groundtruth", "map_resolution_m", 0, 0, 100);
    if (!(g.map_resolution_m > 0))
      throw UserError(cfg.where("groundtruth", "map_resolution_m") +
                      ": required (> 0) with [groundtruth] map");
    const auto o = cfg.getDoubleList("groundtruth", "map_origin_m", {0, 0});
    if (o.size() != 2)
      throw UserError(cfg.where("groundtruth", "map_origin_m") +
                      ": expected two numbers 'x_m y_m' (lower-left corner of the PNG)");
    g.map_origin_x_m = o[0];
    g.map_origin_y_m = o[1];
  } else if (cfg.has("groundtruth", "map")) {
    // An empty map (e.g. --set groundtruth.map= on a config that has one) leaves the map out,
    // and with it the keys that describe it.
    for (const char* key : {"map_resolution_m", "map_origin_m"})
      if (cfg.has("groundtruth", key)) cfg.getString("groundtruth", key, "");
  }
  g.tolerance_s = cfg.getDouble("groundtruth", "tolerance_s", g.tolerance_s, 0, 1e6);
  g.relations_tolerance_s =
      cfg.getDouble("groundtruth", "relations_tolerance_s", g.relations_tolerance_s, 0, 1e6);
  if (cfg.has("groundtruth", "max_relation_dt_s"))
    g.max_relation_dt_s = cfg.getDouble("groundtruth", "max_relation_dt_s", 0, 1e-9, 1e12);
  g.rpe_delta_s = cfg.getDouble("groundtruth", "rpe_delta_s", g.rpe_delta_s, 1e-6, 1e6);
  // Parse the files now, so a broken ground truth stops the command before any run.
  if (!g.trajectory.empty()) readTrajectoryFile(g.trajectory);
  if (!g.relations.empty()) readRelations(g.relations);
  if (!g.map.empty())
    readOccupancyPng(g.map, g.map_resolution_m, g.map_origin_x_m, g.map_origin_y_m);
  return g;
}

double RunMetrics::primaryError() const {
  if (std::isfinite(ate_rmse_m)) return ate_rmse_m;
  if (std::isfinite(rel_trans_mean_m)) return rel_trans_mean_m;
  return final_error_m;
}

const char* RunMetrics::primaryErrorName(const GroundTruth& gt) {
  if (!gt.trajectory.empty()) return "ATE RMSE [m]";
  if (!gt.relations.empty()) return "mean relation error [m]";
  return "final pose error [m]";
}

MapPlacement readMapYaml(const std::string& path) {
  const std::string text = readTextFileMaybeGz(path);
  MapPlacement m;
  bool res = false, origin = false;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("resolution:", 0) == 0) {
      m.resolution_m = std::strtod(line.c_str() + 11, nullptr);
      res = m.resolution_m > 0;
    } else if (line.rfind("origin:", 0) == 0) {
      const auto b = line.find('[');
      if (b == std::string::npos) break;
      char* end = nullptr;
      m.origin_x_m = std::strtod(line.c_str() + b + 1, &end);
      if (end && *end == ',') m.origin_y_m = std::strtod(end + 1, &end);
      origin = end && *end == ',';
    }
  }
  if (!res || !origin)
    throw UserError(path + ": not a map_server YAML with 'resolution' and 'origin: [x, y, 0]'");
  return m;
}

RunMetrics evaluateRun(const std::vector<StampedPose>& traj, const GroundTruth& gt,
                       const std::string& map_png, const std::string& map_yaml,
                       double view_range_m) {
  RunMetrics m;
  m.poses = traj.size();
  if (traj.empty()) throw UserError("the trajectory is empty");
  if (!gt.trajectory.empty()) {
    const auto ref = readTrajectoryFile(gt.trajectory).poses;
    AteOptions ao;
    ao.tolerance_s = gt.tolerance_s;
    const AteResult ate = computeAte(traj, ref, ao);
    if (ate.matched == 0)
      throw UserError(gt.trajectory + ": no pose matches the trajectory's timestamps within " +
                      Json::number(gt.tolerance_s) + " s");
    m.matched = ate.matched;
    m.ate_rmse_m = ate.translation_m.rmse;
    m.ate_mean_m = ate.translation_m.mean;
    m.ate_max_m = ate.translation_m.max;
    m.ate_rot_rmse_deg = ate.rotation_deg.rmse;
    ao.align = true;
    m.ate_aligned_rmse_m = computeAte(traj, ref, ao).translation_m.rmse;
    RpeOptions ro;
    ro.tolerance_s = gt.tolerance_s;
    ro.delta = gt.rpe_delta_s;
    const RpeResult rpe = computeRpe(traj, ref, ro);
    m.rpe_trans_rmse_m = rpe.translation_m.rmse;
    m.rpe_rot_rmse_deg = rpe.rotation_deg.rmse;
    const auto matches = matchByTimestamp(traj, ref, gt.tolerance_s);
    const double t0 = traj.front().t_s;
    for (const auto& pm : matches) {
      const auto& e = traj[pm.est].pose;
      const auto& r = ref[pm.gt].pose;
      m.error_t_s.push_back(traj[pm.est].t_s - t0);
      m.error_m.push_back(std::hypot(e.x_m - r.x_m, e.y_m - r.y_m));
    }
    if (!gt.has_final_pose && !matches.empty()) {
      const auto& last = matches.back();
      const auto& e = traj[last.est].pose;
      const auto& r = ref[last.gt].pose;
      m.final_error_m = std::hypot(e.x_m - r.x_m, e.y_m - r.y_m);
      m.final_error_deg = std::fabs(dpmap::wrapAngle(e.theta_rad - r.theta_rad)) * kRadToDeg;
    }
  }
  if (!gt.relations.empty()) {
    RelationsOptions o;
    o.tolerance_s = gt.relations_tolerance_s;
    o.max_relation_dt_s = gt.max_relation_dt_s;
    const RelationsResult r = computeRelationsError(traj, readRelations(gt.relations), o);
    if (r.used == 0)
      throw UserError(gt.relations + ": no relation matches the trajectory's timestamps within " +
                      Json::number(o.tolerance_s) + " s");
    m.relations_used = r.used;
    m.rel_trans_mean_m = r.translation_m.mean;
    m.rel_trans_std_m = r.translation_m.std;
    m.rel_rot_mean_deg = r.rotation_deg.mean;
    m.rel_rot_std_deg = r.rotation_deg.std;
  }
  if (gt.has_final_pose) {
    const auto& e = traj.back().pose;
    m.final_error_m = std::hypot(e.x_m - gt.final_pose.x_m, e.y_m - gt.final_pose.y_m);
    m.final_error_deg =
        std::fabs(dpmap::wrapAngle(e.theta_rad - gt.final_pose.theta_rad)) * kRadToDeg;
  }
  if (!gt.map.empty() && !map_png.empty()) {
    const MapPlacement p = readMapYaml(map_yaml);
    const OccupancyImage est =
        readOccupancyPng(map_png, p.resolution_m, p.origin_x_m, p.origin_y_m);
    const OccupancyImage ref =
        readOccupancyPng(gt.map, gt.map_resolution_m, gt.map_origin_x_m, gt.map_origin_y_m);
    dpmap::Pose2 start = traj.front().pose;
    std::vector<dpmap::Pose2> path;  // the ground truth over the run's time span
    if (!gt.trajectory.empty()) {
      const auto g = readTrajectoryFile(gt.trajectory).poses;
      if (!g.empty()) start = g.front().pose;
      for (const StampedPose& q : g)
        if (q.t_s <= traj.back().t_s + gt.tolerance_s) path.push_back(q.pose);
    }
    const std::vector<uint8_t> in_view = view_range_m > 0 && !path.empty()
                                             ? wallsInView(ref, path, view_range_m)
                                             : std::vector<uint8_t>{};
    m.map = compareMaps(est, ref, reachableFree(ref, start.x_m, start.y_m), in_view);
    m.has_map_score = true;
    m.free_outside = freeSpaceOutside(est, ref, start.x_m, start.y_m);
  }
  return m;
}

Json toJson(const RunMetrics& m) {
  Json j = Json::object();
  j.set("poses", m.poses)
      .set("matched", m.matched)
      .set("ate_rmse_m", m.ate_rmse_m)
      .set("ate_mean_m", m.ate_mean_m)
      .set("ate_max_m", m.ate_max_m)
      .set("ate_rot_rmse_deg", m.ate_rot_rmse_deg)
      .set("ate_aligned_rmse_m", m.ate_aligned_rmse_m)
      .set("rpe_trans_rmse_m", m.rpe_trans_rmse_m)
      .set("rpe_rot_rmse_deg", m.rpe_rot_rmse_deg)
      .set("relations_used", m.relations_used)
      .set("rel_trans_mean_m", m.rel_trans_mean_m)
      .set("rel_trans_std_m", m.rel_trans_std_m)
      .set("rel_rot_mean_deg", m.rel_rot_mean_deg)
      .set("rel_rot_std_deg", m.rel_rot_std_deg)
      .set("final_error_m", m.final_error_m)
      .set("final_error_deg", m.final_error_deg);
  if (m.has_map_score)
    j.set("map", Json::object()
                     .set("agreement", m.map.agreement)
                     .set("precision", m.map.precision)
                     .set("recall", m.map.recall)
                     .set("wall_recovery", m.map.wall_recovery)
                     .set("free_outside", m.free_outside.share));
  return j;
}

}  // namespace dpslam
