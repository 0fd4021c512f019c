#pragma once
/// Reader of the logs of DP-SLAM 0.1.1 (Eliazar & Parr, Duke), e.g. its sample loop5.log.

#include "app/Log.h"
#include "app/LogReader.h"

#include <string>

namespace dpslam {

/// Reads pairs of lines "Odometry x y theta" (m, rad, absolute) and "Laser N r1 ... rN"
/// (m; beams from -90 deg to +90 deg, step pi/(N-1), i.e. 1 deg for N = 181).
///
/// - The format has no timestamps: step i gets timestamp_s = i * options.dpslam_period_s
///   (0.1 s by default), so trajectories can still be written and compared by step.
/// - Readings >= options.dpslam_max_range_m (7.95 m, DP-SLAM's MAX_SENSE_RANGE; the log writes
///   8.183 for no return) are "no return" (stats.max_range_readings).
/// - An Odometry line not followed by a Laser line is folded forward (stats.empty_frames).
/// Errors: UserError "FILE:LINE: what".
Log readDpslamLog(const std::string& path, const LogReadOptions& options);

}  // namespace dpslam
