// Scoring a run against [groundtruth]: the numbers compare and batch report.

#include "app/Evaluation.h"
#include "app/Config.h"
#include "app/TrajectoryIO.h"
#include "tests/app/TestFiles.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;

namespace dpslam {
namespace {

fs::path tempDir(const std::string& name) {
  return dpslam::test::scratchDir("dpslam_evaluation_test_", name);
}

std::vector<StampedPose> line(double dx, double dtheta) {
  std::vector<StampedPose> t;
  for (int i = 0; i < 11; ++i) t.push_back({100.0 + 0.1 * i, {0.1 * i + dx, 0.0, dtheta}});
  return t;
}

TEST(Evaluation, ScoresAgainstTrajectoryAndFinalPose) {
  const fs::path d = tempDir("traj");
  writeTum((d / "gt.tum").string(), line(0, 0));
  Config cfg = Config::fromText("[groundtruth]\ntrajectory = gt.tum\n", (d / "c.ini").string());
  GroundTruth gt = loadGroundTruth(cfg, (d / "c.ini").string());
  // A constant 0.1 m offset and 0.1 rad heading error.
  RunMetrics m = evaluateRun(line(0.1, 0.1), gt);
  EXPECT_EQ(m.matched, 11u);
  EXPECT_NEAR(m.ate_rmse_m, 0.1, 1e-9);
  EXPECT_NEAR(m.ate_max_m, 0.1, 1e-9);
  EXPECT_NEAR(m.final_error_m, 0.1, 1e-9);  // the last matched ground-truth pose
  EXPECT_NEAR(m.final_error_deg, 0.1 * 180 / M_PI, 1e-6);
  EXPECT_NEAR(m.primaryError(), 0.1, 1e-9);
  ASSERT_EQ(m.error_t_s.size(), 11u);
  EXPECT_NEAR(m.error_t_s.back(), 1.0, 1e-9);
  EXPECT_NEAR(m.error_m[5], 0.1, 1e-9);
  EXPECT_STREQ(RunMetrics::primaryErrorName(gt), "ATE RMSE [m]");
  // A reference final pose takes over the final error.
  Config cfg2 = Config::fromText("[groundtruth]\nfinal_pose = 1.0 0.3 0\n", "c2.ini");
  gt = loadGroundTruth(cfg2, "c2.ini");
  m = evaluateRun(line(0, 0), gt);
  EXPECT_NEAR(m.final_error_m, 0.3, 1e-9);
  EXPECT_TRUE(std::isnan(m.ate_rmse_m));
  EXPECT_NEAR(m.primaryError(), 0.3, 1e-9);
  EXPECT_STREQ(RunMetrics::primaryErrorName(gt), "final pose error [m]");
  // No pose in common: an error, not a zero.
  std::vector<StampedPose> late = line(0, 0);
  for (auto& p : late) p.t_s += 50;
  gt = loadGroundTruth(cfg, (d / "c.ini").string());
  EXPECT_THROW(evaluateRun(late, gt), UserError);
}

TEST(Evaluation, GroundTruthKeysAreChecked) {
  const auto err = [](const std::string& text) {
    try {
      Config c = Config::fromText(text, "g.ini");
      loadGroundTruth(c, "g.ini");
    } catch (const UserError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(err("[groundtruth]\ntrajectory = missing.tum\n").find("g.ini [groundtruth] trajectory"),
            std::string::npos);
  EXPECT_NE(err("[groundtruth]\nfinal_pose = 1 2\n").find("[groundtruth] final_pose"),
            std::string::npos);
  const std::string png = std::string(DPSLAM_SOURCE_DIR) + "/datasets/track/track.world.png";
  EXPECT_NE(err("[groundtruth]\nmap = " + png + "\n").find("map_resolution_m"), std::string::npos);
}

TEST(Evaluation, ReadsTheMapYamlItsWritersWrite) {
  const fs::path d = tempDir("yaml");
  std::ofstream(d / "map.yaml") << "image: map.pgm\nresolution: 0.05\norigin: [-1.25, 2.5, 0.0]\n"
                                   "negate: 0\n";
  const MapPlacement p = readMapYaml((d / "map.yaml").string());
  EXPECT_DOUBLE_EQ(p.resolution_m, 0.05);
  EXPECT_DOUBLE_EQ(p.origin_x_m, -1.25);
  EXPECT_DOUBLE_EQ(p.origin_y_m, 2.5);
  std::ofstream(d / "bad.yaml") << "image: map.pgm\n";
  EXPECT_THROW(readMapYaml((d / "bad.yaml").string()), UserError);
}

}  // namespace
}  // namespace dpslam
