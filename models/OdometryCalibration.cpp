#include "models/OdometryCalibration.h"

#include <cmath>

namespace dpslam::models {

namespace {

/// The signed distance of an increment: negative when the robot reversed.
double signedDistance(const dpmap::Pose2& u) {
  const double rho = std::hypot(u.x_m, u.y_m);
  return u.x_m < 0 ? -rho : rho;
}

// The fit's prior only keeps it defined when the path shows no turn or no travel: a step's
// heading departure has a standard deviation of kDepartureSigmaRad, and each error is a priori
// zero with a standard deviation of 1 (a hundred times any real odometry's).
constexpr double kDepartureSigmaRad = 0.01;
constexpr double kPriorRotPerRad = 1;
constexpr double kPriorDriftRadPerM = 1;

}  // namespace

dpmap::Pose2 OdometryBias::corrected(const dpmap::Pose2& u) const {
  const double extra_rot = rot_per_rad * u.theta_rad;
  const double c = std::cos(extra_rot), s = std::sin(extra_rot);
  return {c * u.x_m - s * u.y_m, s * u.x_m + c * u.y_m,
          u.theta_rad + extra_rot + drift_rad_per_m * signedDistance(u)};
}

OdometryBias fitOdometryBias(const std::vector<dpmap::Pose2>& odometry,
                             const std::vector<dpmap::Pose2>& estimate) {
  // Per step: departure = rot * turn + drift * distance, least squares over the steps. The
  // departure of the whole path is a random walk of the filter's own heading noise plus the
  // errors; its increments are what is independent, so the fit is over increments (a fit of
  // the cumulative departure weighs the last steps most and trades the two errors off along a
  // loop, where the turn grows with the distance).
  double saa = 0, sab = 0, sbb = 0, sad = 0, sbd = 0;
  const std::size_t n = std::min(odometry.size(), estimate.size());
  for (std::size_t i = 1; i < n; ++i) {
    const dpmap::Pose2 u = odometry[i - 1].between(odometry[i]);
    const double a = u.theta_rad, b = signedDistance(u);
    const double d =
        dpmap::wrapAngle(dpmap::wrapAngle(estimate[i].theta_rad - estimate[i - 1].theta_rad) - a);
    saa += a * a;
    sab += a * b;
    sbb += b * b;
    sad += a * d;
    sbd += b * d;
  }
  const double k = kDepartureSigmaRad * kDepartureSigmaRad;
  const double a11 = saa + k / (kPriorRotPerRad * kPriorRotPerRad);
  const double a22 = sbb + k / (kPriorDriftRadPerM * kPriorDriftRadPerM);
  const double det = a11 * a22 - sab * sab;
  OdometryBias bias;
  if (!(det > 0)) return bias;
  bias.rot_per_rad = (a22 * sad - sab * sbd) / det;
  bias.drift_rad_per_m = (a11 * sbd - sab * sad) / det;
  return bias;
}

std::vector<dpmap::Pose2> correctedOdometry(const std::vector<dpmap::Pose2>& odometry,
                                            const OdometryBias& bias) {
  std::vector<dpmap::Pose2> out;
  out.reserve(odometry.size());
  for (std::size_t i = 0; i < odometry.size(); ++i)
    out.push_back(i == 0
                      ? odometry[0]
                      : out.back().compose(bias.corrected(odometry[i - 1].between(odometry[i]))));
  return out;
}

}  // namespace dpslam::models
