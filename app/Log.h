#pragma once
/// The in-memory form of every input log (MRPT rawlog, CARMEN, DP-SLAM 0.1.1), as the filter
/// consumes it: one step per range observation, with the odometry reading at that time.

#include "dpmap/Types.h"

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace dpslam {

/// One sonar of a ring reading. `sensor_pose` is in the robot frame (m, rad).
struct SonarBeam {
  dpmap::Pose2 sensor_pose;
  double range_m = 0;
  bool no_return = false;  ///< no echo (range 0 in MRPT's convention, or >= max range)
};

struct SonarScan {
  std::vector<SonarBeam> beams;
  double max_range_m = 4.0;
  double min_range_m = 0.0;
  double cone_aperture_rad = 0.0;  ///< full cone angle
};

/// A planar laser scan. Beam i points at angle_min_rad + i * angle_step_rad in the sensor frame.
struct LaserScan {
  dpmap::Pose2 sensor_pose;  ///< in the robot frame
  double angle_min_rad = 0;
  double angle_step_rad = 0;
  double max_range_m = 0;
  std::vector<float> ranges_m;
  std::vector<bool> valid;  ///< false: no return / max-range reading
};

struct LogStep {
  double timestamp_s = 0;  ///< the input's own timestamp (UNIX seconds), kept for ground truth
  dpmap::Pose2 odometry;   ///< cumulative odometry reading at this step (odometry frame)
  /// [input] scan_matching = mixture: the odometry chained from scan-matched increments
  /// (ScanMatching.h), in the odometry's frame; unset otherwise.
  std::optional<dpmap::Pose2> matched_odometry;
  bool has_sonar = false;
  SonarScan sonar;
  bool has_laser = false;
  LaserScan laser;
};

/// Counts of recoverable oddities met while reading, reported in summary.json.
struct LogReadStats {
  std::size_t entries = 0;             ///< records/lines read
  std::size_t max_range_readings = 0;  ///< readings treated as "no return"
  std::size_t empty_frames = 0;        ///< frames without range data (odometry folded in)
  std::size_t skipped_entries = 0;     ///< entries of other kinds (images, IMU, ...)
};

struct Log {
  std::string path;
  std::string format;  ///< "rawlog", "carmen", "dpslam"
  std::vector<LogStep> steps;
  LogReadStats stats;
  /// For a log of selected steps (app/UpdateSteps.h): steps[i] is step source_steps[i] of the
  /// log as read. Empty: every step is its own.
  std::vector<std::size_t> source_steps;
  /// The step's index in the log as read (what messages and stats.csv name).
  std::size_t sourceStep(std::size_t t) const {
    return t < source_steps.size() ? source_steps[t] : t;
  }
};

}  // namespace dpslam
