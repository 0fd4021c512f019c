#include "app/CarmenReader.h"
#include "app/Config.h"
#include "app/FileUtil.h"
#include "app/LogReader.h"

#include "tests/app/TestFiles.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using dpslam::Log;
using dpslam::LogReadOptions;
using dpslam::readCarmen;
using dpslam::UserError;

namespace {

constexpr double kPi = 3.14159265358979323846;

std::string fixture(const std::string& name) {
  return std::string(DPSLAM_SOURCE_DIR) + "/datasets/fixtures/" + name;
}

/// The fields of every line of `path` starting with `keyword`.
std::vector<std::vector<std::string>> linesOf(const std::string& path, const std::string& kw) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> out;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::vector<std::string> f;
    std::string w;
    while (s >> w) f.push_back(w);
    if (!f.empty() && f[0] == kw) out.push_back(f);
  }
  return out;
}

class CarmenTest : public dpslam::test::ScratchFolderTest {
 protected:
  CarmenTest() : ScratchFolderTest("dpslam_carmen_") {}
  std::string write(const std::string& name, const std::string& text) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  /// Expects readCarmen to fail with a message starting "FILE:LINE:" and containing `part`.
  void expectError(const std::string& text, std::size_t line, const std::string& part) {
    const std::string p = write("bad.clf", text);
    try {
      readCarmen(p, LogReadOptions{});
      ADD_FAILURE() << "no error for: " << text;
    } catch (const UserError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind(p + ":" + std::to_string(line) + ": ", 0), 0u) << msg;
      EXPECT_NE(msg.find(part), std::string::npos) << msg;
    }
  }
};

const char* kOdom = "ODOM 1.0 2.0 0.5 0 0 0 100.5 host 100.5\n";

std::string flaser(const std::string& ranges_and_poses, const std::string& n = "3") {
  return "FLASER " + n + " " + ranges_and_poses + "\n";
}

}  // namespace

TEST_F(CarmenTest, IntelHeadKeepsTimestampsAndInterpolatesOdom) {
  const std::string path = fixture("intel_head.clf");
  const Log log = readCarmen(path, LogReadOptions{});
  const auto fl = linesOf(path, "FLASER");
  ASSERT_EQ(fl.size(), 80u);
  ASSERT_EQ(log.steps.size(), 80u);
  EXPECT_EQ(log.format, "carmen");
  EXPECT_EQ(log.stats.entries, 236u);
  EXPECT_EQ(log.stats.skipped_entries, 0u);
  EXPECT_DOUBLE_EQ(log.steps[0].timestamp_s, 976052857.337530);
  std::size_t max_range = 0;
  for (std::size_t i = 0; i < fl.size(); ++i) {
    const auto& s = log.steps[i];
    // Exactly the line's ipc_timestamp (field n + 8, the keyword being field 0).
    EXPECT_EQ(s.timestamp_s, std::strtod(fl[i][180 + 8].c_str(), nullptr)) << i;
    ASSERT_TRUE(s.has_laser);
    EXPECT_FALSE(s.has_sonar);
    ASSERT_EQ(s.laser.ranges_m.size(), 180u);
    EXPECT_DOUBLE_EQ(s.laser.angle_min_rad, -kPi / 2);
    EXPECT_DOUBLE_EQ(s.laser.angle_step_rad, kPi / 180);
    EXPECT_DOUBLE_EQ(s.laser.max_range_m, 80.0);
    EXPECT_FLOAT_EQ(s.laser.ranges_m[0], std::strtof(fl[i][2].c_str(), nullptr));
    // In this log the FLASER odometry fields are the ODOM poses interpolated at the scan time
    // (see the log's header), so our interpolation must reproduce them.
    EXPECT_NEAR(s.odometry.x_m, std::strtod(fl[i][185].c_str(), nullptr), 2e-6) << i;
    EXPECT_NEAR(s.odometry.y_m, std::strtod(fl[i][186].c_str(), nullptr), 2e-6) << i;
    EXPECT_NEAR(s.odometry.theta_rad, std::strtod(fl[i][187].c_str(), nullptr), 2e-6) << i;
    EXPECT_NEAR(s.laser.sensor_pose.x_m, 0, 1e-12);
    for (std::size_t k = 0; k < 180; ++k) {
      const bool no_return = s.laser.ranges_m[k] >= 80.0f;
      EXPECT_EQ(s.laser.valid[k], !no_return);
      max_range += no_return;
    }
  }
  EXPECT_EQ(log.stats.max_range_readings, max_range);
  EXPECT_GT(max_range, 0u);
}

