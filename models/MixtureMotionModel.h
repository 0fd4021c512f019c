#pragma once
/// A mixture proposal (Thrun, Fox, Burgard & Dellaert 2001, "Robust Monte Carlo localization
/// for mobile robots": part of the samples drawn from where the sensor puts the robot): each
/// sample is drawn by a motion model round the odometry increment or, with probability
/// `fraction`, round an alternative increment of the same step, the scan-matched one. Where the
/// scan match is right (a wheel slip, a heading glitch the odometry's noise cannot cover) its
/// samples win the weighting; where it is wrong (a corridor that slides, a moving person) the
/// odometry's do, so neither source alone has to be trusted.

#include "dpmap/Models.h"

namespace dpslam::models {

class MixtureMotionModel : public dpmap::MotionModel {
 public:
  /// `base` must outlive this model; `alternative` is the step's other increment (robot frame
  /// at the start of the step, as the odometry increment).
  MixtureMotionModel(const dpmap::MotionModel& base, const dpmap::Pose2& alternative,
                     double fraction)
      : base_(base), alternative_(alternative), fraction_(fraction) {}

  dpmap::Pose2 sample(const dpmap::Pose2& from, const dpmap::Pose2& odometry,
                      dpmap::Rng& rng) const override {
    return base_.sample(from, rng.uniform() < fraction_ ? alternative_ : odometry, rng);
  }

 private:
  const dpmap::MotionModel& base_;
  dpmap::Pose2 alternative_;
  double fraction_;
};

}  // namespace dpslam::models
