#pragma once
/// A loop-closure check for logs without ground truth (loop5.log): on a route that returns to
/// its start, the laser scans of the last steps, placed along a trajectory, should fall on the
/// walls the first steps saw when placed along the same trajectory. Dead reckoning's drift
/// moves them off; a trajectory that closed the loop puts them back.

#include "app/Log.h"
#include "dpmap/Types.h"

#include <cstddef>
#include <vector>

namespace dpslam {

struct ScanAgreement {
  std::size_t endpoints = 0;  ///< beam endpoints of the late steps
  std::size_t agreeing = 0;   ///< of those, within the radius of an early endpoint
  double fraction() const {
    return endpoints ? static_cast<double>(agreeing) / static_cast<double>(endpoints) : 0.0;
  }
};

/// `poses[t]` is the robot's pose at log step t (world frame). Early steps [early_begin,
/// early_end), late steps [late_begin, late_end); laser returns shorter than `max_range_m`.
/// Endpoints are compared on a grid of `resolution_m`: a late endpoint agrees if an early
/// endpoint lies in a cell within `radius_cells` (Chebyshev) of its own.
ScanAgreement scanAgreement(const Log& log, const std::vector<dpmap::Pose2>& poses,
                            std::size_t early_begin, std::size_t early_end, std::size_t late_begin,
                            std::size_t late_end, double max_range_m, double resolution_m,
                            int radius_cells);

}  // namespace dpslam
