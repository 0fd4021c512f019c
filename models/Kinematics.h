#pragma once
/// Differential-drive kinematics of the thesis (§3.3.1, eq. 7-11).

#include "dpmap/Types.h"

namespace dpslam::models {

/// Angular speeds of the two wheel motors (rad/s, positive = forward).
struct WheelSpeeds {
  double right_radps = 0;
  double left_radps = 0;
};

/// Body speeds: forward speed (m/s, negative = reverse) and turn rate (rad/s, CCW positive).
struct BodyVelocity {
  double v_mps = 0;
  double w_radps = 0;
};

class DiffDriveKinematics {
 public:
  /// `wheel_radius_m` is R, `wheel_separation_m` is 2L. Throws dpmap::InvalidArgument if not > 0.
  DiffDriveKinematics(double wheel_radius_m, double wheel_separation_m);

  /// Eq. 7 then eq. 8: V = R*omega per wheel, V_trans = (V_r + V_l)/2, V_rot = (V_r - V_l)/2L.
  /// (Eq. 8 is printed with the wheel angular speeds; with eq. 7 applied it is the ground speeds,
  /// which is what makes eq. 11 its inverse.)
  BodyVelocity bodyFromWheels(const WheelSpeeds& w) const;
  /// Eq. 11: omega_r = (V_t + V_r L)/R, omega_l = (V_t - V_r L)/R.
  WheelSpeeds wheelsFromBody(const BodyVelocity& b) const;

  /// Eq. 9 (trapezoidal integration over one period 1/F of the speeds at the start and the end
  /// of the period) and eq. 10 (alpha += d_rot, then x, y along the new heading). `pose` is in
  /// the world frame. Returns the new pose.
  static dpmap::Pose2 integrate(const dpmap::Pose2& pose, const BodyVelocity& start,
                                const BodyVelocity& end, double rate_hz);

  double halfSeparation() const { return half_sep_m_; }
  double wheelRadius() const { return radius_m_; }

 private:
  double radius_m_;
  double half_sep_m_;  ///< L
};

}  // namespace dpslam::models
