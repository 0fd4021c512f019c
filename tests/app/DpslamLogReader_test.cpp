#include "app/DpslamLogReader.h"
#include "app/Config.h"

#include "tests/app/TestFiles.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace fs = std::filesystem;
using dpslam::Log;
using dpslam::LogReadOptions;
using dpslam::readDpslamLog;
using dpslam::UserError;

namespace {

constexpr double kPi = 3.14159265358979323846;

std::string source(const std::string& rel) {
  return std::string(DPSLAM_SOURCE_DIR) + "/" + rel;
}

class DpslamLogTest : public dpslam::test::ScratchFolderTest {
 protected:
  DpslamLogTest() : ScratchFolderTest("dpslam_dplog_") {}
  std::string write(const std::string& text) {
    const std::string p = (dir_ / "bad.log").string();
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  void expectError(const std::string& text, const std::string& prefix_line,
                   const std::string& part) {
    const std::string p = write(text);
    try {
      readDpslamLog(p, LogReadOptions{});
      ADD_FAILURE() << "no error for: " << text;
    } catch (const UserError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind(p + prefix_line, 0), 0u) << msg;
      EXPECT_NE(msg.find(part), std::string::npos) << msg;
    }
  }
};

std::string laser(int n, const std::string& value = "1.0") {
  std::string s = "Laser " + std::to_string(n);
  for (int i = 0; i < n; ++i) s += " " + value;
  return s + "\n";
}

}  // namespace

TEST_F(DpslamLogTest, Loop5HeadFixture) {
  const Log log = readDpslamLog(source("datasets/fixtures/loop5_head.log"), LogReadOptions{});
  ASSERT_EQ(log.steps.size(), 100u);
  EXPECT_EQ(log.format, "dpslam");
  EXPECT_EQ(log.stats.entries, 200u);
  EXPECT_EQ(log.stats.empty_frames, 0u);
  const auto& s0 = log.steps[0];
  EXPECT_EQ(s0.odometry.x_m, -2.424026);
  EXPECT_EQ(s0.odometry.y_m, 4.800517);
  EXPECT_EQ(s0.odometry.theta_rad, 2.590948);
  EXPECT_EQ(s0.timestamp_s, 0.0);
  EXPECT_DOUBLE_EQ(log.steps[37].timestamp_s, 3.7);  // synthesised: index * 0.1 s
  ASSERT_TRUE(s0.has_laser);
  ASSERT_EQ(s0.laser.ranges_m.size(), 181u);
  EXPECT_FLOAT_EQ(s0.laser.ranges_m[0], 0.642f);
  EXPECT_DOUBLE_EQ(s0.laser.angle_min_rad, -kPi / 2);
  EXPECT_DOUBLE_EQ(s0.laser.angle_step_rad, kPi / 180);
  EXPECT_DOUBLE_EQ(s0.laser.angle_min_rad + 180 * s0.laser.angle_step_rad, kPi / 2);
  EXPECT_DOUBLE_EQ(s0.laser.max_range_m, 7.95);
  std::size_t invalid = 0;
  for (const auto& s : log.steps)
    for (std::size_t i = 0; i < s.laser.ranges_m.size(); ++i) {
      EXPECT_EQ(s.laser.valid[i], s.laser.ranges_m[i] < 7.95f);
      invalid += !s.laser.valid[i];
    }
  EXPECT_EQ(log.stats.max_range_readings, invalid);
}

TEST_F(DpslamLogTest, WholeLoop5) {
  const Log log = readDpslamLog(source("datasets/loop5/loop5.log"), LogReadOptions{});
  EXPECT_EQ(log.steps.size(), 551u);
  EXPECT_EQ(log.stats.max_range_readings, 7075u);  // readings >= 7.95 m (8.183 = no return)
  LogReadOptions opt;
  opt.max_steps = 5;
  EXPECT_EQ(readDpslamLog(source("datasets/loop5/loop5.log"), opt).steps.size(), 5u);
}

TEST_F(DpslamLogTest, OdometryWithoutLaserIsFolded) {
  const std::string p = write("Odometry 0 0 0\nOdometry 1 0 0\n" + laser(3) + "Odometry 2 0 0\n" +
                              laser(3) + "Odometry 3 0 0\n");
  const Log log = readDpslamLog(p, LogReadOptions{});
  ASSERT_EQ(log.steps.size(), 2u);
  EXPECT_EQ(log.steps[0].odometry.x_m, 1.0);
  EXPECT_EQ(log.steps[1].odometry.x_m, 2.0);
  EXPECT_EQ(log.stats.empty_frames, 2u);
  EXPECT_DOUBLE_EQ(log.steps[0].laser.angle_step_rad, kPi / 2);  // 3 beams over 180 deg
}

TEST_F(DpslamLogTest, BadInputs) {
  expectError("Odometry 0 0\n" + laser(3), ":1: ", "4 fields");
  expectError("Odometry 0 0 x\n" + laser(3), ":1: ", "not a number");
  expectError(laser(3), ":1: ", "before any Odometry");
  expectError("Odometry 0 0 0\nLaser 3 1 1\n", ":2: ", "declares 3 readings");
  expectError("Odometry 0 0 0\nLaser 3 1 1 1 1\n", ":2: ", "declares 3 readings");
  expectError("Odometry 0 0 0\nLaser 2.5 1 1\n", ":2: ", "count");
  expectError("Odometry 0 0 0\n" + laser(3, "nan"), ":2: ", "not finite");
  expectError("Odometry 0 0 0\n" + laser(3, "-1"), ":2: ", "negative");
  expectError("Odometry 0 0 0\n" + laser(3, "inf"), ":2: ", "not finite");
  expectError("Odometry 0 0 0\nSonar 1 2\n", ":2: ", "unknown line type");
  expectError("Odometry 0 0 0\n", ": ", "no Laser lines");
  expectError("", ": ", "no Odometry");
}
