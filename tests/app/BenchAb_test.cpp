// tests/bench/ab, the A/B comparison of two builds: it runs both in alternating rounds, reports
// each number's median and range from the runs' own summary.json and stats.csv, says whether
// the trajectories are the same file, and refuses bad arguments and failing runs clearly.

#include "TestFiles.h"

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const std::string kSource = DPSLAM_SOURCE_DIR;
const std::string kBinary = DPSLAM_BINARY;
const std::string kAb = kSource + "/tests/bench/ab";
// A few steps of the bundled loop5 log with a handful of particles (well under a second).
const std::string kRun =
    kSource + "/config/loop5.ini --set filter.particles=4 --set input.max_steps=8";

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

// The median reported for `name` in column A (first number after the name), or -1.
double medianA(const std::string& report, const std::string& name) {
  std::istringstream in(report);
  for (std::string line; std::getline(in, line);) {
    std::istringstream ls(line);
    std::string first;
    double a = -1;
    if (ls >> first && first == name && ls >> a) return a;
  }
  return -1;
}

}  // namespace

TEST(BenchAb, ComparesTwoBuildsInAlternatingRoundsFromTheRunsOwnNumbers) {
  const fs::path dir = dpslam::test::scratchDir("dpslam_ab_", "rounds");
  const Result r =
      sh("bash " + kAb + " -n 3 -o " + dir.string() + " " + kBinary + " " + kBinary + " " + kRun);
  ASSERT_EQ(r.code, 0) << r.out;
  // Three rounds of each build, each its own run folder with the usual outputs.
  for (const char* l : {"a", "b"})
    for (int k = 1; k <= 3; ++k) {
      const fs::path run = dir / (std::string(l) + std::to_string(k));
      EXPECT_TRUE(fs::exists(run / "summary.json")) << run;
      EXPECT_TRUE(fs::exists(run / "stats.csv")) << run;
    }
  EXPECT_FALSE(fs::exists(dir / "a4"));
  for (const char* name :
       {"wall_s", "cpu_s", "peak_MB", "step_s", "weight_s", "write_s", "prune_s"})
    EXPECT_NE(r.out.find(std::string("\n") + name + " "), std::string::npos) << name << r.out;
  // Peak memory is read from the runs (a loop5 run holds tens of MB), and one build run twice
  // with one seed gives the same trajectory.
  const double peak = medianA(r.out, "peak_MB");
  EXPECT_GT(peak, 10.0) << r.out;
  EXPECT_LT(peak, 2000.0) << r.out;
  // The median of A's three runs, from their summary.json.
  std::vector<double> peaks;
  for (int k = 1; k <= 3; ++k) {
    const std::string json = dpslam::test::slurp(dir / ("a" + std::to_string(k)) / "summary.json");
    const auto at = json.find("\"peak_rss_mb\":");
    ASSERT_NE(at, std::string::npos) << json;
    peaks.push_back(std::stod(json.substr(json.find(':', at) + 1)));
  }
  std::sort(peaks.begin(), peaks.end());
  EXPECT_NEAR(peak, peaks[1], 0.006) << r.out;
  EXPECT_NE(r.out.find("trajectory: the same file in all 6 runs"), std::string::npos) << r.out;
  fs::remove_all(dir);
}

TEST(BenchAb, SaysWhenTheTrajectoriesDiffer) {
  const fs::path dir = dpslam::test::scratchDir("dpslam_ab_", "differ");
  // A wrapper build that runs another seed: a different trajectory.
  const fs::path other = dir / "other-seed";
  {
    std::ofstream w(other);
    w << "#!/bin/sh\nexec " << kBinary << " \"$@\" --set filter.seed=7\n";
  }
  fs::permissions(other, fs::perms::owner_all);
  const Result r = sh("bash " + kAb + " -n 1 -o " + (dir / "out").string() + " " + kBinary + " " +
                      other.string() + " " + kRun);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("trajectory: DIFFERS"), std::string::npos) << r.out;
  fs::remove_all(dir);
}

TEST(BenchAb, RefusesBadArgumentsAndReportsAFailingRun) {
  const fs::path dir = dpslam::test::scratchDir("dpslam_ab_", "bad");
  const std::string o = " -o " + dir.string() + " ";
  Result r = sh("bash " + kAb + o + kBinary + " " + kBinary);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("usage:"), std::string::npos) << r.out;
  r = sh("bash " + kAb + " -n x" + o + kBinary + " " + kBinary + " " + kRun);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("rounds must be a positive integer"), std::string::npos) << r.out;
  r = sh("bash " + kAb + o + "/nonexistent/dpslam " + kBinary + " " + kRun);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("/nonexistent/dpslam: not an executable file"), std::string::npos) << r.out;
  r = sh("bash " + kAb + o + kBinary + " " + kBinary + " " + (dir / "missing.ini").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("missing.ini: no such config file"), std::string::npos) << r.out;
  // A run that dpslam refuses: the report names the build and the round, with the log's end.
  r = sh("bash " + kAb + " -n 1" + o + kBinary + " " + kBinary + " " + kRun +
         " --set filter.particles=0");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("failed in round 1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("[filter] particles: 0 is outside"), std::string::npos) << r.out;
  fs::remove_all(dir);
}
