// End-to-end: the map.simplemap of `dpslam run`, read back through MRPT. Its keyframes are the
// filter's steps at trajectory.tum's poses, with the log's observations: an occupancy grid MRPT
// builds from it agrees with dpslam's own map.gridmap.gz.

#include "app/LogReader.h"
#include "app/TrajectoryIO.h"
#include "tests/app/TestFiles.h"

#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/maps/CSimpleMap.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationRange.h>
#include <mrpt/serialization/CArchive.h>
#include <mrpt/system/datetime.h>

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const std::string kSource = DPSLAM_SOURCE_DIR;
const std::string kMalaga =
    "/usr/share/mrpt/datasets/2006-01ENE-21-SENA_Telecom Faculty_one_loop_only.rawlog";

struct Result {
  int code = -1;
  std::string err;
};

/// `dpslam COMMAND ARGS` with its progress display off (`progress_key`), stderr to
/// dir/stderr.txt.
Result command(const char* name, const char* progress_key, const std::string& args,
               const fs::path& dir) {
  const fs::path err = dir / "stderr.txt";
  const std::string cmd = std::string(DPSLAM_BINARY) + " " + name + " " + args + " --set " +
                          progress_key + "=off 2> " + err.string();
  const int status = std::system(cmd.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = dpslam::test::slurp(err);
  return r;
}

Result run(const std::string& args, const fs::path& dir) {
  return command("run", "output.progress", args, dir);
}

/// `dpslam rbpf ARGS` (MRPT's RBPF).
Result rbpf(const std::string& args, const fs::path& dir) {
  return command("rbpf", "rbpf.progress", args, dir);
}

mrpt::maps::CSimpleMap loadSimplemap(const fs::path& p) {
  mrpt::maps::CSimpleMap sm;
  EXPECT_TRUE(sm.loadFromFile(p.string())) << p;
  return sm;
}

mrpt::maps::COccupancyGridMap2D loadGridmap(const fs::path& p) {
  mrpt::maps::COccupancyGridMap2D grid;
  mrpt::io::CFileGZInputStream f(p.string());
  auto arch = mrpt::serialization::archiveFrom(f);
  arch >> grid;
  return grid;
}

/// MRPT's grid built from the simple map, as observations2map does: every observation inserted
/// at its keyframe's mean pose (or at the origin, to show that the poses matter), on the
/// geometry of `like`.
mrpt::maps::COccupancyGridMap2D rebuild(const mrpt::maps::CSimpleMap& sm,
                                        const mrpt::maps::COccupancyGridMap2D& like,
                                        bool at_origin = false) {
  mrpt::maps::COccupancyGridMap2D grid(like.getXMin(), like.getXMax(), like.getYMin(),
                                       like.getYMax(), like.getResolution());
  // MRPT's default stops a ray at 15 m; dpslam's map takes it to the laser's maximum range.
  grid.insertionOptions.maxDistanceInsertion = 100;
  for (const auto& kf : sm) {
    const mrpt::poses::CPose3D pose = at_origin ? mrpt::poses::CPose3D() : kf.pose->getMeanVal();
    for (const auto& obs : *kf.sf) grid.insertObservation(*obs, pose);
  }
  return grid;
}

/// Occupied: P(free) <= 0.35 (dpslam's export threshold P(occupied) >= 0.65).
bool occupied(const mrpt::maps::COccupancyGridMap2D& g, int x, int y) {
  return x >= 0 && y >= 0 && x < static_cast<int>(g.getSizeX()) &&
         y < static_cast<int>(g.getSizeY()) && g.getCell(x, y) <= 0.351f;
}

struct Agreement {
  std::size_t cells = 0;  ///< occupied cells of the first map
  std::size_t near = 0;   ///< of them, within one cell of an occupied cell of the second
  double fraction() const { return cells ? static_cast<double>(near) / cells : 0.0; }
};

/// How many occupied cells of `a` have an occupied cell of `b` within one cell (3 x 3).
Agreement agreement(const mrpt::maps::COccupancyGridMap2D& a,
                    const mrpt::maps::COccupancyGridMap2D& b) {
  Agreement r;
  for (int y = 0; y < static_cast<int>(a.getSizeY()); ++y)
    for (int x = 0; x < static_cast<int>(a.getSizeX()); ++x) {
      if (!occupied(a, x, y)) continue;
      ++r.cells;
      const int bx = b.x2idx(a.idx2x(x)), by = b.y2idx(a.idx2y(y));
      bool found = false;
      for (int dy = -1; dy <= 1 && !found; ++dy)
        for (int dx = -1; dx <= 1 && !found; ++dx) found = occupied(b, bx + dx, by + dy);
      r.near += found;
    }
  return r;
}

/// Agreement of dpslam's map with MRPT's grid from the simple map, measured (cells within one
/// cell, 3 x 3): Malaga's first 40 steps (config/mrpt-malaga.ini, beam_stride 4) 0.891 of
/// dpslam's 807 occupied cells near MRPT's, 0.512 of MRPT's 2998 near dpslam's (dpslam reads
/// every 4th beam, MRPT's grid every beam and marks a cell occupied after one hit); MIT CSAIL's
/// first 40 scans 1.000 and 0.921. With every keyframe at the origin: 0.356 and 0.112 (Malaga),
/// 0 and 0 (MIT CSAIL, 576 m from the origin).
constexpr double kDpslamInMrpt = 0.8;
constexpr double kMrptInDpslam = 0.4;

/// Checks map.simplemap in `out`: a keyframe per step of trajectory.tum at its pose, with the
/// step's laser scan, and MRPT's grid from it agrees with map.gridmap.gz.
void checkLaserRun(const fs::path& out, const std::string& what, std::size_t steps) {
  const auto traj = dpslam::readTum((out / "trajectory.tum").string());
  ASSERT_EQ(traj.size(), steps) << what;
  const mrpt::maps::CSimpleMap sm = loadSimplemap(out / "map.simplemap");
  ASSERT_EQ(sm.size(), steps) << what;
  for (std::size_t k = 0; k < sm.size(); ++k) {
    const auto [pdf, sf] = sm.get(k);
    const mrpt::poses::CPose3D mean = pdf->getMeanVal();
    // trajectory.tum holds 9 decimals.
    EXPECT_NEAR(mean.x(), traj[k].pose.x_m, 1e-6) << what << " keyframe " << k;
    EXPECT_NEAR(mean.y(), traj[k].pose.y_m, 1e-6) << what << " keyframe " << k;
    EXPECT_NEAR(std::remainder(mean.yaw() - traj[k].pose.theta_rad, 2 * M_PI), 0, 1e-6)
        << what << " keyframe " << k;
    const auto scan = sf->getObservationByClass<mrpt::obs::CObservation2DRangeScan>();
    ASSERT_TRUE(scan) << what << " keyframe " << k;
    EXPECT_NEAR(mrpt::Clock::toDouble(scan->timestamp), traj[k].t_s, 1e-5) << what;
  }
  const auto grid = loadGridmap(out / "map.gridmap.gz");
  const auto rebuilt = rebuild(sm, grid);
  const auto at_origin = rebuild(sm, grid, true);
  const Agreement a = agreement(grid, rebuilt), b = agreement(rebuilt, grid);
  const Agreement a0 = agreement(grid, at_origin), b0 = agreement(at_origin, grid);
  std::printf(
      "%s: %zu keyframes; dpslam's %zu occupied cells within a cell of MRPT's grid from the "
      "simple map: %.3f; MRPT's %zu near dpslam's: %.3f (every keyframe at the origin: %.3f, "
      "%.3f)\n",
      what.c_str(), sm.size(), a.cells, a.fraction(), b.cells, b.fraction(), a0.fraction(),
      b0.fraction());
  EXPECT_GT(a.cells, 200u) << what;
  EXPECT_GT(b.cells, a.cells / 2) << what;  // the observations are there
  EXPECT_GT(a.fraction(), kDpslamInMrpt) << what;
  EXPECT_GT(b.fraction(), kMrptInDpslam) << what;
  // The check has teeth: keyframes left at the origin fail it.
  EXPECT_FALSE(a0.fraction() > kDpslamInMrpt && b0.fraction() > kMrptInDpslam) << what;
}

TEST(RunSimplemap, MalagaRawlogKeyframesRebuildTheGridmap) {
  if (!fs::exists(kMalaga)) GTEST_SKIP() << kMalaga << " absent (package mrpt-common)";
  const fs::path out = dpslam::test::scratchDir("dpslam_run_simplemap_", "malaga");
  const Result r =
      run(kSource + "/config/mrpt-malaga.ini --set input.max_steps=40 --out " + out.string(), out);
  ASSERT_EQ(r.code, 0) << r.err;
  checkLaserRun(out, "malaga", 40);
  fs::remove_all(out);
}

TEST(RunSimplemap, CarmenLogKeyframesRebuildTheGridmap) {
  // CARMEN's FLASER: the scan starts at -90 deg, the laser sits ahead of the robot's centre.
  const fs::path out = dpslam::test::scratchDir("dpslam_run_simplemap_", "mit");
  const fs::path ini = out / "mit.ini";
  std::ofstream(ini) << "[input]\nlog = " << kSource
                     << "/datasets/fixtures/mit_csail_head.clf\nformat = carmen\nsensor = laser\n"
                     << "[filter]\nparticles = 10\nseed = 3\n[motion]\nmodel = thrun\n"
                     << "[sensor]\nmodel = penetration\nresolution_m = 0.05\n";
  const Result r = run(ini.string() + " --out " + out.string(), out);
  ASSERT_EQ(r.code, 0) << r.err;
  checkLaserRun(out, "mit-csail", 40);
  fs::remove_all(out);
}

/// The track's sonar log, first `steps` steps, as dpslam reads it.
dpslam::Log trackLog(std::size_t steps) {
  dpslam::LogReadOptions o;
  o.max_steps = steps;
  o.isolate_rawlog = false;
  return dpslam::readLog(kSource + "/datasets/track/track.rawlog", "auto", o);
}

/// Keyframe `sf` holds step `want`'s sonar ring as read, and no laser.
void expectSonarRing(const mrpt::obs::CSensoryFrame& sf, const dpslam::SonarScan& want,
                     const std::string& what) {
  EXPECT_FALSE(sf.getObservationByClass<mrpt::obs::CObservation2DRangeScan>()) << what;
  const auto sonar = sf.getObservationByClass<mrpt::obs::CObservationRange>();
  ASSERT_TRUE(sonar) << what;
  EXPECT_FLOAT_EQ(sonar->maxSensorDistance, static_cast<float>(want.max_range_m)) << what;
  EXPECT_FLOAT_EQ(sonar->sensorConeApperture, static_cast<float>(want.cone_aperture_rad)) << what;
  ASSERT_EQ(want.beams.size(), 16u) << what;
  ASSERT_EQ(sonar->sensedData.size(), want.beams.size()) << what;
  for (std::size_t i = 0; i < want.beams.size(); ++i) {
    EXPECT_FLOAT_EQ(sonar->sensedData[i].sensedDistance, static_cast<float>(want.beams[i].range_m))
        << what << " sonar " << i;
    EXPECT_NEAR(sonar->sensedData[i].sensorPose.yaw, want.beams[i].sensor_pose.theta_rad, 1e-9)
        << what << " sonar " << i;
  }
}

TEST(RunSimplemap, WithUpdateMinTravelOnlyTheFilterStepsAreKeyframes) {
  const fs::path out = dpslam::test::scratchDir("dpslam_run_simplemap_", "updates");
  const Result r = run(kSource +
                           "/config/default.ini --set input.max_steps=150"
                           " --set filter.particles=20 --set filter.update_min_travel_m=0.1"
                           " --out " +
                           out.string(),
                       out);
  ASSERT_EQ(r.code, 0) << r.err;
  // stats.csv has a row per filter step, naming the log's step.
  std::ifstream stats(out / "stats.csv");
  std::string line;
  std::getline(stats, line);
  std::vector<std::size_t> steps;
  while (std::getline(stats, line)) steps.push_back(std::stoul(line));
  ASSERT_GT(steps.size(), 5u);
  ASSERT_LT(steps.size(), 100u);
  const auto traj = dpslam::readTum((out / "trajectory.tum").string());
  ASSERT_EQ(traj.size(), 150u);
  const dpslam::Log log = trackLog(150);
  const mrpt::maps::CSimpleMap sm = loadSimplemap(out / "map.simplemap");
  ASSERT_EQ(sm.size(), steps.size());
  for (std::size_t k = 0; k < sm.size(); ++k) {
    const std::size_t t = steps[k];
    const auto [pdf, sf] = sm.get(k);
    EXPECT_NEAR(pdf->getMeanVal().x(), traj[t].pose.x_m, 1e-6) << "step " << t;
    EXPECT_NEAR(pdf->getMeanVal().y(), traj[t].pose.y_m, 1e-6) << "step " << t;
    expectSonarRing(*sf, log.steps[t].sonar, "step " + std::to_string(t));
  }
  fs::remove_all(out);
}

TEST(RunSimplemap, SonarRunKeyframesHoldTheLogsSonarRings) {
  const fs::path out = dpslam::test::scratchDir("dpslam_run_simplemap_", "sonar");
  const Result r =
      run(kSource + "/config/default.ini --set input.max_steps=30 --out " + out.string(), out);
  ASSERT_EQ(r.code, 0) << r.err;
  const dpslam::Log log = trackLog(30);
  ASSERT_EQ(log.steps.size(), 30u);
  const auto traj = dpslam::readTum((out / "trajectory.tum").string());
  const mrpt::maps::CSimpleMap sm = loadSimplemap(out / "map.simplemap");
  ASSERT_EQ(sm.size(), 30u);
  for (std::size_t k = 0; k < sm.size(); ++k) {
    const auto [pdf, sf] = sm.get(k);
    EXPECT_NEAR(pdf->getMeanVal().x(), traj[k].pose.x_m, 1e-6) << k;
    EXPECT_NEAR(pdf->getMeanVal().y(), traj[k].pose.y_m, 1e-6) << k;
    expectSonarRing(*sf, log.steps[k].sonar, "step " + std::to_string(k));
  }
  fs::remove_all(out);
}

// `dpslam rbpf` writes map.simplemap as `dpslam run` does: a keyframe per step at its
// trajectory.tum pose (MRPT's most likely particle's path), with the log's observations.

TEST(RbpfSimplemap, MalagaRawlogKeyframesRebuildMrptsGridmap) {
  if (!fs::exists(kMalaga)) GTEST_SKIP() << kMalaga << " absent (package mrpt-common)";
  const fs::path out = dpslam::test::scratchDir("dpslam_rbpf_simplemap_", "malaga");
  const Result r = rbpf(kSource +
                            "/config/compare-malaga.ini --set input.max_steps=40"
                            " --set MappingApplication.sampleSize=3 --out " +
                            out.string(),
                        out);
  ASSERT_EQ(r.code, 0) << r.err;
  checkLaserRun(out, "rbpf malaga", 40);
  fs::remove_all(out);
}

TEST(RbpfSimplemap, SonarKeyframesHoldTheLogsSonarRings) {
  const fs::path out = dpslam::test::scratchDir("dpslam_rbpf_simplemap_", "sonar");
  const Result r = rbpf(kSource +
                            "/config/compare-track.ini --set input.max_steps=30"
                            " --set MappingApplication.sampleSize=4 --out " +
                            out.string(),
                        out);
  ASSERT_EQ(r.code, 0) << r.err;
  const dpslam::Log log = trackLog(30);
  ASSERT_EQ(log.steps.size(), 30u);
  const auto traj = dpslam::readTum((out / "trajectory.tum").string());
  ASSERT_EQ(traj.size(), 30u);
  const mrpt::maps::CSimpleMap sm = loadSimplemap(out / "map.simplemap");
  ASSERT_EQ(sm.size(), 30u);
  for (std::size_t k = 0; k < sm.size(); ++k) {
    const auto [pdf, sf] = sm.get(k);
    EXPECT_NEAR(pdf->getMeanVal().x(), traj[k].pose.x_m, 1e-6) << k;
    EXPECT_NEAR(pdf->getMeanVal().y(), traj[k].pose.y_m, 1e-6) << k;
    EXPECT_NEAR(std::remainder(pdf->getMeanVal().yaw() - traj[k].pose.theta_rad, 2 * M_PI), 0, 1e-6)
        << k;
    expectSonarRing(*sf, log.steps[k].sonar, "step " + std::to_string(k));
  }
  fs::remove_all(out);
}

}  // namespace
