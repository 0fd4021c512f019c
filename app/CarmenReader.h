#pragma once
/// CARMEN log reader (.clf/.log, optionally gzip-compressed).

#include "app/Log.h"
#include "app/LogReader.h"

#include <string>

namespace dpslam {

/// Reads a CARMEN log: FLASER and ROBOTLASER1 lines give the steps, ODOM lines the odometry,
/// PARAM lines robot_front_laser_max (m) and laser_front_laser_resolution (deg).
///
/// - Timestamps: each step keeps its line's own ipc_timestamp, parsed exactly (MRPT's
///   carmen_log_parse_line adds it to a caller-given start time, and carmen2rawlog passes the
///   conversion time, which breaks matching with .relations files).
/// - Odometry: if the log has ODOM lines, the ODOM poses linearly interpolated at the scan's
///   timestamp (heading along the shorter arc; before the first / after the last ODOM line,
///   that line's pose). Otherwise the odometry fields of the laser line.
/// - FLASER geometry follows CARMEN's own reader (readlog.c): first beam at -pi/2, step 1 deg
///   for 180/181 readings, 0.5 deg for 360/361, 0.25 deg for 400/401, else pi/(n-1); the PARAM
///   laser_front_laser_resolution overrides the step. The sensor pose is the laser pose field
///   expressed in the odometry pose field's frame (zero for Intel and MIT CSAIL).
/// - ROBOTLASER1 carries its own start angle, angular resolution and maximum range.
/// - Readings at or beyond the maximum range, or 0, are "no return" (stats.max_range_readings).
/// - Other keywords (RLASER, RAWLASER*, TRUEPOS, SYNC, ...) are counted in stats.skipped_entries.
/// Errors: UserError "FILE:LINE: what".
Log readCarmen(const std::string& path, const LogReadOptions& options);

}  // namespace dpslam
