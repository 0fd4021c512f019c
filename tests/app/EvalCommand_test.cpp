// End-to-end tests of `dpslam eval`: the real binary on small files, and the Intel benchmark.

#include "app/EvalIO.h"
#include "app/EvalMetrics.h"
#include "app/Relations.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <sys/wait.h>
#include <unistd.h>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace dpslam {
namespace {

namespace fs = std::filesystem;

const std::string kFixtures = DPSLAM_SOURCE_DIR "/datasets/fixtures/intel/";

class EvalCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("dpslam_eval_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  std::string write(const std::string& name, const std::string& content) const {
    std::ofstream(path(name), std::ios::binary) << content;
    return path(name);
  }

  static std::string slurp(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

  /// Runs `dpslam eval ARGS`; returns the exit code, fills out_ and err_.
  int eval(const std::string& args) {
    const std::string cmd = std::string("'") + DPSLAM_BINARY + "' eval " + args + " >'" +
                            path("stdout") + "' 2>'" + path("stderr") + "'";
    const int status = std::system(cmd.c_str());
    out_ = slurp(path("stdout"));
    err_ = slurp(path("stderr"));
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  /// A TUM file of n poses: t = t0 + i·dt, moving along a curve.
  std::string tum(const std::string& name, int n, double t0, double dt = 0.1) const {
    std::string s = "# t x y z qx qy qz qw\n";
    char buf[256];
    for (int i = 0; i < n; ++i) {
      const double th = 0.05 * i;
      std::snprintf(buf, sizeof(buf), "%.6f %.6f %.6f 0 0 0 %.12f %.12f\n", t0 + i * dt, 0.3 * i,
                    0.01 * i * i, std::sin(th / 2), std::cos(th / 2));
      s += buf;
    }
    return write(name, s);
  }

  fs::path dir_;
  std::string out_, err_;
};

TEST_F(EvalCommand, HelpDescribesEveryOption) {
  ASSERT_EQ(eval("--help"), 0) << err_;
  for (const char* opt :
       {"--traj", "--gt", "--relations", "--tolerance-s", "--align", "--rpe-delta-s",
        "--rpe-delta-m", "--max-relation-dt", "--map", "--gt-map", "--resolution",
        "--map-resolution", "--gt-resolution", "--map-origin", "--gt-origin", "--json",
        "--loop-log", "--loop-early", "--loop-late"})
    EXPECT_NE(out_.find(opt), std::string::npos) << opt;
}

TEST_F(EvalCommand, IdenticalTrajectoriesScoreZero) {
  const std::string t = tum("a.tum", 40, 1000.0);
  ASSERT_EQ(eval("--traj " + t + " --gt " + t + " --json " + path("r.json")), 0) << err_;
  EXPECT_NE(out_.find("matched 40 estimated / 40 ground-truth poses"), std::string::npos) << out_;
  const std::string j = slurp(path("r.json"));
  EXPECT_NE(j.find("\"matched_est\": 40"), std::string::npos) << j;
  EXPECT_NE(j.find("\"pairs\": 30"), std::string::npos) << j;  // 1 s steps at 10 Hz
  // Every statistic of every error is zero.
  const std::regex stat(R"re("(rmse|mean|median|std|min|max)": ([-0-9.e+]+))re");
  int n = 0;
  for (auto it = std::sregex_iterator(j.begin(), j.end(), stat); it != std::sregex_iterator();
       ++it, ++n)
    EXPECT_EQ(std::stod((*it)[2]), 0.0) << (*it)[0];
  EXPECT_EQ(n, 4 * 6);
  // Written atomically: no temporary left behind.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir_))
    files += e.path().filename().string()[0] == '.';
  EXPECT_EQ(files, 0);
}

TEST_F(EvalCommand, ScoresATumTrajectoryAgainstMrptGroundTruth) {
  // MRPT's ground truth "t x y phi" (its simulator's *.rawlog.GT.txt): the same curve as the
  // TUM estimate, 0.1 m further in x, with 3 decimals as MRPT writes them.
  const std::string est = tum("est.tum", 40, 1464600320.0);
  std::string text = "% t x y phi\n";
  char buf[256];
  for (int i = 0; i < 40; ++i) {
    std::snprintf(buf, sizeof(buf), "%.6f %.3f %.3f %.3f\n", 1464600320.0 + i * 0.1, 0.3 * i + 0.1,
                  0.01 * i * i, 0.05 * i);
    text += buf;
  }
  const std::string gt = write("simul.rawlog.GT.txt", text);
  ASSERT_EQ(eval("--traj " + est + " --gt " + gt + " --json " + path("r.json")), 0) << err_;
  EXPECT_NE(out_.find("(40 poses, TUM 't x y z qx qy qz qw') vs ground truth " + gt +
                      " (40 poses, MRPT 't x y phi')"),
            std::string::npos)
      << out_;
  EXPECT_NE(out_.find("matched 40 estimated / 40 ground-truth poses"), std::string::npos) << out_;
  const std::string j = slurp(path("r.json"));
  EXPECT_NE(j.find("\"gt_format\": \"MRPT 't x y phi'\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"trajectory_format\": \"TUM 't x y z qx qy qz qw'\""), std::string::npos) << j;
  const std::regex rmse(R"re("translation_m": \{\s*"count": 40,\s*"rmse": ([-0-9.e+]+))re");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(j, m, rmse)) << j;
  EXPECT_NEAR(std::stod(m[1]), 0.1, 1e-3);
  // Either file may be MRPT's: the ground truth scored against itself is zero.
  ASSERT_EQ(eval("--traj " + gt + " --gt " + gt), 0) << err_;
  EXPECT_NE(out_.find("(40 poses, MRPT 't x y phi') vs ground truth"), std::string::npos) << out_;
  // A malformed line is one line naming the file and line.
  const std::string bad = write("bad.GT.txt", "1 0 0 0\n2 0 0 0\n3 0 0\n");
  EXPECT_EQ(eval("--traj " + est + " --gt " + bad), 1);
  EXPECT_EQ(err_, "dpslam eval: error: " + bad + ":3: expected 4 columns (t x y phi), got 3\n");
}

// MRPT's simulated dataset with its ground truth: `dpslam run` on simul.rawlog writes the
// rawlog's own timestamps (UNIX seconds), which are the ground truth's.
TEST_F(EvalCommand, DpslamRunOnMrptsSimulatedRawlogAgainstItsGroundTruth) {
  const std::string demo =
      "/usr/share/mrpt/datasets/graphslam-engine-demos/action_observations_map/";
  if (!fs::exists(demo + "simul.rawlog.GT.txt")) GTEST_SKIP() << "mrpt-common not installed";
  const std::string out = path("run");
  const std::string cmd = std::string("timeout 300 '") + DPSLAM_BINARY + "' run '" +
                          DPSLAM_SOURCE_DIR + "/config/mrpt-malaga.ini' --set input.log=" + demo +
                          "simul.rawlog --set input.max_steps=100 --set filter.particles=10 " +
                          "--set filter.proposals_per_particle=1 --set filter.prescore_keep=0 " +
                          "--set output.progress=off --out '" + out + "' >/dev/null 2>'" +
                          path("run.err") + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(path("run.err"));
  ASSERT_EQ(eval("--traj " + out + "/trajectory.tum --gt " + demo + "simul.rawlog.GT.txt"), 0)
      << err_;
  EXPECT_NE(out_.find("MRPT 't x y phi'"), std::string::npos) << out_;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out_, m, std::regex("matched ([0-9]+) estimated"))) << out_;
  EXPECT_GE(std::stoi(m[1]), 90) << out_;
}

