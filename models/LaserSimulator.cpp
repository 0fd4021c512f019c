#include "models/LaserSimulator.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace dpslam::models {

void LaserNoiseOptions::validate() const {
  if (!(laser_sigma_m >= 0) || !std::isfinite(laser_sigma_m))
    throw dpmap::InvalidArgument("laser_sigma_m must be a finite value >= 0");
  if (!(laser_no_return_prob >= 0 && laser_no_return_prob <= 1))
    throw dpmap::InvalidArgument("laser_no_return_prob must be in [0, 1]");
}

LaserSimulator::LaserSimulator(const RobotDescription& robot, const LaserNoiseOptions& noise)
    : robot_(robot), noise_(noise) {
  robot_.validate();
  noise_.validate();
  if (!robot_.laser.enabled) throw dpmap::InvalidArgument("the robot has no laser configured");
}

LaserReading LaserSimulator::read(const OccupancyWorld& world, const dpmap::Pose2& pose,
                                  dpmap::Rng& rng) const {
  const dpmap::Pose2 s = pose.compose(robot_.laserPose());
  const int n = robot_.laser.beam_count;
  const double max_r = robot_.laser.max_range_m;
  LaserReading out;
  out.ranges_m.resize(static_cast<size_t>(n));
  out.valid.resize(static_cast<size_t>(n));
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int i = 0; i < n; ++i) {
    const double d = world.castRay(s.x_m, s.y_m, s.theta_rad + robot_.laserBeamAngle(i), max_r);
    const bool lost = noise_.laser_no_return_prob > 0 && u(rng) < noise_.laser_no_return_prob;
    const double e = noise_.laser_sigma_m > 0 ? noise_.laser_sigma_m * g(rng) : 0.0;
    const double r = d + e;
    const bool ok = !lost && std::isfinite(d) && r < max_r;
    out.ranges_m[static_cast<size_t>(i)] = static_cast<float>(ok ? std::max(r, 0.0) : max_r);
    out.valid[static_cast<size_t>(i)] = ok;
  }
  return out;
}

}  // namespace dpslam::models
