// End-to-end tests of `dpslam simulate`: the real binary on a short route.

#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationRange.h>
#include <mrpt/obs/CRawlog.h>
#include <mrpt/obs/CSensoryFrame.h>

#include "dpmap/Types.h"
#include "tests/app/BoundedRun.h"
#include "tests/app/HostileGridmap.h"
#include "tests/app/TestFiles.h"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

fs::path tempDir(const std::string& name) {
  return dpslam::test::scratchDir("dpslam_simulate_test_", name);
}

// A short drive up the right corridor of the thesis's track.
std::string config(const std::string& world = "", const std::string& extra_robot = "",
                   const std::string& waypoints = "4.3 1.6", const std::string& noise = "",
                   bool laser = false) {
  std::string w = world.empty() ? "[world]\ntype = rectangles\nresolution_m = 0.02\n"
                                  "bounds_m = -0.2 -0.2 5.2 3.2\n"
                                  "frame_walls = -0.05 -0.05 5.05 3.05 0.05\n"
                                  "rect_block = 1.75 1.2 3.25 1.8\n"
                                : world;
  return "[simulation]\nname = t\nseed = 7\nlaps = 1\nstart_x_m = 4.3\nstart_y_m = 0.55\n"
         "start_theta_rad = 1.5707963267948966\nwaypoints_m = " +
         waypoints + "\nmax_time_per_waypoint_s = 30\n\n" + w +
         "\n[robot]\nlaser = " + (laser ? "true\nlaser_beam_count = 37\n" : "false\n") +
         extra_robot + "\n[sensor_noise]\n" + noise + "\n";
}

struct RunResult {
  int code = -1;
  std::string out, err;
};

RunResult runSimulate(const fs::path& dir, const std::string& ini_text, const fs::path& out) {
  const fs::path ini = dir / "sim.ini";
  std::ofstream(ini) << ini_text;
  const std::string cmd = std::string(DPSLAM_BINARY) + " simulate " + ini.string() + " --out " +
                          out.string() + " > " + (dir / "stdout").string() + " 2> " +
                          (dir / "stderr").string();
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream o(dir / "stdout"), e(dir / "stderr");
  std::stringstream so, se;
  so << o.rdbuf();
  se << e.rdbuf();
  r.out = so.str();
  r.err = se.str();
  return r;
}

std::vector<std::vector<double>> readTum(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::vector<double> v(8);
    for (double& x : v) s >> x;
    EXPECT_TRUE(static_cast<bool>(s)) << line;
    rows.push_back(v);
  }
  return rows;
}

using dpslam::test::slurp;

size_t filesIn(const fs::path& d) {
  if (!fs::exists(d)) return 0;
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(d)) {
    (void)e;
    ++n;
  }
  return n;
}

}  // namespace

