#pragma once
/// MRPT rawlog reader: action/sensory-frame pairs and observation-only layouts, gzip or plain.

#include "app/Log.h"
#include "app/LogReader.h"

#include <string>

namespace dpslam {

/// Reads an MRPT rawlog object by object (never the whole file in memory).
///
/// - Action/sensory-frame layout: the increments of every CActionRobotMovement2D (mean of its
///   pose-change pdf) are accumulated into cumulative odometry starting at (0,0,0).
/// - Observation-only layout: each CObservationOdometry gives the absolute odometry.
/// - One step per sensory frame that holds range data (CObservation2DRangeScan: the first one is
///   the laser; CObservationRange: all entries form the sonar ring). In the observation-only
///   layout, one step per range observation; a laser and a sonar observation with the same
///   timestamp and no odometry between them share a step.
/// - Frames without range data fold their odometry forward (stats.empty_frames); observations
///   of other classes are counted in stats.skipped_entries.
/// Errors: UserError "FILE: entry N: what".
Log readRawlog(const std::string& path, const LogReadOptions& options);

}  // namespace dpslam
