#pragma once
/// The filter's passes over a log for `dpslam run`: the passes of [filter]
/// calibration_passes, each after the first on the odometry corrected by the errors fitted to
/// the one before; the last pass; and [loop_closure], the path straightened and the map
/// written again along it.

#include "app/Log.h"
#include "app/RunLimits.h"
#include "app/RunModes.h"
#include "app/RunSupport.h"
#include "dpmap/Models.h"

#include <functional>
#include <string>

namespace dpslam {

/// Runs the filter over `run_log` as `s` says. A pass stopped by a signal or a limit is the
/// result, else the last pass; the result's stats rows go to `write_stats`. Its summary holds
/// "loop_closure" (when the closure step ran) and "odometry_calibration". `run_log`'s
/// odometry is as read again on return.
RunOutput runPasses(const RunSettings& s, const dpmap::MotionModel& motion, Log& run_log,
                    MapBounds& bounds, Progress& progress,
                    const std::function<void(const std::string&)>& write_stats);

}  // namespace dpslam