TEST(Simulate, RawlogReadsBackThroughMrptWithTheGroundTruthTimestamps) {
  const fs::path d = tempDir("readback");
  const RunResult r = runSimulate(d, config("", "", "4.3 1.6", "", true), d / "out");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f :
       {"t.rawlog", "t.groundtruth.tum", "t.odometry.tum", "t.world.png", "t.effective.ini"})
    EXPECT_TRUE(fs::exists(d / "out" / f)) << f;
  const auto gt = readTum(d / "out" / "t.groundtruth.tum");
  const auto odo = readTum(d / "out" / "t.odometry.tum");
  ASSERT_GT(gt.size(), 20u);
  ASSERT_EQ(odo.size(), gt.size());

  mrpt::obs::CRawlog log;
  ASSERT_TRUE(log.loadFromRawLogFile((d / "out" / "t.rawlog").string()));
  ASSERT_EQ(log.size(), 2 * gt.size());  // one action collection + one sensory frame per step
  size_t k = 0;
  mrpt::poses::CPose2D odom(odo[0][1], odo[0][2], 2 * std::atan2(odo[0][6], odo[0][7]));
  for (size_t i = 0; i + 1 < log.size(); i += 2, ++k) {
    const auto acts = log.getAsAction(i);
    const auto sf = log.getAsObservations(i + 1);
    ASSERT_TRUE(acts && sf);
    const auto mov = acts->getBestMovementEstimation();
    ASSERT_TRUE(mov);
    EXPECT_NEAR(mrpt::Clock::toDouble(mov->timestamp), gt[k][0], 1e-6);
    // The noisy increments integrate to the dead-reckoning path.
    odom = odom + mov->rawOdometryIncrementReading;
    EXPECT_NEAR(odom.x(), odo[k][1], 2e-6);
    EXPECT_NEAR(odom.y(), odo[k][2], 2e-6);
    const auto sonar = sf->getObservationByClass<mrpt::obs::CObservationRange>();
    ASSERT_TRUE(sonar);
    EXPECT_NEAR(mrpt::Clock::toDouble(sonar->timestamp), gt[k][0], 1e-6);
    ASSERT_EQ(sonar->sensedData.size(), 16u);
    EXPECT_FLOAT_EQ(sonar->maxSensorDistance, 4.0f);
    for (size_t s = 0; s < 16; ++s) {
      const auto& m = sonar->sensedData[s];
      EXPECT_NEAR(dpmap::wrapAngle(m.sensorPose.yaw - s * M_PI / 8), 0.0, 1e-9);
      EXPECT_NEAR(std::hypot(m.sensorPose.x, m.sensorPose.y), 0.2, 1e-9);
      EXPECT_GE(m.sensedDistance, 0.0f);
      EXPECT_LE(m.sensedDistance, 4.0f);
    }
    const auto scan = sf->getObservationByClass<mrpt::obs::CObservation2DRangeScan>();
    ASSERT_TRUE(scan);
    EXPECT_EQ(scan->getScanSize(), 37u);
    if (k > 0) {
      EXPECT_NEAR(gt[k][0] - gt[k - 1][0], 0.1, 1e-6);
    }
  }
  EXPECT_EQ(k, gt.size());
  // The robot went up the corridor: last true pose near the waypoint.
  EXPECT_NEAR(gt.back()[2], 1.6, 0.2);
  fs::remove_all(d);
}

TEST(Simulate, SameSeedGivesByteIdenticalFiles) {
  const fs::path d = tempDir("seed");
  ASSERT_EQ(runSimulate(d, config(), d / "a").code, 0);
  ASSERT_EQ(runSimulate(d, config(), d / "b").code, 0);
  for (const char* f : {"t.rawlog", "t.groundtruth.tum", "t.odometry.tum", "t.world.png"})
    EXPECT_EQ(slurp(d / "a" / f), slurp(d / "b" / f)) << f;
  std::string other = config();
  other.replace(other.find("seed = 7"), 8, "seed = 8");
  ASSERT_EQ(runSimulate(d, other, d / "c").code, 0);
  EXPECT_NE(slurp(d / "a" / "t.odometry.tum"), slurp(d / "c" / "t.odometry.tum"));
  fs::remove_all(d);
}

namespace {
void expectCleanFailure(const std::string& name, const std::string& ini,
                        const std::string& must_mention) {
  const fs::path d = tempDir(name);
  const RunResult r = runSimulate(d, ini, d / "out");
  EXPECT_NE(r.code, 0) << name;
  EXPECT_NE(r.err.find(must_mention), std::string::npos) << name << ": " << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << name << ": " << r.err;
  EXPECT_EQ(filesIn(d / "out"), 0u) << name;
  fs::remove_all(d);
}
}  // namespace

