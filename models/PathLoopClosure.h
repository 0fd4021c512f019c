#pragma once
/// Loop closure over a SLAM path: the correction of the past that a particle filter cannot
/// make once all its particles share one history.
///
/// A particle filter's lineages meet within a few metres (stats.csv's common_ancestor_age), so
/// when the robot comes back to a place it mapped a loop earlier, every particle carries the
/// same accumulated heading error and the filter has nothing left to choose from. The path it
/// returns is right locally and bent globally. This step straightens it: keyframes along the
/// path each carry a multiscan (Beevers & Huang 2006: the readings of a stretch of path, placed
/// by the path, so that a sparse sensor's readings become enough to match), each keyframe's
/// multiscan is matched against those of keyframes a loop earlier (correlative matching over a
/// window that grows with the distance travelled since the last closure: Olson 2009), and the
/// accepted matches and the path's own increments form a pose graph (Lu & Milios 1997) whose
/// solution moves the keyframes; every step of the path follows its keyframes.

#include "dpmap/Types.h"
#include "models/WallLines.h"

#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace dpslam::models {

struct PathLoopClosureOptions {
  double keyframe_spacing_m = 1.0;  ///< a keyframe every this much travel along the path
  /// A keyframe's multiscan as the reference of later ones: the readings this far either side
  double multiscan_half_length_m = 4.0;
  double query_half_length_m = 1.5;  ///< ... and as matched against earlier ones
  double min_loop_length_m = 10;     ///< keyframes matched only this far apart along the path
  double cell_m = 0.05;              ///< the matching grid
  double match_sigma_m = 0.15;       ///< a reading's match to the nearest reading of the other
  double min_score = 0.7;            ///< mean match of a multiscan's readings to accept a loop
  /// ... and its margin over the best match farther than 0.6 m from it (a corridor matches
  /// all along: only a match that stands out is taken)
  double min_margin = 0.1;
  std::size_t min_points = 40;  ///< readings a multiscan needs to be matched
  /// The search window round the path's prediction grows with the distance travelled since
  /// the last accepted closure: xy by this fraction, heading by this many rad per metre.
  double window_xy_per_m = 0.06, window_xy_min_m = 0.6, window_xy_max_m = 3.0;
  double window_theta_per_m = 0.006, window_theta_min_rad = 0.1, window_theta_max_rad = 0.5;
  /// The path's own increments between keyframes: their standard deviations.
  double path_sigma_xy_m_per_m = 0.03, path_sigma_theta_rad_per_m = 0.01;
  std::size_t candidates_per_keyframe = 3;  ///< earlier keyframes tried per keyframe
  /// A closure whose error after the solution exceeds this (chi-square, 3 degrees of freedom)
  /// is taken for a false match and dropped.
  double max_closure_chi2 = 16.3;
  /// A loop joins the graph only once a closure at a later keyframe, at most this many
  /// keyframes on, agrees with its first: the two put the earlier stretch of path within
  /// confirm_xy_m and confirm_theta_rad of each other. 0: every closure joins at once.
  std::size_t confirm_keyframes = 0;
  double confirm_xy_m = 0.3, confirm_theta_rad = 0.1;
  /// Rectilinear walls (WallLines.h): each keyframe's straight walls, among its readings of
  /// walls_half_length_m of path either side, set its heading modulo 90° against the
  /// building's axis. The axis starts where the walls of the path's first
  /// rectilinear_axis_from_m put it (their mode), is held there while each keyframe's walls
  /// within rectilinear_gate_rad of it join the graph, and is then estimated with the path.
  /// Used only if the walls say the building is rectilinear: at least rectilinear_min_share of
  /// the lines' points lie on lines within the gate; otherwise the path is closed without them.
  bool rectilinear = false;
  double rectilinear_gate_rad = 0.05;
  double rectilinear_min_share = 0.5;
  double rectilinear_axis_from_m = 10;  ///< the axis from the lines of this much path
  /// A keyframe's walls are sought among the readings this far either side along the path
  /// (placed by the path: a longer stretch bends with its heading drift).
  double walls_half_length_m = 2;
  WallLineOptions walls;
};

struct PathLoopClosureResult {
  std::vector<dpmap::Pose2> poses;  ///< the corrected path, one pose per input pose
  std::size_t keyframes = 0;
  std::size_t matches_tried = 0;
  std::size_t closures_accepted = 0;
  std::size_t closures_dropped = 0;  ///< accepted by the match, refused by the graph
  /// Matched, but no closure at a later keyframe agreed with them: never joined the graph.
  std::size_t closures_unconfirmed = 0;
  /// Rectilinear walls: whether they set the path's heading, the keyframes they set, the share
  /// of the lines' points on lines along the axis, and the axis (rad, in [0, pi/2)).
  bool rectilinear_used = false;
  std::size_t rectilinear_keyframes = 0;
  double rectilinear_share = 0;
  double rectilinear_axis_rad = 0;
};

/// `path`: a pose per step (world frame); `points`: that step's readings with an echo, as
/// points in the robot frame. Returns the path with its loops closed; with no closure found,
/// the path as given.
PathLoopClosureResult closeLoops(const std::vector<dpmap::Pose2>& path,
                                 const std::vector<std::vector<Eigen::Vector2f>>& points,
                                 const PathLoopClosureOptions& options = {});

}  // namespace dpslam::models
