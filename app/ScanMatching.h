#pragma once
/// Scan-matched odometry for laser logs: each step's odometry increment is refined by aligning
/// its scan with the previous one (point-to-line ICP), starting from the wheel odometry's
/// increment. DP-SLAM then samples its proposals around the refined increments, which keeps a long
/// laser log's particles near the truth where the wheel odometry drifts (MRPT's RBPF reaches the
/// same with its scan-matched "optimal" proposal). Off by default ([input] scan_matching); with
/// `mixture` the wheel odometry is kept and only part of the proposals follow the scan match.

#include "app/Log.h"

#include <cstddef>

namespace dpslam {

struct ScanMatchOptions {
  double max_correction_m = 0.3;    ///< refinements moving the increment further are rejected
  double max_correction_rad = 0.2;  ///< likewise for its rotation
  double min_goodness = 0.5;        ///< ICP's share of matched points needed to accept
  std::size_t min_points = 20;      ///< scans with fewer valid readings keep the odometry
  double max_point_range_m = 30.0;  ///< readings further away are not matched
  /// Where the match leaves a direction of the translation weakly constrained (a corridor's
  /// axis: its information below this share of the strongest direction's), the increment keeps
  /// the odometry's translation along it and takes the match's in the other direction and its
  /// rotation (Zhang, Kaess & Singh 2016's solution remapping for degenerate problems).
  double degenerate_ratio = 0.1;
};

struct ScanMatchStats {
  std::size_t refined = 0;     ///< increments replaced by the scan match
  std::size_t degenerate = 0;  ///< of those, kept the odometry along a weak direction
  std::size_t rejected = 0;    ///< matches refused (poor goodness, correction too large)
  std::size_t skipped = 0;     ///< steps without two usable scans
};

/// Rewrites `log`'s cumulative odometry from its refined increments (the first reading is
/// kept). Deterministic. Requires laser steps; steps without a laser scan keep their increment.
ScanMatchStats scanMatchOdometry(Log& log, const ScanMatchOptions& o);

/// Leaves `log`'s odometry as read and sets every step's matched_odometry: the odometry chained
/// from the refined increments, from the first reading on ([input] scan_matching = mixture).
ScanMatchStats addMatchedOdometry(Log& log, const ScanMatchOptions& o);

}  // namespace dpslam
