// The MRPT side of dpslam compare: log steps into MRPT observations (one CObservationRange per
// sonar), MRPT's own loader for rbpf-slam configs, MRPT's grid as a GridExport.

#include "app/Rbpf.h"
#include "app/Config.h"
#include "app/Plot.h"
#include "app/RbpfMrpt.h"
#include "tests/app/TestFiles.h"

#include <mrpt/config/CConfigFileMemory.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationRange.h>
#include <mrpt/poses/CPose3D.h>

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace dpslam {
namespace {

const char* const kStockMrptConfig =
    "/usr/share/mrpt/config_files/rbpf-slam/gridmapping_optimal_sampling.ini";

LogStep sonarStep() {
  LogStep s;
  s.timestamp_s = 1700000000.25;
  s.has_sonar = true;
  s.sonar.max_range_m = 4.0;
  s.sonar.min_range_m = 0.0;
  s.sonar.cone_aperture_rad = 0.4363;
  for (int i = 0; i < 16; ++i) {
    SonarBeam b;
    const double a = i * M_PI / 8;
    b.sensor_pose = {0.2 * std::cos(a), 0.2 * std::sin(a), a};
    b.range_m = 1.0 + 0.1 * i;
    b.no_return = i == 3;  // flagged no echo
    s.sonar.beams.push_back(b);
  }
  s.sonar.beams[5].range_m = 4.0;  // at max range: no return
  s.sonar.beams[7].range_m = 0.0;  // MRPT's "no echo"
  return s;
}

TEST(Rbpf, SonarRingBecomesOneObservationPerSonarWithItsOwnPose) {
  const LogStep st = sonarStep();
  const auto sf = toSensoryFrame(st, "sonar", true);
  ASSERT_EQ(sf.size(), 13u);  // 16 sonars, 3 without an echo left out
  std::size_t k = 0;
  for (int i = 0; i < 16; ++i) {
    if (i == 3 || i == 5 || i == 7) continue;
    const auto o =
        std::dynamic_pointer_cast<mrpt::obs::CObservationRange>(sf.getObservationByIndex(k++));
    ASSERT_TRUE(o);
    ASSERT_EQ(o->sensedData.size(), 1u);
    const auto& m = o->sensedData[0];
    EXPECT_EQ(m.sensorID, i);
    EXPECT_NEAR(m.sensedDistance, 1.0 + 0.1 * i, 1e-6);
    EXPECT_NEAR(m.sensorPose.x, st.sonar.beams[static_cast<std::size_t>(i)].sensor_pose.x_m, 1e-9);
    EXPECT_NEAR(m.sensorPose.y, st.sonar.beams[static_cast<std::size_t>(i)].sensor_pose.y_m, 1e-9);
    EXPECT_NEAR(std::remainder(m.sensorPose.yaw - i * M_PI / 8, 2 * M_PI), 0, 1e-6);
    EXPECT_FLOAT_EQ(o->maxSensorDistance, 4.0f);
    EXPECT_NEAR(o->sensorConeApperture, 0.4363, 1e-6);
    EXPECT_NEAR(mrpt::Clock::toDouble(o->timestamp), st.timestamp_s, 1e-5);
  }
  // Without the split: one observation with the 13 echoes (what MRPT's grid mishandles).
  const auto ring = toSensoryFrame(st, "sonar", false);
  ASSERT_EQ(ring.size(), 1u);
  const auto o =
      std::dynamic_pointer_cast<mrpt::obs::CObservationRange>(ring.getObservationByIndex(0));
  ASSERT_TRUE(o);
  EXPECT_EQ(o->sensedData.size(), 13u);
}

TEST(Rbpf, TheSplitRingMapsEverySonarWhereTheRingMapsOnlyTheFirst) {
  // The reason for the split (design notes §3): insert both forms into empty grids and count
  // the cells each makes occupied.
  LogStep st = sonarStep();
  for (auto& b : st.sonar.beams) b.no_return = false, b.range_m = 1.5;
  const auto occupied = [&](bool split) {
    mrpt::maps::COccupancyGridMap2D g(-3, 3, -3, 3, 0.05);
    const auto sf = toSensoryFrame(st, "sonar", split);
    sf.insertObservationsInto(g, mrpt::poses::CPose3D());
    std::size_t n = 0, quadrants[4] = {0, 0, 0, 0};
    for (unsigned y = 0; y < g.getSizeY(); ++y)
      for (unsigned x = 0; x < g.getSizeX(); ++x)
        if (g.getCell(x, y) < 0.4f) {
          ++n;
          quadrants[(g.idx2x(x) > 0 ? 0 : 1) + (g.idx2y(y) > 0 ? 0 : 2)]++;
        }
    std::size_t q = 0;
    for (auto c : quadrants) q += c > 0;
    return std::make_pair(n, q);
  };
  const auto split = occupied(true), ring = occupied(false);
  EXPECT_EQ(split.second, 4u);  // walls all around the robot
  EXPECT_GT(split.first, 3 * ring.first);
}

TEST(Rbpf, LaserScanIsSymmetricAboutTheSensorAxis) {
  LogStep s;
  s.has_laser = true;
  s.laser.sensor_pose = {0.1, 0, 0};
  s.laser.angle_min_rad = -M_PI / 2;
  s.laser.angle_step_rad = M_PI / 180;
  s.laser.max_range_m = 8;
  for (int i = 0; i < 181; ++i) {
    s.laser.ranges_m.push_back(1.0f + 0.01f * static_cast<float>(i));
    s.laser.valid.push_back(i != 10);
  }
  const auto sf = toSensoryFrame(s, "laser", true);
  ASSERT_EQ(sf.size(), 1u);
  const auto o =
      std::dynamic_pointer_cast<mrpt::obs::CObservation2DRangeScan>(sf.getObservationByIndex(0));
  ASSERT_TRUE(o);
  ASSERT_EQ(o->getScanSize(), 181u);
  EXPECT_NEAR(o->aperture, M_PI, 1e-5);
  EXPECT_NEAR(o->sensorPose.yaw(), 0, 1e-9);
  EXPECT_NEAR(o->sensorPose.x(), 0.1, 1e-9);
  EXPECT_FALSE(o->getScanRangeValidity(10));
  EXPECT_TRUE(o->getScanRangeValidity(11));
  EXPECT_NEAR(o->getScanRange(180), 2.8f, 1e-6);
  // An asymmetric scan (0 .. 90 deg): the sensor turns to its middle.
  s.laser.angle_min_rad = 0;
  s.laser.ranges_m.resize(91);
  s.laser.valid.resize(91);
  const auto o2 = std::dynamic_pointer_cast<mrpt::obs::CObservation2DRangeScan>(
      toSensoryFrame(s, "laser", true).getObservationByIndex(0));
  EXPECT_NEAR(o2->sensorPose.yaw(), M_PI / 4, 1e-9);
  EXPECT_NEAR(o2->aperture, M_PI / 2, 1e-5);
}

TEST(Rbpf, StockMrptConfigLoadsThroughMrptsOwnLoader) {
  const std::string stock = kStockMrptConfig;
  if (!std::filesystem::exists(stock)) GTEST_SKIP() << "mrpt-apps not installed";
  const std::string text = test::slurp(stock);
  const auto o = loadMrptRbpfOptions(text, "MappingApplication", stock);
  EXPECT_EQ(mrptParticleCount(o), 25u);
  EXPECT_NEAR(mrptGridResolution(o), 0.07, 1e-6);
  EXPECT_EQ(o.PF_options.PF_algorithm, mrpt::bayes::CParticleFilter::pfAuxiliaryPFOptimal);
  EXPECT_NEAR(o.insertionLinDistance, 1.0, 1e-6);
  EXPECT_THROW(loadMrptRbpfOptions(text, "NoSuchSection", stock), UserError);
  // A key MRPT requires, missing: MRPT's own one-line message, not its stack trace.
  try {
    loadMrptRbpfOptions("[MappingApplication]\nsampleSize = 5\n", "MappingApplication", "x.ini");
    ADD_FAILURE() << "accepted";
  } catch (const UserError& e) {
    const std::string w = e.what();
    EXPECT_EQ(w.find('\n'), std::string::npos) << w;
    EXPECT_NE(w.find("x.ini [MappingApplication]: MRPT rejects"), std::string::npos) << w;
  }
}

TEST(Rbpf, SummaryWithoutMrptSlamAgreesWithTheWholeOptions) {
  // `dpslam compare` describes the MRPT config without mrpt-slam (describeMrptRbpf); the helper
  // dpslam-rbpf then loads the whole options. Both must read the same particles and grid.
  const std::string stock = kStockMrptConfig;
  if (!std::filesystem::exists(stock)) GTEST_SKIP() << "mrpt-apps not installed";
  std::string text = test::slurp(stock);
  for (const bool modified : {false, true}) {
    if (modified) {  // other particles, algorithm and resolution, as a user's config would set
      mrpt::config::CConfigFileMemory ini(text);
      ini.write("MappingApplication", "sampleSize", "9");
      ini.write("MappingApplication", "PF_algorithm", "0");
      ini.write("MappingApplication_occupancyGrid_00_creationOpts", "resolution", "0.15");
      ini.getContent(text);
    }
    const MrptRbpfSummary d = describeMrptRbpf(text, "MappingApplication", stock);
    const auto o = loadMrptRbpfOptions(text, "MappingApplication", stock);
    EXPECT_EQ(d.particles, mrptParticleCount(o));
    EXPECT_EQ(d.resolution_m, mrptGridResolution(o));
    EXPECT_EQ(d.pf_algorithm, static_cast<int>(o.PF_options.PF_algorithm));
    EXPECT_EQ(d.particles, modified ? 9u : 25u);
    EXPECT_NEAR(d.resolution_m, modified ? 0.15 : 0.07, 1e-6);
    EXPECT_EQ(d.pf_algorithm, modified ? 0 : 3);
  }
  EXPECT_THROW(describeMrptRbpf(text, "NoSuchSection", stock), UserError);
  EXPECT_THROW(
      describeMrptRbpf("[MappingApplication]\nsampleSize = 0\n", "MappingApplication", "x.ini"),
      UserError);
}

std::string loadedLibraries(const std::string& program) {
  // What the dynamic loader maps for the program, without running it (what ldd prints).
  const auto dir = test::scratchDir("rbpf_", "libs");
  const std::string cmd =
      "LD_TRACE_LOADED_OBJECTS=1 " + program + " > " + (dir / "libs.txt").string() + " 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const std::string libs = test::slurp(dir / "libs.txt");
  std::filesystem::remove_all(dir);
  return libs;
}

TEST(Rbpf, OnlyTheHelperProgramLoadsMrptSlam) {
  // mrpt-slam pulls in ~120 shared libraries (~30 MB resident) that DP-SLAM never uses: dpslam
  // must not load it; its helper dpslam-rbpf, which `dpslam rbpf` executes, does.
  const std::filesystem::path dpslam = DPSLAM_BINARY;
  const std::string main_libs = loadedLibraries(dpslam.string());
  const std::string helper_libs = loadedLibraries((dpslam.parent_path() / "dpslam-rbpf").string());
  EXPECT_NE(main_libs.find("libmrpt-obs"), std::string::npos) << main_libs;
  EXPECT_EQ(main_libs.find("libmrpt-slam"), std::string::npos);
  EXPECT_NE(helper_libs.find("libmrpt-slam"), std::string::npos) << helper_libs;
}

TEST(Rbpf, MissingHelperProgramIsAOneLineError) {
  // dpslam copied alone somewhere: `dpslam rbpf` says which program is missing.
  const auto dir = test::scratchDir("rbpf_", "alone");
  std::filesystem::copy_file(DPSLAM_BINARY, dir / "dpslam");
  const std::string err = (dir / "err.txt").string();
  const std::string cmd = (dir / "dpslam").string() + " rbpf x.ini 2> " + err;
  const int status = std::system(cmd.c_str());
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 1) << status;
  std::istringstream f(test::slurp(err));
  std::string line, rest;
  std::getline(f, line);
  EXPECT_FALSE(std::getline(f, rest)) << "more than one line: " << rest;
  EXPECT_NE(line.find("dpslam rbpf: error: cannot run the helper program " +
                      (dir / "dpslam-rbpf").string() + ": No such file or directory"),
            std::string::npos)
      << line;
  std::filesystem::remove_all(dir);
}

// With [rbpf] mrpt_config, keys of the config's own MRPT sections (a --set, a batch parameter)
// override the file's key by key; the file's other keys stay.
TEST(Rbpf, MrptConfigFileKeysAreOverriddenByTheConfigsSections) {
  const std::string stock = kStockMrptConfig;
  if (!std::filesystem::exists(stock)) GTEST_SKIP() << "mrpt-apps not installed";
  Config cfg = Config::fromText("[input]\nlog = x.rawlog\n[rbpf]\nmrpt_config = " + stock +
                                    "\nmotion_section = m\n[m]\nmodel = thrun\n",
                                "t.ini");
  const RbpfSettings plain = loadRbpfSettings(cfg, "t.ini");
  const auto o1 = loadMrptRbpfOptions(plain.mrpt_ini_text, "MappingApplication", stock);
  EXPECT_EQ(mrptParticleCount(o1), 25u);
  cfg.applyOverride("MappingApplication.sampleSize=7");
  cfg.applyOverride("MappingApplication_occupancyGrid_00_creationOpts.resolution=0.2");
  const RbpfSettings s = loadRbpfSettings(cfg, "t.ini");
  const auto o = loadMrptRbpfOptions(s.mrpt_ini_text, "MappingApplication", stock);
  EXPECT_EQ(mrptParticleCount(o), 7u);
  EXPECT_NEAR(mrptGridResolution(o), 0.2, 1e-6);
  EXPECT_EQ(o.PF_options.PF_algorithm, mrpt::bayes::CParticleFilter::pfAuxiliaryPFOptimal);
  EXPECT_NEAR(o.insertionLinDistance, 1.0, 1e-6);
  EXPECT_NO_THROW(cfg.requireAllKeysUsed());
}

TEST(Rbpf, MrptSectionsAndMotionModel) {
  Config cfg = Config::fromText(
      "[input]\nlog = x.rawlog\n[rbpf]\nmotion_section = m\nseed = 7\n[m]\nmodel = thrun\n"
      "alfa1_rot_rot = 0.2\n[Map]\nsampleSize = 3\nPF_algorithm = 0\n"
      "pfOptimalProposal_mapSelection = 0\nadaptiveSampleSize = 0\nBETA = 0.5\n"
      "resamplingMethod = 0\ninsertionLinDistance = 1\ninsertionAngDistance_deg = 10\n"
      "localizeLinDistance = 1\nlocalizeAngDistance_deg = 10\npowFactor = 1\n"
      "pfAuxFilterOptimal_MaximumSearchSamples = 10\n"
      "[Map_occupancyGrid_00_creationOpts]\nresolution = 0.1\n[MapOther]\nx = 1\n",
      "t.ini");
  EXPECT_EQ(mrptSections(cfg, "Map"),
            (std::vector<std::string>{"Map", "Map_occupancyGrid_00_creationOpts"}));
  cfg.applyOverride("rbpf.mrpt_section=Map");
  cfg.applyOverride("Map.occupancyGrid_count=1");
  const RbpfSettings s = loadRbpfSettings(cfg, "t.ini");
  EXPECT_EQ(s.seed, 7u);
  EXPECT_EQ(s.motion_model, "thrun");
  EXPECT_EQ(s.motion.modelSelection, mrpt::obs::CActionRobotMovement2D::mmThrun);
  EXPECT_NEAR(s.motion.thrunModel.alfa1_rot_rot, 0.2, 1e-6);
  // [MapOther] is not MRPT's: it is an unknown section here.
  EXPECT_THROW(cfg.requireAllKeysUsed(), UserError);
  // A DP-SLAM-only odometry model is refused for MRPT, naming the key.
  Config bad = Config::fromText("[input]\nlog = x\n[rbpf]\n[motion]\nmodel = thesis\n", "b.ini");
  try {
    loadRbpfSettings(bad, "b.ini");
    ADD_FAILURE();
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("b.ini [motion] model"), std::string::npos) << e.what();
  }
}

