#include "models/OdometryErrorModel.h"

#include <cmath>
#include <random>
#include <string>

namespace dpslam::models {
namespace {

void requireSigma(double v, const char* field) {
  if (!(v >= 0) || !std::isfinite(v))
    throw dpmap::InvalidArgument(std::string(field) + " must be a finite value >= 0, got " +
                                 std::to_string(v));
}
void requireFiniteValue(double v, const char* field) {
  if (!std::isfinite(v)) throw dpmap::InvalidArgument(std::string(field) + " must be finite");
}

double gauss(dpmap::Rng& rng, double mu, double sigma) {
  if (sigma <= 0) return mu;  // no draw: a noise-free model consumes no random numbers
  std::normal_distribution<double> n(mu, sigma);
  return n(rng);
}

}  // namespace

void OdometryErrorOptions::validate() const {
  requireFiniteValue(rot_mu_rad_per_rad, "rot_mu_rad_per_rad");
  requireFiniteValue(trans_mu_m_per_m, "trans_mu_m_per_m");
  requireFiniteValue(drift_mu_rad_per_m, "drift_mu_rad_per_m");
  requireSigma(rot_sigma_rad_per_rad, "rot_sigma_rad_per_rad");
  requireSigma(trans_sigma_m_per_m, "trans_sigma_m_per_m");
  requireSigma(drift_sigma_rad_per_m, "drift_sigma_rad_per_m");
}

OdometryErrorModel::OdometryErrorModel(const OdometryErrorOptions& o) : o_(o) {
  o_.validate();
}

dpmap::Pose2 OdometryErrorModel::sample(const dpmap::Pose2& from, const dpmap::Pose2& odometry,
                                        dpmap::Rng& rng) const {
  return sampleWithErrors(from, odometry, rng, nullptr);
}

dpmap::Pose2 OdometryErrorModel::sampleWithErrors(const dpmap::Pose2& from,
                                                  const dpmap::Pose2& odometry, dpmap::Rng& rng,
                                                  OdometryErrorSample* errors) const {
  dpmap::requireFinite(from, "OdometryErrorModel::sample from");
  dpmap::requireFinite(odometry, "OdometryErrorModel::sample odometry");
  // Eq. 12: split the step into a rotation d_alpha and a translation rho. A backwards step
  // (reverse driving, fig. 10) has a negative rho and a travel direction within +-90 degrees of
  // the heading, so reversing does not look like a half turn.
  const double d_alpha = odometry.theta_rad;
  double rho = std::hypot(odometry.x_m, odometry.y_m);
  double travel_dir = rho > 0 ? std::atan2(odometry.y_m, odometry.x_m) : d_alpha;
  if (odometry.x_m < 0) {
    rho = -rho;
    travel_dir = dpmap::wrapAngle(travel_dir + 3.14159265358979323846);
  }
  const double abs_rot = std::fabs(d_alpha), abs_rho = std::fabs(rho);

  // Eq. 13: theta += d_alpha + N(mu_R, sigma_R d_alpha); mu as a fraction of the signed turn.
  const double e_rot =
      gauss(rng, o_.rot_mu_rad_per_rad * d_alpha, o_.rot_sigma_rad_per_rad * abs_rot);
  // Eq. 14: x, y += N(mu_T, rho sigma_T) along the (perturbed) travel direction; theta +=
  // N(mu_TR, rho sigma_TR).
  const double e_trans = gauss(rng, o_.trans_mu_m_per_m * rho, o_.trans_sigma_m_per_m * abs_rho);
  const double e_drift =
      gauss(rng, o_.drift_mu_rad_per_m * rho, o_.drift_sigma_rad_per_m * abs_rho);
  if (errors) *errors = {e_rot, e_trans, e_drift};

  const double dir = from.theta_rad + travel_dir + e_rot;
  const double dist = rho + e_trans;
  return {from.x_m + dist * std::cos(dir), from.y_m + dist * std::sin(dir),
          dpmap::wrapAngle(from.theta_rad + d_alpha + e_rot + e_drift)};
}

}  // namespace dpslam::models
