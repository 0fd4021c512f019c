// End-to-end tests of `dpslam run`: the real binary on the bundled datasets; every output file
// read back with the library that defines its format; bad input gives one-line errors.

#include "app/CompareSetup.h"
#include "app/EvalIO.h"
#include "app/EvalMetrics.h"
#include "app/Evaluation.h"
#include "app/Json.h"
#include "app/LogReader.h"
#include "app/LoopClosure.h"
#include "app/Relations.h"
#include "app/TrajectoryIO.h"
#include "tests/app/TestFiles.h"

#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/serialization/CArchive.h>
#include <octomap/OcTree.h>
#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace {

const std::string kSource = DPSLAM_SOURCE_DIR;

fs::path tempDir(const std::string& name) {
  return dpslam::test::scratchDir("dpslam_run_test_", name);
}

struct Result {
  int code = -1;
  std::string err;
};

Result run(const std::string& args, const fs::path& dir) {
  const fs::path err = dir / "stderr.txt";
  const std::string cmd = std::string(DPSLAM_BINARY) + " run " + args + " 2> " + err.string();
  const int status = std::system(cmd.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(err);
  std::stringstream ss;
  ss << in.rdbuf();
  r.err = ss.str();
  return r;
}

using dpslam::test::slurp;

const std::string kDefault = kSource + "/config/default.ini";

// A short run of the default config: the track, first 150 steps, 30 particles.
const std::string kShort =
    " --set input.max_steps=150 --set filter.particles=30"
    " --set output.progress=off";

TEST(Run, WritesEveryOutputAndEachReadsBack) {
  const fs::path out = tempDir("outputs");
  const Result r = run(kDefault + kShort + " --out " + out.string(), out);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"trajectory.tum", "trajectory_filtered.tum", "map.png", "map_path.png",
                        "map.gridmap.gz", "map.simplemap", "map.pgm", "map.yaml", "map.bt",
                        "stats.csv", "summary.json", "config.ini"})
    EXPECT_TRUE(fs::exists(out / f)) << f;

  // Trajectories: one pose per processed scan, with the input's timestamps.
  const auto smoothed = dpslam::readTum((out / "trajectory.tum").string());
  const auto filtered = dpslam::readTum((out / "trajectory_filtered.tum").string());
  const auto gt = dpslam::readTum(kSource + "/datasets/track/track.groundtruth.tum");
  ASSERT_EQ(smoothed.size(), 150u);
  ASSERT_EQ(filtered.size(), 150u);
  for (std::size_t i = 0; i < 150; ++i) {
    EXPECT_NEAR(smoothed[i].t_s, gt[i].t_s, 1e-6);
    EXPECT_EQ(smoothed[i].t_s, filtered[i].t_s);
  }
  // Same frame as the ground truth (the config gives the start pose): the first pose is it.
  EXPECT_NEAR(smoothed[0].pose.x_m, gt[0].pose.x_m, 0.05);
  EXPECT_NEAR(smoothed[0].pose.y_m, gt[0].pose.y_m, 0.05);
  // MRPT loads the grid map.
  mrpt::maps::COccupancyGridMap2D grid;
  {
    mrpt::io::CFileGZInputStream f((out / "map.gridmap.gz").string());
    auto arch = mrpt::serialization::archiveFrom(f);
    arch >> grid;
  }
  EXPECT_GT(grid.getSizeX(), 10u);
  EXPECT_GT(grid.getSizeY(), 10u);
  std::size_t mrpt_occupied = 0;
  for (unsigned y = 0; y < grid.getSizeY(); ++y)
    for (unsigned x = 0; x < grid.getSizeX(); ++x) mrpt_occupied += grid.getCell(x, y) < 0.35f;
  EXPECT_GT(mrpt_occupied, 20u);  // walls were seen (MRPT cells hold P(free))

  // OctoMap loads the .bt with occupied voxels.
  octomap::OcTree tree((out / "map.bt").string());
  std::size_t occupied_leaves = 0;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it)
    occupied_leaves += tree.isNodeOccupied(*it);
  EXPECT_GT(occupied_leaves, 20u);

  // OpenCV loads the images; the map has the grid's size.
  const cv::Mat png = cv::imread((out / "map.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(png.empty());
  EXPECT_EQ(png.cols, static_cast<int>(grid.getSizeX()));
  const cv::Mat path_png = cv::imread((out / "map_path.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(path_png.empty());
  const cv::Mat pgm = cv::imread((out / "map.pgm").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(pgm.empty());
  EXPECT_EQ(pgm.cols, png.cols);
  EXPECT_NE(slurp(out / "map.yaml").find("resolution: 0.05"), std::string::npos);

  // stats.csv has a header and one row per step; summary.json says completed.
  std::ifstream stats(out / "stats.csv");
  std::string line;
  std::size_t rows = 0;
  std::getline(stats, line);
  EXPECT_EQ(line.rfind("step,timestamp_s,predict_s", 0), 0u);
  while (std::getline(stats, line)) ++rows;
  EXPECT_EQ(rows, 150u);
  const std::string summary = slurp(out / "summary.json");
  EXPECT_NE(summary.find("\"completed\": true"), std::string::npos);
  EXPECT_NE(summary.find("\"seed\": 1"), std::string::npos);
  // Where the map frame's first pose came from.
  EXPECT_NE(summary.find("\"initial_pose_from\": \"[filter] initial_pose\""), std::string::npos)
      << summary;
  EXPECT_NE(summary.find("\"initial_pose\": ["), std::string::npos) << summary;
  // The effective config records the overrides.
  EXPECT_NE(slurp(out / "config.ini").find("particles = 30"), std::string::npos);
  fs::remove_all(out);
}

TEST(Run, SameSeedSameResultForAnyThreadCount) {
  const fs::path a = tempDir("seed_a"), b = tempDir("seed_b"), c = tempDir("seed_c");
  const std::string shortRun =
      " --set input.max_steps=60 --set filter.particles=20"
      " --set output.progress=off";
  ASSERT_EQ(run(kDefault + shortRun + " --set filter.threads=1 --out " + a.string(), a).code, 0);
  ASSERT_EQ(run(kDefault + shortRun + " --set filter.threads=2 --out " + b.string(), b).code, 0);
  ASSERT_EQ(run(kDefault + shortRun + " --set filter.seed=2 --out " + c.string(), c).code, 0);
  EXPECT_EQ(slurp(a / "trajectory.tum"), slurp(b / "trajectory.tum"));
  EXPECT_EQ(slurp(a / "map.pgm"), slurp(b / "map.pgm"));
  EXPECT_NE(slurp(a / "trajectory.tum"), slurp(c / "trajectory.tum"));
  for (const auto& d : {a, b, c}) fs::remove_all(d);
}

// [filter] calibration_passes = 2 (the default): a first run whose path, its loops closed,
// gives the odometry's heading errors, then the run that counts, on the corrected odometry;
// stats.csv holds the last run's steps.
TEST(Run, CalibrationPassesFitTheOdometrysHeadingErrorsAndRunAgain) {
  const fs::path one = tempDir("calib_one"), two = tempDir("calib_two");
  const std::string args = kDefault +
                           " --set input.max_steps=300 --set filter.particles=30"
                           " --set output.progress=off --set filter.threads=1";
  ASSERT_EQ(run(args + " --set filter.calibration_passes=1 --out " + one.string(), one).code, 0);
  const Result r = run(args + " --out " + two.string(), two);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto calibration = [](const fs::path& d) {
    const dpslam::Json s = dpslam::Json::parse(slurp(d / "summary.json"), "summary.json");
    EXPECT_EQ(s.find("status")->asString(), "completed");
    return *s.find("odometry_calibration");
  };
  const dpslam::Json c1 = calibration(one), c2 = calibration(two);
  EXPECT_EQ(c1.find("passes")->asDouble(), 1.0);
  EXPECT_EQ(c1.find("rot_per_rad")->asDouble(), 0.0);
  EXPECT_EQ(c1.find("drift_rad_per_m")->asDouble(), 0.0);
  EXPECT_EQ(c2.find("passes")->asDouble(), 2.0);
  // The track's odometry turns 1 % too much and drifts 5 mrad per metre (config/sim-track.ini;
  // the correction is minus those): 30 s of the track give -0.0087 / rad and -0.0051 / m.
  const double rot = c2.find("rot_per_rad")->asDouble();
  const double drift = c2.find("drift_rad_per_m")->asDouble();
  EXPECT_GT(rot, -0.015);
  EXPECT_LT(rot, -0.004);
  EXPECT_GT(drift, -0.008);
  EXPECT_LT(drift, -0.002);
  // The second run is the result: one stats row per step, a path of its own.
  std::istringstream stats(slurp(two / "stats.csv"));
  std::size_t rows = 0;
  for (std::string line; std::getline(stats, line);) rows += line.empty() ? 0 : 1;
  EXPECT_EQ(rows, 301u);
  EXPECT_NE(slurp(one / "trajectory.tum"), slurp(two / "trajectory.tum"));
  for (const auto& d : {one, two}) fs::remove_all(d);
}

TEST(Run, TrackTrajectoryAgainstGroundTruthAndDeadReckoning) {
  // The whole track (1052 steps, two laps) with config/default.ini as shipped: the sonar cone
  // model, tempered from the ESS, two calibration passes. Measured at seeds 1, 2, 3: ATE RMSE
  // 0.059, 0.058, 0.104 m against dead reckoning's 0.292 m (0.20x at seed 1); walls recovered
  // 0.98, 0.98, 0.94; occupied precision 0.40, 0.37, 0.34. Asserted with margin at seed 1:
  // 0.25x dead reckoning, 0.75 of the walls, precision 0.35.
  const fs::path out = tempDir("track");
  const Result r = run(kDefault + " --set output.progress=off --out " + out.string(), out);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto gt = dpslam::readTum(kSource + "/datasets/track/track.groundtruth.tum");
  const auto odo = dpslam::readTum(kSource + "/datasets/track/track.odometry.tum");
  dpslam::AteOptions o;
  o.tolerance_s = 1e-3;
  const auto dr = dpslam::computeAte(odo, gt, o);
  EXPECT_NEAR(dr.translation_m.rmse, 0.292, 0.005);
  const auto slam = dpslam::computeAte(dpslam::readTum((out / "trajectory.tum").string()), gt, o);
  EXPECT_EQ(slam.matched, gt.size());
  EXPECT_LT(slam.translation_m.rmse, 0.25 * dr.translation_m.rmse);
  // The map against the world (datasets/track: 2 cm cells, lower-left corner at -0.2 -0.2).
  const dpslam::MapPlacement at = dpslam::readMapYaml((out / "map.yaml").string());
  const dpslam::MapScore map = dpslam::compareMaps(
      dpslam::readOccupancyPng((out / "map.png").string(), at.resolution_m, at.origin_x_m,
                               at.origin_y_m),
      dpslam::readOccupancyPng(kSource + "/datasets/track/track.world.png", 0.02, -0.2, -0.2));
  EXPECT_GT(map.wall_recovery, 0.75);
  EXPECT_GT(map.precision, 0.35);

  // The thesis's binary model at its 1 cm and 150 particles, switched to with --set alone
  // (the other models' keys in [sensor] do not stand in its way), tempered by 0.2, with the
  // default loop closure and calibration passes. Measured at seeds 1-10: 0.076, 0.063, 0.034,
  // 0.040, 0.057, 0.062, 0.042, 0.057, 0.049, 0.053 m (at most 0.26x dead reckoning). Before a
  // reading that matches no obstacle was charged (BatchedReads.ThesisSonarModelCharges...),
  // 0.29-0.40 m: worse than dead reckoning. Asserted at seed 1 (0.26x) against the 2x target.
  const Result r2 = run(kDefault +
                            " --set sensor.model=thesis-binary --set sensor.resolution_m=0.01"
                            " --set filter.particles=150 --set filter.likelihood_power=0.2"
                            " --set output.progress=off --out " +
                            out.string(),
                        out);
  ASSERT_EQ(r2.code, 0) << r2.err;
  const auto thesis = dpslam::computeAte(dpslam::readTum((out / "trajectory.tum").string()), gt, o);
  EXPECT_EQ(thesis.matched, gt.size());
  EXPECT_LT(thesis.translation_m.rmse, 0.5 * dr.translation_m.rmse);
  fs::remove_all(out);
}

TEST(Run, MrptRawlogLoop5AndCarmenRunToTheEnd) {
  // MRPT's 224-step rawlog (mrpt-common), a cut of loop5.log and a cut of Intel's CARMEN log.
  const fs::path out = tempDir("formats");
  const std::string rawlog =
      "/usr/share/mrpt/datasets/2006-01ENE-21-SENA_Telecom Faculty_one_loop_only.rawlog";
  struct Case {
    std::string log, format;
    std::size_t steps;
  };
  for (const Case& c : {Case{rawlog, "rawlog", 225},
                        Case{kSource + "/datasets/fixtures/loop5_head.log", "dpslam", 100},
                        Case{kSource + "/datasets/fixtures/intel_head.clf", "carmen", 80}}) {
    const fs::path ini = out / "laser.ini";
    std::ofstream(ini) << "[input]\nlog = " << c.log << "\nformat = auto\nsensor = laser\n"
                       << "[filter]\nparticles = 10\nseed = 3\n[motion]\nmodel = thrun\n"
                       << "[sensor]\nmodel = penetration\nresolution_m = 0.1\nbeam_stride = 8\n"
                       << "[output]\nprogress = off\n";
    const Result r = run("'" + ini.string() + "' --out " + out.string(), out);
    ASSERT_EQ(r.code, 0) << c.log << ": " << r.err;
    EXPECT_EQ(dpslam::readTum((out / "trajectory.tum").string()).size(), c.steps) << c.log;
    const std::string summary = slurp(out / "summary.json");
    EXPECT_NE(summary.find("\"format\": \"" + c.format + "\""), std::string::npos) << summary;
    // The same log with scan-matched odometry: every step still runs, and the summary says
    // how many increments the scan match refined.
    const Result m =
        run("'" + ini.string() + "' --set input.scan_matching=icp --out " + out.string(), out);
    ASSERT_EQ(m.code, 0) << c.log << ": " << m.err;
    EXPECT_EQ(dpslam::readTum((out / "trajectory.tum").string()).size(), c.steps) << c.log;
    const std::string ms = slurp(out / "summary.json");
    EXPECT_NE(ms.find("\"scan_matching\""), std::string::npos) << ms;
    EXPECT_EQ(ms.find("\"refined_steps\": 0,"), std::string::npos) << ms;
  }
  fs::remove_all(out);
}

TEST(Run, MixtureProposalKeepsTheOdometryAndFollowsTheScanMatchInPart) {
  // [input] scan_matching = mixture on a cut of loop5.log: the summary says so, and the path
  // is neither the one the wheel odometry alone gives nor the one of icp (half the proposals
  // follow each increment).
  const fs::path out = tempDir("mixture");
  const fs::path ini = out / "laser.ini";
  std::ofstream(ini) << "[input]\nlog = " << kSource << "/datasets/fixtures/loop5_head.log\n"
                     << "sensor = laser\n[filter]\nparticles = 10\nseed = 3\n[motion]\n"
                     << "model = thrun\n[sensor]\nmodel = penetration\nresolution_m = 0.1\n"
                     << "beam_stride = 8\n[output]\nprogress = off\n";
  std::map<std::string, std::vector<dpslam::StampedPose>> paths;
  for (const std::string mode : {"off", "icp", "mixture"}) {
    const fs::path dir = out / mode;
    const Result r = run(
        "'" + ini.string() + "' --set input.scan_matching=" + mode + " --out " + dir.string(), out);
    ASSERT_EQ(r.code, 0) << mode << ": " << r.err;
    paths[mode] = dpslam::readTum((dir / "trajectory.tum").string());
    ASSERT_EQ(paths[mode].size(), 100u) << mode;
    if (mode == "mixture") {
      const std::string summary = slurp(dir / "summary.json");
      EXPECT_NE(summary.find("\"method\": \"mixture\""), std::string::npos) << summary;
      EXPECT_NE(summary.find("\"mixture_fraction\": 0.5"), std::string::npos) << summary;
      EXPECT_EQ(summary.find("\"refined_steps\": 0,"), std::string::npos) << summary;
    }
  }
  const auto apart = [](const std::vector<dpslam::StampedPose>& a,
                        const std::vector<dpslam::StampedPose>& b) {
    double most = 0;
    for (std::size_t i = 0; i < a.size() && i < b.size(); ++i)
      most =
          std::max(most, std::hypot(a[i].pose.x_m - b[i].pose.x_m, a[i].pose.y_m - b[i].pose.y_m));
    return most;
  };
  EXPECT_GT(apart(paths["mixture"], paths["off"]), 0.01);
  EXPECT_GT(apart(paths["mixture"], paths["icp"]), 0.01);
  fs::remove_all(out);
}

double ateRmse(const fs::path& traj, const std::string& gt_path) {
  dpslam::AteOptions o;
  o.tolerance_s = 1e-3;
  const auto gt = dpslam::readTum(gt_path);
  const auto r = dpslam::computeAte(dpslam::readTum(traj.string()), gt, o);
  EXPECT_EQ(r.matched, gt.size()) << traj;
  return r.translation_m.rmse;
}

const std::string kOffice = kSource + "/config/office.ini";
const std::string kOfficeGt = kSource + "/datasets/office/office.groundtruth.tum";

TEST(RunSlow, OfficeLaserFlatAndHierarchicalAgainstDeadReckoning) {
  // The whole office loop (2237 steps, 75.7 m) with config/office.ini's laser setting.
  // Measured (2026-12-18): dead reckoning ATE RMSE 3.107 m; flat, 40 particles, weights
  // tempered by likelihood_power = 0.25: 0.102 m at seed 1 (seeds 2, 3: 0.069, 0.086 m;
  // untempered 0.414, 0.180, 0.165 m); hierarchical, 20 low-level + 20 high-level particles
  // (the same budget of 40), low level tempered alike: 0.518 m at seed 1 (seeds 2, 3: 0.422,
  // 0.407 m; untempered 0.308, 0.323, 0.445 m).
  const fs::path flat = tempDir("office_flat"), hier = tempDir("office_hier");
  const Result a = run(kOffice + " --set output.progress=off --out " + flat.string(), flat);
  ASSERT_EQ(a.code, 0) << a.err;
  const Result b = run(kOffice +
                           " --set filter.mode=hierarchical --set filter.particles=20"
                           " --set hierarchy.particles=20 --set output.progress=off --out " +
                           hier.string(),
                       hier);
  ASSERT_EQ(b.code, 0) << b.err;
  const double dr = ateRmse(kSource + "/datasets/office/office.odometry.tum", kOfficeGt);
  const double e_flat = ateRmse(flat / "trajectory.tum", kOfficeGt);
  const double e_hier = ateRmse(hier / "trajectory.tum", kOfficeGt);
  EXPECT_NEAR(dr, 3.107, 0.01);
  EXPECT_LT(e_flat, dr / 4) << "flat " << e_flat;  // several times smaller
  EXPECT_LT(e_hier, dr / 3) << "hierarchical " << e_hier;
  // On this laser log flat mode is the better one (docs/experiments.md, "Hierarchical mode"); on
  // the sonar office hierarchical mode is
  // (OfficeSonarHierarchicalNoWorseThanFlatWithTheSameParticles).
  std::printf("office ATE RMSE: dead reckoning %.3f m, flat %.3f m, hierarchical %.3f m\n", dr,
              e_flat, e_hier);
  // The hierarchical run's stats name both levels; its summary says which mode ran.
  const std::string stats = slurp(hier / "stats.csv");
  EXPECT_NE(stats.find(",low,"), std::string::npos);
  EXPECT_NE(stats.find(",high,"), std::string::npos);
  EXPECT_NE(slurp(hier / "summary.json").find("\"mode\": \"hierarchical\""), std::string::npos);
  for (const auto& d : {flat, hier}) fs::remove_all(d);
}

TEST(RunSlow, OfficeSonarHierarchicalNoWorseThanFlatWithTheSameParticles) {
  // config/office-sonar.ini as shipped: the whole office loop with the 16 sonars, hierarchical,
  // 30 low-level + 30 high-level particles; flat mode with the same budget of 60 beside it.
  // Measured (2026-12-18, seed 1): dead reckoning 3.107 m, flat 1.868 m, hierarchical 0.908 m.
  // Over seeds 1-10 hierarchical is better at 8 (mean 1.319 m against 1.634 m;
  // docs/experiments.md), so this seed's order is the usual one.
  const fs::path flat = tempDir("office_sonar_flat"), hier = tempDir("office_sonar_hier");
  const std::string cfg = kSource + "/config/office-sonar.ini --set output.progress=off";
  const Result a =
      run(cfg + " --set filter.mode=flat --set filter.particles=60 --out " + flat.string(), flat);
  ASSERT_EQ(a.code, 0) << a.err;
  const Result b = run(cfg + " --out " + hier.string(), hier);
  ASSERT_EQ(b.code, 0) << b.err;
  const double dr = ateRmse(kSource + "/datasets/office/office.odometry.tum", kOfficeGt);
  const double e_flat = ateRmse(flat / "trajectory.tum", kOfficeGt);
  const double e_hier = ateRmse(hier / "trajectory.tum", kOfficeGt);
  std::printf("sonar office ATE RMSE: dead reckoning %.3f m, flat %.3f m, hierarchical %.3f m\n",
              dr, e_flat, e_hier);
  EXPECT_NEAR(dr, 3.107, 0.01);
  EXPECT_LE(e_hier, e_flat);
  EXPECT_LT(e_hier, dr / 2) << "hierarchical " << e_hier;
  EXPECT_LT(e_flat, dr) << "flat " << e_flat;
  EXPECT_NE(slurp(hier / "summary.json").find("\"mode\": \"hierarchical\""), std::string::npos);
  for (const auto& d : {flat, hier}) fs::remove_all(d);
}

TEST(RunSlow, DefaultConfigOnTheTrackBeatsDeadReckoning) {
  // The README's first command: config/default.ini (the whole track, 1052 steps, 16 sonars,
  // sonar-cone model, 60 particles, likelihood_power = auto, loop closure, two calibration
  // passes). Measured (seed 1): ATE RMSE 0.059 m against dead reckoning's 0.292 m, 5.0x
  // smaller (seeds 2, 3: 0.058, 0.104 m).
  const fs::path out = tempDir("default_track");
  const Result r = run(kDefault + " --set output.progress=off --out " + out.string(), out);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string gt = kSource + "/datasets/track/track.groundtruth.tum";
  const double dr = ateRmse(kSource + "/datasets/track/track.odometry.tum", gt);
  const double slam = ateRmse(out / "trajectory.tum", gt);
  std::printf("track ATE RMSE: dead reckoning %.3f m, DP-SLAM (default.ini) %.3f m\n", dr, slam);
  EXPECT_NEAR(dr, 0.292, 0.005);
  EXPECT_LT(slam, dr / 4);
  fs::remove_all(out);
}

TEST(RunSlow, MrptMalagaRawlogWithScanMatchingEndsNearMrptsReference) {
  // config/mrpt-malaga.ini as shipped (225 frames, 50 particles x 10 proposals with per-particle
  // pre-scoring, scan-matched odometry). MRPT's RBPF test expects the final pose near
  // (3.45, -18.04, -86.5 deg) and allows 1 m. Measured (seed 1): 0.797 m and 0.7 deg from it
  // (seeds 2-4: 0.634, 0.713, 0.823 m); one proposal per particle 1.155 m; without scan
  // matching 2.27 m and 9.2 deg; the wheel odometry ends 8.8 m away.
  const fs::path out = tempDir("malaga");
  const Result r =
      run(kSource + "/config/mrpt-malaga.ini --set output.progress=off --out " + out.string(), out);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto traj = dpslam::readTum((out / "trajectory.tum").string());
  ASSERT_EQ(traj.size(), 225u);
  const dpmap::Pose2 last = traj.back().pose;
  const double d = std::hypot(last.x_m - 3.45, last.y_m + 18.04);
  const double dyaw = std::abs(dpmap::wrapAngle(last.theta_rad + 86.5 * M_PI / 180));
  std::printf("malaga final pose (%.2f, %.2f, %.1f deg): %.3f m, %.2f deg from MRPT's reference\n",
              last.x_m, last.y_m, last.theta_rad * 180 / M_PI, d, dyaw * 180 / M_PI);
  EXPECT_LT(d, 1.0);
  EXPECT_LT(dyaw, 3 * M_PI / 180);
  EXPECT_NE(slurp(out / "summary.json").find("\"scan_matching\""), std::string::npos);
  fs::remove_all(out);
}

TEST(RunSlow, LaserDefaultOnMrptsSimulatedRawlogBeatsDeadReckoning) {
  // config/laser.ini, the laser default, unchanged but for the log, on the first 150 steps of
  // MRPT's simulated laser rawlog (mrpt-common: skipped without it), scored against the
  // simulator's ground truth over those steps. Measured at seed 1 (2026-12-25): ATE RMSE
  // 0.094 m against dead reckoning's 0.381 m (0.25x; 0.189 m before the tempering target's
  // change); the whole log (1733 steps): 0.170 m against 17.29 m. Asserted with margin: 0.14 m
  // (1.5x the measured ATE) and 0.37x dead reckoning.
  const std::string demo =
      "/usr/share/mrpt/datasets/graphslam-engine-demos/action_observations_map/";
  if (!fs::exists(demo + "simul.rawlog.GT.txt")) GTEST_SKIP() << "mrpt-common not installed";
  const std::size_t steps = 150;
  const fs::path out = tempDir("mrpt_simul");
  const Result r =
      run(kSource + "/config/laser.ini --set input.log=" + demo +
              "simul.rawlog --set input.max_steps=" + std::to_string(steps) +
              " --set filter.threads=1 --set output.progress=off --out " + out.string(),
          out);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto traj = dpslam::readTum((out / "trajectory.tum").string());
  ASSERT_EQ(traj.size(), steps);
  // The ground truth ('t x y phi', one pose per log step) over the steps run.
  std::vector<dpslam::StampedPose> gt;
  for (const auto& p : dpslam::readTrajectoryFile(demo + "simul.rawlog.GT.txt").poses)
    if (p.t_s <= traj.back().t_s + 1e-3) gt.push_back(p);
  ASSERT_EQ(gt.size(), steps);
  // Dead reckoning over the same steps, as `dpslam compare` has it (from the log's first
  // odometry, as laser.ini's initial_pose = odometry).
  dpslam::LogReadOptions lo;
  lo.max_steps = steps;
  const auto odo = dpslam::deadReckoning(dpslam::readLog(demo + "simul.rawlog", "rawlog", lo), {});
  const dpslam::AteOptions o;  // dpslam eval's 0.01 s
  const auto dr = dpslam::computeAte(odo, gt, o);
  const auto slam = dpslam::computeAte(traj, gt, o);
  EXPECT_EQ(dr.matched, steps);
  EXPECT_EQ(slam.matched, steps);
  std::printf("simul.rawlog, %zu steps: ATE RMSE %.3f m, dead reckoning %.3f m\n", steps,
              slam.translation_m.rmse, dr.translation_m.rmse);
  EXPECT_NEAR(dr.translation_m.rmse, 0.381, 0.002);
  EXPECT_LT(slam.translation_m.rmse, 0.14);
  EXPECT_LT(slam.translation_m.rmse, 0.37 * dr.translation_m.rmse);
  fs::remove_all(out);
}

TEST(Run, HierarchicalSameSeedSameResultForAnyThreadCount) {
  // The high level runs on its own thread while the low level goes on: results must not
  // depend on timing or on the number of weighting threads.
  const fs::path a = tempDir("hier_a"), b = tempDir("hier_b");
  const std::string args = kOffice +
                           " --set filter.mode=hierarchical --set input.max_steps=130"
                           " --set filter.particles=8 --set hierarchy.particles=8"
                           " --set hierarchy.segment_steps=25 --set output.progress=off";
  ASSERT_EQ(run(args + " --set filter.threads=1 --out " + a.string(), a).code, 0);
  ASSERT_EQ(run(args + " --set filter.threads=2 --out " + b.string(), b).code, 0);
  EXPECT_EQ(slurp(a / "trajectory.tum"), slurp(b / "trajectory.tum"));
  EXPECT_EQ(slurp(a / "trajectory_filtered.tum"), slurp(b / "trajectory_filtered.tum"));
  EXPECT_EQ(slurp(a / "map.pgm"), slurp(b / "map.pgm"));
  // 130 steps in segments of 25: 6 segments, the last one 5 steps; one pose per step.
  EXPECT_EQ(dpslam::readTum((a / "trajectory.tum").string()).size(), 130u);
  EXPECT_NE(slurp(a / "summary.json").find("\"segments\": 6"), std::string::npos);
  for (const auto& d : {a, b}) fs::remove_all(d);
}

// 60 office steps with 6 (low-level) particles and 20-step segments in `mode`, plus `extra`.
Result runShortOffice(const std::string& mode, const std::string& extra, const fs::path& out) {
  return run(kOffice + " --set filter.mode=" + mode +
                 " --set input.max_steps=60 --set filter.particles=6"
                 " --set hierarchy.segment_steps=20 --set output.progress=off" +
                 extra + " --out " + out.string(),
             out);
}

TEST(Run, PrescoringRunsFlatAndInTheHierarchicalLowLevel) {
  // [filter] prescore_keep applies to the flat filter and to the low level; the high level
  // keeps its own proposals_per_particle without it.
  for (const char* mode : {"flat", "hierarchical"}) {
    const fs::path out = tempDir(std::string("prescore_") + mode);
    const Result r = runShortOffice(mode,
                                    " --set hierarchy.particles=6"
                                    " --set filter.proposals_per_particle=4"
                                    " --set filter.prescore_keep=2",
                                    out);
    ASSERT_EQ(r.code, 0) << mode << ": " << r.err;
    EXPECT_EQ(dpslam::readTum((out / "trajectory.tum").string()).size(), 60u) << mode;
    EXPECT_NE(slurp(out / "summary.json").find("\"prescore_keep\": 2"), std::string::npos);
    fs::remove_all(out);
  }
  // More kept than drawn is refused, naming the key.
  const fs::path bad = tempDir("prescore_bad");
  const Result r = run(kOffice +
                           " --set filter.proposals_per_particle=2 --set filter.prescore_keep=3"
                           " --set output.progress=off --out " +
                           bad.string(),
                       bad);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("[filter] prescore_keep"), std::string::npos) << r.err;
  fs::remove_all(bad);
}

TEST(Run, PerParticleSelectionRunsFlatAndAtBothLevels) {
  // [filter] proposal_selection is the flat filter's and the low level's; [hierarchy]
  // proposal_selection (defaulting to [filter]'s) the high level's. summary.json says which.
  for (const char* mode : {"flat", "hierarchical"}) {
    const fs::path out = tempDir(std::string("selection_") + mode);
    const Result r = runShortOffice(mode,
                                    " --set hierarchy.particles=5"
                                    " --set filter.proposals_per_particle=3"
                                    " --set filter.proposal_selection=per_particle"
                                    " --set hierarchy.proposals_per_particle=2",
                                    out);
    ASSERT_EQ(r.code, 0) << mode << ": " << r.err;
    EXPECT_EQ(dpslam::readTum((out / "trajectory.tum").string()).size(), 60u) << mode;
    const std::string summary = slurp(out / "summary.json");
    EXPECT_NE(summary.find("\"proposal_selection\": \"per_particle\""), std::string::npos);
    if (std::string(mode) == "hierarchical") {
      EXPECT_NE(summary.find("\"high_level_proposal_selection\": \"per_particle\""),
                std::string::npos)
          << summary;
      EXPECT_NE(summary.find("\"high_level_proposals_per_particle\": 2"), std::string::npos);
    }
    fs::remove_all(out);
  }
  const fs::path bad = tempDir("selection_bad");
  const Result r = run(kOffice + " --set hierarchy.proposal_selection=best" +
                           " --set output.progress=off --out " + bad.string(),
                       bad);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("[hierarchy] proposal_selection"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(bad / "trajectory.tum"));
  fs::remove_all(bad);
}

TEST(Run, HierarchicalSegmentsSeededWithThePreviousSegmentsLastScans) {
  // [hierarchy] seed_steps (DP-SLAM 0.1.1; default half a segment): each segment's fresh
  // low-level map starts with the previous segment's last scans. It changes the result against
  // an empty map (0), keeps it independent of the thread count, and may not exceed the segment;
  // the default (half of 20) is what summary.json says.
  const fs::path plain = tempDir("seed_plain"), a = tempDir("seed_a"), b = tempDir("seed_b");
  const std::string hier = " --set hierarchy.particles=6";
  ASSERT_EQ(runShortOffice("hierarchical", hier + " --set hierarchy.seed_steps=0", plain).code, 0);
  const std::string seeded = hier + " --set hierarchy.seed_steps=10";
  const Result ra = runShortOffice("hierarchical", seeded + " --set filter.threads=1", a);
  ASSERT_EQ(ra.code, 0) << ra.err;
  ASSERT_EQ(runShortOffice("hierarchical", seeded + " --set filter.threads=2", b).code, 0);
  EXPECT_EQ(dpslam::readTum((a / "trajectory.tum").string()).size(), 60u);
  EXPECT_NE(slurp(a / "trajectory.tum"), slurp(plain / "trajectory.tum"));
  EXPECT_EQ(slurp(a / "trajectory.tum"), slurp(b / "trajectory.tum"));
  EXPECT_EQ(slurp(a / "map.pgm"), slurp(b / "map.pgm"));
  EXPECT_NE(slurp(a / "summary.json").find("\"seed_steps\": 10"), std::string::npos);
  EXPECT_NE(slurp(plain / "summary.json").find("\"seed_steps\": 0"), std::string::npos);
  const fs::path d = tempDir("seed_default");
  ASSERT_EQ(runShortOffice("hierarchical", hier + " --set filter.threads=1", d).code, 0);
  EXPECT_EQ(slurp(d / "trajectory.tum"), slurp(a / "trajectory.tum"));
  const fs::path bad = tempDir("seed_bad");
  const Result r = runShortOffice("hierarchical", " --set hierarchy.seed_steps=21", bad);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("[hierarchy] seed_steps"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(bad / "trajectory.tum"));
  for (const auto& dir : {plain, a, b, bad, d}) fs::remove_all(dir);
}

TEST(RunSlow, Loop5HierarchicalRunsToTheEnd) {
  const fs::path out = tempDir("loop5_hier");
  const Result r = run(kSource +
                           "/config/loop5.ini --set filter.mode=hierarchical"
                           " --set filter.particles=10 --set hierarchy.particles=10"
                           " --set sensor.beam_stride=6 --set output.progress=off --out " +
                           out.string(),
                       out);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(dpslam::readTum((out / "trajectory.tum").string()).size(), 551u);
  EXPECT_EQ(dpslam::readTum((out / "trajectory_filtered.tum").string()).size(), 551u);
  EXPECT_NE(slurp(out / "summary.json").find("\"segments\": 14"), std::string::npos);
  fs::remove_all(out);
}

TEST(RunSlow, Loop5RunsToTheEndAndClosesTheLoop) {
  // loop5.log has no ground truth; it ends where it started. The check: the laser endpoints of
  // the last 25 steps, placed along a trajectory, should land within one 5 cm cell of the
  // endpoints of the first 50 steps placed along the same trajectory (app/LoopClosure.h).
  // Dead reckoning's heading drift puts them elsewhere; a trajectory that closed the loop
  // puts them back. Measured with config/loop5.ini (60 particles): see the asserts.
  const fs::path out = tempDir("loop5");
  const Result r =
      run(kSource + "/config/loop5.ini --set output.progress=off --out " + out.string(), out);
  ASSERT_EQ(r.code, 0) << r.err;
  const dpslam::Log log =
      dpslam::readLog(kSource + "/datasets/loop5/loop5.log", "dpslam", dpslam::LogReadOptions{});
  const auto est = dpslam::readTum((out / "trajectory.tum").string());
  ASSERT_EQ(est.size(), log.steps.size());
  std::vector<dpmap::Pose2> slam, odom;
  for (const auto& p : est) slam.push_back(p.pose);
  for (const auto& st : log.steps) odom.push_back(st.odometry);  // the run's frame: odometry
  const auto check = [&](const std::vector<dpmap::Pose2>& poses) {
    return dpslam::scanAgreement(log, poses, 0, 50, 526, 551, 7.95, 0.05, 1);
  };
  const auto a_slam = check(slam), a_odom = check(odom);
  EXPECT_GT(a_slam.endpoints, 3000u);
  EXPECT_NEAR(a_odom.fraction(), 0.254, 0.01);
  EXPECT_GT(a_slam.fraction(), a_odom.fraction() + 0.08)
      << "slam " << a_slam.fraction() << " odometry " << a_odom.fraction();
  fs::remove_all(out);
}

TEST(LoopClosure, ScanAgreementByHand) {
  // Two steps, each one beam straight ahead hitting 2 m away. Same pose: the endpoint agrees;
  // the second pose 0.3 m to the side: it does not (0.3 m > one 5 cm cell).
  dpslam::Log log;
  dpslam::LogStep st;
  st.has_laser = true;
  st.laser.angle_min_rad = 0;
  st.laser.angle_step_rad = 0.01;
  st.laser.max_range_m = 8;
  st.laser.ranges_m = {2.0f};
  st.laser.valid = {true};
  log.steps = {st, st};
  EXPECT_EQ(
      dpslam::scanAgreement(log, {{0, 0, 0}, {0, 0, 0}}, 0, 1, 1, 2, 7.95, 0.05, 1).fraction(),
      1.0);
  EXPECT_EQ(
      dpslam::scanAgreement(log, {{0, 0, 0}, {0, 0.3, 0}}, 0, 1, 1, 2, 7.95, 0.05, 1).agreeing, 0u);
  EXPECT_EQ(
      dpslam::scanAgreement(log, {{0, 0, 0}, {0, 0.03, 0}}, 0, 1, 1, 2, 7.95, 0.05, 1).agreeing,
      1u);  // within the one-cell radius
  EXPECT_THROW(dpslam::scanAgreement(log, {{0, 0, 0}}, 0, 1, 1, 2, 7.95, 0.05, 1),
               dpmap::InvalidArgument);
}

TEST(Run, BadInputIsAOneLineErrorWithoutOutputs) {
  const fs::path dir = tempDir("bad");
  const fs::path out = dir / "out";
  auto check = [&](const std::string& args, const std::string& expect) {
    const Result r = run(args + " --out " + out.string(), dir);
    EXPECT_NE(r.code, 0) << args;
    EXPECT_NE(r.err.find(expect), std::string::npos) << args << " -> " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(out / "trajectory.tum")) << args;
    EXPECT_FALSE(fs::exists(out / "summary.json")) << args;
  };
  check((dir / "missing.ini").string(), "missing.ini");
  check(kDefault + " --set filter.particles=0", "[filter] particles");
  check(kDefault + " --set filter.particlez=10", "[filter] particlez: unknown key");
  check(kDefault + " --set sensor.resolution_m=-1", "[sensor] resolution_m");
  check(kDefault + " --set sensor.sigma_m=abc", "[sensor] sigma_m");
  check(kDefault + " --set filter.resampling=bogus", "[filter] resampling");
  check(kDefault + " --set input.log=/nonexistent.rawlog",
        "--set input.log=/nonexistent.rawlog [input] log: /nonexistent.rawlog: no such file");
  // A config's [input] log naming a missing file: the error names the config's key and the
  // path (relative to the config's folder).
  const std::string missing_log = (dir / "missing-log.ini").string();
  std::ofstream(missing_log) << "[input]\nlog = nowhere.rawlog\n";
  check(missing_log,
        missing_log + " [input] log: " + (dir / "nowhere.rawlog").string() + ": no such file");
  check(missing_log + " --set input.log=" + dir.string(),
        "--set input.log=" + dir.string() + " [input] log: " + dir.string() + ": ");
  check(kDefault + " --set input.sensor=laser", "no laser data");
  check(kDefault + " --bogus", "unknown option");
  check(kDefault + " --set filter.mode=layered", "[filter] mode");
  check(kDefault + " --set hierarchy.segment_steps=0", "[hierarchy] segment_steps");
  check(kDefault + " --set high_sensor.sigma_m=-2", "[high_sensor] sigma_m");
  check(kDefault + " --set input.scan_matching=yes", "[input] scan_matching");
  check(kDefault + " --set input.scan_matching=icp", "scan_matching = icp needs laser data");
  check(kDefault + " --set input.scan_match_min_goodness=2", "[input] scan_match_min_goodness");
  // A corrupt log: garbage bytes.
  const fs::path junk = dir / "junk.log";
  std::ofstream(junk) << "Odometry 1 2\nLaser 3 1 2\n";
  check(kDefault + " --set input.log=" + junk.string(), junk.string());
  fs::remove_all(dir);
}

}  // namespace

namespace {

TEST(Run, UpdatesAfterTheRobotMovedStillGiveAPoseAtEveryScan) {
  // [filter] update_min_travel_m / update_min_rotation_rad: the filter runs on fewer steps;
  // the trajectories keep one pose per scan with the input's timestamps, stats.csv has a row
  // per filter step naming the log's step, and the steps in between follow the odometry.
  const auto gt = dpslam::readTum(kSource + "/datasets/track/track.groundtruth.tum");
  const auto odo = dpslam::readTum(kSource + "/datasets/track/track.odometry.tum");
  for (const char* mode : {"flat", "hierarchical"}) {
    const fs::path out = tempDir(std::string("updates_") + mode);
    const Result r = run(kDefault +
                             " --set input.max_steps=300 --set filter.particles=20"
                             " --set filter.update_min_travel_m=0.1"
                             " --set filter.update_min_rotation_rad=0.2"
                             " --set filter.mode=" +
                             mode +
                             " --set hierarchy.segment_steps=10 --set hierarchy.particles=10"
                             " --set output.progress=off --out " +
                             out.string(),
                         out);
    ASSERT_EQ(r.code, 0) << mode << ": " << r.err;
    for (const char* f : {"trajectory.tum", "trajectory_filtered.tum"}) {
      const auto traj = dpslam::readTum((out / f).string());
      ASSERT_EQ(traj.size(), 300u) << mode << " " << f;
      for (std::size_t i = 0; i < traj.size(); ++i)
        ASSERT_NEAR(traj[i].t_s, gt[i].t_s, 1e-6) << mode << " " << f << " " << i;
    }
    // Filter steps: step 0, then only where the odometry moved 0.1 m or turned 0.2 rad.
    std::ifstream stats(out / "stats.csv");
    std::string line;
    std::getline(stats, line);
    std::vector<std::size_t> steps;
    while (std::getline(stats, line))
      if (line.find(",high") == std::string::npos) steps.push_back(std::stoul(line));
    ASSERT_GT(steps.size(), 10u) << mode;
    EXPECT_LT(steps.size(), 150u) << mode;
    EXPECT_EQ(steps.front(), 0u);
    for (std::size_t k = 1; k < steps.size(); ++k) {
      ASSERT_GT(steps[k], steps[k - 1]);
      const dpmap::Pose2 d = odo[steps[k - 1]].pose.between(odo[steps[k]].pose);
      EXPECT_TRUE(std::hypot(d.x_m, d.y_m) >= 0.1 - 1e-6 ||
                  std::abs(dpmap::wrapAngle(d.theta_rad)) >= 0.2 - 1e-6)
          << mode << " step " << steps[k];
    }
    const std::string summary = slurp(out / "summary.json");
    EXPECT_NE(summary.find("\"filter_steps\": " + std::to_string(steps.size()) + ","),
              std::string::npos)
        << summary;
    EXPECT_NE(summary.find("\"steps_completed\": 300,"), std::string::npos) << summary;
    // Between two filter steps the smoothed path moves as the odometry does.
    const auto traj = dpslam::readTum((out / "trajectory.tum").string());
    const std::size_t a = steps[3], b = steps[4];
    ASSERT_GT(b, a + 1) << "no skipped step to check";
    for (std::size_t t = a + 1; t < b; ++t) {
      const dpmap::Pose2 want = odo[a].pose.between(odo[t].pose);
      const dpmap::Pose2 got = traj[a].pose.between(traj[t].pose);
      EXPECT_NEAR(got.x_m, want.x_m, 1e-6) << mode << " " << t;
      EXPECT_NEAR(got.y_m, want.y_m, 1e-6) << mode << " " << t;
      EXPECT_NEAR(dpmap::wrapAngle(got.theta_rad - want.theta_rad), 0, 1e-6) << mode << " " << t;
    }
    fs::remove_all(out);
  }
  // A negative threshold is refused, naming the key.
  const fs::path bad = tempDir("updates_bad");
  const Result r =
      run(kDefault + " --set filter.update_min_travel_m=-1 --out " + bad.string(), bad);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("[filter] update_min_travel_m"), std::string::npos) << r.err;
  fs::remove_all(bad);
}

}  // namespace