TEST_F(EvalCommand, RelationsOfAnIdenticalTrajectoryScoreZero) {
  const std::string t = tum("a.tum", 10, 1000.0, 0.5);
  // Relations computed from the trajectory itself: pose 0 → pose 3 and pose 2 → pose 9.
  const auto p = readTumTrajectory(t);
  std::string rel;
  for (auto [i, j] : {std::pair{0, 3}, std::pair{2, 9}}) {
    const dpmap::Pose2 d = p[i].pose.between(p[j].pose);
    char buf[256];
    std::snprintf(buf, sizeof(buf), "%.6f %.6f %.17g %.17g 0 0 0 %.17g\n", p[i].t_s, p[j].t_s,
                  d.x_m, d.y_m, d.theta_rad);
    rel += buf;
  }
  const std::string r = write("a.relations", rel);
  ASSERT_EQ(eval("--traj " + t + " --relations " + r + " --json " + path("r.json")), 0) << err_;
  const std::string j = slurp(path("r.json"));
  EXPECT_NE(j.find("\"used\": 2"), std::string::npos) << j;
  EXPECT_NE(j.find("\"unmatched\": 0"), std::string::npos) << j;
  const std::regex mean(R"re("mean": ([-0-9.e+]+))re");
  for (auto it = std::sregex_iterator(j.begin(), j.end(), mean); it != std::sregex_iterator(); ++it)
    EXPECT_NEAR(std::stod((*it)[1]), 0.0, 1e-10) << (*it)[0];
  // With --max-relation-dt 2 the 3.5 s relation is excluded and reported.
  ASSERT_EQ(eval("--traj " + t + " --relations " + r + " --max-relation-dt 2"), 0) << err_;
  EXPECT_NE(out_.find("2 relations, 1 used, 0 unmatched"), std::string::npos) << out_;
  EXPECT_NE(out_.find("1 excluded"), std::string::npos) << out_;
}

