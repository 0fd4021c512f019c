#include "tests/fuzz/FuzzSupport.h"

#include <sys/mman.h>
#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace dpslam::fuzz {

namespace {
std::string& currentInput() {
  static std::string name;
  return name;
}
}  // namespace

void setCurrentInput(const std::string& name) {
  currentInput() = name;
}

void fail(const char* target, const std::string& what) {
  std::fprintf(stderr, "fuzz target %s: invariant violated: %s\n", target, what.c_str());
  if (!currentInput().empty()) std::fprintf(stderr, "input: %s\n", currentInput().c_str());
  std::fflush(stderr);
  std::abort();
}

const std::string& inputAsFile(const uint8_t* data, std::size_t size) {
  static int fd = -1;
  static std::string path;
  if (fd < 0) {
    fd = ::memfd_create("dpslam-fuzz-input", MFD_CLOEXEC);
    if (fd < 0) fail("support", "memfd_create failed");
    path = "/proc/self/fd/" + std::to_string(fd);
  }
  if (::ftruncate(fd, 0) != 0) fail("support", "ftruncate failed");
  std::size_t done = 0;
  while (done < size) {
    const ssize_t w = ::pwrite(fd, data + done, size - done, static_cast<off_t>(done));
    if (w <= 0) fail("support", "pwrite failed");
    done += static_cast<std::size_t>(w);
  }
  return path;
}

void checkUserError(const char* target, const UserError& e, const std::string& origin) {
  const std::string m = e.what();
  check(!m.empty(), target, "empty error message");
  check(m.find('\n') == std::string::npos, target, "error message spans lines: " + m);
  check(m.rfind(origin, 0) == 0, target,
        "error message does not start with '" + origin + "': " + m);
}

namespace {
bool finite(const dpmap::Pose2& p) {
  return p.isFinite();
}
}  // namespace

void checkLog(const char* t, const Log& log) {
  check(!log.steps.empty(), t, "a log without steps was returned");
  check(log.format == "rawlog" || log.format == "carmen" || log.format == "dpslam", t,
        "unknown format '" + log.format + "'");
  for (std::size_t i = 0; i < log.steps.size(); ++i) {
    const LogStep& s = log.steps[i];
    const std::string at = "step " + std::to_string(i) + ": ";
    check(std::isfinite(s.timestamp_s), t, at + "timestamp not finite");
    check(finite(s.odometry), t, at + "odometry not finite");
    check(s.has_laser || s.has_sonar, t, at + "a step without range data");
    if (s.has_laser) {
      const LaserScan& l = s.laser;
      check(!l.ranges_m.empty(), t, at + "empty laser scan");
      check(l.ranges_m.size() == l.valid.size(), t, at + "ranges and validity flags differ");
      check(finite(l.sensor_pose), t, at + "laser pose not finite");
      check(std::isfinite(l.angle_min_rad) && std::isfinite(l.angle_step_rad), t,
            at + "laser angles not finite");
      check(std::isfinite(l.max_range_m) && l.max_range_m > 0, t,
            at + "laser max range not a positive number: " + std::to_string(l.max_range_m));
      for (std::size_t k = 0; k < l.ranges_m.size(); ++k) {
        const float r = l.ranges_m[k];
        check(std::isfinite(r) && r >= 0, t, at + "laser reading not finite or negative");
        if (l.valid[k])
          check(r > 0 && static_cast<double>(r) < l.max_range_m, t,
                at + "a valid laser reading outside (0, max range)");
      }
    }
    if (s.has_sonar) {
      const SonarScan& so = s.sonar;
      check(!so.beams.empty(), t, at + "empty sonar scan");
      check(std::isfinite(so.max_range_m) && so.max_range_m > 0, t,
            at + "sonar max range not a positive number: " + std::to_string(so.max_range_m));
      check(std::isfinite(so.min_range_m) && so.min_range_m >= 0, t,
            at + "sonar min range not finite or negative");
      check(std::isfinite(so.cone_aperture_rad) && so.cone_aperture_rad >= 0, t,
            at + "sonar cone aperture not finite or negative");
      for (const SonarBeam& b : so.beams) {
        check(finite(b.sensor_pose), t, at + "sonar pose not finite");
        check(std::isfinite(b.range_m) && b.range_m >= 0, t,
              at + "sonar reading not finite or negative");
      }
    }
  }
}

}  // namespace dpslam::fuzz
