#include "models/WaypointNavigator.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace dpslam::models {
namespace {
constexpr double kPi = 3.14159265358979323846;

void requirePositive(double v, const char* field) {
  if (!(v > 0) || !std::isfinite(v))
    throw dpmap::InvalidArgument(std::string(field) + " must be > 0");
}

double limitChange(double target, double previous, double max_change) {
  return previous + std::clamp(target - previous, -max_change, max_change);
}
}  // namespace

void NavigationOptions::validate() const {
  requirePositive(v_max_mps, "v_max_mps");
  requirePositive(w_max_radps, "w_max_radps");
  requirePositive(acc_max_mps2, "acc_max_mps2");
  requirePositive(w_acc_max_radps2, "w_acc_max_radps2");
  requirePositive(sr_rotation, "sr_rotation");
  requirePositive(st_translation, "st_translation");
  requirePositive(sr_translation, "sr_translation");
  requirePositive(st_both, "st_both");
  requirePositive(sr_both, "sr_both");
  requirePositive(waypoint_tolerance_m, "waypoint_tolerance_m");
  requirePositive(front_exponent, "front_exponent");
  if (!(translate_only_below_rad >= 0 && translate_only_below_rad <= rotate_only_above_rad &&
        rotate_only_above_rad <= kPi))
    throw dpmap::InvalidArgument(
        "translate_only_below_rad <= rotate_only_above_rad <= pi must hold");
  if (!(reverse_above_rad >= 0.5 * kPi && reverse_above_rad <= kPi))
    throw dpmap::InvalidArgument("reverse_above_rad must be in [pi/2, pi]");
  if (!(proximity_m >= 0 && influence_m > proximity_m) || !std::isfinite(influence_m))
    throw dpmap::InvalidArgument("0 <= proximity_m < influence_m must hold");
}

WaypointNavigator::WaypointNavigator(const NavigationOptions& o, std::vector<Waypoint> waypoints)
    : o_(o), waypoints_(std::move(waypoints)) {
  o_.validate();
  for (const auto& w : waypoints_)
    if (!std::isfinite(w.x_m) || !std::isfinite(w.y_m))
      throw dpmap::InvalidArgument("waypoint is not finite");
}

double WaypointNavigator::velocityLaw(double delta, double v_max, double sensitivity) {
  const double o = delta < 0 ? -1.0 : 1.0;  // O_t, O_r: the direction of the motion
  const double base = 1.0 - 1.0 / (std::fabs(delta) / v_max + 1.0);
  return o * v_max * std::pow(base, sensitivity);
}

double WaypointNavigator::normalisedDistance(double range_m, double proximity_m,
                                             double influence_m) {
  const double d = (std::min(range_m, influence_m) - proximity_m) / (influence_m - proximity_m);
  return std::max(d, 0.0);
}

double WaypointNavigator::frontFactor(const std::vector<double>& d, int front, double exponent) {
  const int n = static_cast<int>(d.size());
  const auto at = [&](int k) { return d[static_cast<size_t>(((k % n) + n) % n)]; };
  const double f = (16.0 * at(front) + 8.0 * (at(front - 1) + at(front + 1))) / 32.0;
  return std::pow(std::clamp(f, 0.0, 1.0), exponent);
}

double WaypointNavigator::angularProximity(const std::vector<double>& d, int front) {
  const int n = static_cast<int>(d.size());
  const auto at = [&](int k) { return d[static_cast<size_t>(((k % n) + n) % n)]; };
  // Sensors are numbered counter-clockwise, so front+1+i is on the left of the travel
  // direction and front-1-i on its right (for reverse driving, front = n/2 and the same
  // formula holds in the travel frame, which is why the thesis prints eq. 5 twice).
  const double w[] = {8, 4, 2, 1};
  double p = 0, wsum = 0;
  for (int i = 0; i < 4 && i + 1 < n / 2; ++i) {
    p += w[i] * (at(front + 1 + i) - at(front - 1 - i));
    wsum += w[i];
  }
  return wsum > 0 ? p / 15.0 : 0.0;
}

NavigationCommand WaypointNavigator::step(const dpmap::Pose2& pose,
                                          const std::vector<SonarReading>& sonar, double dt_s) {
  NavigationCommand cmd;
  if (!(dt_s > 0)) throw dpmap::InvalidArgument("navigation period must be > 0");
  // Skip every waypoint already within the tolerance.
  while (index_ < waypoints_.size() &&
         std::hypot(waypoints_[index_].x_m - pose.x_m, waypoints_[index_].y_m - pose.y_m) <
             o_.waypoint_tolerance_m) {
    ++index_;
    direction_chosen_ = false;
    cmd.reached_waypoint = true;
  }
  cmd.waypoint_index = index_;
  BodyVelocity target;
  if (index_ >= waypoints_.size()) {
    cmd.finished = true;
  } else {
    const Waypoint& wp = waypoints_[index_];
    const double dist = std::hypot(wp.x_m - pose.x_m, wp.y_m - pose.y_m);
    const double bearing = std::atan2(wp.y_m - pose.y_m, wp.x_m - pose.x_m);
    double err = dpmap::wrapAngle(bearing - pose.theta_rad);
    // Reverse driving (the MagellanPro is radially symmetric): chosen once per waypoint when
    // the waypoint lies behind, so that the robot backs up instead of turning round.
    if (!direction_chosen_) {
      reverse_ = o_.allow_reverse && std::fabs(err) > o_.reverse_above_rad;
      direction_chosen_ = true;
    }
    if (reverse_) err = dpmap::wrapAngle(err + kPi);
    const double aerr = std::fabs(err);
    // Table 1: the task decides the sensitivities.
    double v = 0, w = 0;
    if (aerr > o_.rotate_only_above_rad) {
      w = velocityLaw(err, o_.w_max_radps, o_.sr_rotation);
    } else if (aerr < o_.translate_only_below_rad) {
      v = velocityLaw(dist, o_.v_max_mps, o_.st_translation);
      w = velocityLaw(err, o_.w_max_radps, o_.sr_translation);
    } else {
      v = velocityLaw(dist, o_.v_max_mps, o_.st_both);
      w = velocityLaw(err, o_.w_max_radps, o_.sr_both);
    }
    if (reverse_) v = -v;
    target = {v, w};
  }
  // Acceleration limits, from the previous command.
  BodyVelocity out{limitChange(target.v_mps, last_.v_mps, o_.acc_max_mps2 * dt_s),
                   limitChange(target.w_radps, last_.w_radps, o_.w_acc_max_radps2 * dt_s)};
  // Reactive terms (eq. 2-5). They only slow the translation down and speed up / slow down the
  // rotation; they never change a direction.
  if (o_.reactive && sonar.size() >= 4 && !cmd.finished) {
    std::vector<double> d(sonar.size());
    for (size_t i = 0; i < sonar.size(); ++i)
      d[i] = normalisedDistance(sonar[i].range_m, o_.proximity_m, o_.influence_m);
    const int front = out.v_mps < 0 ? static_cast<int>(sonar.size() / 2) : 0;
    out.v_mps *= frontFactor(d, front, o_.front_exponent);
    const double p = angularProximity(d, front);
    if (out.w_radps * p > 0)
      out.w_radps *= 1.0 + std::fabs(p);
    else if (out.w_radps * p < 0)
      out.w_radps /= 1.0 + std::fabs(p);
    out.w_radps = std::clamp(out.w_radps, -o_.w_max_radps, o_.w_max_radps);
  }
  cmd.velocity = out;
  cmd.reverse = reverse_;
  last_ = out;
  return cmd;
}

}  // namespace dpslam::models
