#pragma once
/// Simulated planar laser scans on a known world.

#include "models/OccupancyWorld.h"
#include "models/RobotDescription.h"

#include <vector>

namespace dpslam::models {

struct LaserNoiseOptions {
  double laser_sigma_m = 0.01;        ///< Gaussian range noise
  double laser_no_return_prob = 0.0;  ///< probability that a beam returns nothing

  void validate() const;
};

struct LaserReading {
  std::vector<float> ranges_m;  ///< beam i at RobotDescription::laserBeamAngle(i)
  std::vector<bool> valid;      ///< false: no return (range = max range)
};

class LaserSimulator {
 public:
  /// Requires robot.laser.enabled; throws dpmap::InvalidArgument otherwise or on bad values.
  LaserSimulator(const RobotDescription& robot, const LaserNoiseOptions& noise);
  /// Scan taken at robot pose `pose` (world frame). Readings at or beyond max range are invalid.
  LaserReading read(const OccupancyWorld& world, const dpmap::Pose2& pose, dpmap::Rng& rng) const;

 private:
  RobotDescription robot_;
  LaserNoiseOptions noise_;
};

}  // namespace dpslam::models
