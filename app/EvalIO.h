#pragma once
/// Input readers of `dpslam eval`: trajectories (TUM and MRPT's ground-truth text) and map PNGs.

#include "app/EvalMetrics.h"

#include <cstddef>
#include <string>
#include <vector>

namespace dpslam {

/// The trajectory text formats `dpslam eval` reads, told apart by their number of columns.
enum class TrajectoryFormat {
  Tum,         ///< 8 columns "t x y z qx qy qz qw" (TUM RGB-D benchmark; dpslam's output)
  MrptPose2d,  ///< 4 columns "t x y phi" (MRPT's ground truth: GridMapNavSimul, graphslam-engine,
               ///< CPose2DInterpolator::saveToTextFile), phi in radians
  MrptPose3d,  ///< 7 columns "t x y z yaw pitch roll" (CPose3DInterpolator::saveToTextFile)
};

/// "TUM 't x y z qx qy qz qw'", "MRPT 't x y phi'" or "MRPT 't x y z yaw pitch roll'".
const char* describeTrajectoryFormat(TrajectoryFormat format);

/// The poses of a trajectory file and the format they were read in.
struct TrajectoryFile {
  TrajectoryFormat format = TrajectoryFormat::Tum;
  std::vector<StampedPose> poses;
};

/// Reads a trajectory in any TrajectoryFormat (gzip allowed): the first data line's column count
/// decides the format, and every other data line must have as many. Timestamps (seconds; MRPT's
/// are UNIX seconds) must increase strictly; the heading is phi, yaw, or the quaternion's yaw.
/// Throws UserError "FILE:LINE: ..." for a bad line and "FILE: ..." for an unreadable or empty
/// file.
TrajectoryFile readTrajectoryFile(const std::string& path);

/// Parses trajectory text in any TrajectoryFormat; `origin` names it in errors.
TrajectoryFile parseTrajectoryFile(const std::string& text, const std::string& origin);

/// Reads a TUM trajectory (`t x y z qx qy qz qw` per line; gzip allowed) as planar poses: the
/// heading is the yaw of the quaternion, which must be of unit length within 1e-3. Timestamps must
/// increase strictly. Throws UserError
/// "FILE:LINE: ..." for a bad line and "FILE: ..." for an unreadable or empty file.
std::vector<StampedPose> readTumTrajectory(const std::string& path);

/// Parses TUM text; `origin` names it in errors.
std::vector<StampedPose> parseTumTrajectory(const std::string& text, const std::string& origin);

/// Reads a map PNG (any depth/channels, converted to 8-bit gray) and classifies its pixels with
/// classifyGray. Throws UserError naming the path if it cannot be read.
OccupancyImage readOccupancyPng(const std::string& path, double resolution_m, double origin_x_m,
                                double origin_y_m);

}  // namespace dpslam
