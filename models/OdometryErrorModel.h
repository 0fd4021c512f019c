#pragma once
/// The thesis's odometry error model (§3.3.2, eq. 12-14), used both to corrupt the simulated
/// odometry and as the particle filter's proposal.

#include "dpmap/Models.h"

namespace dpslam::models {

/// Error parameters. Each step is split into a rotation (eq. 13) and a translation (eq. 14).
/// The thesis writes N(mu, sigma * motion): sigma grows with the rotation / distance of the step.
/// Here mu is scaled by the motion too (a systematic error per radian / per metre, e.g. a
/// mis-calibrated wheel separation or wheel radius) so that a robot at rest does not drift and
/// the bias does not depend on how the path is cut into steps.
struct OdometryErrorOptions {
  double rot_mu_rad_per_rad = 0.0;      ///< mu_R: systematic rotation error per radian turned
  double rot_sigma_rad_per_rad = 0.05;  ///< sigma_R: rotation noise per radian turned (eq. 13)
  double trans_mu_m_per_m = 0.0;        ///< mu_T: systematic distance error per metre
  double trans_sigma_m_per_m = 0.05;    ///< sigma_T: distance noise per metre (eq. 14)
  double drift_mu_rad_per_m = 0.0;      ///< mu_TR: heading drift per metre travelled
  double drift_sigma_rad_per_m = 0.02;  ///< sigma_TR: heading noise per metre (eq. 14)

  /// Throws dpmap::InvalidArgument naming the field if a sigma is negative or a value is NaN.
  void validate() const;
};

/// The realised errors of one sample, for tests and diagnostics.
struct OdometryErrorSample {
  double rot_error_rad = 0;    ///< added to the rotation (eq. 13)
  double trans_error_m = 0;    ///< added to the signed distance (eq. 14)
  double drift_error_rad = 0;  ///< added to the heading after the translation (eq. 14)
};

class OdometryErrorModel final : public dpmap::MotionModel {
 public:
  explicit OdometryErrorModel(const OdometryErrorOptions& o);

  /// `odometry` is the increment in the robot frame at the start of the step. The step is: turn
  /// by d_alpha = odometry.theta + N(mu_R d_alpha, sigma_R |d_alpha|) (eq. 13), then travel the
  /// signed distance rho (negative when reversing) + N(mu_T rho, sigma_T |rho|) along the
  /// travel direction rotated by the rotation error, then turn by N(mu_TR rho, sigma_TR |rho|)
  /// (eq. 14). For a step of eq. 10 the travel direction is the new heading, as in eq. 14.
  /// With all sigmas and mus 0 the result is exactly from ⊕ odometry.
  dpmap::Pose2 sample(const dpmap::Pose2& from, const dpmap::Pose2& odometry,
                      dpmap::Rng& rng) const override;

  /// Same as sample(), also returning the errors drawn.
  dpmap::Pose2 sampleWithErrors(const dpmap::Pose2& from, const dpmap::Pose2& odometry,
                                dpmap::Rng& rng, OdometryErrorSample* errors) const;

  const OdometryErrorOptions& options() const { return o_; }

 private:
  OdometryErrorOptions o_;
};

}  // namespace dpslam::models
