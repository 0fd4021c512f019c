#pragma once
/// The two ways `dpslam run` runs DP-SLAM over a log: one flat filter, or the hierarchical
/// two-level filter (dpmap/Hierarchy.h). Both return the same results for the writers.

#include "app/Json.h"
#include "app/Log.h"
#include "app/MapWriters.h"
#include "app/RunSupport.h"
#include "app/TrajectoryIO.h"
#include "dpmap/Models.h"

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace dpslam {

struct RunOutput {
  std::size_t steps_done = 0;         ///< steps processed (fewer than the log's if stopped)
  std::string stop_reason;            ///< why the run stopped early (from RunHooks), or empty
  std::vector<StampedPose> smoothed;  ///< final best path through the ancestry, one per step
  std::vector<StampedPose> filtered;  ///< best estimate at each step
  GridExport grid;                    ///< the final best particle's map (empty if refused)
  std::string export_refused;         ///< why the map was not exported (a limit), or empty
  RunCounters counters;
  double wall_s = 0, cpu_s = 0;
  Json summary = Json::object();  ///< mode-specific summary fields
};

/// Makes the sensor model of one step's scan; `high_level` selects [high_sensor]'s options.
template <class Cell>
using SensorFactory = std::function<std::unique_ptr<dpmap::SensorModel<Cell>>(
    const models::RangeScanData& scan, bool high_level)>;

/// What the caller watches during a run.
struct RunHooks {
  /// Before step t (odometry increment u, its scan), with the particles that will process it
  /// (world frame; for hierarchical mode the high level's): a non-empty reason stops the run
  /// there, keeping the steps done (a stop signal, a limit).
  std::function<std::string(std::size_t t, const std::vector<dpmap::Particle>& particles,
                            const dpmap::Pose2& u, const models::RangeScanData& scan)>
      before_step;
  /// After every processed step, with the number of steps done.
  std::function<void(std::size_t)> on_step;
  /// Receives stats.csv as it is produced: the header, then rows (the hierarchical mode's
  /// high-level rows after all the low-level ones), so it never accumulates in memory.
  std::function<void(const std::string&)> write_stats;
  /// Before the final map is exported (if set): a non-empty reason (a limit it would exceed)
  /// leaves RunOutput::grid empty and becomes RunOutput::export_refused.
  std::function<std::string()> before_export;
};

/// Both throw UserError naming the log and the step if a step fails. A step the motion model
/// refuses (StepRefused, app/RunLimits.h) stops the run before it, as RunHooks::before_step.
template <class Cell>
RunOutput runFlat(const RunSettings& s, const Log& log, const dpmap::MotionModel& motion,
                  const SensorFactory<Cell>& make_sensor, const RunHooks& hooks);

template <class Cell>
RunOutput runHierarchical(const RunSettings& s, const Log& log, const dpmap::MotionModel& motion,
                          const SensorFactory<Cell>& make_sensor, const RunHooks& hooks);

/// The start pose of the run in the map frame.
dpmap::Pose2 runStartPose(const RunSettings& s, const Log& log);

}  // namespace dpslam