// The keys MRPT's particle-filter loader requires, and one grid.
const char* const kMinimalMrpt =
    "[MappingApplication]\nsampleSize = 3\nPF_algorithm = 0\nadaptiveSampleSize = 0\n"
    "BETA = 0.5\nresamplingMethod = 0\npowFactor = 1\n"
    "pfAuxFilterOptimal_MaximumSearchSamples = 10\noccupancyGrid_count = 1\n"
    "[MappingApplication_occupancyGrid_00_creationOpts]\nresolution = 0.1\n";

/// describeMrptRbpf's error for kMinimalMrpt with `key` = `value` in `section`.
std::string describeError(const std::string& key, const std::string& value,
                          const std::string& section = "MappingApplication",
                          const MrptKeyNames& names = {}) {
  mrpt::config::CConfigFileMemory ini(kMinimalMrpt);
  ini.write(section, key, value);
  try {
    describeMrptRbpf(ini.getContent(), "MappingApplication", "x.ini", names);
  } catch (const UserError& e) {
    return e.what();
  }
  return "(no error)";
}

// MRPT reads sampleSize with atoi into an unsigned field: "1e12" is 1 particle, "abc" 0, and -3
// four billion (gigabytes within seconds). Each value MRPT's loaders read is checked instead.
TEST(Rbpf, MrptValuesAreCheckedAsStrictlyAsOurs) {
  EXPECT_EQ(describeError("sampleSize", "5"), "(no error)");
  EXPECT_EQ(describeError("sampleSize", "-3"),
            "x.ini [MappingApplication] sampleSize: '-3' must be >= 1");
  EXPECT_EQ(describeError("sampleSize", "1e12"),
            "x.ini [MappingApplication] sampleSize: '1e12' is not an integer");
  EXPECT_EQ(describeError("sampleSize", "abc"),
            "x.ini [MappingApplication] sampleSize: 'abc' is not an integer");
  EXPECT_EQ(describeError("sampleSize", "99999999999"),
            "x.ini [MappingApplication] sampleSize: '99999999999' is out of the integer range");
  EXPECT_EQ(describeError("BETA", "half"),
            "x.ini [MappingApplication] BETA: 'half' is not a number");
  EXPECT_EQ(describeError("BETA", "2"), "x.ini [MappingApplication] BETA: '2' must be <= 1");
  EXPECT_EQ(describeError("PF_algorithm", "7"),
            "x.ini [MappingApplication] PF_algorithm: '7' must be <= 3");
  EXPECT_EQ(describeError("occupancyGrid_count", "-1"),
            "x.ini [MappingApplication] occupancyGrid_count: '-1' must be >= 0");
  EXPECT_EQ(describeError("resolution", "0", "MappingApplication_occupancyGrid_00_creationOpts"),
            "x.ini [MappingApplication_occupancyGrid_00_creationOpts] resolution: '0' must be >= "
            "1e-06");
  EXPECT_EQ(describeError("rawlog_offset", "3"),
            "x.ini [MappingApplication] rawlog_offset: dpslam rbpf reads the log from its first "
            "entry (give 0, and cut the log with MRPT's rawlog-edit instead)");
  // MRPT's comments and bool words are MRPT's.
  EXPECT_EQ(describeError("sampleSize", "12  // particles"), "(no error)");
  EXPECT_EQ(describeError("BETA", "0.10// a comment"), "(no error)");
  EXPECT_EQ(describeError("adaptiveSampleSize", "false"), "(no error)");
  // The names given for keys of the config itself (a --set) are used.
  EXPECT_EQ(describeError(
                "sampleSize", "-3", "MappingApplication",
                {{{"MappingApplication", "sampleSize"}, "--set MappingApplication.sampleSize=-3"}}),
            "--set MappingApplication.sampleSize=-3: '-3' must be >= 1");
}

