#include "models/Kinematics.h"

#include <cmath>
#include <string>

namespace dpslam::models {

DiffDriveKinematics::DiffDriveKinematics(double wheel_radius_m, double wheel_separation_m)
    : radius_m_(wheel_radius_m), half_sep_m_(0.5 * wheel_separation_m) {
  if (!(wheel_radius_m > 0) || !std::isfinite(wheel_radius_m))
    throw dpmap::InvalidArgument("wheel_radius_m must be > 0, got " +
                                 std::to_string(wheel_radius_m));
  if (!(wheel_separation_m > 0) || !std::isfinite(wheel_separation_m))
    throw dpmap::InvalidArgument("wheel_separation_m must be > 0, got " +
                                 std::to_string(wheel_separation_m));
}

BodyVelocity DiffDriveKinematics::bodyFromWheels(const WheelSpeeds& w) const {
  const double vr = radius_m_ * w.right_radps;  // eq. 7
  const double vl = radius_m_ * w.left_radps;
  return {0.5 * (vr + vl), (vr - vl) / (2.0 * half_sep_m_)};  // eq. 8
}

WheelSpeeds DiffDriveKinematics::wheelsFromBody(const BodyVelocity& b) const {
  return {(b.v_mps + b.w_radps * half_sep_m_) / radius_m_,  // eq. 11
          (b.v_mps - b.w_radps * half_sep_m_) / radius_m_};
}

dpmap::Pose2 DiffDriveKinematics::integrate(const dpmap::Pose2& pose, const BodyVelocity& start,
                                            const BodyVelocity& end, double rate_hz) {
  if (!(rate_hz > 0)) throw dpmap::InvalidArgument("integration rate must be > 0 Hz");
  const double d_trans = (start.v_mps + end.v_mps) / (2.0 * rate_hz);  // eq. 9
  const double d_rot = (start.w_radps + end.w_radps) / (2.0 * rate_hz);
  const double alpha = dpmap::wrapAngle(pose.theta_rad + d_rot);  // eq. 10
  return {pose.x_m + d_trans * std::cos(alpha), pose.y_m + d_trans * std::sin(alpha), alpha};
}

}  // namespace dpslam::models