TEST(Simulate, BadInputIsAOneLineErrorAndLeavesNoOutputs) {
  const std::string missing = "/nonexistent/dpslam/world.png";
  expectCleanFailure("missing",
                     config("[world]\ntype = png\nfile = " + missing + "\nresolution_m = 0.02\n"),
                     missing);
  const fs::path g = tempDir("garbage_png");
  const std::string garbage = (g / "garbage.png").string();
  std::ofstream(garbage) << "not a png";
  expectCleanFailure("garbage",
                     config("[world]\ntype = png\nfile = " + garbage + "\nresolution_m = 0.02\n"),
                     garbage);
  fs::remove_all(g);
  expectCleanFailure("in_wall", config("", "", "4.3 1.6, 2.5 1.5"), "waypoints_m");
  expectCleanFailure("sonar_count", config("", "sonar_count = 0\n"), "sonar_count");
  expectCleanFailure("sigma", config("", "", "4.3 1.6", "sonar_sigma_m = -0.1\n"), "sonar_sigma_m");
  expectCleanFailure("unknown_key", config("", "wheel_radius = 0.1\n"), "wheel_radius");
  // A route through the block: with the reactive terms the robot stops short of it and the
  // waypoint is unreachable; without them it hits the block. Both are reported.
  const std::string through = config("", "", "4.3 2.45, 0.75 2.45, 0.75 1.5, 4.3 1.5");
  expectCleanFailure("unreachable", through, "not reached");
  expectCleanFailure("collision", through + "[navigation]\nreactive = false\n", "collided");
}

TEST(Simulate, GridmapClaimingAHugeGridIsAOneLineErrorWithinBounds) {
  // A 300-byte gridmap whose header claims 65535 x 65535 cells (4 GB, which MRPT allocates
  // before reading a cell): refused on one line naming the file, without the memory, quickly.
  const fs::path d = tempDir("huge_gridmap");
  const std::string huge = dpslam::test::gridmapClaimingCells(d / "huge.gridmap", 65535);
  ASSERT_FALSE(huge.empty()) << "the gridmap header is not where MRPT 2 puts it";
  const fs::path ini = d / "sim.ini";
  std::ofstream(ini) << config("[world]\ntype = gridmap\nfile = " + huge + "\n");
  const double timeout_s = 120;  // a refusal takes well under a second: this catches a hang
  const auto r =
      dpslam::test::runBounded({"simulate", ini.string(), "--out", (d / "out").string()}, d,
                               timeout_s, rlim_t{8} << 30, std::chrono::milliseconds(20));
  ASSERT_FALSE(r.timed_out) << "still running after " << timeout_s << " s: " << r.err;
  EXPECT_TRUE(r.exited) << "killed by signal " << r.code << ": " << r.err;
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(r.lines(), 1) << r.err;
  // How the sandbox's child fails depends on the allocator: with the standard operator new,
  // std::bad_alloc ("claims more memory", World_test); with mimalloc's, an abort ("crashed").
  EXPECT_NE(r.err.find(huge + ": cannot deserialise"), std::string::npos) << r.err;
  EXPECT_LT(r.max_resident_kb, 768L << 10) << r.err;
  EXPECT_EQ(filesIn(d / "out"), 0u);
  fs::remove_all(d);
}

// The sonar model's newer options (specular, multipath, outliers) are off by default and
// draw nothing then: the bundled datasets come out of their configs byte for byte.
TEST(Simulate, BundledDatasetsRegenerateByteForByte) {
  const fs::path src(DPSLAM_SOURCE_DIR);
  for (const std::string name : {"track", "office"}) {
    const fs::path d = tempDir("bundled_" + name);
    const std::string cmd = std::string(DPSLAM_BINARY) + " simulate " +
                            (src / "config" / ("sim-" + name + ".ini")).string() + " --out " +
                            (d / "out").string() + " > " + (d / "stdout").string() + " 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(d / "stdout");
    for (const std::string suffix :
         {".rawlog", ".groundtruth.tum", ".odometry.tum", ".world.png"}) {
      const std::string bundled = slurp(src / "datasets" / name / (name + suffix));
      ASSERT_FALSE(bundled.empty()) << name << suffix;
      EXPECT_TRUE(slurp(d / "out" / (name + suffix)) == bundled) << name << suffix;
    }
    fs::remove_all(d);
  }
}