TEST_F(EvalCommand, IntelOdometryOnShortRelations) {
  // Kümmerle et al. 2009's relations of the Intel log, scoring the raw odometry: relations
  // shorter than 3 s give a mean translational error of about 3.3 cm.
  const auto traj = readTumTrajectory(kFixtures + "intel-flaser-odometry.tum.gz");
  const auto rels = readRelations(kFixtures + "intel.relations");
  RelationsOptions opt;
  opt.max_relation_dt_s = 3.0;
  const RelationsResult r = computeRelationsError(traj, rels, opt);
  EXPECT_EQ(r.relations, 2984u);
  EXPECT_EQ(r.used, 1683u);
  EXPECT_EQ(r.unmatched, 0u);
  EXPECT_EQ(r.excluded_dt, 1301u);
  EXPECT_NEAR(r.translation_m.mean, 0.0331, 0.0005);
  EXPECT_NEAR(r.translation_m.std, 0.0418, 0.0005);
  EXPECT_NEAR(r.translation_sq_m2.mean, 0.00284, 0.00005);
  EXPECT_NEAR(r.rotation_deg.mean, 1.70, 0.01);
  // Every relation stamp is a scan stamp: all match without the dt limit too.
  EXPECT_EQ(computeRelationsError(traj, rels, {}).unmatched, 0u);

  // The same through the binary, with the JSON report.
  ASSERT_EQ(eval("--traj " + kFixtures + "intel-flaser-odometry.tum.gz --relations " + kFixtures +
                 "intel.relations --max-relation-dt 3 --json " + path("intel.json")),
            0)
      << err_;
  const std::string j = slurp(path("intel.json"));
  std::smatch m;
  ASSERT_TRUE(
      std::regex_search(j, m, std::regex(R"re("translation_m": \{\s*"mean": ([-0-9.e+]+))re")))
      << j;
  EXPECT_NEAR(std::stod(m[1]), 0.0331, 0.0005);
  EXPECT_NE(j.find("\"used\": 1683"), std::string::npos) << j;
  EXPECT_NE(j.find("\"excluded_dt\": 1301"), std::string::npos) << j;
}

TEST_F(EvalCommand, NoMatchingTimestampsIsAnError) {
  const std::string est = tum("est.tum", 10, 0.0), gt = tum("gt.tum", 10, 100.0);
  EXPECT_EQ(eval("--traj " + est + " --gt " + gt), 1);
  EXPECT_NE(err_.find(est + ": none of its 10 poses matches a pose of " + gt + " within 0.01 s"),
            std::string::npos)
      << err_;
  const std::string rel = write("r.relations", "100 100.5 1 0 0 0 0 0\n100.1 100.2 1 0 0 0 0 0\n");
  EXPECT_EQ(eval("--traj " + est + " --relations " + rel), 1);
  EXPECT_NE(err_.find(rel + ": none of the 2 relations matches poses of " + est), std::string::npos)
      << err_;
  EXPECT_NE(err_.find("first: line 1"), std::string::npos) << err_;
}

