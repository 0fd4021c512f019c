// tests/bench/vs-dpslam011, the side-by-side benchmark against a user's DP-SLAM 0.1.1: its dry
// run prints the commands of both programs, the budget it gives dpslam is one that dpslam
// accepts, and it refuses bad arguments and a failing build of 0.1.1 clearly. The timed runs
// themselves take minutes and are not run here.

#include "TestFiles.h"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace fs = std::filesystem;

namespace {

const std::string kSource = DPSLAM_SOURCE_DIR;
const std::string kBinary = DPSLAM_BINARY;
const std::string kScript = kSource + "/tests/bench/vs-dpslam011";

struct Result {
  int code = -1;
  std::string out;  // stdout and stderr
};
Result sh(const std::string& cmd) {
  Result r;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) r.out.append(buf, n);
  const int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// A folder that looks like 0.1.1's sources to the script, with `makefile` as its Makefile.
fs::path fakeSources(const fs::path& dir, const std::string& makefile) {
  fs::create_directories(dir);
  for (const char* f : {"slam.cpp", "low.c", "high.c"}) std::ofstream(dir / f) << "\n";
  std::ofstream(dir / "Makefile") << makefile;
  return dir;
}

}  // namespace

TEST(BenchVsDpslam011, DryRunPrintsBothCommandsWithABudgetDpslamAccepts) {
  const fs::path dir = dpslam::test::scratchDir("dpslam_vs011_", "dry");
  const fs::path old = fakeSources(dir / "dpslam011", "slam:\n\tfalse\n");
  Result r = sh("bash " + kScript + " -d -b " + kBinary + " " + old.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("build: make -C " + old.string() + " slam"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(old.string() + "/slam -p " + kSource + "/datasets/loop5/loop5.log"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("3 round(s)"), std::string::npos) << r.out;  // the default
  for (const char* set :
       {"filter.mode=hierarchical", "filter.particles=50", "hierarchy.particles=50",
        "filter.proposals_per_particle=10", "hierarchy.proposals_per_particle=10",
        "filter.prescore_keep=3", "filter.prescore_per_particle=true", "sensor.beam_stride=1",
        "filter.threads=1", "filter.update_min_travel_m=0.05",
        "filter.update_min_rotation_rad=0.03"})
    EXPECT_NE(r.out.find(std::string("--set ") + set), std::string::npos) << set << r.out;
  EXPECT_NE(r.out.find(" eval --traj OUT/new<round>/trajectory.tum --loop-log "), std::string::npos)
      << r.out;
  // The printed dpslam command, on the first few steps: dpslam knows every key it sets.
  const std::string lead = "dpslam: /usr/bin/time -v ", tail = " --set output.dir=";
  const auto b = r.out.find(lead), e = r.out.find(tail, b);
  ASSERT_NE(b, std::string::npos) << r.out;
  ASSERT_NE(e, std::string::npos) << r.out;
  const std::string run = r.out.substr(b + lead.size(), e - b - lead.size());
  const Result s = sh(run + " --set input.max_steps=4 --set output.dir=" + (dir / "run").string());
  EXPECT_EQ(s.code, 0) << run << "\n" << s.out;
  EXPECT_TRUE(fs::exists(dir / "run" / "trajectory.tum")) << s.out;
  // The rounds and the binary are options.
  r = sh("bash " + kScript + " -d -n 2 -b " + kBinary + " " + old.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("2 round(s)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("-v " + kBinary + " run "), std::string::npos) << r.out;
  fs::remove_all(dir);
}

TEST(BenchVsDpslam011, RefusesBadArgumentsAndAFailingBuild) {
  const fs::path dir = dpslam::test::scratchDir("dpslam_vs011_", "bad");
  const fs::path old = fakeSources(dir / "dpslam011", "slam:\n\t@echo no compiler here; false\n");
  const std::string b = " -b " + kBinary + " ";
  Result r = sh("bash " + kScript + b);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("usage:"), std::string::npos) << r.out;
  r = sh("bash " + kScript + " -n x" + b + old.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("rounds must be a positive integer"), std::string::npos) << r.out;
  r = sh("bash " + kScript + b + (dir / "nowhere").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("nowhere: no such folder"), std::string::npos) << r.out;
  fs::create_directories(dir / "empty");
  r = sh("bash " + kScript + b + (dir / "empty").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("not DP-SLAM 0.1.1's source folder (no Makefile)"), std::string::npos)
      << r.out;
  r = sh("bash " + kScript + " -b /nonexistent/dpslam " + old.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("/nonexistent/dpslam: not an executable file"), std::string::npos) << r.out;
  r = sh("bash " + kScript + b + "-l " + (dir / "missing.log").string() + " " + old.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("missing.log: no such log file"), std::string::npos) << r.out;
  // A build that fails stops the benchmark before any run, with the end of make's output.
  if (::access("/usr/bin/time", X_OK) == 0 && sh("command -v convert").code == 0) {
    r = sh("bash " + kScript + " -n 1 -o " + (dir / "out").string() + b + old.string());
    EXPECT_EQ(r.code, 1) << r.out;
    EXPECT_NE(r.out.find("building DP-SLAM 0.1.1 failed"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("no compiler here"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(dir / "out" / "old1"));
  }
  fs::remove_all(dir);
}
