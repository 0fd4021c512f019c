#pragma once
/// Sparse, sonar-like sensing derived from a laser log (Beevers & Huang 2006, "SLAM with sparse
/// sensing"; Zhou, Hu, Liu & Khan 2022, "Efficient 2D graph SLAM for sparse sensing"): each
/// laser scan becomes a few readings at evenly spaced bearings across the laser's field, each
/// the nearest laser return within a cone around its bearing, capped at a sonar's range. The
/// result is a sonar ring like a real one (a cone, the nearest surface in it answers), scored
/// against the real laser log's references.

#include "app/Log.h"

#include <cstddef>

namespace dpslam {

struct VirtualSonarOptions {
  std::size_t count = 0;                 ///< readings per scan (0 = off)
  double cone_rad = 0.4363323129985824;  ///< full cone angle (25°)
  double max_range_m = 5.0;              ///< nearer returns only; none = no echo
};

/// One scan's readings: `count` bearings evenly spaced (one: the middle) so that every cone
/// lies inside the laser's field, the outermost half a cone in from its first and last beams
/// (a field narrower than the cone: every bearing at its middle), each from the laser's pose.
/// Throws nothing; a scan with no valid beam in a cone gives that reading no echo.
SonarScan virtualSonar(const LaserScan& laser, const VirtualSonarOptions& o);

/// Gives every step with a laser scan the virtual sonar of that scan (has_sonar = true).
void addVirtualSonar(Log& log, const VirtualSonarOptions& o);

}  // namespace dpslam
