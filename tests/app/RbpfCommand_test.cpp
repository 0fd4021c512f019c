// `dpslam rbpf` end to end: a stock MRPT rbpf-slam INI run as it is, with the log on the command
// line, and a shipped compare config run as it is.

#include "tests/app/TestFiles.h"

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

const std::string kSource = DPSLAM_SOURCE_DIR;
const std::string kStockDir = "/usr/share/mrpt/config_files/rbpf-slam/";
const std::string kMalagaLog =
    "/usr/share/mrpt/datasets/2006-01ENE-21-SENA_Telecom Faculty_one_loop_only.rawlog";

struct Outcome {
  int code = -1;
  std::string err;
};

/// Runs `dpslam ARGS` (ARGS already quoted) bounded by `timeout 300`; stderr captured.
Outcome dpslam(const std::string& args, const fs::path& dir) {
  const std::string err = (dir / "stderr.txt").string();
  const std::string cmd =
      "timeout 300 '" + std::string(DPSLAM_BINARY) + "' " + args + " >/dev/null 2>'" + err + "'";
  const int status = std::system(cmd.c_str());
  Outcome r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = dpslam::test::slurp(err);
  return r;
}

std::size_t poses(const fs::path& tum) {
  const std::string t = dpslam::test::slurp(tum);
  return static_cast<std::size_t>(std::count(t.begin(), t.end(), '\n')) - 1;  // minus header
}

TEST(RbpfCommand, StockMrptIniRunsAsItIsWithTheLogOnTheCommandLine) {
  const std::string ini = kStockDir + "gridmapping_optimal_sampling.ini";
  if (!fs::exists(ini) || !fs::exists(kMalagaLog)) GTEST_SKIP() << "MRPT's samples not installed";
  const fs::path dir = dpslam::test::scratchDir("dpslam_rbpfcmd_", "stock");
  const Outcome r = dpslam("rbpf '" + ini + "' --log '" + kMalagaLog +
                               "' --set input.max_steps=30 --set rbpf.progress=off --out '" +
                               (dir / "out").string() + "'",
                           dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(poses(dir / "out" / "trajectory.tum"), 30u);
  const std::string summary = dpslam::test::slurp(dir / "out" / "summary.json");
  EXPECT_NE(summary.find("\"particles\": 25"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"pf_algorithm\": \"pfAuxiliaryPFOptimal\""), std::string::npos)
      << summary;
  EXPECT_TRUE(fs::exists(dir / "out" / "map.png"));
  fs::remove_all(dir);
}

TEST(RbpfCommand, StockMrptIniWithoutLogUsesItsRawlogFile) {
  // gridmapping_optimal_sampling.ini names ../../datasets/...one_loop_only.rawlog, relative to
  // its folder.
  const std::string ini = kStockDir + "gridmapping_optimal_sampling.ini";
  if (!fs::exists(ini) || !fs::exists(kMalagaLog)) GTEST_SKIP() << "MRPT's samples not installed";
  const fs::path dir = dpslam::test::scratchDir("dpslam_rbpfcmd_", "rawlog_file");
  const Outcome r =
      dpslam("rbpf '" + ini + "' --set input.max_steps=5 --set rbpf.progress=off " +
                 "--set MappingApplication.sampleSize=5 --out '" + (dir / "out").string() + "'",
             dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(poses(dir / "out" / "trajectory.tum"), 5u);
  fs::remove_all(dir);
}

TEST(RbpfCommand, ShippedCompareConfigRunsAsItIs) {
  // [filter], [sensor], [output], [groundtruth], [compare] are DP-SLAM's or the comparison's.
  const fs::path dir = dpslam::test::scratchDir("dpslam_rbpfcmd_", "compare");
  const Outcome r = dpslam("rbpf '" + kSource +
                               "/config/compare-track.ini' --set input.max_steps=20 --set "
                               "MappingApplication.sampleSize=5 --set rbpf.progress=off --out '" +
                               (dir / "out").string() + "'",
                           dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(poses(dir / "out" / "trajectory.tum"), 20u);
  // MRPT starts where DP-SLAM does: [filter] initial_pose (the simulation's start).
  std::istringstream tum(dpslam::test::slurp(dir / "out" / "trajectory.tum"));
  std::string header;
  double t = 0, x = 0, y = 0;
  std::getline(tum, header);
  ASSERT_TRUE(tum >> t >> x >> y);
  EXPECT_NEAR(x, 4.30, 0.05);
  EXPECT_NEAR(y, 0.55, 0.05);
  fs::remove_all(dir);
}

}  // namespace