TEST_F(EvalCommand, BadTrajectoryLineNamesFileAndLine) {
  const std::string gt = tum("gt.tum", 10, 0.0);
  const std::string bad =
      write("bad.tum", "# header\n0 0 0 0 0 0 0 1\n0.1 0 0 0 0 0 1\n0.2 0 0 0 0 0 0 1\n");
  EXPECT_EQ(eval("--traj " + bad + " --gt " + gt), 1);
  EXPECT_NE(err_.find(bad + ":3: expected 8 columns (t x y z qx qy qz qw), got 7"),
            std::string::npos)
      << err_;
  EXPECT_EQ(err_.find('\n'), err_.size() - 1) << "one line: " << err_;
  EXPECT_TRUE(out_.empty()) << out_;
}

TEST_F(EvalCommand, BadRelationsLineNamesFileAndLine) {
  const std::string t = tum("a.tum", 10, 0.0);
  const std::string bad = write("bad.relations", "0 0.5 1 0 0 0 0 0\n0 0.5 1 0 0 0 0\n");
  EXPECT_EQ(eval("--traj " + t + " --relations " + bad), 1);
  EXPECT_NE(err_.find(bad + ":2: expected 8 columns (t1 t2 x y z roll pitch yaw), got 7"),
            std::string::npos)
      << err_;
}

TEST_F(EvalCommand, BadCommandLines) {
  const std::string t = tum("a.tum", 10, 0.0);
  EXPECT_EQ(eval("--traj " + t + " --gt " + t + " --frobnicate"), 1);
  EXPECT_NE(err_.find("unknown option '--frobnicate'"), std::string::npos) << err_;
  EXPECT_EQ(eval("--traj " + t + " --gt"), 1);
  EXPECT_NE(err_.find("--gt: missing value"), std::string::npos) << err_;
  EXPECT_EQ(eval("--traj " + t + " --gt " + t + " --tolerance-s abc"), 1);
  EXPECT_NE(err_.find("--tolerance-s: 'abc' is not a finite number"), std::string::npos) << err_;
  EXPECT_EQ(eval("--traj " + t + " --gt " + path("missing.tum")), 1);
  EXPECT_NE(err_.find(path("missing.tum") + ": no such file"), std::string::npos) << err_;
  EXPECT_EQ(eval(""), 1);
  EXPECT_NE(err_.find("nothing to evaluate"), std::string::npos) << err_;
  EXPECT_EQ(eval("--traj " + t), 1);
  EXPECT_EQ(eval("--traj " + t + " --gt " + t + " --rpe-delta-s 1 --rpe-delta-m 1"), 1);
  EXPECT_EQ(eval("--map " + t), 1);
  // --opt=value works too.
  EXPECT_EQ(eval("--traj=" + t + " --gt=" + t + " --rpe-delta-m=0.5 --align"), 0) << err_;
}

TEST_F(EvalCommand, LoopClosureOfLoop5sOdometry) {
  // loop5.log's own odometry as a TUM trajectory (one pose per step): its score is the
  // odometry's, a quarter of the late endpoints on the early walls (tests/app/Run_test.cpp).
  const std::string log = DPSLAM_SOURCE_DIR "/datasets/loop5/loop5.log";
  std::ifstream in(log);
  std::string s, word;
  char buf[256];
  int steps = 0;
  for (std::string line; std::getline(in, line);) {
    std::istringstream ls(line);
    double x = 0, y = 0, th = 0;
    if (!(ls >> word) || word != "Odometry" || !(ls >> x >> y >> th)) continue;
    std::snprintf(buf, sizeof(buf), "%.1f %.6f %.6f 0 0 0 %.12f %.12f\n", 0.1 * steps, x, y,
                  std::sin(th / 2), std::cos(th / 2));
    s += buf;
    ++steps;
  }
  ASSERT_EQ(steps, 551);
  const std::string t = write("odom.tum", s);
  ASSERT_EQ(eval("--traj " + t + " --loop-log " + log + " --json " + path("l.json")), 0) << err_;
  EXPECT_NE(out_.find("endpoints of the last 25 steps"), std::string::npos) << out_;
  const std::string j = slurp(path("l.json"));
  const std::regex frac(R"re("fraction": ([0-9.e+-]+))re");
  std::vector<double> f;
  for (auto it = std::sregex_iterator(j.begin(), j.end(), frac); it != std::sregex_iterator(); ++it)
    f.push_back(std::stod((*it)[1]));
  ASSERT_EQ(f.size(), 2u) << j;
  EXPECT_NEAR(f[0], 0.254, 0.01) << j;
  EXPECT_NEAR(f[0], f[1], 1e-9) << j;  // the trajectory is the odometry
  // Other step ranges; a trajectory without one pose per step; the options alone.
  ASSERT_EQ(eval("--traj " + t + " --loop-log " + log + " --loop-early 100 --loop-late 50"), 0)
      << err_;
  EXPECT_NE(out_.find("the last 50 steps"), std::string::npos) << out_;
  EXPECT_EQ(eval("--traj " + tum("short.tum", 10, 0.0) + " --loop-log " + log), 1);
  EXPECT_NE(err_.find("needs one pose per step"), std::string::npos) << err_;
  EXPECT_EQ(eval("--traj " + t + " --loop-log " + log + " --loop-late 0"), 1);
  EXPECT_NE(err_.find("not a positive whole number"), std::string::npos) << err_;
  EXPECT_EQ(eval("--traj " + t + " --loop-log " + log + " --loop-early 500 --loop-late 100"), 1);
  EXPECT_NE(err_.find("exceed the 551 steps"), std::string::npos) << err_;
  EXPECT_EQ(eval("--traj " + t + " --gt " + t + " --loop-early 10"), 1);
  EXPECT_NE(err_.find("--loop-early and --loop-late need --loop-log"), std::string::npos) << err_;
}

