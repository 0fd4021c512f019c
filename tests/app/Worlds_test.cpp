// The world configs of config/worlds/: each one simulates (a 20 s slice of its route), and the
// generated-world keys are checked like every other key.

#include "tests/app/TestFiles.h"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

namespace fs = std::filesystem;

namespace {

const fs::path kWorlds = fs::path(DPSLAM_SOURCE_DIR) / "config" / "worlds";

struct Result {
  int code = -1;
  std::string out, err;
};

Result simulate(const fs::path& ini, const fs::path& dir, const std::string& sets) {
  const std::string cmd = std::string(DPSLAM_BINARY) + " simulate " + ini.string() + " --out " +
                          (dir / "out").string() + " " + sets + " > " + (dir / "stdout").string() +
                          " 2> " + (dir / "stderr").string();
  const int status = std::system(cmd.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = dpslam::test::slurp(dir / "stdout");
  r.err = dpslam::test::slurp(dir / "stderr");
  return r;
}

// Simulates a 20 s slice of every world config in `folder` and checks its outputs; a generated
// world also says so. Returns how many configs it ran.
size_t simulateEverySlice(const fs::path& folder, bool generated) {
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(folder)) {
    if (e.path().extension() != ".ini") continue;
    const std::string name = e.path().stem().string();
    const fs::path d = dpslam::test::scratchDir("dpslam_worlds_test_", name);
    const Result r =
        simulate(e.path(), d, "--set simulation.end_after_s=20 --set simulation.seed=2");
    EXPECT_EQ(r.code, 0) << name << ": " << r.err;
    if (generated) {
      EXPECT_NE(r.out.find("generated world:"), std::string::npos) << name << ": " << r.out;
    }
    EXPECT_NE(r.out.find("without echo"), std::string::npos) << name << ": " << r.out;
    EXPECT_TRUE(fs::exists(d / "out" / (name + ".rawlog"))) << name;
    // 20 s at 10 Hz, plus the start.
    EXPECT_NE(r.out.find(name + ": 201 steps"), std::string::npos) << name << ": " << r.out;
    fs::remove_all(d);
    ++n;
  }
  return n;
}

}  // namespace

TEST(Worlds, TheTenWorldConfigsExist) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(kWorlds))
    if (e.path().extension() == ".ini") names.insert(e.path().stem().string());
  for (const char* n : {"corridor", "rooms", "hall", "loop-small", "loop-large", "office-clutter",
                        "grid", "specular-corridor", "specular-loop", "specular-rooms"})
    EXPECT_TRUE(names.count(n)) << n;
}

TEST(Worlds, EveryWorldConfigSimulatesASliceOfItsRoute) {
  EXPECT_GE(simulateEverySlice(kWorlds, true), 10u);
}

TEST(Worlds, GeneratedWorldKeysAreChecked) {
  const fs::path d = dpslam::test::scratchDir("dpslam_worlds_test_", "keys");
  const fs::path ini = kWorlds / "loop-small.ini";
  const auto fails = [&](const std::string& sets, const std::string& mention) {
    const Result r = simulate(ini, d, sets);
    EXPECT_NE(r.code, 0) << sets;
    EXPECT_NE(r.err.find(mention), std::string::npos) << sets << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << sets << ": " << r.err;
  };
  fails("--set world.kind=castle", "kind");
  fails("--set world.size_m=3", "size_m");
  fails("--set \"world.size_m=4 4\"", "size_m");
  fails("--set world.corridor_width_m=0.5", "corridor_width_m");
  fails("--set world.type=rectangles --set \"world.bounds_m=0 0 5 5\"", "auto");
  fails("--set sensor_noise.sonar_specular_max_incidence_rad=0", "sonar_multipath_prob");
  fails("--set sensor_noise.sonar_outlier_prob=2", "sonar_outlier_prob");
  fs::remove_all(d);
}

// config/worlds/real/: real buildings' maps (datasets/worlds/) driven along recorded routes.
TEST(Worlds, EveryRealBuildingConfigSimulatesASliceOfItsRoute) {
  EXPECT_GE(simulateEverySlice(kWorlds / "real", false), 1u);
}
