#pragma once
/// Scoring a finished run (a folder written by `dpslam run` or `dpslam rbpf`) against the
/// ground truth named in a [groundtruth] section. Shared by `dpslam compare` and
/// `dpslam batch`, so both methods are measured with the same metrics (EvalMetrics.h).

#include "app/Config.h"
#include "app/EvalMetrics.h"
#include "app/Json.h"
#include "app/MapWriters.h"
#include "app/TrajectoryIO.h"

#include <limits>
#include <string>
#include <vector>

namespace dpslam {

/// [groundtruth]: any of a TUM trajectory, a relations file, a reference final pose, a map.
struct GroundTruth {
  std::string trajectory;  ///< TUM or MRPT "t x y phi" file ("" = none)
  std::string relations;   ///< .relations file ("" = none)
  bool has_final_pose = false;
  dpmap::Pose2 final_pose;  ///< reference pose at the end of the log
  std::string map;          ///< PNG (dark = occupied), "" = none
  double map_resolution_m = 0;
  double map_origin_x_m = 0, map_origin_y_m = 0;
  double tolerance_s = 0.01;             ///< TUM timestamp matching
  double relations_tolerance_s = 0.001;  ///< relation stamps equal scan stamps
  double max_relation_dt_s = std::numeric_limits<double>::infinity();
  double rpe_delta_s = 1.0;

  bool any() const {
    return !trajectory.empty() || !relations.empty() || has_final_pose || !map.empty();
  }
};

/// Reads [groundtruth] (paths relative to the config's folder) and checks that every named
/// file exists. Throws UserError naming the key.
GroundTruth loadGroundTruth(Config& cfg, const std::string& config_path);

constexpr double kNoValue = std::numeric_limits<double>::quiet_NaN();

struct RunMetrics {
  std::size_t poses = 0;
  // against the ground-truth trajectory
  std::size_t matched = 0;
  double ate_rmse_m = kNoValue, ate_mean_m = kNoValue, ate_max_m = kNoValue,
         ate_rot_rmse_deg = kNoValue;
  /// ATE RMSE after the least-squares rigid (SE(2)) alignment of the trajectory to the ground
  /// truth (alignRigid2D): the shape error, without the error of the frame.
  double ate_aligned_rmse_m = kNoValue;
  double rpe_trans_rmse_m = kNoValue, rpe_rot_rmse_deg = kNoValue;
  // against the relations
  std::size_t relations_used = 0;
  double rel_trans_mean_m = kNoValue, rel_trans_std_m = kNoValue;
  double rel_rot_mean_deg = kNoValue, rel_rot_std_deg = kNoValue;
  // at the end of the log: the final_pose if given, else the last matched ground-truth pose
  double final_error_m = kNoValue, final_error_deg = kNoValue;
  /// Translation error of every matched pose, against seconds since the first pose.
  std::vector<double> error_t_s, error_m;
  // against the ground-truth map
  bool has_map_score = false;
  MapScore map;
  /// Free space outside the walls (freeSpaceOutside), from the first ground-truth pose (or the
  /// trajectory's first pose without a ground-truth trajectory).
  FreeOutsideScore free_outside;

  /// The headline error: ATE RMSE, else mean relation error, else final error.
  double primaryError() const;
  static const char* primaryErrorName(const GroundTruth& gt);
};

/// Scores `traj` (and the map PNG with its map.yaml, if `map_png` is given and the ground
/// truth has a map). Throws UserError when nothing of the trajectory matches the ground truth.
/// `view_range_m` > 0 (the sensor's range) with a ground-truth trajectory: the walls scored are
/// those in view of the ground truth's path up to the end of `traj` (wallsInView).
RunMetrics evaluateRun(const std::vector<StampedPose>& traj, const GroundTruth& gt,
                       const std::string& map_png = "", const std::string& map_yaml = "",
                       double view_range_m = 0);

/// Resolution and lower-left origin of a ROS map_server YAML as written by writePgmYaml.
struct MapPlacement {
  double resolution_m = 0, origin_x_m = 0, origin_y_m = 0;
};
MapPlacement readMapYaml(const std::string& path);

Json toJson(const RunMetrics& m);

}  // namespace dpslam
