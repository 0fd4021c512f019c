#pragma once
/// Trajectories in the TUM RGB-D benchmark format: one pose per line,
/// "timestamp x y z qx qy qz qw" (s, m, unit quaternion), '#' comments allowed.

#include "dpmap/Types.h"

#include <string>
#include <vector>

namespace dpslam {

/// A pose with the input's own timestamp (UNIX seconds for rawlogs and CARMEN logs).
struct StampedPose {
  double t_s = 0;
  dpmap::Pose2 pose;
};

/// The poses of `trajectory`, without their timestamps.
std::vector<dpmap::Pose2> posesOf(const std::vector<StampedPose>& trajectory);

/// The TUM text for `trajectory` (planar: z = 0, quaternion of a rotation by theta about z).
/// Timestamps are written with 9 decimals, or with 17 significant digits where 9 decimals would
/// not read back as the same double, so they match the input's timestamps exactly.
std::string formatTum(const std::vector<StampedPose>& trajectory);

/// Writes formatTum(trajectory) to `path` atomically. Throws UserError.
void writeTum(const std::string& path, const std::vector<StampedPose>& trajectory);

/// Reads a TUM file. Each non-comment line must have exactly 8 finite numbers and a unit
/// quaternion (|q| within 1e-3 of 1); the heading is the quaternion's yaw. Throws UserError
/// "FILE:LINE: what".
std::vector<StampedPose> readTum(const std::string& path);

}  // namespace dpslam
