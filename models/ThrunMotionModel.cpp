#include "models/ThrunMotionModel.h"

#include <cmath>
#include <random>
#include <string>

namespace dpslam::models {

void ThrunOptions::validate() const {
  const double v[] = {alfa1_rot_rot,   alfa2_rot_trans,     alfa3_trans_trans,
                      alfa4_trans_rot, additional_std_xy_m, additional_std_phi_rad};
  const char* names[] = {"alfa1_rot_rot",   "alfa2_rot_trans",     "alfa3_trans_trans",
                         "alfa4_trans_rot", "additional_std_xy_m", "additional_std_phi_rad"};
  for (int i = 0; i < 6; ++i)
    if (!(v[i] >= 0) || !std::isfinite(v[i]))
      throw dpmap::InvalidArgument(std::string("Thrun motion model: ") + names[i] +
                                   " must be a finite value >= 0");
}

ThrunMotionModel::ThrunMotionModel(const ThrunOptions& o) : o_(o) {
  o_.validate();
}

dpmap::Pose2 ThrunMotionModel::sampleIncrement(const dpmap::Pose2& odometry,
                                               dpmap::Rng& rng) const {
  // Decomposition rot1, trans, rot2 of the increment (book p. 136; MRPT mmThrun).
  const double rot1 =
      (odometry.x_m != 0 || odometry.y_m != 0) ? std::atan2(odometry.y_m, odometry.x_m) : 0.0;
  const double trans = std::hypot(odometry.x_m, odometry.y_m);
  const double rot2 = dpmap::wrapAngle(odometry.theta_rad - rot1);
  std::normal_distribution<double> n(0.0, 1.0);
  // The order of the draws follows MRPT: rot1, trans, rot2, x, y, phi.
  const double rot1_d =
      rot1 - (o_.alfa1_rot_rot * std::fabs(rot1) + o_.alfa2_rot_trans * trans) * n(rng);
  const double trans_d = trans - (o_.alfa3_trans_trans * trans +
                                  o_.alfa4_trans_rot * (std::fabs(rot1) + std::fabs(rot2))) *
                                     n(rng);
  const double rot2_d =
      rot2 - (o_.alfa1_rot_rot * std::fabs(rot2) + o_.alfa2_rot_trans * trans) * n(rng);
  const double x = trans_d * std::cos(rot1_d) + o_.additional_std_xy_m * n(rng);
  const double y = trans_d * std::sin(rot1_d) + o_.additional_std_xy_m * n(rng);
  const double phi = rot1_d + rot2_d + o_.additional_std_phi_rad * n(rng);
  return {x, y, dpmap::wrapAngle(phi)};
}

dpmap::Pose2 ThrunMotionModel::sample(const dpmap::Pose2& from, const dpmap::Pose2& odometry,
                                      dpmap::Rng& rng) const {
  dpmap::requireFinite(from, "ThrunMotionModel::sample from");
  dpmap::requireFinite(odometry, "ThrunMotionModel::sample odometry");
  return from.compose(sampleIncrement(odometry, rng));
}

}  // namespace dpslam::models
