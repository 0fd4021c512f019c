#pragma once
/// The navigation functions of the thesis (§3.1): waypoint following with the velocity law of
/// eq. 1 and the sensitivities of table 1, acceleration limits, reverse driving where it avoids
/// a turn, and the reactive obstacle terms of eq. 2-5 computed from the sonar ring.

#include "models/Kinematics.h"
#include "models/SonarSimulator.h"

#include <vector>

namespace dpslam::models {

struct Waypoint {
  double x_m = 0;
  double y_m = 0;
};

struct NavigationOptions {
  double v_max_mps = 0.4;         ///< V_t,max of eq. 1
  double w_max_radps = 1.0;       ///< V_r,max of eq. 1
  double acc_max_mps2 = 0.4;      ///< translational acceleration limit
  double w_acc_max_radps2 = 2.0;  ///< rotational acceleration limit
  // Table 1 (sensitivities S of eq. 1) for the three tasks.
  double sr_rotation = 1.25;     ///< rotation only
  double st_translation = 1.00;  ///< translation (heading almost right)
  double sr_translation = 0.75;
  double st_both = 1.25;  ///< rotation and translation together
  double sr_both = 1.00;
  double rotate_only_above_rad = 0.7853981633974483;      ///< heading error above: turn in place
  double translate_only_below_rad = 0.08726646259971647;  ///< heading error below: translation
  double waypoint_tolerance_m = 0.10;  ///< a waypoint is reached within this distance
  bool allow_reverse = true;           ///< drive backwards when the waypoint is behind (fig. 10)
  double reverse_above_rad = 1.9198621771937625;  ///< heading error (110 deg) that triggers it
  bool reactive = true;                           ///< apply eq. 2-5
  double proximity_m = 0.12;                      ///< P of eq. 2: below this the translation stops
  double influence_m = 0.8;     ///< I of eq. 2: obstacles farther than this are ignored
  double front_exponent = 1.5;  ///< the exponent of eq. 3

  void validate() const;  ///< throws dpmap::InvalidArgument naming the field
};

struct NavigationCommand {
  BodyVelocity velocity;          ///< the command at the end of this period
  bool finished = false;          ///< every waypoint reached (velocity is then zero)
  bool reached_waypoint = false;  ///< the active waypoint was reached in this call
  size_t waypoint_index = 0;      ///< the active waypoint after this call
  bool reverse = false;           ///< driving backwards towards the active waypoint
};

class WaypointNavigator {
 public:
  WaypointNavigator(const NavigationOptions& o, std::vector<Waypoint> waypoints);

  /// One control period of length `dt_s`. `pose`: the pose the robot navigates by (world
  /// frame). `sonar`: the ring's latest readings, index i at bearing i*2pi/n (empty: no
  /// reactive terms). Returns the body speeds to command.
  NavigationCommand step(const dpmap::Pose2& pose, const std::vector<SonarReading>& sonar,
                         double dt_s);

  /// Eq. 1: O * V_max * (1 - 1/(|delta|/V_max + 1))^S, O the sign of delta.
  static double velocityLaw(double delta, double v_max, double sensitivity);
  /// Eq. 2: D = (min(V, I) - P) / (I - P), negative values as 0.
  static double normalisedDistance(double range_m, double proximity_m, double influence_m);
  /// Eq. 3 with sonar `front` and its neighbours: ((16 D_f + 8 (D_f-1 + D_f+1)) / 32)^e.
  static double frontFactor(const std::vector<double>& d, int front, double exponent);
  /// Eq. 4-5 in the travel frame of `front`: S_i = D(left i+1) - D(right i+1) for the pairs
  /// around `front`, P = (8 S_0 + 4 S_1 + 2 S_2 + S_3)/15. Positive: more room on the left of
  /// the travel direction (obstacles on the right), so turning left (CCW) is favoured.
  /// (Eq. 4 is printed with a '+' and a division by I; the text says the values are
  /// subtracted, and D is already normalised by eq. 2, so neither is used here.)
  static double angularProximity(const std::vector<double>& d, int front);

  size_t activeWaypoint() const { return index_; }
  bool finished() const { return index_ >= waypoints_.size(); }
  const std::vector<Waypoint>& waypoints() const { return waypoints_; }

 private:
  NavigationOptions o_;
  std::vector<Waypoint> waypoints_;
  size_t index_ = 0;
  bool reverse_ = false;
  bool direction_chosen_ = false;
  BodyVelocity last_;
};

}  // namespace dpslam::models
