#include "app/CalibrationPasses.h"

namespace dpslam {

std::vector<dpmap::Pose2> odometryPoses(const Log& log) {
  std::vector<dpmap::Pose2> poses;
  poses.reserve(log.steps.size());
  for (const LogStep& step : log.steps) poses.push_back(step.odometry);
  return poses;
}

void setOdometryPoses(Log& log, const std::vector<dpmap::Pose2>& poses) {
  for (std::size_t i = 0; i < log.steps.size() && i < poses.size(); ++i)
    log.steps[i].odometry = poses[i];
}

models::OdometryBias fitToPath(const Log& log, const std::vector<dpmap::Pose2>& odometry,
                               const std::vector<StampedPose>& path) {
  std::vector<dpmap::Pose2> odo, est;
  std::size_t j = 0;
  for (std::size_t i = 0; i < log.steps.size() && i < odometry.size(); ++i) {
    while (j < path.size() && path[j].t_s < log.steps[i].timestamp_s) ++j;
    if (j == path.size()) break;
    if (path[j].t_s != log.steps[i].timestamp_s) continue;
    odo.push_back(odometry[i]);
    est.push_back(path[j].pose);
  }
  return models::fitOdometryBias(odo, est);
}

}  // namespace dpslam
