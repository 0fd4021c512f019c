// Virtual sonar from a laser scan: each reading the nearest valid laser return within its cone,
// at bearings evenly spread so that every cone lies in the laser's field, capped at the sonar's
// range.

#include "app/VirtualSonar.h"

#include <gtest/gtest.h>

#include <cmath>

namespace dpslam {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A 181-beam, 180° laser with every range 3 m, mounted 0.1 m ahead of the robot's centre.
LaserScan flatScan() {
  LaserScan l;
  l.sensor_pose = {0.1, 0, 0};
  l.angle_min_rad = -kPi / 2;
  l.angle_step_rad = kPi / 180;
  l.max_range_m = 8;
  l.ranges_m.assign(181, 3.0f);
  l.valid.assign(181, true);
  return l;
}

TEST(VirtualSonar, NearestValidReturnWithinEachCone) {
  LaserScan l = flatScan();
  l.ranges_m[90 + 10] = 1.5f;  // 10° left: inside the middle cone (±12.5°)
  l.ranges_m[90 - 13] = 0.5f;  // 13° right: just outside it
  l.ranges_m[90 + 5] = 0.2f;   // nearer, but no return
  l.valid[90 + 5] = false;
  VirtualSonarOptions o;
  o.count = 9;  // every 19.375° from -77.5° to +77.5°: each 25° cone inside the 180° field
  const SonarScan s = virtualSonar(l, o);
  ASSERT_EQ(s.beams.size(), 9u);
  EXPECT_DOUBLE_EQ(s.cone_aperture_rad, o.cone_rad);
  EXPECT_DOUBLE_EQ(s.max_range_m, 5.0);
  const double edge = kPi / 2 - o.cone_rad / 2;
  for (std::size_t k = 0; k < 9; ++k) {
    const double bearing = -edge + k * edge / 4;
    EXPECT_NEAR(s.beams[k].sensor_pose.theta_rad, bearing, 1e-12) << k;
    EXPECT_DOUBLE_EQ(s.beams[k].sensor_pose.x_m, 0.1) << k;
    EXPECT_FALSE(s.beams[k].no_return) << k;
  }
  EXPECT_FLOAT_EQ(static_cast<float>(s.beams[4].range_m), 1.5f);
  // 13° right is within the cone at -19.375° (6.375° from it).
  EXPECT_FLOAT_EQ(static_cast<float>(s.beams[3].range_m), 0.5f);
  EXPECT_FLOAT_EQ(static_cast<float>(s.beams[0].range_m), 3.0f);
}

// A cone at the field's end would reach beyond the laser: a surface there, which the laser
// cannot see, would be nearer than the reading says. The outermost cones end at the field's ends.
TEST(VirtualSonar, OutermostConesEndAtTheFieldsEnds) {
  LaserScan l = flatScan();
  l.ranges_m[0] = 1.0f;    // the field's first beam (-90°): the first cone's edge
  l.ranges_m[180] = 2.0f;  // and its last (+90°)
  VirtualSonarOptions o;
  o.count = 5;
  const SonarScan s = virtualSonar(l, o);
  ASSERT_EQ(s.beams.size(), 5u);
  EXPECT_NEAR(s.beams[0].sensor_pose.theta_rad - o.cone_rad / 2, -kPi / 2, 1e-12);
  EXPECT_NEAR(s.beams[4].sensor_pose.theta_rad + o.cone_rad / 2, kPi / 2, 1e-12);
  EXPECT_FLOAT_EQ(static_cast<float>(s.beams[0].range_m), 1.0f);
  EXPECT_FLOAT_EQ(static_cast<float>(s.beams[4].range_m), 2.0f);
  EXPECT_FLOAT_EQ(static_cast<float>(s.beams[2].range_m), 3.0f);
}

// A field narrower than the cone: every reading looks along its middle.
TEST(VirtualSonar, FieldNarrowerThanTheConeGivesItsMiddle) {
  LaserScan l = flatScan();
  l.ranges_m.assign(11, 3.0f);  // -90° .. -80°
  l.valid.assign(11, true);
  VirtualSonarOptions o;
  o.count = 3;
  const SonarScan s = virtualSonar(l, o);
  ASSERT_EQ(s.beams.size(), 3u);
  for (const SonarBeam& b : s.beams)
    EXPECT_NEAR(b.sensor_pose.theta_rad, -kPi / 2 + kPi / 36, 1e-12);
}

TEST(VirtualSonar, BeyondTheSonarsRangeIsNoEcho) {
  LaserScan l = flatScan();
  VirtualSonarOptions o;
  o.count = 4;
  o.max_range_m = 2.5;
  const SonarScan s = virtualSonar(l, o);
  ASSERT_EQ(s.beams.size(), 4u);
  for (const SonarBeam& b : s.beams) {
    EXPECT_TRUE(b.no_return);
    EXPECT_DOUBLE_EQ(b.range_m, 2.5);
  }
  // Four bearings from -77.5° to +77.5° (every 51.67°).
  const double edge = kPi / 2 - o.cone_rad / 2;
  EXPECT_NEAR(s.beams[1].sensor_pose.theta_rad, -edge / 3, 1e-12);
}

TEST(VirtualSonar, AddedToEveryLaserStepOnly) {
  Log log;
  log.steps.resize(3);
  log.steps[0].has_laser = true;
  log.steps[0].laser = flatScan();
  log.steps[2].has_laser = true;
  log.steps[2].laser = flatScan();
  VirtualSonarOptions o;
  o.count = 1;
  addVirtualSonar(log, o);
  EXPECT_TRUE(log.steps[0].has_sonar);
  EXPECT_FALSE(log.steps[1].has_sonar);
  ASSERT_EQ(log.steps[2].sonar.beams.size(), 1u);
  EXPECT_NEAR(log.steps[2].sonar.beams[0].sensor_pose.theta_rad, 0.0, 1e-12);
  EXPECT_FLOAT_EQ(static_cast<float>(log.steps[2].sonar.beams[0].range_m), 3.0f);
}

}  // namespace
}  // namespace dpslam