TEST_F(EvalCommand, MapAgainstGroundTruthMap) {
  // 20x20 ground truth at 0.1 m: a square room, walls one cell thick.
  cv::Mat gt(20, 20, CV_8UC1, cv::Scalar(255));
  cv::rectangle(gt, cv::Point(2, 2), cv::Point(17, 17), cv::Scalar(0), 1);
  gt(cv::Rect(0, 0, 20, 2)).setTo(128);  // unknown band above the room
  ASSERT_TRUE(cv::imwrite(path("gt.png"), gt));
  ASSERT_TRUE(cv::imwrite(path("same.png"), gt));
  ASSERT_EQ(eval("--map " + path("same.png") + " --gt-map " + path("gt.png") +
                 " --resolution 0.1 --json " + path("m.json")),
            0)
      << err_;
  std::string j = slurp(path("m.json"));
  EXPECT_NE(j.find("\"agreement\": 1,"), std::string::npos) << j;
  EXPECT_NE(j.find("\"wall_recovery\": 1"), std::string::npos) << j;
  EXPECT_NE(j.find("\"walls\": 60"), std::string::npos) << j;  // the border of the 16x16 square

  // The same map stored with a 1-pixel larger border on the left and bottom, told by its origin.
  cv::Mat shifted(21, 21, CV_8UC1, cv::Scalar(128));
  gt.copyTo(shifted(cv::Rect(1, 0, 20, 20)));
  ASSERT_TRUE(cv::imwrite(path("shifted.png"), shifted));
  ASSERT_EQ(eval("--map " + path("shifted.png") + " --gt-map " + path("gt.png") +
                 " --resolution 0.1 --map-origin -0.1 -0.1 --json " + path("m2.json")),
            0)
      << err_;
  j = slurp(path("m2.json"));
  EXPECT_NE(j.find("\"agreement\": 1,"), std::string::npos) << j;
  EXPECT_NE(j.find("\"known_both\": 360"), std::string::npos) << j;  // 20 x 18 known cells
  // Without the origin, it is off by one cell: walls still within one cell, agreement lower.
  ASSERT_EQ(eval("--map " + path("shifted.png") + " --gt-map " + path("gt.png") +
                 " --resolution 0.1 --json " + path("m3.json")),
            0)
      << err_;
  j = slurp(path("m3.json"));
  EXPECT_EQ(j.find("\"agreement\": 1,"), std::string::npos) << j;
  EXPECT_NE(j.find("\"wall_recovery\": 1"), std::string::npos) << j;

  EXPECT_EQ(eval("--map " + path("nope.png") + " --gt-map " + path("gt.png")), 1);
  EXPECT_NE(err_.find(path("nope.png") + ": no such file"), std::string::npos) << err_;
}

}  // namespace
}  // namespace dpslam
