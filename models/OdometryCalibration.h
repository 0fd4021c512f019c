#pragma once
/// The odometry's systematic heading errors, fitted to a SLAM path (Roy & Thrun 1999, "Online
/// self-calibration for mobile robots": the maximum-likelihood calibration given the robot's
/// localisation).
///
/// A robot's odometry turns a little too much or too little per radian (the wheel separation)
/// and drifts a little per metre (unequal wheel radii). Those errors grow with the distance,
/// while a motion model's random error grows with its square root, so over tens of metres a
/// filter's particles no longer cover the true heading and its map bends with the odometry.
/// Where the maps correct the odometry (a loop closed, a corner seen again), the SLAM path's
/// heading departs from the odometry's by the accumulated errors: a least-squares fit of that
/// departure against the radians turned and the metres travelled gives them. A second run of
/// the filter on the corrected odometry then starts without them.

#include "dpmap/Types.h"

#include <vector>

namespace dpslam::models {

/// In the convention of the thesis's motion model (OdometryErrorModel, eq. 13-14): the turn
/// of a step is off by rot_per_rad times the turn, which also turns its travel direction, and
/// its heading drifts by drift_rad_per_m times the (signed) distance.
struct OdometryBias {
  double rot_per_rad = 0;
  double drift_rad_per_m = 0;

  /// The increment `u` (robot frame at the start of the step) as the robot made it.
  dpmap::Pose2 corrected(const dpmap::Pose2& u) const;
};

/// The errors that best explain how `estimate`'s heading departs from `odometry`'s: both are
/// poses at the same instants (any frames; only their increments count). A weak zero-mean
/// prior keeps an error the path does not show (no turn, no travel) at zero.
OdometryBias fitOdometryBias(const std::vector<dpmap::Pose2>& odometry,
                             const std::vector<dpmap::Pose2>& estimate);

/// `odometry` (cumulative poses) with every increment corrected by `bias`; the first pose kept.
std::vector<dpmap::Pose2> correctedOdometry(const std::vector<dpmap::Pose2>& odometry,
                                            const OdometryBias& bias);

}  // namespace dpslam::models