TEST_F(CarmenTest, MitCsailUsesLaserLineOdometryAnd361Beams) {
  const std::string path = fixture("mit_csail_head.clf");
  const Log log = readCarmen(path, LogReadOptions{});
  const auto fl = linesOf(path, "FLASER");
  ASSERT_EQ(log.steps.size(), 40u);
  for (std::size_t i = 0; i < fl.size(); ++i) {
    const auto& s = log.steps[i];
    ASSERT_EQ(s.laser.ranges_m.size(), 361u);
    EXPECT_DOUBLE_EQ(s.laser.angle_step_rad, kPi / 360);  // -90 ... +90 deg in 0.5 deg
    EXPECT_EQ(s.odometry.x_m, std::strtod(fl[i][361 + 5].c_str(), nullptr));
    EXPECT_EQ(s.odometry.theta_rad, std::strtod(fl[i][361 + 7].c_str(), nullptr));
    EXPECT_EQ(s.timestamp_s, std::strtod(fl[i][361 + 8].c_str(), nullptr));
    for (std::size_t k = 0; k < 361; ++k)
      if (s.laser.ranges_m[k] > 81.9f) {
        EXPECT_FALSE(s.laser.valid[k]);
      }
  }
  EXPECT_DOUBLE_EQ(log.steps[0].timestamp_s, 1134864629.895182 - 0.0);
  EXPECT_GT(log.stats.max_range_readings, 1000u);
}