namespace {

TEST(RunSlow, LaserDefaultOnIntelBeatsGMappingsPublishedError) {
  // config/laser.ini, the laser default, on the whole Intel log (13631 scans, ../shared, not
  // bundled: skipped without it), only [input] changed: 100 particles x 10 pre-scored
  // proposals, half round the scan-matched increment, a filter step every 0.3 m or 15 deg.
  // Measured at seeds 1-5 (2026-12-25): 0.048, 0.047, 0.048, 0.047, 0.047 m over 2984
  // relations (seed 1: 1.32 deg) with 2261 filter steps; without the mixture proposal (before
  // the tempering target's change) 0.058, 0.133, 0.598, 0.057, 0.724 m. GMapping's published
  // mean is 0.070 m; asserted at seed 1 with a margin of a quarter: 0.060 m and 1.65 deg.
  const fs::path shared = fs::path(kSource) / "../shared/datasets/carmen";
  if (!fs::exists(shared / "intel.clf.gz")) GTEST_SKIP() << "no " << shared.string();
  const fs::path out = tempDir("intel");
  const Result r =
      run(kSource + "/config/laser.ini --set input.log=" + (shared / "intel.clf.gz").string() +
              " --set input.laser_max_range_m=20 --set output.progress=off --out " + out.string(),
          out);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto traj = dpslam::readTum((out / "trajectory.tum").string());
  EXPECT_EQ(traj.size(), 13631u);
  EXPECT_NE(slurp(out / "summary.json").find("\"filter_steps\": 2261,"), std::string::npos);
  const auto rel = dpslam::computeRelationsError(
      traj, dpslam::readRelations((shared / "intel.relations").string()), {});
  EXPECT_EQ(rel.used, rel.relations);
  std::printf("intel relations: %.3f +- %.3f m, %.2f +- %.2f deg over %zu\n",
              rel.translation_m.mean, rel.translation_m.std, rel.rotation_deg.mean,
              rel.rotation_deg.std, rel.used);
  EXPECT_LT(rel.translation_m.mean, 0.060);
  EXPECT_LT(rel.rotation_deg.mean, 1.65);
  fs::remove_all(out);
}

}  // namespace