TEST(Rbpf, KeysMrptDoesNotReadAreErrorsNamingTheKey) {
  const std::string stock = kStockMrptConfig;
  if (!std::filesystem::exists(stock)) GTEST_SKIP() << "mrpt-apps not installed";
  const std::string text = test::slurp(stock);
  const auto error = [&](const std::string& section, const std::string& key) {
    mrpt::config::CConfigFileMemory ini(text);
    ini.write(section, key, "10");
    try {
      loadMrptRbpfOptions(ini.getContent(), "MappingApplication", stock);
    } catch (const UserError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(error("MappingApplication", "smapleSize"),
            stock +
                " [MappingApplication] smapleSize: unknown key (MRPT's RBPF-SLAM reads no "
                "such key in this section)");
  EXPECT_EQ(error("MappingApplication_occupancyGrid_00_insertOpts", "maxDistanceInsertoin"),
            stock +
                " [MappingApplication_occupancyGrid_00_insertOpts] maxDistanceInsertoin: "
                "unknown key (MRPT's RBPF-SLAM reads no such key in this section)");
  EXPECT_EQ(error("MappingApplication_occupancyGrid_01_creationOpts", "resolution"),
            stock +
                " [MappingApplication_occupancyGrid_01_creationOpts]: MRPT's RBPF-SLAM reads "
                "nothing of this section (a misspelled name, or a map beyond the count its "
                "*_count key gives)");
  // rbpf-slam's own keys (its log, output folder, windows) are accepted.
  EXPECT_EQ(error("MappingApplication", "PROGRESS_WINDOW_WIDTH"), "(no error)");
}

// "accept a stock MRPT rbpf-slam INI as it is": every one MRPT ships passes the key check.
TEST(Rbpf, EveryStockMrptIniPassesTheKeyCheck) {
  const std::filesystem::path dir = "/usr/share/mrpt/config_files/rbpf-slam";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "mrpt-apps not installed";
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() != ".ini") continue;
    // MRPT 2.5 itself refuses this one: its gas grids require gasSensorLabel, which it lacks.
    if (e.path().filename() == "gas_mapping_2lasers_2enoses.ini") continue;
    ++n;
    const std::string text = test::slurp(e.path());
    try {
      loadMrptRbpfOptions(text, "MappingApplication", e.path().string());
    } catch (const std::exception& ex) {
      ADD_FAILURE() << ex.what();
    }
  }
  EXPECT_GE(n, 5);
}

