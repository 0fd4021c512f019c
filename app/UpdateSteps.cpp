#include "app/UpdateSteps.h"

#include <cmath>
#include <utility>

namespace dpslam {

std::vector<std::size_t> selectUpdateSteps(const Log& log, const UpdateThresholds& u) {
  std::vector<std::size_t> sel;
  if (log.steps.empty()) return sel;
  sel.push_back(0);
  for (std::size_t t = 1; t < log.steps.size(); ++t) {
    if (!u.active()) {
      sel.push_back(t);
      continue;
    }
    const dpmap::Pose2 d = log.steps[sel.back()].odometry.between(log.steps[t].odometry);
    const bool moved = u.min_travel_m > 0 && std::hypot(d.x_m, d.y_m) >= u.min_travel_m;
    const bool turned =
        u.min_rotation_rad > 0 && std::abs(dpmap::wrapAngle(d.theta_rad)) >= u.min_rotation_rad;
    if (moved || turned) sel.push_back(t);
  }
  return sel;
}

Log takeSteps(Log& log, const std::vector<std::size_t>& selected) {
  Log out;
  out.path = log.path;
  out.format = log.format;
  out.stats = log.stats;
  out.source_steps = selected;
  out.steps.reserve(selected.size());
  std::size_t next = 0;
  for (std::size_t t = 0; t < log.steps.size(); ++t) {
    LogStep& step = log.steps[t];
    if (next < selected.size() && selected[next] == t) {
      out.steps.push_back(step);
      out.steps.back().sonar = std::move(step.sonar);
      out.steps.back().laser = std::move(step.laser);
      ++next;
    }
    step.sonar = SonarScan{};
    step.laser = LaserScan{};
  }
  return out;
}

std::vector<StampedPose> fillSkippedSteps(const Log& log, const std::vector<std::size_t>& selected,
                                          const std::vector<StampedPose>& at_selected,
                                          std::size_t covered) {
  std::vector<StampedPose> out;
  const std::size_t n = std::min(selected.size(), at_selected.size());
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t from = selected[i];
    const std::size_t to =
        std::min(i + 1 < selected.size() ? selected[i + 1] : log.steps.size(), covered);
    const dpmap::Pose2& odo = log.steps[from].odometry;
    for (std::size_t t = from; t < to; ++t)
      out.push_back({log.steps[t].timestamp_s,
                     t == from ? at_selected[i].pose
                               : at_selected[i].pose.compose(odo.between(log.steps[t].odometry))});
  }
  return out;
}

}  // namespace dpslam
