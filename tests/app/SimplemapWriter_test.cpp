// writeSimplemap round trip: MRPT's CSimpleMap::loadFromFile reads what it writes, with the
// keyframes' poses and observations placing every beam where dpslam places it.

#include "app/SimplemapWriter.h"
#include "app/Config.h"
#include "tests/app/TestFiles.h"

#include <mrpt/maps/CSimpleMap.h>
#include <mrpt/maps/CSimplePointsMap.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationRange.h>
#include <mrpt/poses/CPose3DPDFGaussian.h>
#include <mrpt/system/datetime.h>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

namespace fs = std::filesystem;

namespace {

/// Three steps: a laser whose scan is asymmetric about the sensor axis (as CARMEN's FLASER
/// and ROBOTLASER1 are) on a sensor off the robot's centre, with an invalid beam; a sonar
/// ring of three readings, one without echo.
dpslam::Log sampleLog() {
  dpslam::Log log;
  log.path = "sample";
  log.format = "carmen";
  for (int k = 0; k < 3; ++k) {
    dpslam::LogStep st;
    st.timestamp_s = 1136000000.25 + k;
    st.has_laser = true;
    dpslam::LaserScan& l = st.laser;
    l.sensor_pose = {0.3, -0.1, 0.05};
    l.angle_min_rad = -1.2;
    l.angle_step_rad = k == 2 ? -0.1 : 0.1;  // step 2 scans left to right
    l.max_range_m = 8.0;
    for (int i = 0; i < 20; ++i) {
      l.ranges_m.push_back(1.0f + 0.1f * static_cast<float>(i + k));
      l.valid.push_back(i != 7);
    }
    l.ranges_m[7] = 8.0f;
    st.has_sonar = true;
    st.sonar.max_range_m = 4.0;
    st.sonar.min_range_m = 0.1;
    st.sonar.cone_aperture_rad = 0.4;
    for (int i = 0; i < 3; ++i) {
      dpslam::SonarBeam b;
      b.sensor_pose = {0.1 * i, 0.2, 0.5 * i};
      b.range_m = i == 1 ? 0.0 : 1.5 + i;
      b.no_return = i == 1;
      st.sonar.beams.push_back(b);
    }
    log.steps.push_back(st);
  }
  return log;
}

std::vector<dpslam::StampedPose> samplePoses(const dpslam::Log& log) {
  std::vector<dpslam::StampedPose> poses;
  for (std::size_t k = 0; k < log.steps.size(); ++k)
    poses.push_back({log.steps[k].timestamp_s,
                     {1.0 + static_cast<double>(k), -2.0, 0.3 * static_cast<double>(k)}});
  return poses;
}

TEST(SimplemapWriter, MrptLoadsItAndPlacesEveryBeamWhereDpslamDoes) {
  const fs::path dir = dpslam::test::scratchDir("dpslam_simplemap_", "roundtrip");
  const dpslam::Log log = sampleLog();
  const auto poses = samplePoses(log);
  const std::string path = (dir / "map.simplemap").string();
  dpslam::writeSimplemap(path, log, poses);
  // gzip, as MRPT's CFileGZOutputStream writes it.
  const std::string bytes = dpslam::test::slurp(path);
  ASSERT_GE(bytes.size(), 2u);
  EXPECT_EQ(static_cast<unsigned char>(bytes[0]), 0x1f);
  EXPECT_EQ(static_cast<unsigned char>(bytes[1]), 0x8b);

  mrpt::maps::CSimpleMap sm;
  ASSERT_TRUE(sm.loadFromFile(path));
  ASSERT_EQ(sm.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    const auto [pdf, sf] = sm.get(k);
    const auto* g = dynamic_cast<const mrpt::poses::CPose3DPDFGaussian*>(pdf.get());
    ASSERT_NE(g, nullptr) << k;
    const dpmap::Pose2& want = poses[k].pose;
    EXPECT_DOUBLE_EQ(g->mean.x(), want.x_m);
    EXPECT_DOUBLE_EQ(g->mean.y(), want.y_m);
    EXPECT_NEAR(g->mean.yaw(), want.theta_rad, 1e-12);
    EXPECT_NEAR(std::sqrt(g->cov(0, 0)), dpslam::kSimplemapSigmaXy_m, 1e-12);
    EXPECT_NEAR(std::sqrt(g->cov(3, 3)), dpslam::kSimplemapSigmaYaw_rad, 1e-12);

    const auto scan = sf->getObservationByClass<mrpt::obs::CObservation2DRangeScan>();
    ASSERT_TRUE(scan) << k;
    EXPECT_EQ(scan->sensorLabel, "LASER");
    EXPECT_FLOAT_EQ(scan->maxRange, 8.0f);
    EXPECT_NEAR(mrpt::Clock::toDouble(scan->timestamp), log.steps[k].timestamp_s, 1e-6);
    // Every valid beam's end point, through MRPT's own projection, is dpslam's.
    mrpt::maps::CSimplePointsMap pts;
    pts.insertionOptions.minDistBetweenLaserPoints = 0;
    pts.insertObservation(*scan, g->mean);
    const dpslam::LaserScan& l = log.steps[k].laser;
    ASSERT_EQ(pts.size(), l.ranges_m.size() - 1) << k;
    std::size_t matched = 0;
    for (std::size_t i = 0; i < l.ranges_m.size(); ++i) {
      if (!l.valid[i]) continue;
      const double a = l.angle_min_rad + static_cast<double>(i) * l.angle_step_rad;
      const double r = l.ranges_m[i];
      const dpmap::Pose2 end =
          want.compose(l.sensor_pose).compose({r * std::cos(a), r * std::sin(a), 0});
      for (std::size_t p = 0; p < pts.size(); ++p) {
        float x, y, z;
        pts.getPoint(p, x, y, z);
        if (std::hypot(x - end.x_m, y - end.y_m) < 1e-4) {
          ++matched;
          break;
        }
      }
    }
    EXPECT_EQ(matched, l.ranges_m.size() - 1) << k;

    const auto sonar = sf->getObservationByClass<mrpt::obs::CObservationRange>();
    ASSERT_TRUE(sonar) << k;
    EXPECT_FLOAT_EQ(sonar->maxSensorDistance, 4.0f);
    EXPECT_FLOAT_EQ(sonar->minSensorDistance, 0.1f);
    EXPECT_FLOAT_EQ(sonar->sensorConeApperture, 0.4f);
    ASSERT_EQ(sonar->sensedData.size(), 3u);
    for (std::size_t i = 0; i < 3; ++i) {
      const auto& m = sonar->sensedData[i];
      const dpslam::SonarBeam& b = log.steps[k].sonar.beams[i];
      EXPECT_EQ(m.sensorID, i);
      EXPECT_FLOAT_EQ(m.sensedDistance, static_cast<float>(b.range_m));
      EXPECT_NEAR(m.sensorPose.x, b.sensor_pose.x_m, 1e-12);
      EXPECT_NEAR(m.sensorPose.y, b.sensor_pose.y_m, 1e-12);
      EXPECT_NEAR(m.sensorPose.yaw, b.sensor_pose.theta_rad, 1e-12);
    }
  }
  fs::remove_all(dir);
}

TEST(SimplemapWriter, KeyframesAreTheLogsStepsThePosesCover) {
  const fs::path dir = dpslam::test::scratchDir("dpslam_simplemap_", "steps");
  const std::string path = (dir / "map.simplemap").string();
  dpslam::Log log = sampleLog();
  // Steps 0, 2 and 5 of the log as read (the filter's steps): keyframe k is at the pose of
  // its own step; poses up to step 3 cover two of them.
  log.source_steps = {0, 2, 5};
  std::vector<dpslam::StampedPose> poses(4);
  poses[0] = {log.steps[0].timestamp_s, {1, 2, 0.1}};
  poses[1] = {0.5, {9, 9, 9}};
  poses[2] = {log.steps[1].timestamp_s, {3, 4, 0.2}};
  poses[3] = {0.7, {9, 9, 9}};
  dpslam::writeSimplemap(path, log, poses, /*with_sonar=*/false);
  mrpt::maps::CSimpleMap sm;
  ASSERT_TRUE(sm.loadFromFile(path));
  ASSERT_EQ(sm.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    const auto [pdf, sf] = sm.get(k);
    const mrpt::poses::CPose3D mean = pdf->getMeanVal();
    EXPECT_DOUBLE_EQ(mean.x(), poses[2 * k].pose.x_m);
    EXPECT_DOUBLE_EQ(mean.y(), poses[2 * k].pose.y_m);
    EXPECT_TRUE(sf->getObservationByClass<mrpt::obs::CObservation2DRangeScan>());
    EXPECT_FALSE(sf->getObservationByClass<mrpt::obs::CObservationRange>());  // left out
  }
  // No pose: an empty simple map MRPT still reads.
  dpslam::writeSimplemap(path, log, {});
  ASSERT_TRUE(sm.loadFromFile(path));
  EXPECT_EQ(sm.size(), 0u);
  fs::remove_all(dir);
}

TEST(SimplemapWriter, AnUnwritableFolderIsAUserErrorNamingThePath) {
  const dpslam::Log log = sampleLog();
  try {
    dpslam::writeSimplemap("/nonexistent-dir/map.simplemap", log, samplePoses(log));
    FAIL() << "no error";
  } catch (const dpslam::UserError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/map.simplemap"), std::string::npos)
        << e.what();
  }
}

}  // namespace
