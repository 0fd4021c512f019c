#pragma once
/// The odometry motion model of Thrun, Burgard & Fox, "Probabilistic Robotics" (2005) p. 136,
/// exactly as MRPT's CActionRobotMovement2D (mmThrun) samples it, as a dpmap::MotionModel.

#include "dpmap/Models.h"

namespace dpslam::models {

/// Mirrors CActionRobotMovement2D::TMotionModelOptions::TOptions_ThrunModel, MRPT defaults.
/// As in MRPT the alphas multiply standard deviations (not variances as in the book).
struct ThrunOptions {
  double alfa1_rot_rot = 0.05;                    ///< rad of rot std per rad of rotation
  double alfa2_rot_trans = 0.06981317007977318;   ///< rad of rot std per m (DEG2RAD(4))
  double alfa3_trans_trans = 0.01;                ///< m of trans std per m
  double alfa4_trans_rot = 0.005729577951308232;  ///< m of trans std per rad (RAD2DEG(1e-4))
  double additional_std_xy_m = 0.001;
  double additional_std_phi_rad = 0.0008726646259971648;  ///< 0.05 degrees

  void validate() const;  ///< all values must be finite and >= 0
};

/// MRPT draws this model with its global random generator; this class reimplements MRPT's
/// formulas (drawSingleSample_modelThrun) drawing from our dpmap::Rng, so a run is
/// reproducible from the config seed and sampling is thread-safe.
class ThrunMotionModel final : public dpmap::MotionModel {
 public:
  explicit ThrunMotionModel(const ThrunOptions& o);
  dpmap::Pose2 sample(const dpmap::Pose2& from, const dpmap::Pose2& odometry,
                      dpmap::Rng& rng) const override;
  /// The sampled increment (robot frame), without composing with a start pose.
  dpmap::Pose2 sampleIncrement(const dpmap::Pose2& odometry, dpmap::Rng& rng) const;

 private:
  ThrunOptions o_;
};

}  // namespace dpslam::models
