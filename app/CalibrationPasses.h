#pragma once
/// `[filter] calibration_passes`: the filter runs over the log more than once, each run after
/// the first on the odometry corrected by the systematic errors fitted to the previous run's
/// path (models/OdometryCalibration.h).

#include "app/Log.h"
#include "app/TrajectoryIO.h"
#include "models/OdometryCalibration.h"

#include <vector>

namespace dpslam {

/// The log's cumulative odometry, one pose per step.
std::vector<dpmap::Pose2> odometryPoses(const Log& log);

/// Replaces the log's odometry by `poses` (one per step).
void setOdometryPoses(Log& log, const std::vector<dpmap::Pose2>& poses);

/// The errors of `odometry` (the log's raw odometry, one pose per step of `log`) that explain
/// a run's smoothed path; the path's poses are matched to the log's steps by timestamp.
models::OdometryBias fitToPath(const Log& log, const std::vector<dpmap::Pose2>& odometry,
                               const std::vector<StampedPose>& path);

}  // namespace dpslam
