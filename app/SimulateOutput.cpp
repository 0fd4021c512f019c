#include "app/SimulateOutput.h"

#include "app/Config.h"
#include "app/FileUtil.h"
#include "app/GzOutput.h"

#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationRange.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/serialization/CArchive.h>

#include <cmath>
#include <cstdio>

namespace dpslam {

mrpt::Clock::time_point simulationTimestamp(double start_unix_s, double rate_hz, size_t k) {
  const auto t0 = mrpt::Clock::fromDouble(start_unix_s);
  return t0 + mrpt::Clock::duration(std::llround(static_cast<double>(k) * 1e7 / rate_hz));
}

std::string tumLine(double t_s, const dpmap::Pose2& p) {
  char buf[200];
  std::snprintf(buf, sizeof(buf), "%.6f %.6f %.6f 0 0 0 %.9f %.9f\n", t_s, p.x_m, p.y_m,
                std::sin(0.5 * p.theta_rad), std::cos(0.5 * p.theta_rad));
  return buf;
}

std::string tumTrajectory(const models::SimResult& r, double start_unix_s, double rate_hz,
                          bool truth) {
  std::string out;
  out.reserve(r.steps.size() * 80);
  for (size_t k = 0; k < r.steps.size(); ++k)
    out += tumLine(mrpt::Clock::toDouble(simulationTimestamp(start_unix_s, rate_hz, k)),
                   truth ? r.steps[k].truth : r.steps[k].odometry);
  return out;
}

void writeSimulationRawlog(const std::string& path, const models::SimResult& r,
                           const models::RobotDescription& robot, double start_unix_s,
                           double rate_hz) {
  const auto sonar_poses = robot.sonarPoses();
  mrpt::obs::CActionRobotMovement2D::TMotionModelOptions motion;  // MRPT defaults, Gaussian
  motion.modelSelection = mrpt::obs::CActionRobotMovement2D::mmGaussian;
  writeMrptGz(path, "the rawlog", [&](mrpt::serialization::CArchive& arch) {
    for (size_t k = 0; k < r.steps.size(); ++k) {
      const models::SimStep& s = r.steps[k];
      const auto ts = simulationTimestamp(start_unix_s, rate_hz, k);

      mrpt::obs::CActionCollection acts;
      mrpt::obs::CActionRobotMovement2D act;
      const dpmap::Pose2& inc = s.odometry_increment;
      act.computeFromOdometry(mrpt::poses::CPose2D(inc.x_m, inc.y_m, inc.theta_rad), motion);
      act.timestamp = ts;
      acts.insert(act);

      mrpt::obs::CSensoryFrame sf;
      auto sonar = mrpt::obs::CObservationRange::Create();
      sonar->sensorLabel = "SONAR_RING";
      sonar->timestamp = ts;
      sonar->minSensorDistance = static_cast<float>(robot.sonar.sonar_min_range_m);
      sonar->maxSensorDistance = static_cast<float>(robot.sonar.sonar_max_range_m);
      sonar->sensorConeApperture = static_cast<float>(robot.sonar.sonar_cone_aperture_rad);
      for (size_t i = 0; i < s.sonar.size(); ++i) {
        mrpt::obs::CObservationRange::TMeasurement m;
        m.sensorID = static_cast<uint16_t>(i);
        const dpmap::Pose2& sp = sonar_poses[i];
        m.sensorPose = mrpt::math::TPose3D(sp.x_m, sp.y_m, 0.0, sp.theta_rad, 0.0, 0.0);
        // No return: the thesis's convention, a reading at the max range.
        m.sensedDistance = static_cast<float>(s.sonar[i].no_return ? robot.sonar.sonar_max_range_m
                                                                   : s.sonar[i].range_m);
        sonar->sensedData.push_back(m);
      }
      sf.insert(sonar);
      if (s.has_laser) {
        auto scan = mrpt::obs::CObservation2DRangeScan::Create();
        scan->sensorLabel = "LASER";
        scan->timestamp = ts;
        scan->aperture = static_cast<float>(robot.laser.fov_rad);
        scan->rightToLeft = true;
        scan->maxRange = static_cast<float>(robot.laser.max_range_m);
        const dpmap::Pose2 lp = robot.laserPose();
        scan->sensorPose = mrpt::poses::CPose3D(lp.x_m, lp.y_m, 0.0, lp.theta_rad, 0.0, 0.0);
        scan->resizeScan(s.laser.ranges_m.size());
        for (size_t i = 0; i < s.laser.ranges_m.size(); ++i) {
          scan->setScanRange(i, s.laser.ranges_m[i]);
          scan->setScanRangeValidity(i, s.laser.valid[i]);
        }
        sf.insert(scan);
      }
      arch << acts << sf;
    }
  });
}

}  // namespace dpslam
