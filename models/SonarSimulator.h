#pragma once
/// Simulated sonar ring readings on a known world (thesis §3.4, §3.5).

#include "models/OccupancyWorld.h"
#include "models/RobotDescription.h"

#include <vector>

namespace dpslam::models {

struct SonarNoiseOptions {
  double sonar_sigma_m = 0.053;         ///< Gaussian range noise (thesis §3.5)
  double sonar_no_return_prob = 0.075;  ///< echo lost although an obstacle is there (7.5 %)
  /// Angular spacing of the rays traced across the cone. 0.5 degrees keeps the gap between
  /// neighbouring rays below 3.5 cm at 4 m.
  double sonar_ray_step_rad = 0.008726646259971648;

  void validate() const;  ///< sigma >= 0, probability in [0, 1], ray step > 0
};

struct SonarReading {
  double range_m = 0;      ///< distance from the sensor (on the body circle, eq. 15)
  bool no_return = false;  ///< no echo: range_m is then the max range (thesis convention)
};

class SonarSimulator {
 public:
  /// Validates both; throws dpmap::InvalidArgument naming the field.
  SonarSimulator(const RobotDescription& robot, const SonarNoiseOptions& noise);

  /// Noise-free distance from sonar i, at robot pose `pose` (world frame), to the nearest
  /// occupied cell inside its cone (not only on its axis); +infinity if none within max range.
  double trueRange(const OccupancyWorld& world, const dpmap::Pose2& pose, int i) const;
  /// A noisy reading of sonar i: first the no-return draw, then the range noise; readings
  /// at or beyond the max range are "no return" and report the max range; readings below the
  /// min range report the min range.
  SonarReading read(const OccupancyWorld& world, const dpmap::Pose2& pose, int i,
                    dpmap::Rng& rng) const;
  /// All sonars, in index order.
  std::vector<SonarReading> readRing(const OccupancyWorld& world, const dpmap::Pose2& pose,
                                     dpmap::Rng& rng) const;

  const RobotDescription& robot() const { return robot_; }
  const SonarNoiseOptions& noise() const { return noise_; }

 private:
  RobotDescription robot_;
  SonarNoiseOptions noise_;
  std::vector<dpmap::Pose2> poses_;
  std::vector<double> ray_offsets_rad_;
};

}  // namespace dpslam::models
