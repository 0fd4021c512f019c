#include "app/LoopClosure.h"

#include <cmath>
#include <cstdint>
#include <unordered_set>

namespace dpslam {

namespace {
uint64_t key(dpmap::CellIndex c) {
  return (static_cast<uint64_t>(static_cast<uint32_t>(c.x)) << 32) | static_cast<uint32_t>(c.y);
}

template <class F>
void forEachEndpoint(const LogStep& step, const dpmap::Pose2& pose, double max_range_m, F&& f) {
  if (!step.has_laser) return;
  const LaserScan& l = step.laser;
  const dpmap::Pose2 sensor = pose.compose(l.sensor_pose);
  for (std::size_t i = 0; i < l.ranges_m.size(); ++i) {
    const double r = l.ranges_m[i];
    if (!l.valid[i] || !(r > 0) || r >= max_range_m || r >= l.max_range_m) continue;
    const double a = sensor.theta_rad + l.angle_min_rad + static_cast<double>(i) * l.angle_step_rad;
    f(sensor.x_m + r * std::cos(a), sensor.y_m + r * std::sin(a));
  }
}
}  // namespace

ScanAgreement scanAgreement(const Log& log, const std::vector<dpmap::Pose2>& poses,
                            std::size_t early_begin, std::size_t early_end, std::size_t late_begin,
                            std::size_t late_end, double max_range_m, double resolution_m,
                            int radius_cells) {
  if (poses.size() != log.steps.size())
    throw dpmap::InvalidArgument("scanAgreement: one pose per log step is needed");
  if (early_end > log.steps.size() || late_end > log.steps.size() || early_begin > early_end ||
      late_begin > late_end || radius_cells < 0)
    throw dpmap::InvalidArgument("scanAgreement: bad step ranges");
  const dpmap::GridGeometry grid(resolution_m);
  std::unordered_set<uint64_t> early;
  for (std::size_t t = early_begin; t < early_end; ++t)
    forEachEndpoint(log.steps[t], poses[t], max_range_m, [&](double x, double y) {
      const dpmap::CellIndex c = grid.cellOf(x, y);
      for (int dy = -radius_cells; dy <= radius_cells; ++dy)
        for (int dx = -radius_cells; dx <= radius_cells; ++dx)
          early.insert(key({c.x + dx, c.y + dy}));
    });
  ScanAgreement a;
  for (std::size_t t = late_begin; t < late_end; ++t)
    forEachEndpoint(log.steps[t], poses[t], max_range_m, [&](double x, double y) {
      ++a.endpoints;
      a.agreeing += early.count(key(grid.cellOf(x, y)));
    });
  return a;
}

}  // namespace dpslam
