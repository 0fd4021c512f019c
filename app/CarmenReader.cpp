#include "app/CarmenReader.h"

#include "app/Config.h"
#include "app/FileUtil.h"
#include "app/Json.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string_view>
#include <vector>

namespace dpslam {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct OdomSample {
  double t_s;
  dpmap::Pose2 pose;
};

/// CARMEN readlog.c, carmen_laser_guess_angle_increment: the beam step of an old-style FLASER.
double guessAngleIncrement(std::size_t n) {
  if (n == 180 || n == 181) return kPi / 180.0;
  if (n == 360 || n == 361) return kPi / 360.0;
  if (n == 400 || n == 401) return kPi / 720.0;
  return n > 1 ? kPi / static_cast<double>(n - 1) : 0.0;
}

class CarmenParser {
 public:
  CarmenParser(const std::string& path, const LogReadOptions& opt) : path_(path), opt_(opt) {}

  Log run() {
    InputFile in(path_);
    Log log;
    log.path = path_;
    log.format = "carmen";
    std::string line;
    std::vector<std::string_view> f;
    bool scans_done = false;
    while (in.getline(line)) {
      ++line_no_;
      const std::size_t first = line.find_first_not_of(" \t");
      if (first == std::string::npos || line[first] == '#') continue;
      logio::splitFields(std::string_view(line).substr(first), f);
      if (f.empty()) continue;  // only '\r' characters (splitFields skips them too)
      ++stats_.entries;
      const std::string_view kw = f[0];
      if (kw == "ODOM") {
        parseOdom(f);
        // After the last wanted scan, one ODOM line at or after it suffices to interpolate.
        if (scans_done && odoms_.back().t_s >= steps_.back().timestamp_s) break;
      } else if (scans_done) {
        continue;
      } else if (kw == "FLASER") {
        parseFlaser(f);
      } else if (kw == "ROBOTLASER1") {
        parseRobotLaser(f);
      } else if (kw == "PARAM") {
        parseParam(f);
      } else {
        ++stats_.skipped_entries;
      }
      if (!scans_done && opt_.max_steps > 0 && steps_.size() >= opt_.max_steps) {
        scans_done = true;
        // No ODOM line so far: the laser lines' own odometry is used, nothing more to read.
        if (odoms_.empty() || odoms_.back().t_s >= steps_.back().timestamp_s) break;
      }
    }
    if (steps_.empty())
      throw UserError(path_ + ": no FLASER or ROBOTLASER1 lines: the log holds no range data");
    if (!odoms_.empty()) {
      std::stable_sort(odoms_.begin(), odoms_.end(),
                       [](const OdomSample& a, const OdomSample& b) { return a.t_s < b.t_s; });
      for (LogStep& s : steps_) s.odometry = interpolate(s.timestamp_s);
    }
    log.steps = std::move(steps_);
    log.stats = stats_;
    return log;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw UserError(logio::where(path_, line_no_) + what);
  }

  /// A scan's time: after the previous scan's, or the trajectories (one pose per scan, stamped
  /// with it) could not be written nor scored.
  double scanTime(double t) const {
    if (!steps_.empty() && !(t > steps_.back().timestamp_s))
      fail("ipc_timestamp " + Json::number(t) + " is not after the previous scan's (" +
           Json::number(steps_.back().timestamp_s) + "): scan timestamps must increase");
    return t;
  }

  double number(const std::vector<std::string_view>& f, std::size_t i, const char* what) const {
    double v = 0;
    if (i >= f.size()) fail(std::string(f[0]) + ": missing field " + what);
    if (!logio::parseNumber(f[i], v))
      fail(std::string(f[0]) + ": field " + std::to_string(i) + " (" + what +
           ") is not a number: '" + std::string(f[i]) + "'");
    if (!std::isfinite(v))
      fail(std::string(f[0]) + ": field " + std::to_string(i) + " (" + what + ") is not finite: '" +
           std::string(f[i]) + "'");
    return v;
  }

