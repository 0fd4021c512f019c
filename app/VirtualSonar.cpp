#include "app/VirtualSonar.h"

#include <algorithm>
#include <cmath>

namespace dpslam {

SonarScan virtualSonar(const LaserScan& laser, const VirtualSonarOptions& o) {
  SonarScan sonar;
  sonar.cone_aperture_rad = o.cone_rad;
  sonar.max_range_m = std::min(o.max_range_m, laser.max_range_m > 0 ? laser.max_range_m : 1e300);
  sonar.min_range_m = 0;
  const std::size_t beams = laser.ranges_m.size();
  if (beams == 0 || o.count == 0) return sonar;
  const double first = laser.angle_min_rad;
  const double span = laser.angle_step_rad * static_cast<double>(beams - 1);
  // Every cone lies inside the laser's field, as a real sonar's cone is whole: the outermost
  // bearings are half a cone in from the field's ends (a field narrower than a cone: its middle).
  const double inset = std::min(0.5 * o.cone_rad, 0.5 * span);
  const double from = first + inset, spread = span - 2 * inset;
  for (std::size_t k = 0; k < o.count; ++k) {
    const double bearing =
        o.count > 1 ? from + spread * static_cast<double>(k) / static_cast<double>(o.count - 1)
                    : from + 0.5 * spread;
    double nearest = sonar.max_range_m;
    bool echo = false;
    for (std::size_t i = 0; i < beams; ++i) {
      const double a = first + laser.angle_step_rad * static_cast<double>(i);
      if (std::abs(a - bearing) > 0.5 * o.cone_rad + 1e-12) continue;
      const double r = laser.ranges_m[i];
      if (!laser.valid[i] || !(r > 0) || !(r < laser.max_range_m) || !(r < nearest)) continue;
      nearest = r;
      echo = true;
    }
    SonarBeam b;
    b.sensor_pose = laser.sensor_pose.compose({0, 0, bearing});
    b.range_m = echo ? nearest : sonar.max_range_m;
    b.no_return = !echo;
    sonar.beams.push_back(b);
  }
  return sonar;
}

void addVirtualSonar(Log& log, const VirtualSonarOptions& o) {
  for (LogStep& step : log.steps) {
    if (!step.has_laser) continue;
    step.sonar = virtualSonar(step.laser, o);
    step.has_sonar = true;
  }
}

}  // namespace dpslam
