#include "models/SonarSimulator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

namespace dpslam::models {

void SonarNoiseOptions::validate() const {
  if (!(sonar_sigma_m >= 0) || !std::isfinite(sonar_sigma_m))
    throw dpmap::InvalidArgument("sonar_sigma_m must be a finite value >= 0");
  if (!(sonar_no_return_prob >= 0 && sonar_no_return_prob <= 1))
    throw dpmap::InvalidArgument("sonar_no_return_prob must be in [0, 1]");
  if (!(sonar_ray_step_rad > 0) || !std::isfinite(sonar_ray_step_rad))
    throw dpmap::InvalidArgument("sonar_ray_step_rad must be > 0");
}

SonarSimulator::SonarSimulator(const RobotDescription& robot, const SonarNoiseOptions& noise)
    : robot_(robot), noise_(noise) {
  robot_.validate();
  noise_.validate();
  poses_ = robot_.sonarPoses();
  const double ap = robot_.sonar.sonar_cone_aperture_rad;
  const int n = ap > 0 ? static_cast<int>(std::ceil(ap / noise_.sonar_ray_step_rad)) : 0;
  // Rays at -ap/2 ... +ap/2, evenly spaced (both edges included), axis first so that ties
  // are irrelevant (we take the minimum anyway).
  ray_offsets_rad_.push_back(0.0);
  for (int k = 0; k <= n; ++k) {
    const double off = -0.5 * ap + (n > 0 ? ap * k / n : 0.0);
    if (std::fabs(off) > 1e-12) ray_offsets_rad_.push_back(off);
  }
}

double SonarSimulator::trueRange(const OccupancyWorld& world, const dpmap::Pose2& pose,
                                 int i) const {
  if (i < 0 || i >= static_cast<int>(poses_.size()))
    throw dpmap::InvalidArgument("sonar index " + std::to_string(i) + " out of range");
  const dpmap::Pose2 s = pose.compose(poses_[static_cast<size_t>(i)]);
  const double max_r = robot_.sonar.sonar_max_range_m;
  double best = std::numeric_limits<double>::infinity();
  for (double off : ray_offsets_rad_)
    best = std::min(best, world.castRay(s.x_m, s.y_m, s.theta_rad + off, std::min(best, max_r)));
  return best <= max_r ? best : std::numeric_limits<double>::infinity();
}

SonarReading SonarSimulator::read(const OccupancyWorld& world, const dpmap::Pose2& pose, int i,
                                  dpmap::Rng& rng) const {
  const double max_r = robot_.sonar.sonar_max_range_m;
  const double min_r = robot_.sonar.sonar_min_range_m;
  const double d = trueRange(world, pose, i);
  // The draws happen whatever the geometry, so the random stream does not depend on the world.
  bool lost = false;
  if (noise_.sonar_no_return_prob > 0) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    lost = u(rng) < noise_.sonar_no_return_prob;
  }
  double e = 0;
  if (noise_.sonar_sigma_m > 0) {
    std::normal_distribution<double> n(0.0, noise_.sonar_sigma_m);
    e = n(rng);
  }
  if (lost || !std::isfinite(d)) return {max_r, true};
  const double r = d + e;
  if (r >= max_r) return {max_r, true};
  return {std::max(r, min_r), false};
}

std::vector<SonarReading> SonarSimulator::readRing(const OccupancyWorld& world,
                                                   const dpmap::Pose2& pose,
                                                   dpmap::Rng& rng) const {
  std::vector<SonarReading> out;
  out.reserve(poses_.size());
  for (int i = 0; i < static_cast<int>(poses_.size()); ++i)
    out.push_back(read(world, pose, i, rng));
  return out;
}

}  // namespace dpslam::models
