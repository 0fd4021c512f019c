#pragma once
/// MRPT's closed-form Gaussian odometry model (CActionRobotMovement2D, mmGaussian) as a
/// dpmap::MotionModel.

#include "dpmap/Models.h"

namespace dpslam::models {

/// The parameters of mrpt::obs::CActionRobotMovement2D::TMotionModelOptions::
/// TOptions_GaussianModel, with MRPT's defaults. (MRPT labels a2 [m/deg] and a3 [deg/m] but
/// applies them to radians; the values here are used exactly as MRPT uses them.)
struct MrptGaussianOptions {
  double a1 = 0.01;                  ///< xy std per metre travelled
  double a2 = 0.05729577951308232;   ///< xy std per radian turned (MRPT: RAD2DEG(0.001))
  double a3 = 0.017453292519943295;  ///< phi std per metre travelled (MRPT: DEG2RAD(1.0))
  double a4 = 0.05;                  ///< phi std per radian turned
  double min_std_xy_m = 0.01;        ///< additional xy std
  double min_std_phi_rad = 0.003490658503988659;  ///< additional phi std (0.2 degrees)

  void validate() const;  ///< all values must be finite and >= 0
};

/// The covariance comes from MRPT itself (CActionRobotMovement2D::computeFromOdometry, which
/// builds J C J^T around the odometry increment); the sample is drawn with our dpmap::Rng as
/// mean + V sqrt(D) z (eigen-decomposition of the covariance, as MRPT's fastDrawSingleSample
/// does), because MRPT's own drawSingleSample uses MRPT's global random generator, which would
/// make runs irreproducible and not thread-safe.
class MrptGaussianMotionModel final : public dpmap::MotionModel {
 public:
  explicit MrptGaussianMotionModel(const MrptGaussianOptions& o);
  dpmap::Pose2 sample(const dpmap::Pose2& from, const dpmap::Pose2& odometry,
                      dpmap::Rng& rng) const override;
  /// The 3x3 covariance (x, y, phi) MRPT computes for `odometry`, row-major.
  void covariance(const dpmap::Pose2& odometry, double cov[9]) const;

 private:
  MrptGaussianOptions o_;
};

}  // namespace dpslam::models