TEST(Rbpf, GridExportKeepsMrptsFrameAndMarksUnobservedCellsUnknown) {
  mrpt::maps::COccupancyGridMap2D g(-1, 1, -2, 0, 0.1);
  g.setPos(0.55f, -1.45f, 0.0f);  // occupied (MRPT stores P(free))
  g.setPos(-0.55f, -0.45f, 1.0f);
  const GridExport e = exportMrptGrid(g);
  EXPECT_EQ(e.width, static_cast<int>(g.getSizeX()));
  EXPECT_NEAR(e.origin_x_m, -1, 1e-6);
  EXPECT_NEAR(e.origin_y_m, -2, 1e-6);
  EXPECT_NEAR(e.at(g.x2idx(0.55f), g.y2idx(-1.45f)), 1.0, 1e-2);
  EXPECT_NEAR(e.at(g.x2idx(-0.55f), g.y2idx(-0.45f)), 0.0, 1e-2);
  EXPECT_LT(e.at(0, 0), 0);  // never observed
}

TEST(Plot, NiceRanges) {
  NiceRange r = niceRange(0, 15, 3);
  EXPECT_DOUBLE_EQ(r.min, 0);
  EXPECT_DOUBLE_EQ(r.max, 15);
  EXPECT_DOUBLE_EQ(r.step, 5);
  r = niceRange(0, 0.32, 4);
  EXPECT_DOUBLE_EQ(r.step, 0.1);
  EXPECT_DOUBLE_EQ(r.max, 0.4);
  r = niceRange(50, 1000, 5);
  EXPECT_DOUBLE_EQ(r.step, 200);
  EXPECT_DOUBLE_EQ(r.min, 0);
  EXPECT_DOUBLE_EQ(r.max, 1000);
  r = niceRange(3, 3, 5);  // a single value gets a range around it
  EXPECT_LT(r.min, 3);
  EXPECT_GT(r.max, 3);
}

