// End-to-end tests of `dpslam rbpf` and `dpslam compare`: the real binary on the bundled track
// (cut short), every number of the report checked against an independent evaluation, and bad
// input giving one-line errors and no half-written output folder.

#include "app/ChildProcess.h"
#include "app/EvalIO.h"
#include "app/EvalMetrics.h"
#include "app/Json.h"
#include "app/TrajectoryIO.h"
#include "tests/app/BoundedRun.h"
#include "tests/app/Processes.h"
#include "tests/app/TestFiles.h"

#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/serialization/CArchive.h>
#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;

namespace {

const std::string kSource = DPSLAM_SOURCE_DIR;
const std::string kCompare = kSource + "/config/compare-track.ini";
const std::string kGt = kSource + "/datasets/track/track.groundtruth.tum";
// The track, first 60 steps, a few particles.
const std::string kShort =
    " --set input.max_steps=60 --set filter.particles=4 --set MappingApplication.sampleSize=4"
    " --set output.progress=off --set rbpf.progress=off";

fs::path tempDir(const std::string& name) {
  return dpslam::test::scratchDir("dpslam_cmp_test_", name);
}

struct Result {
  int code = -1;
  std::string out, err;
};

using dpslam::test::slurp;

Result dpslam(const std::string& args, const fs::path& dir) {
  const std::string cmd = std::string(DPSLAM_BINARY) + " " + args + " > " +
                          (dir / "stdout.txt").string() + " 2> " + (dir / "stderr.txt").string();
  const int status = std::system(cmd.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(dir / "stdout.txt");
  r.err = slurp(dir / "stderr.txt");
  return r;
}

double jnum(const dpslam::Json& j, const std::string& path) {
  const dpslam::Json* v = &j;
  std::size_t b = 0;
  while (true) {
    const auto e = path.find('.', b);
    v = v->find(path.substr(b, e == std::string::npos ? std::string::npos : e - b));
    if (!v) return std::nan("");
    if (e == std::string::npos) return v->asDouble();
    b = e + 1;
  }
}

TEST(Rbpf, RunsMrptOnTheLogAndWritesTrajectoriesWithTheLogsTimestamps) {
  const fs::path d = tempDir("rbpf");
  // A standalone rbpf config: the MRPT half that compare writes, run directly.
  std::string cfg = slurp(kCompare);
  const fs::path c = d / "rbpf.ini";
  {
    // Keep [input], [rbpf], [rbpf_motion] and the MRPT sections.
    std::ofstream o(c);
    std::istringstream in(cfg);
    std::string line;
    bool keep = false;
    while (std::getline(in, line)) {
      if (!line.empty() && line[0] == '[')
        keep = line == "[input]" || line == "[rbpf]" || line == "[rbpf_motion]" ||
               line.rfind("[MappingApplication", 0) == 0;
      if (line.rfind("log =", 0) == 0) line = "log = " + kSource + "/datasets/track/track.rawlog";
      if (keep) o << line << "\n";
    }
    o << "[rbpf]\ninitial_pose = 4.30 0.55 1.5707963267948966\n";
  }
  const Result r = dpslam("rbpf " + c.string() +
                              " --set input.max_steps=60 --set MappingApplication.sampleSize=4"
                              " --set rbpf.progress=off --out " +
                              (d / "out").string(),
                          d);
  ASSERT_EQ(r.code, 0) << r.err;
  const fs::path o = d / "out";
  for (const char* f :
       {"trajectory.tum", "trajectory_filtered.tum", "map.png", "map_path.png", "map.gridmap.gz",
        "map.simplemap", "map.pgm", "map.yaml", "stats.csv", "summary.json", "config.ini"})
    EXPECT_TRUE(fs::exists(o / f)) << f;
  const auto traj = dpslam::readTum((o / "trajectory.tum").string());
  const auto filt = dpslam::readTum((o / "trajectory_filtered.tum").string());
  const auto gt = dpslam::readTum(kGt);
  ASSERT_EQ(traj.size(), 60u);
  ASSERT_EQ(filt.size(), 60u);
  for (std::size_t i = 0; i < 60; ++i) {
    EXPECT_NEAR(traj[i].t_s, gt[i].t_s, 1e-6);
    EXPECT_EQ(traj[i].t_s, filt[i].t_s);
  }
  EXPECT_NEAR(traj[0].pose.x_m, 4.30, 0.05);  // MRPT started at the configured pose
  EXPECT_NEAR(traj[0].pose.y_m, 0.55, 0.05);
  const dpslam::Json s = dpslam::Json::parse(slurp(o / "summary.json"), "summary.json");
  EXPECT_TRUE(s.find("completed")->asBool());
  EXPECT_EQ(jnum(s, "particles"), 4);
  EXPECT_EQ(jnum(s, "steps"), 60);
  EXPECT_NEAR(jnum(s, "resolution_m"), 0.05, 1e-6);
  EXPECT_GT(jnum(s, "filter_updates"), 3);
  EXPECT_EQ(s.find("sonar_observations")->asString(), "one CObservationRange per sonar");
  // MRPT loads the grid it wrote; the walls were seen.
  mrpt::maps::COccupancyGridMap2D grid;
  {
    mrpt::io::CFileGZInputStream f((o / "map.gridmap.gz").string());
    auto arch = mrpt::serialization::archiveFrom(f);
    arch >> grid;
  }
  std::size_t occupied = 0;
  for (unsigned y = 0; y < grid.getSizeY(); ++y)
    for (unsigned x = 0; x < grid.getSizeX(); ++x) occupied += grid.getCell(x, y) < 0.35f;
  EXPECT_GT(occupied, 20u);
  // The same seed gives the same trajectory.
  const Result r2 = dpslam("rbpf " + c.string() +
                               " --set input.max_steps=60 --set MappingApplication.sampleSize=4"
                               " --set rbpf.progress=off --out " +
                               (d / "out2").string(),
                           d);
  ASSERT_EQ(r2.code, 0) << r2.err;
  EXPECT_EQ(slurp(o / "trajectory.tum"), slurp(d / "out2" / "trajectory.tum"));
}

TEST(Compare, RunsBothMethodsAndReportsWhatAnIndependentEvaluationFinds) {
  const fs::path d = tempDir("e2e");
  const fs::path out = d / "cmp";
  const Result r = dpslam("compare " + kCompare + kShort + " --out " + out.string(), d);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f :
       {"report.md", "report.html", "compare.json", "maps.png", "error_over_time.png",
        "dpslam/trajectory.tum", "rbpf/trajectory.tum", "dpslam/config.in.ini",
        "rbpf/config.in.ini", "dpslam/summary.json", "rbpf/summary.json"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  // Nothing else is left beside the output folder (the temporary one was renamed).
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator(d)) entries += e.is_directory();
  EXPECT_EQ(entries, 1u);

  const dpslam::Json j = dpslam::Json::parse(slurp(out / "compare.json"), "compare.json");
  const auto gt = dpslam::readTumTrajectory(kGt);
  for (const char* m : {"dpslam", "rbpf"}) {
    // ATE recomputed here from the method's own trajectory file.
    const auto est = dpslam::readTumTrajectory((out / m / "trajectory.tum").string());
    ASSERT_EQ(est.size(), 60u) << m;
    dpslam::AteOptions ao;
    const auto ate = dpslam::computeAte(est, gt, ao);
    EXPECT_EQ(ate.matched, 60u);
    EXPECT_DOUBLE_EQ(jnum(j, std::string(m) + ".ate_rmse_m"), ate.translation_m.rmse) << m;
    const auto& last = est.back().pose;
    EXPECT_NEAR(jnum(j, std::string(m) + ".final_error_m"),
                std::hypot(last.x_m - gt[59].pose.x_m, last.y_m - gt[59].pose.y_m), 1e-9);
    // Measured in a child process: real numbers, peak memory at least an idle process's.
    EXPECT_GT(jnum(j, std::string(m) + ".process_wall_s"), 0);
    EXPECT_GT(jnum(j, std::string(m) + ".cpu_s"), 0);
    EXPECT_GE(jnum(j, std::string(m) + ".rusage_max_rss_mb"),
              0.9 * jnum(j, std::string(m) == "dpslam" ? "idle_process_max_rss_mb"
                                                       : "idle_rbpf_process_max_rss_mb"));
    EXPECT_GT(jnum(j, std::string(m) + ".rusage_max_rss_mb"), 20);
    EXPECT_DOUBLE_EQ(jnum(j, std::string(m) + ".rss_above_idle_mb"),
                     jnum(j, std::string(m) + ".rusage_max_rss_mb") -
                         jnum(j, std::string(m) == "dpslam" ? "idle_process_max_rss_mb"
                                                            : "idle_rbpf_process_max_rss_mb"));
    EXPECT_NEAR(jnum(j, std::string(m) + ".summary.peak_rss_mb"),
                jnum(j, std::string(m) + ".rusage_max_rss_mb"),
                0.5 * jnum(j, std::string(m) + ".rusage_max_rss_mb"));
    EXPECT_EQ(jnum(j, std::string(m) + ".summary.particles"), 4);
    EXPECT_GT(jnum(j, std::string(m) + ".map.agreement"), 0.3);
  }
  EXPECT_EQ(j.find("dpslam")->find("summary")->find("method"), nullptr);
  EXPECT_EQ(j.find("rbpf")->find("summary")->find("method")->asString(), "mrpt-rbpf");
  // Odometry's ATE equals that of the odometry the simulator wrote.
  const auto odo = dpslam::readTumTrajectory(kSource + "/datasets/track/track.odometry.tum");
  const std::vector<dpslam::StampedPose> odo60(odo.begin(), odo.begin() + 60);
  EXPECT_NEAR(jnum(j, "odometry.ate_rmse_m"), dpslam::computeAte(odo60, gt, {}).translation_m.rmse,
              1e-5);

  const std::string md = slurp(out / "report.md");
  EXPECT_NE(md.find("| ATE RMSE [m] |"), std::string::npos);
  EXPECT_NE(md.find("one `CObservationRange` per sonar"), std::string::npos);
  EXPECT_NE(md.find("![maps of both methods over the ground truth](maps.png)"), std::string::npos);
  EXPECT_NE(md.find("[MappingApplication]"), std::string::npos);  // the configs used
  EXPECT_NE(md.find("wait4"), std::string::npos);
  EXPECT_NE(md.find("| peak resident memory above its program's idle peak [MiB] |"),
            std::string::npos);
  const std::string html = slurp(out / "report.html");
  EXPECT_NE(html.find("<img src=\"error_over_time.png\""), std::string::npos);
  EXPECT_NE(html.find("<table>"), std::string::npos);
  const cv::Mat maps = cv::imread((out / "maps.png").string());
  ASSERT_FALSE(maps.empty());
  EXPECT_GT(maps.cols, maps.rows);  // side by side
  // The table's first number is DP-SLAM's ATE as compare.json has it.
  char ate[32];
  std::snprintf(ate, sizeof ate, "| ATE RMSE [m] | %.3f |", jnum(j, "dpslam.ate_rmse_m"));
  EXPECT_NE(md.find(ate), std::string::npos) << ate;
  // Child configs: both read the same log, by absolute path.
  const std::string log_line = "log = " + kSource + "/datasets/track/track.rawlog";
  EXPECT_NE(slurp(out / "dpslam/config.in.ini").find(log_line), std::string::npos);
  EXPECT_NE(slurp(out / "rbpf/config.in.ini").find(log_line), std::string::npos);
}

// MRPT's 224-step laser rawlog (mrpt-common) with config/compare-malaga.ini as shipped, whose
// MRPT side is MRPT's stock config file: shortened, and MRPT's particle count overridden with
// --set on top of that file. Both reports are written; the final-pose error of each method is
// the one of its own trajectory file against [groundtruth] final_pose.
TEST(Compare, MrptRawlogWithTheStockMrptConfigAndAnOverride) {
  const std::string rawlog =
      "/usr/share/mrpt/datasets/2006-01ENE-21-SENA_Telecom Faculty_one_loop_only.rawlog";
  if (!fs::exists(rawlog)) GTEST_SKIP() << "mrpt-common not installed";
  const fs::path d = tempDir("malaga");
  const fs::path out = d / "cmp";
  const Result r = dpslam("compare " + kSource +
                              "/config/compare-malaga.ini --set input.max_steps=30"
                              " --set filter.particles=4 --set MappingApplication.sampleSize=3"
                              " --set output.progress=off --set rbpf.progress=off --out " +
                              out.string(),
                          d);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"report.md", "report.html", "compare.json", "maps.png"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  const dpslam::Json j = dpslam::Json::parse(slurp(out / "compare.json"), "compare.json");
  EXPECT_EQ(jnum(j, "dpslam.summary.particles"), 4);
  EXPECT_EQ(jnum(j, "rbpf.summary.particles"), 3);  // the override won over the stock file's 25
  const double ref_x = 3.45, ref_y = -18.04;        // [groundtruth] final_pose
  for (const char* m : {"dpslam", "rbpf"}) {
    const auto est = dpslam::readTumTrajectory((out / m / "trajectory.tum").string());
    ASSERT_EQ(est.size(), 30u) << m;
    EXPECT_NEAR(jnum(j, std::string(m) + ".final_error_m"),
                std::hypot(est.back().pose.x_m - ref_x, est.back().pose.y_m - ref_y), 1e-6)
        << m;
  }
  EXPECT_NE(slurp(out / "report.md").find("final pose error"), std::string::npos);
  fs::remove_all(d);
}

TEST(Compare, EmptyGroundTruthMapLeavesTheMapAndItsKeysOut) {
  // compare-track.ini has map, map_resolution_m and map_origin_m; an empty map drops all three.
  const fs::path d = tempDir("no_map");
  const Result r =
      dpslam("compare " + kCompare + kShort +
                 " --set input.max_steps=20 --set groundtruth.map= --out " + (d / "out").string(),
             d);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string j = slurp(d / "out" / "compare.json");
  EXPECT_EQ(j.find("wall_recovery"), std::string::npos) << j.substr(0, 400);
  EXPECT_NE(j.find("ate"), std::string::npos);
  fs::remove_all(d);
}

TEST(Compare, RemovesTheWorkFoldersOfCompareRunsThatNoLongerExist) {
  // A second signal ends compare at once and leaves its hidden work folder
  // (.NAME.partial-PID); the next compare to the same folder removes those whose process is
  // gone, and no other.
  const fs::path d = tempDir("stale");
  pid_t dead = 4194303;  // the largest pid_max
  while (dead > 1 && !(::kill(dead, 0) != 0 && errno == ESRCH)) --dead;
  const fs::path stale = d / (".out.partial-" + std::to_string(dead));
  const fs::path alive = d / (".out.partial-" + std::to_string(::getpid()));
  const fs::path other = d / ".out.partial-x1",
                 sibling = d / (".other.partial-" + std::to_string(dead));
  for (const fs::path& p : {stale, alive, other, sibling}) {
    fs::create_directories(p / "dpslam");
    std::ofstream(p / "dpslam" / "stats.csv") << "step\n";
  }
  const Result r = dpslam(
      "compare " + kCompare + kShort + " --set input.max_steps=20 --out " + (d / "out").string(),
      d);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(alive));
  EXPECT_TRUE(fs::exists(other));
  EXPECT_TRUE(fs::exists(sibling));
  EXPECT_TRUE(fs::exists(d / "out" / "compare.json"));
  fs::remove_all(d);
}

TEST(Compare, BadInputIsAOneLineErrorAndLeavesNoOutput) {
  const fs::path d = tempDir("bad");
  const auto expectError = [&](const std::string& extra, const std::string& what) {
    const fs::path out = d / "never";
    const Result r = dpslam("compare " + kCompare + kShort + extra + " --out " + out.string(), d);
    EXPECT_EQ(r.code, 1) << extra;
    EXPECT_NE(r.err.find(what), std::string::npos) << extra << "\n" << r.err;
    EXPECT_FALSE(fs::exists(out)) << extra;
    for (const auto& e : fs::directory_iterator(d))
      EXPECT_EQ(e.path().filename().string().find(".never.partial"), std::string::npos);
  };
  expectError(" --set compare.colour=red", "[compare] colour: unknown key");
  expectError(" --set groundtruth.trajectory=nowhere.tum", "[groundtruth] trajectory");
  expectError(" --set MappingApplication.sampleSize=0", "sampleSize");
  expectError(" --set MappingApplication.sampleSize=-3", "sampleSize: '-3' must be >= 1");
  expectError(" --set rbpf_motion.model=thesis", "[rbpf_motion] model");
  expectError(" --set filter.particles=0", "[filter] particles");
  // The log is missing: refused before any child runs, naming where the path was given.
  expectError(" --set input.log=/nonexistent.rawlog",
              "--set input.log=/nonexistent.rawlog [input] log: /nonexistent.rawlog: no such file");
  {
    const Result r = dpslam("compare " + kCompare + kShort +
                                " --set input.log=/nonexistent.rawlog --out " + (d / "x").string(),
                            d);
    EXPECT_EQ(r.err.find("running"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  const Result h = dpslam("compare --help", d);
  EXPECT_EQ(h.code, 0);
  EXPECT_NE(h.out.find("[groundtruth]"), std::string::npos);
}

/// The processes whose parent is `parent` (from /proc/PID/stat), zombies included.
std::vector<pid_t> childrenOf(pid_t parent) {
  std::vector<pid_t> found;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/proc", ec)) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    const std::string stat = slurp(e.path() / "stat");
    // "PID (COMM) STATE PPID ...": COMM may hold spaces and parentheses; the last ')' ends it.
    const auto close = stat.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(stat.substr(close + 1));
    std::string state;
    long ppid = 0;
    if (rest >> state >> ppid && ppid == parent) found.push_back(std::stoi(name));
  }
  return found;
}

TEST(Compare, SigtermToCompareAloneStopsItsChildAndLeavesNoOutput) {
  // The whole track with 30 particles: DP-SLAM runs about a minute in compare's child. SIGTERM
  // goes to compare alone (not its process group), once the child has begun its steps: the
  // child must not outlive compare, which exits 128 + SIGTERM with one line and no output.
  const fs::path d = tempDir("sigterm");
  const fs::path out = d / "cmp";
  const std::vector<std::string> args = {"compare", kCompare,
                                         "--set",   "filter.particles=30",
                                         "--set",   "MappingApplication.sampleSize=4",
                                         "--set",   "output.progress=off",
                                         "--set",   "rbpf.progress=off",
                                         "--out",   out.string()};
  std::vector<pid_t> children;
  double running_since = -1;
  bool signalled = false;
  const auto r = dpslam::test::runBounded(
      args, d, 300, rlim_t{16} << 30, std::chrono::milliseconds(20), [&](pid_t pid, double t) {
        if (signalled) return;
        const fs::path work = d / (".cmp.partial-" + std::to_string(pid));
        if (running_since < 0 &&
            slurp(work / "dpslam" / "summary.json").find("\"running\"") != std::string::npos)
          running_since = t;
        if (running_since < 0 || t < running_since + 1.5) return;
        children = childrenOf(pid);
        ::kill(pid, SIGTERM);
        signalled = true;
      });
  // Whatever compare started and left running: every process it started names the output
  // folder's parent (compare's own children's pids were recorded too).
  const std::vector<pid_t> left = dpslam::test::processesMentioning(d.string());
  for (pid_t c : left) ::kill(c, SIGKILL);
  ASSERT_TRUE(signalled) << "compare ended before DP-SLAM's child ran: " << r.err;
  ASSERT_FALSE(r.timed_out) << r.err;
  EXPECT_EQ(children.size(), 1u) << "compare's children when it was signalled";
  for (pid_t c : children)
    EXPECT_EQ(std::count(left.begin(), left.end(), c), 0) << "child " << c << " outlived compare";
  EXPECT_TRUE(left.empty()) << left.size() << " processes still running after compare ended";
  ASSERT_TRUE(r.exited) << "killed by signal " << r.code << ": " << r.err;
  EXPECT_EQ(r.code, 128 + SIGTERM) << r.err;
  // Its own message is one line, the last (the child's own line about its stop comes before).
  const std::string last = dpslam::lastLine((d / "stderr.txt").string(), 10000);
  EXPECT_EQ(last.rfind("dpslam compare: interrupted by SIGTERM while DP-SLAM ran", 0), 0u) << r.err;
  EXPECT_NE(last.find("nothing was written to " + out.string()), std::string::npos) << last;
  EXPECT_FALSE(fs::exists(out));
  for (const auto& e : fs::directory_iterator(d))
    EXPECT_EQ(e.path().filename().string().find(".cmp.partial"), std::string::npos) << e.path();
  fs::remove_all(d);
}

}  // namespace
