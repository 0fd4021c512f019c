#include "app/DpslamLogReader.h"

#include "app/Config.h"
#include "app/FileUtil.h"

#include <cmath>
#include <limits>
#include <string_view>
#include <vector>

namespace dpslam {

Log readDpslamLog(const std::string& path, const LogReadOptions& options) {
  constexpr double kPi = 3.14159265358979323846;
  const double max_range =
      options.laser_max_range_m > 0 ? options.laser_max_range_m : options.dpslam_max_range_m;
  InputFile in(path);
  Log log;
  log.path = path;
  log.format = "dpslam";
  std::string line;
  std::vector<std::string_view> f;
  std::size_t line_no = 0;
  bool have_odometry = false;
  bool odometry_used = true;  // the last Odometry line already produced a step
  dpmap::Pose2 odometry;
  auto fail = [&](const std::string& what) { throw UserError(logio::where(path, line_no) + what); };
  auto number = [&](std::string_view s, const std::string& what) {
    double v = 0;
    if (!logio::parseNumber(s, v)) fail(what + " is not a number: '" + std::string(s) + "'");
    if (!std::isfinite(v)) fail(what + " is not finite: '" + std::string(s) + "'");
    return v;
  };
  while (in.getline(line)) {
    ++line_no;
    const std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    logio::splitFields(std::string_view(line).substr(first), f);
    if (f.empty()) continue;  // only '\r' characters (splitFields skips them too)
    ++log.stats.entries;
    if (f[0] == "Odometry") {
      if (f.size() != 4)
        fail("expected 'Odometry x y theta' (4 fields), found " + std::to_string(f.size()));
      if (!odometry_used) ++log.stats.empty_frames;  // an Odometry line without its Laser line
      odometry = {number(f[1], "Odometry x"), number(f[2], "Odometry y"),
                  number(f[3], "Odometry theta")};
      have_odometry = true;
      odometry_used = false;
    } else if (f[0] == "Laser") {
      if (!have_odometry) fail("Laser line before any Odometry line");
      if (f.size() < 2) fail("expected 'Laser N r1 ... rN'");
      const double nd = number(f[1], "Laser reading count");
      if (nd < 2 || nd > 100000 || nd != std::floor(nd))
        fail("Laser reading count must be an integer >= 2, found '" + std::string(f[1]) + "'");
      const auto n = static_cast<std::size_t>(nd);
      if (f.size() != n + 2)
        fail("Laser declares " + std::to_string(n) + " readings but the line has " +
             std::to_string(f.size() - 2));
      LogStep step;
      // DP-SLAM 0.1.1 logs have no time: synthesise a fixed-rate clock from the step index.
      step.timestamp_s = static_cast<double>(log.steps.size()) * options.dpslam_period_s;
      step.odometry = odometry;
      step.has_laser = true;
      LaserScan& scan = step.laser;
      scan.angle_min_rad = -kPi / 2;
      scan.angle_step_rad = kPi / static_cast<double>(n - 1);
      scan.max_range_m = max_range;
      scan.ranges_m.resize(n);
      scan.valid.resize(n);
      for (std::size_t i = 0; i < n; ++i) {
        const double r = number(f[i + 2], "Laser reading " + std::to_string(i));
        if (r < 0)
          fail("Laser reading " + std::to_string(i) + " is negative: " + std::string(f[i + 2]));
        // Ranges are kept as float: beyond its range the value would become infinite.
        if (r > std::numeric_limits<float>::max())
          fail("Laser reading " + std::to_string(i) +
               " is absurdly large: " + std::string(f[i + 2]));
        // Valid both as read and as stored in float: a tiny reading rounds to 0, one just below
        // the maximum range may round up to it, one at it (8.183) may round down below it.
        scan.ranges_m[i] = static_cast<float>(r);
        const double stored = scan.ranges_m[i];
        const bool ok = r > 0 && r < max_range && stored > 0 && stored < max_range;
        scan.valid[i] = ok;
        if (!ok) ++log.stats.max_range_readings;
      }
      log.steps.push_back(std::move(step));
      logio::checkMemory(path, log.steps.size(), options);
      odometry_used = true;
      if (options.max_steps > 0 && log.steps.size() >= options.max_steps) break;
    } else {
      fail("unknown line type '" + std::string(f[0]) +
           "' (a DP-SLAM log has only Odometry and Laser lines)");
    }
  }
  if (!odometry_used) ++log.stats.empty_frames;
  if (!have_odometry) throw UserError(path + ": no Odometry lines: the log holds no odometry");
  if (log.steps.empty()) throw UserError(path + ": no Laser lines: the log holds no range data");
  return log;
}

}  // namespace dpslam
