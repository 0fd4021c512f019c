#pragma once
/// Geometry and sensor layout of a differential-drive robot with a sonar ring (thesis §3, fig. 8).
/// The defaults describe the MagellanPro; another robot is only another set of values.

#include "dpmap/Types.h"

#include <vector>

namespace dpslam::models {

/// Sonar ring: `sonar_count` sensors evenly spaced around the round body, sensor 0 looking
/// forward (+x of the robot frame), sensor i at angle sonar_first_angle_rad + i * 2*pi/count,
/// counter-clockwise (so sensor 1 is front-left and sensor count-1 is front-right, fig. 10).
struct SonarRingOptions {
  int sonar_count = 16;                ///< 16 sonars, 22.5 degrees apart
  double sonar_first_angle_rad = 0.0;  ///< bearing of sensor 0 in the robot frame
  double sonar_min_range_m = 0.0;      ///< readings below this are reported as this value
  double sonar_max_range_m = 4.0;      ///< thesis: 0-4 m; also the "no return" value
  double sonar_cone_aperture_rad = 0.4363323129985824;  ///< full cone angle (25 degrees)
};

/// Optional planar laser, mounted on the robot centre line.
struct LaserOptions {
  bool enabled = false;
  int beam_count = 181;
  double fov_rad = 3.141592653589793;  ///< beams span [-fov/2, +fov/2] in the sensor frame
  double max_range_m = 8.0;
  double mount_x_m = 0.0;  ///< sensor position along the robot's x axis
};

struct RobotDescription {
  double wheel_radius_m = 0.06;      ///< R (eq. 7)
  double wheel_separation_m = 0.36;  ///< 2L (eq. 8, 11): distance between the wheels
  double body_radius_m = 0.20;       ///< Rr (eq. 15): sonars sit on this circle
  SonarRingOptions sonar;
  LaserOptions laser;

  /// Throws dpmap::InvalidArgument naming the field when a value is impossible
  /// (non-positive sizes, no sonars, max range <= min range, ...).
  void validate() const;

  /// Pose of sonar i in the robot frame: on the body circle, looking outwards (eq. 15: the
  /// reading d is measured from there, so the endpoint is at d + Rr from the robot centre).
  dpmap::Pose2 sonarPose(int i) const;
  std::vector<dpmap::Pose2> sonarPoses() const;
  /// Pose of the laser in the robot frame.
  dpmap::Pose2 laserPose() const { return {laser.mount_x_m, 0.0, 0.0}; }
  /// Bearing of laser beam i in the laser frame (beam 0 on the right, counter-clockwise).
  double laserBeamAngle(int i) const;
};

}  // namespace dpslam::models