TEST_F(CarmenTest, HandmadeRobotLaserParamAndSkippedKeywords) {
  const Log log = readCarmen(fixture("carmen_handmade.clf"), LogReadOptions{});
  ASSERT_EQ(log.steps.size(), 3u);
  EXPECT_EQ(log.stats.entries, 6u);
  EXPECT_EQ(log.stats.skipped_entries, 2u);  // SYNC, RAWLASER1
  EXPECT_EQ(log.stats.max_range_readings, 4u);

  const auto& a = log.steps[0];  // ROBOTLASER1: own start angle, resolution, max range
  EXPECT_EQ(a.timestamp_s, 1134864629.895182);
  EXPECT_DOUBLE_EQ(a.laser.angle_min_rad, -1.0);
  EXPECT_DOUBLE_EQ(a.laser.angle_step_rad, 0.5);
  EXPECT_DOUBLE_EQ(a.laser.max_range_m, 10.0);
  EXPECT_EQ(a.laser.valid, (std::vector<bool>{true, true, false, false, true}));
  EXPECT_NEAR(a.laser.sensor_pose.x_m, 0.1, 1e-12);
  EXPECT_NEAR(a.laser.sensor_pose.y_m, 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(a.odometry.x_m, 1.0);
  EXPECT_DOUBLE_EQ(a.odometry.y_m, 2.0);

  const auto& b = log.steps[1];  // FLASER 4: PARAM max range 50, step pi/3
  EXPECT_DOUBLE_EQ(b.laser.max_range_m, 50.0);
  EXPECT_DOUBLE_EQ(b.laser.angle_min_rad, -kPi / 2);
  EXPECT_DOUBLE_EQ(b.laser.angle_step_rad, kPi / 3);
  EXPECT_EQ(b.laser.valid, (std::vector<bool>{true, false, true, true}));
  EXPECT_EQ(b.timestamp_s, 1134864630.000001);
  EXPECT_DOUBLE_EQ(b.odometry.theta_rad, 0.1);

  const auto& c = log.steps[2];  // ROBOTLASER1 with remissions, robot heading pi/2
  EXPECT_NEAR(c.laser.sensor_pose.x_m, 0.1, 1e-12);
  EXPECT_NEAR(c.laser.sensor_pose.y_m, 0.0, 1e-12);
  EXPECT_NEAR(c.laser.sensor_pose.theta_rad, 0.0, 1e-12);
  EXPECT_NEAR(c.odometry.theta_rad, kPi / 2, 1e-12);
}

TEST_F(CarmenTest, OptionsOverrideMaxRangeAndLimitSteps) {
  LogReadOptions opt;
  opt.laser_max_range_m = 2.0;
  opt.max_steps = 10;
  const Log log = readCarmen(fixture("intel_head.clf"), opt);
  ASSERT_EQ(log.steps.size(), 10u);
  EXPECT_DOUBLE_EQ(log.steps[0].laser.max_range_m, 2.0);
  const Log full = readCarmen(fixture("intel_head.clf"), LogReadOptions{});
  for (std::size_t i = 0; i < 10; ++i) {
    EXPECT_EQ(log.steps[i].timestamp_s, full.steps[i].timestamp_s);
    EXPECT_EQ(log.steps[i].odometry.x_m, full.steps[i].odometry.x_m);
  }
}

TEST_F(CarmenTest, GzippedCopyReadsTheSame) {
  const std::string text = dpslam::readFileMaybeGz(fixture("intel_head.clf"));
  const std::string gz = (dir_ / "intel_head.clf.gz").string();
  gzFile f = gzopen(gz.c_str(), "wb");
  gzwrite(f, text.data(), static_cast<unsigned>(text.size()));
  gzclose(f);
  const Log a = readCarmen(fixture("intel_head.clf"), LogReadOptions{});
  const Log b = readCarmen(gz, LogReadOptions{});
  ASSERT_EQ(a.steps.size(), b.steps.size());
  for (std::size_t i = 0; i < a.steps.size(); ++i) {
    EXPECT_EQ(a.steps[i].timestamp_s, b.steps[i].timestamp_s);
    EXPECT_EQ(a.steps[i].laser.ranges_m, b.steps[i].laser.ranges_m);
  }
  // Truncated gzip: an error, not a shorter log.
  std::ifstream raw(gz, std::ios::binary);
  std::string comp((std::istreambuf_iterator<char>(raw)), std::istreambuf_iterator<char>());
  const std::string cut = (dir_ / "cut.clf.gz").string();
  std::ofstream(cut, std::ios::binary) << comp.substr(0, comp.size() * 2 / 3);
  EXPECT_THROW(readCarmen(cut, LogReadOptions{}), UserError);
}

TEST_F(CarmenTest, MalformedLinesAreErrorsWithFileAndLine) {
  const std::string poses = "1 2 0 1 2 0 100.0 host 100.0";
  expectError(std::string(kOdom) + flaser("1.0 2.0 x.5 " + poses), 2, "not a number");
  expectError(flaser("1.0 2.0 " + poses), 1, "expected 14 fields");          // 2 of 3 readings
  expectError(flaser("1.0 2.0 3.0 4.0 " + poses), 1, "expected 14 fields");  // 4 of 3
  expectError(flaser("1.0 nan 3.0 " + poses), 1, "negative or not finite");
  expectError(flaser("1.0 -2 3.0 " + poses), 1, "negative or not finite");
  expectError(flaser("1.0 inf 3.0 " + poses), 1, "negative or not finite");
  expectError(flaser("1.0 2.0 3.0 " + poses, "three"), 1, "not a number");
  expectError(flaser("1.0 2.0 3.0 1 2 0 1 2 0 nan host 100.0"), 1, "not finite");
  expectError("# c\nODOM 1 2 3 0 0 0 100.0 host\n", 2, "expected 10 fields");
  expectError("ODOM 1 2 zz 0 0 0 100.0 host 100.0\n", 1, "not a number");
  expectError("ROBOTLASER1 0 -1 2 0.5 10 0.01 0 3 1 2\n", 1, "ROBOTLASER1");
  expectError("PARAM robot_front_laser_max -3 1 h 1\n", 1, "robot_front_laser_max");
  // Scan times going back (a reversed log, or 0.0 midway) or standing still: the trajectories
  // have one pose per scan, stamped with it (issue 30, item 10).
  const std::string at = "1.0 2.0 3.0 1 2 0 1 2 0 ";
  expectError(flaser(at + "100.0 host 100.0") + flaser(at + "0.0 host 0.0"), 2,
              "ipc_timestamp 0 is not after the previous scan's (100): scan timestamps must");
  expectError(flaser(at + "100.0 host 100.0") + kOdom + flaser(at + "100.0 host 100.0"), 3,
              "ipc_timestamp 100 is not after");
}

TEST_F(CarmenTest, LogWithoutRangeDataIsAnError) {
  const std::string p = write("odom_only.clf", std::string("# only odometry\n") + kOdom + kOdom);
  EXPECT_THROW(readCarmen(p, LogReadOptions{}), UserError);
  EXPECT_THROW(readCarmen(write("empty.clf", ""), LogReadOptions{}), UserError);
}

TEST_F(CarmenTest, InterpolationBetweenOdomLines) {
  const std::string p = write("interp.clf",
                              "FLASER 3 1 1 1 9 9 9 9 9 9 9.0 h 9.0\n"
                              "ODOM 0 0 3.0 0 0 0 10.0 h 10.0\n"
                              "FLASER 3 1 1 1 9 9 9 9 9 9 10.25 h 10.25\n"
                              "ODOM 1 2 -3.0 0 0 0 11.0 h 11.0\n"
                              "FLASER 3 1 1 1 9 9 9 9 9 9 11.0 h 11.0\n"
                              "FLASER 3 1 1 1 9 9 9 9 9 9 12.0 h 12.0\n");
  const Log log = readCarmen(p, LogReadOptions{});
  ASSERT_EQ(log.steps.size(), 4u);
  EXPECT_DOUBLE_EQ(log.steps[0].odometry.x_m, 0.0);  // before the first: hold the first
  EXPECT_DOUBLE_EQ(log.steps[1].odometry.x_m, 0.25);
  EXPECT_DOUBLE_EQ(log.steps[1].odometry.y_m, 0.5);
  // Heading along the shorter arc: 3.0 -> -3.0 crosses pi.
  const double dtheta = 2 * kPi - 6.0;
  EXPECT_NEAR(log.steps[1].odometry.theta_rad, 3.0 + 0.25 * dtheta, 1e-12);
  EXPECT_DOUBLE_EQ(log.steps[2].odometry.x_m, 1.0);  // exactly at an ODOM line
  EXPECT_DOUBLE_EQ(log.steps[3].odometry.x_m, 1.0);  // after the last: hold the last
}

// The full benchmark logs, from ../shared beside the repository (CI only).
TEST(CarmenShared, FullLogsMatchTheirRelationsTimestamps) {
  const std::string dir = std::string(DPSLAM_SOURCE_DIR) + "/../shared/datasets/carmen/";
  if (!fs::exists(dir + "intel.clf.gz")) GTEST_SKIP() << "no " << dir;
  // Intel's relations repeat the FLASER timestamps exactly; MIT CSAIL's are rounded to 5
  // decimals (1134864646.32420 for the line's 1134864646.324202), so they match within 5e-6 s.
  struct Case {
    const char* log;
    const char* relations;
    std::size_t steps;
    double tolerance_s;
  };
  for (const Case& c : {Case{"intel.clf.gz", "intel.relations", 13631, 0.0},
                        Case{"mit-csail.clf.gz", "mit-csail.relations", 1988, 5.1e-6}}) {
    const Log log = readCarmen(dir + c.log, LogReadOptions{});
    ASSERT_EQ(log.steps.size(), c.steps) << c.log;
    std::vector<double> stamps;
    for (const auto& s : log.steps) stamps.push_back(s.timestamp_s);
    std::sort(stamps.begin(), stamps.end());
    std::ifstream rel(dir + c.relations);
    std::string line;
    std::size_t n = 0, unmatched = 0;
    while (std::getline(rel, line)) {
      std::istringstream in(line);
      std::string t1, t2;
      if (!(in >> t1 >> t2)) continue;
      for (const std::string& t : {t1, t2}) {
        const double v = std::strtod(t.c_str(), nullptr);
        auto it = std::lower_bound(stamps.begin(), stamps.end(), v - c.tolerance_s);
        unmatched += !(it != stamps.end() && *it <= v + c.tolerance_s);
      }
      ++n;
    }
    EXPECT_EQ(unmatched, 0u) << c.relations;
    EXPECT_GT(n, 1000u);
  }
}
