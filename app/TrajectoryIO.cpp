#include "app/TrajectoryIO.h"

#include "app/Config.h"
#include "app/FileUtil.h"
#include "app/Json.h"
#include "app/TextFields.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string_view>

namespace dpslam {

namespace {
std::string formatTime(double t) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.9f", t);
  if (std::strtod(buf, nullptr) != t) std::snprintf(buf, sizeof(buf), "%.17g", t);
  return buf;
}
}  // namespace

/// A coordinate: 9 decimals (nanometres), or 17 significant digits when that is shorter and
/// exact (|v| >= 1e15: "%.9f" of 1e300 is 310 characters, which once overflowed the line buffer).
static std::string formatCoordinate(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), std::abs(v) < 1e15 ? "%.9f" : "%.17g", v);
  return buf;
}

std::vector<dpmap::Pose2> posesOf(const std::vector<StampedPose>& trajectory) {
  std::vector<dpmap::Pose2> poses;
  poses.reserve(trajectory.size());
  for (const StampedPose& p : trajectory) poses.push_back(p.pose);
  return poses;
}

std::string formatTum(const std::vector<StampedPose>& trajectory) {
  std::string out = "# timestamp x y z qx qy qz qw\n";
  out.reserve(out.size() + trajectory.size() * 96);
  char buf[96];
  for (const StampedPose& p : trajectory) {
    const double h = 0.5 * p.pose.theta_rad;
    std::snprintf(buf, sizeof(buf), " 0 0 0 %.12f %.12f\n", std::sin(h), std::cos(h));
    out += formatTime(p.t_s);
    out += ' ';
    out += formatCoordinate(p.pose.x_m);
    out += ' ';
    out += formatCoordinate(p.pose.y_m);
    out += buf;
  }
  return out;
}

void writeTum(const std::string& path, const std::vector<StampedPose>& trajectory) {
  for (const StampedPose& p : trajectory)
    if (!std::isfinite(p.t_s) || !p.pose.isFinite())
      throw UserError(path + ": cannot write a trajectory with a non-finite pose or timestamp");
  writeFileAtomic(path, formatTum(trajectory));
}

std::vector<StampedPose> readTum(const std::string& path) {
  InputFile in(path);
  std::vector<StampedPose> out;
  std::string line;
  std::vector<std::string_view> f;
  std::size_t line_no = 0;
  while (in.getline(line)) {
    ++line_no;
    logio::splitFields(line, f);
    if (f.empty() || f[0][0] == '#') continue;
    if (f.size() != 8)
      throw UserError(logio::where(path, line_no) +
                      "expected 8 fields 'timestamp x y z qx qy qz qw', found " +
                      std::to_string(f.size()));
    double v[8];
    for (int i = 0; i < 8; ++i) {
      if (!logio::parseNumber(f[i], v[i]) || !std::isfinite(v[i]))
        throw UserError(logio::where(path, line_no) + "field " + std::to_string(i + 1) +
                        " is not a finite number: '" + std::string(f[i]) + "'");
    }
    const double qx = v[4], qy = v[5], qz = v[6], qw = v[7];
    // hypot: the squares of a component beyond 1e154 overflow to inf.
    const double norm = std::hypot(std::hypot(qx, qy), std::hypot(qz, qw));
    if (std::fabs(norm - 1.0) > 1e-3)
      throw UserError(logio::where(path, line_no) +
                      "quaternion is not of unit length (|q| = " + Json::number(norm) + ")");
    StampedPose p;
    p.t_s = v[0];
    p.pose.x_m = v[1];
    p.pose.y_m = v[2];
    p.pose.theta_rad = std::atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz));
    out.push_back(p);
  }
  return out;
}

}  // namespace dpslam
