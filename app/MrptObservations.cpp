#include "app/MrptObservations.h"

#include <mrpt/poses/CPose3D.h>
#include <mrpt/system/datetime.h>

#include <cmath>
#include <cstdint>

namespace dpslam {

mrpt::obs::CObservation2DRangeScan::Ptr toMrptLaserScan(const LaserScan& l, double timestamp_s) {
  auto obs = mrpt::obs::CObservation2DRangeScan::Create();
  obs->timestamp = mrpt::Clock::fromDouble(timestamp_s);
  obs->sensorLabel = "LASER";
  const std::size_t n = l.ranges_m.size();
  obs->rightToLeft = l.angle_step_rad >= 0;
  const double step_abs = std::fabs(l.angle_step_rad);
  obs->aperture = static_cast<float>(step_abs * static_cast<double>(n > 1 ? n - 1 : 0));
  // MRPT's beams are symmetric about the sensor's x axis: turn the sensor to the scan's middle.
  const double mid =
      l.angle_min_rad + 0.5 * l.angle_step_rad * static_cast<double>(n > 1 ? n - 1 : 0);
  const dpmap::Pose2 sp = l.sensor_pose.compose({0, 0, mid});
  obs->sensorPose = mrpt::poses::CPose3D(sp.x_m, sp.y_m, 0, sp.theta_rad, 0, 0);
  obs->maxRange = static_cast<float>(l.max_range_m);
  obs->resizeScan(n);
  for (std::size_t i = 0; i < n; ++i) {
    // Beam i keeps its index: a left-to-right MRPT scan runs from +aperture/2 down, as ours
    // with a negative step does.
    const float r = l.ranges_m[i];
    const bool valid = l.valid[i] && r > 0 && r < l.max_range_m;
    obs->setScanRange(i, valid ? r : static_cast<float>(l.max_range_m));
    obs->setScanRangeValidity(i, valid);
  }
  return obs;
}

mrpt::obs::CObservationRange::Ptr toMrptSonarRing(const SonarScan& s, double timestamp_s) {
  auto o = mrpt::obs::CObservationRange::Create();
  o->timestamp = mrpt::Clock::fromDouble(timestamp_s);
  o->sensorLabel = "SONAR";
  o->minSensorDistance = static_cast<float>(s.min_range_m);
  o->maxSensorDistance = static_cast<float>(s.max_range_m);
  o->sensorConeApperture = static_cast<float>(s.cone_aperture_rad);
  for (std::size_t i = 0; i < s.beams.size(); ++i) {
    const SonarBeam& b = s.beams[i];
    mrpt::obs::CObservationRange::TMeasurement m;
    m.sensorID = static_cast<uint16_t>(i);
    m.sensorPose =
        mrpt::math::TPose3D(b.sensor_pose.x_m, b.sensor_pose.y_m, 0, b.sensor_pose.theta_rad, 0, 0);
    m.sensedDistance = static_cast<float>(b.range_m);
    o->sensedData.push_back(m);
  }
  return o;
}

}  // namespace dpslam
