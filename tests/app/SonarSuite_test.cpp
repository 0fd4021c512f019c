// The CI slice of the sonar suite, end to end: `dpslam batch tests/app/suite/slice.ini` (3
// simulated worlds x 2 seeds x DP-SLAM with config/default.ini and MRPT's RBPF, each run cut to
// its first 400 steps). Every run's metrics exist and are finite, the suite tables are written,
// and the accuracy stays within the bounds below.

#include "app/Batch.h"
#include "app/Json.h"
#include "tests/app/TestFiles.h"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

namespace fs = std::filesystem;

namespace {

// ---- accuracy bounds ---------------------------------------------------------------------
// Measured on the slice with config/default.ini (sonar-cone, two calibration passes, loop
// closure with the rectilinear walls; 400 steps), 2026-12-25: DP-SLAM's ATE ratio worst 0.91
// (square, seed 1), mean 0.50; occupied precision 0.305 or more (square, seed 1); walls in
// view recovered 0.33 or more (office, seed 2) and 0.96 on the track; free outside the walls
// 0.064 or less; RBPF's ATE ratio 23 or less. The bounds keep a margin of about a third.
// 400 steps leave dead reckoning little time to drift, so the ratios sit nearer 1 than over
// whole logs. A broken pipeline (wrong frame or start pose, a map that is not scored against
// its world) breaks them.

// DP-SLAM's ATE RMSE as a ratio to dead reckoning's, at every run.
constexpr double kMaxDpslamAteRatio = 1.2;
// ... and its mean over all runs of the slice.
constexpr double kMaxDpslamMeanAteRatio = 0.65;
// MRPT RBPF's ATE ratio at every run.
constexpr double kMaxRbpfAteRatio = 40.0;
// DP-SLAM's map against the world, at every run.
constexpr double kMinDpslamOccupiedPrecision = 0.22;
constexpr double kMinDpslamWallRecovery = 0.22;
constexpr double kMaxDpslamFreeOutside = 0.1;

const std::string kSource = DPSLAM_SOURCE_DIR;

int dpslam(const std::string& args, const fs::path& dir, std::string* err) {
  const std::string cmd =
      std::string(DPSLAM_BINARY) + " " + args + " > /dev/null 2> " + (dir / "stderr.txt").string();
  const int status = std::system(cmd.c_str());
  *err = dpslam::test::slurp(dir / "stderr.txt");
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(SonarSuite, CiSliceRunsAndBeatsItsBounds) {
  const fs::path d = dpslam::test::scratchDir("dpslam_sonarsuite_test_", "slice");
  const fs::path out = d / "out";
  std::string err;
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(
      dpslam("batch " + kSource + "/tests/app/suite/slice.ini --out " + out.string(), d, &err), 0)
      << err;
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("sonar suite CI slice: %.1f s\n", wall_s);

  const auto rows =
      dpslam::parseResultsCsv(dpslam::test::slurp(out / "results.csv"), "results.csv");
  ASSERT_EQ(rows.size(), 12u);  // 3 worlds x 2 methods x 2 seeds
  for (const auto& r : rows) {
    ASSERT_EQ(r.status, "ok") << r.run_id << ": " << r.error;
    for (const char* c : {"ate_rmse_m", "ate_aligned_rmse_m", "odometry_ate_rmse_m", "ate_ratio",
                          "ate_aligned_ratio", "final_error_m", "map_precision", "map_recall",
                          "map_wall_recovery", "map_free_outside"})
      EXPECT_TRUE(std::isfinite(r.values.at(c))) << r.run_id << " " << c;
    EXPECT_EQ(r.values.at("steps"), 400) << r.run_id;
    // Aligned is never worse than raw (the alignment minimises the same sum).
    EXPECT_LE(r.values.at("ate_aligned_rmse_m"), r.values.at("ate_rmse_m") + 1e-9) << r.run_id;
    if (r.method == "dpslam") {
      EXPECT_LT(r.values.at("ate_ratio"), kMaxDpslamAteRatio) << r.run_id;
      EXPECT_GT(r.values.at("map_precision"), kMinDpslamOccupiedPrecision) << r.run_id;
      EXPECT_GT(r.values.at("map_wall_recovery"), kMinDpslamWallRecovery) << r.run_id;
      EXPECT_LT(r.values.at("map_free_outside"), kMaxDpslamFreeOutside) << r.run_id;
    } else {
      EXPECT_LT(r.values.at("ate_ratio"), kMaxRbpfAteRatio) << r.run_id;
    }
  }
  // Each seed's world was simulated once, with that seed: the two seeds' logs differ.
  for (const char* w : {"track", "office", "square"}) {
    const fs::path a = out / "data" / w / "seed-1", b = out / "data" / w / "seed-2";
    ASSERT_TRUE(fs::exists(a / "simulation.json")) << a;
    ASSERT_TRUE(fs::exists(b / "simulation.json")) << b;
    EXPECT_NE(dpslam::test::slurp(a / (std::string(w) + ".odometry.tum")),
              dpslam::test::slurp(b / (std::string(w) + ".odometry.tum")))
        << w;
  }

  const dpslam::Json s = dpslam::Json::parse(dpslam::test::slurp(out / "suite.json"), "suite");
  ASSERT_EQ(s.find("per_dataset")->size(), 6u);
  const dpslam::Json& overall = *s.find("overall");
  ASSERT_EQ(overall.size(), 2u);
  const dpslam::Json& dp = overall.at(0);
  ASSERT_EQ(dp.find("method")->asString(), "dpslam");
  EXPECT_EQ(dp.find("datasets")->asDouble(), 3.0);
  EXPECT_LT(dp.find("metrics")->find("ate_ratio")->find("mean")->asDouble(),
            kMaxDpslamMeanAteRatio);
  const std::string md = dpslam::test::slurp(out / "summary.md");
  EXPECT_NE(md.find("## Suite: against dead reckoning and the world"), std::string::npos) << md;
  EXPECT_NE(md.find("beats DR at every seed"), std::string::npos);
  EXPECT_NE(err.find("dpslam batch: suite: DP-SLAM beats dead reckoning"), std::string::npos)
      << err;
  fs::remove_all(d);
}

}  // namespace
