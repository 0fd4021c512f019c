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
  std::vector<StampedPose> smoothed;  ///< final best path through the ancestry, one per step
  std::vector<StampedPose> filtered;  ///< best estimate at each step
  GridExport grid;                    ///< the final best particle's map
  std::string stats_csv;
  RunCounters counters;
  double wall_s = 0, cpu_s = 0;
  Json summary = Json::object();  ///< mode-specific summary fields
};

/// Makes the sensor model of one step's scan; `high_level` selects [high_sensor]'s options.
template <class Cell>
using SensorFactory = std::function<std::unique_ptr<dpmap::SensorModel<Cell>>(
    const models::RangeScanData& scan, bool high_level)>;

/// Called after every processed step with the number of steps done.
using StepCallback = std::function<void(std::size_t)>;

template <class Cell>
RunOutput runFlat(const RunSettings& s, const Log& log, const dpmap::MotionModel& motion,
                  const SensorFactory<Cell>& make_sensor, const StepCallback& on_step);

template <class Cell>
RunOutput runHierarchical(const RunSettings& s, const Log& log, const dpmap::MotionModel& motion,
                          const SensorFactory<Cell>& make_sensor, const StepCallback& on_step);

/// The start pose of the run in the map frame.
dpmap::Pose2 runStartPose(const RunSettings& s, const Log& log);

}  // namespace dpslam
