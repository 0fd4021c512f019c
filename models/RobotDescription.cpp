#include "models/RobotDescription.h"

#include <cmath>
#include <string>

namespace dpslam::models {
namespace {
constexpr double kPi = 3.14159265358979323846;

void require(bool ok, const char* field, const std::string& why) {
  if (!ok) throw dpmap::InvalidArgument(std::string(field) + ": " + why);
}
}  // namespace

void RobotDescription::validate() const {
  require(std::isfinite(wheel_radius_m) && wheel_radius_m > 0, "wheel_radius_m", "must be > 0");
  require(std::isfinite(wheel_separation_m) && wheel_separation_m > 0, "wheel_separation_m",
          "must be > 0");
  require(std::isfinite(body_radius_m) && body_radius_m > 0, "body_radius_m", "must be > 0");
  require(sonar.sonar_count >= 1, "sonar_count", "must be >= 1");
  require(std::isfinite(sonar.sonar_min_range_m) && sonar.sonar_min_range_m >= 0,
          "sonar_min_range_m", "must be >= 0");
  require(
      std::isfinite(sonar.sonar_max_range_m) && sonar.sonar_max_range_m > sonar.sonar_min_range_m,
      "sonar_max_range_m", "must be > sonar_min_range_m");
  require(std::isfinite(sonar.sonar_cone_aperture_rad) && sonar.sonar_cone_aperture_rad >= 0 &&
              sonar.sonar_cone_aperture_rad < kPi,
          "sonar_cone_aperture_rad", "must be in [0, pi)");
  if (laser.enabled) {
    require(laser.beam_count >= 1, "laser beam_count", "must be >= 1");
    require(std::isfinite(laser.fov_rad) && laser.fov_rad >= 0 && laser.fov_rad <= 2 * kPi,
            "laser fov_rad", "must be in [0, 2 pi]");
    require(std::isfinite(laser.max_range_m) && laser.max_range_m > 0, "laser max_range_m",
            "must be > 0");
  }
}

dpmap::Pose2 RobotDescription::sonarPose(int i) const {
  const double beta =
      dpmap::wrapAngle(sonar.sonar_first_angle_rad + 2.0 * kPi * i / sonar.sonar_count);
  return {body_radius_m * std::cos(beta), body_radius_m * std::sin(beta), beta};
}

std::vector<dpmap::Pose2> RobotDescription::sonarPoses() const {
  std::vector<dpmap::Pose2> out;
  out.reserve(static_cast<size_t>(sonar.sonar_count));
  for (int i = 0; i < sonar.sonar_count; ++i) out.push_back(sonarPose(i));
  return out;
}

double RobotDescription::laserBeamAngle(int i) const {
  if (laser.beam_count <= 1) return 0.0;
  return -0.5 * laser.fov_rad + laser.fov_rad * i / (laser.beam_count - 1);
}

}  // namespace dpslam::models