  std::size_t count(const std::vector<std::string_view>& f, std::size_t i, const char* what) const {
    const double v = number(f, i, what);
    if (v < 0 || v != std::floor(v) || v > 100000)
      fail(std::string(f[0]) + ": " + what + " is not a valid count: '" + std::string(f[i]) + "'");
    return static_cast<std::size_t>(v);
  }

  void expectFields(const std::vector<std::string_view>& f, std::size_t n,
                    const std::string& layout) const {
    if (f.size() != n)
      fail(std::string(f[0]) + ": expected " + std::to_string(n) + " fields (" + layout +
           "), found " + std::to_string(f.size()));
  }

  dpmap::Pose2 pose(const std::vector<std::string_view>& f, std::size_t i, const char* what) const {
    return {number(f, i, what), number(f, i + 1, what), number(f, i + 2, what)};
  }

  /// Ranges f[i .. i+n) into `scan`; range 0 or >= max is "no return".
  void ranges(const std::vector<std::string_view>& f, std::size_t i, std::size_t n,
              LaserScan& scan) {
    scan.ranges_m.resize(n);
    scan.valid.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      double r = 0;
      if (!logio::parseNumber(f[i + k], r))
        fail(std::string(f[0]) + ": reading " + std::to_string(k) + " is not a number: '" +
             std::string(f[i + k]) + "'");
      if (!std::isfinite(r) || r < 0)
        fail(std::string(f[0]) + ": reading " + std::to_string(k) +
             " is negative or not finite: '" + std::string(f[i + k]) + "'");
      // Ranges are kept as float: beyond its range the value would become infinite.
      if (r > std::numeric_limits<float>::max())
        fail(std::string(f[0]) + ": reading " + std::to_string(k) + " is absurdly large: '" +
             std::string(f[i + k]) + "'");
      // Valid both as read and as stored in float: a tiny reading rounds to 0, one just below
      // the maximum range may round up to it, one at it (8.183) may round down below it.
      scan.ranges_m[k] = static_cast<float>(r);
      const double stored = scan.ranges_m[k];
      const bool ok = r > 0 && r < scan.max_range_m && stored > 0 && stored < scan.max_range_m;
      scan.valid[k] = ok;
      if (!ok) ++stats_.max_range_readings;
    }
  }

  void parseOdom(const std::vector<std::string_view>& f) {
    expectFields(f, 10, "ODOM x y theta tv rv accel ipc_timestamp ipc_hostname logger_timestamp");
    odoms_.push_back({number(f, 7, "ipc_timestamp"), pose(f, 1, "x y theta")});
  }

  void parseParam(const std::vector<std::string_view>& f) {
    if (f.size() < 3) fail("PARAM: expected 'PARAM name value ...'");
    if (f[1] == "robot_front_laser_max") {
      param_max_range_m_ = number(f, 2, "robot_front_laser_max");
      if (!(param_max_range_m_ > 0)) fail("PARAM robot_front_laser_max must be > 0");
    } else if (f[1] == "laser_front_laser_resolution") {
      param_resolution_deg_ = number(f, 2, "laser_front_laser_resolution");
      if (!(param_resolution_deg_ > 0)) fail("PARAM laser_front_laser_resolution must be > 0");
    }
  }

  // FLASER n r1..rn x y theta odom_x odom_y odom_theta ipc_timestamp ipc_hostname logger_ts
  void parseFlaser(const std::vector<std::string_view>& f) {
    const std::size_t n = count(f, 1, "num_readings");
    if (n == 0) fail("FLASER: num_readings is 0");
    expectFields(f, n + 11,
                 "FLASER " + std::to_string(n) +
                     " readings, x y theta odom_x odom_y odom_theta ipc_timestamp ipc_hostname "
                     "logger_timestamp");
    LogStep step;
    step.has_laser = true;
    LaserScan& scan = step.laser;
    scan.max_range_m = opt_.laser_max_range_m > 0 ? opt_.laser_max_range_m
                       : param_max_range_m_ > 0   ? param_max_range_m_
                                                  : opt_.carmen_default_max_range_m;
    scan.angle_min_rad = -kPi / 2;
    scan.angle_step_rad =
        param_resolution_deg_ > 0 ? param_resolution_deg_ * kPi / 180.0 : guessAngleIncrement(n);
    ranges(f, 2, n, scan);
    const dpmap::Pose2 laser_pose = pose(f, n + 2, "x y theta");
    const dpmap::Pose2 odom = pose(f, n + 5, "odom_x odom_y odom_theta");
    scan.sensor_pose = odom.between(laser_pose);
    step.odometry = odom;
    step.timestamp_s = scanTime(number(f, n + 8, "ipc_timestamp"));
    steps_.push_back(std::move(step));
    logio::checkMemory(path_, steps_.size(), opt_);
  }

