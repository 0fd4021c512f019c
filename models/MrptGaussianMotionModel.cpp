#include "models/MrptGaussianMotionModel.h"

#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/poses/CPosePDFGaussian.h>

#include <Eigen/Dense>

#include <cmath>
#include <random>
#include <string>

namespace dpslam::models {

void MrptGaussianOptions::validate() const {
  const double v[] = {a1, a2, a3, a4, min_std_xy_m, min_std_phi_rad};
  const char* names[] = {"a1", "a2", "a3", "a4", "min_std_xy_m", "min_std_phi_rad"};
  for (int i = 0; i < 6; ++i)
    if (!(v[i] >= 0) || !std::isfinite(v[i]))
      throw dpmap::InvalidArgument(std::string("MRPT Gaussian motion model: ") + names[i] +
                                   " must be a finite value >= 0");
}

MrptGaussianMotionModel::MrptGaussianMotionModel(const MrptGaussianOptions& o) : o_(o) {
  o_.validate();
}

void MrptGaussianMotionModel::covariance(const dpmap::Pose2& odometry, double cov[9]) const {
  mrpt::obs::CActionRobotMovement2D act;
  mrpt::obs::CActionRobotMovement2D::TMotionModelOptions opts;
  opts.modelSelection = mrpt::obs::CActionRobotMovement2D::mmGaussian;
  opts.gaussianModel = {o_.a1, o_.a2, o_.a3, o_.a4, o_.min_std_xy_m, o_.min_std_phi_rad};
  act.computeFromOdometry(mrpt::poses::CPose2D(odometry.x_m, odometry.y_m, odometry.theta_rad),
                          opts);
  const auto* g = dynamic_cast<const mrpt::poses::CPosePDFGaussian*>(act.poseChange.get());
  if (!g) throw dpmap::InvalidArgument("MRPT did not return a Gaussian pose PDF");
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) cov[3 * r + c] = g->cov(r, c);
}

dpmap::Pose2 MrptGaussianMotionModel::sample(const dpmap::Pose2& from, const dpmap::Pose2& odometry,
                                             dpmap::Rng& rng) const {
  dpmap::requireFinite(from, "MrptGaussianMotionModel::sample from");
  dpmap::requireFinite(odometry, "MrptGaussianMotionModel::sample odometry");
  double c[9];
  covariance(odometry, c);
  Eigen::Matrix3d cov;
  cov << c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8];
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  const Eigen::Vector3d sd = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d z;
  for (int i = 0; i < 3; ++i) z[i] = n(rng);
  const Eigen::Vector3d d = es.eigenvectors() * sd.cwiseProduct(z);
  return from.compose({odometry.x_m + d[0], odometry.y_m + d[1], odometry.theta_rad + d[2]});
}

}  // namespace dpslam::models
