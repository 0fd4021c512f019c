#pragma once
/// Filter updates only after the robot moved (MRPT's localizeLinDistance / localizeAngDistance,
/// GMapping's linearUpdate / angularUpdate): the filter processes step 0 and then each step
/// whose odometry is at least `min_travel_m` away from, or turned at least `min_rotation_rad`
/// from, the last processed step's. The steps in between follow the odometry from the last
/// processed step, so the trajectories still have a pose at every scan of the log.

#include "app/Log.h"
#include "app/TrajectoryIO.h"

#include <cstddef>
#include <vector>

namespace dpslam {

struct UpdateThresholds {
  double min_travel_m = 0;      ///< [filter] update_min_travel_m (0 = no threshold)
  double min_rotation_rad = 0;  ///< [filter] update_min_rotation_rad (0 = no threshold)
  bool active() const { return min_travel_m > 0 || min_rotation_rad > 0; }
};

/// The steps the filter processes, in order: all of them when no threshold is set.
std::vector<std::size_t> selectUpdateSteps(const Log& log, const UpdateThresholds& u);

/// The selected steps of `log`, moved out of it (their scans leave `log`; the skipped steps'
/// scans are dropped, their odometry and timestamps kept), with source_steps set.
Log takeSteps(Log& log, const std::vector<std::size_t>& selected);

/// Poses at every step of `log` up to `covered` (exclusive) from `at_selected[i]`, the pose at
/// step selected[i]: a step t after selected[i] and before selected[i + 1] gets
/// at_selected[i] composed with the odometry from selected[i] to t. Steps before the first
/// pose given are left out.
std::vector<StampedPose> fillSkippedSteps(const Log& log, const std::vector<std::size_t>& selected,
                                          const std::vector<StampedPose>& at_selected,
                                          std::size_t covered);

}  // namespace dpslam