  // ROBOTLASER1 laser_type start_angle fov angular_res max_range accuracy remission_mode
  //   n r1..rn m rem1..remm laser_x laser_y laser_theta robot_x robot_y robot_theta
  //   tv rv forward_safety_dist side_safety_dist turn_axis ipc_timestamp ipc_hostname logger_ts
  void parseRobotLaser(const std::vector<std::string_view>& f) {
    if (f.size() < 10) fail("ROBOTLASER1: line too short");
    const std::size_t n = count(f, 8, "num_readings");
    if (n == 0) fail("ROBOTLASER1: num_readings is 0");
    if (f.size() < 10 + n)
      fail("ROBOTLASER1: fewer readings than num_readings = " + std::to_string(n));
    const std::size_t m = count(f, 9 + n, "num_remissions");
    const std::size_t k = 10 + n + m;
    expectFields(f, k + 14,
                 "ROBOTLASER1 with " + std::to_string(n) + " readings and " + std::to_string(m) +
                     " remissions");
    LogStep step;
    step.has_laser = true;
    LaserScan& scan = step.laser;
    scan.angle_min_rad = number(f, 2, "start_angle");
    scan.angle_step_rad = number(f, 4, "angular_resolution");
    const double line_max = number(f, 5, "maximum_range");
    scan.max_range_m = opt_.laser_max_range_m > 0 ? opt_.laser_max_range_m : line_max;
    if (!(scan.max_range_m > 0)) fail("ROBOTLASER1: maximum_range must be > 0");
    ranges(f, 9, n, scan);
    for (std::size_t i = 0; i < m; ++i) number(f, 10 + n + i, "remission");
    const dpmap::Pose2 laser_pose = pose(f, k, "laser_x laser_y laser_theta");
    const dpmap::Pose2 robot = pose(f, k + 3, "robot_x robot_y robot_theta");
    scan.sensor_pose = robot.between(laser_pose);
    step.odometry = robot;
    step.timestamp_s = scanTime(number(f, k + 11, "ipc_timestamp"));
    steps_.push_back(std::move(step));
    logio::checkMemory(path_, steps_.size(), opt_);
  }

  dpmap::Pose2 interpolate(double t) const {
    auto it = std::lower_bound(odoms_.begin(), odoms_.end(), t,
                               [](const OdomSample& o, double v) { return o.t_s < v; });
    if (it == odoms_.begin()) return it->pose;
    if (it == odoms_.end()) return odoms_.back().pose;
    if (it->t_s == t) return it->pose;
    const OdomSample& a = *(it - 1);
    const OdomSample& b = *it;
    const double u = (t - a.t_s) / (b.t_s - a.t_s);
    return {a.pose.x_m + u * (b.pose.x_m - a.pose.x_m), a.pose.y_m + u * (b.pose.y_m - a.pose.y_m),
            dpmap::wrapAngle(a.pose.theta_rad +
                             u * dpmap::wrapAngle(b.pose.theta_rad - a.pose.theta_rad))};
  }

  const std::string& path_;
  const LogReadOptions& opt_;
  std::size_t line_no_ = 0;
  LogReadStats stats_;
  std::vector<LogStep> steps_;
  std::vector<OdomSample> odoms_;
  double param_max_range_m_ = 0;
  double param_resolution_deg_ = 0;
};

}  // namespace

Log readCarmen(const std::string& path, const LogReadOptions& options) {
  return CarmenParser(path, options).run();
}

}  // namespace dpslam
