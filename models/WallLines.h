#pragma once
/// Straight walls in a multiscan, and the heading they give in a rectilinear building.
///
/// Most buildings are rectilinear: their walls run along two perpendicular directions (the
/// "Manhattan world" of Coughlan & Yuille 1999; used for SLAM by Nguyen, Harati, Martinelli,
/// Siegwart & Tomatis 2006, "Orthogonal SLAM"). A wall that a keyframe's multiscan sees as a
/// line then tells the keyframe's heading modulo 90°, wherever the robot is and however far it
/// has come: what a sparse sensor's filter cannot observe along a corridor (its heading error
/// only shows over the distance travelled, which its own map absorbs).

#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace dpslam::models {

struct WallLineOptions {
  double inlier_m = 0.075;      ///< a point within this of a line supports it
  double max_gap_m = 0.5;       ///< a wall's points are no farther apart along it than this
  double min_length_m = 1.5;    ///< the shortest wall taken
  std::size_t min_points = 12;  ///< ... and the fewest points
  double max_rms_m = 0.05;      ///< a wall's points scatter about its line by at most this
  std::size_t max_lines = 3;    ///< lines taken per multiscan, the best supported first
  /// A line's heading standard deviation is at least this (its points are placed by a path
  /// whose own heading is uncertain, and the multiscans of nearby keyframes share points).
  double min_sigma_rad = 0.015;
};

struct WallLine {
  double angle_rad = 0;  ///< the line's direction, in [0, pi), in the multiscan's frame
  double sigma_rad = 0;  ///< standard deviation of angle_rad
  double length_m = 0;
  std::size_t points = 0;
};

/// The straight walls among `points` (one point per cell: a multiscan), best supported first:
/// a Hough search over directions, each line the longest run of its inliers without a gap,
/// refined by total least squares; its points are taken out before the next is sought.
std::vector<WallLine> wallLines(const std::vector<Eigen::Vector2f>& points,
                                const WallLineOptions& options = {});

/// `angle` less the nearest of `axis` + k pi/2: in [-pi/4, pi/4).
double rectilinearResidual(double angle, double axis);

/// The rectilinear axis in [0, pi/2) that the directions `angles` (weights `weights`) share
/// most: their weighted circular mean modulo pi/2.
double rectilinearAxis(const std::vector<double>& angles, const std::vector<double>& weights);

}  // namespace dpslam::models