TEST(Plot, EverySeriesIsDrawnInItsColour) {
  PlotSpec ps;
  ps.title = "t";
  ps.x_label = "x";
  ps.y_label = "y";
  ps.series.push_back({"a", {0, 1, 2, 3}, {0, 1, 2, 3}, cv::Scalar(0, 0, 255)});
  ps.series.push_back({"b", {0, 1, 2, 3}, {3, 2, 1, 0}, cv::Scalar(255, 0, 0)});
  ps.series.push_back({"empty", {0}, {std::nan("")}, cv::Scalar(0, 255, 0)});
  const cv::Mat img = renderPlot(ps);
  ASSERT_EQ(img.cols, ps.width);
  ASSERT_EQ(img.rows, ps.height);
  std::size_t red = 0, blue = 0, green = 0;
  for (int r = 0; r < img.rows; ++r)
    for (int c = 0; c < img.cols; ++c) {
      const auto v = img.at<cv::Vec3b>(r, c);
      red += v == cv::Vec3b(0, 0, 255);
      blue += v == cv::Vec3b(255, 0, 0);
      green += v == cv::Vec3b(0, 255, 0);
    }
  EXPECT_GT(red, 200u);
  EXPECT_GT(blue, 200u);
  EXPECT_EQ(green, 0u);  // no finite point: not drawn, no legend entry
  PlotSpec none;
  none.series.push_back({"n", {1}, {std::nan("")}, cv::Scalar(0, 0, 0)});
  EXPECT_THROW(renderPlot(none), UserError);
}

}  // namespace
}  // namespace dpslam
