// The sonar suite's pieces of dpslam batch: simulated datasets ([dataset.NAME] simulate, the
// data of each seed and the overrides that point a run at it), a compare config whose DP-SLAM
// half is a separate run config ([compare] dpslam_config), and the suite summary (mean over
// seeds and worst seed, "beats dead reckoning at every seed").

#include "app/Batch.h"
#include "app/BatchData.h"
#include "app/CompareSetup.h"
#include "app/Config.h"
#include "app/FileUtil.h"
#include "app/Json.h"
#include "tests/app/TestFiles.h"

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;

namespace dpslam {
namespace {

const std::string kSource = DPSLAM_SOURCE_DIR;

fs::path tempDir(const std::string& name) {
  return dpslam::test::scratchDir("dpslam_batchsuite_test_", name);
}

std::string write(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
  return p.string();
}

// The thesis track, one lap: a short simulation.
std::string writeTrackSim(const fs::path& dir) {
  std::string t = test::slurp(kSource + "/config/sim-track.ini");
  const auto at = t.find("laps = 2");
  EXPECT_NE(at, std::string::npos);
  t.replace(at, 8, "laps = 1");
  return write(dir / "track.ini", t);
}

bool hasOverride(const std::vector<std::string>& o, const std::string& s) {
  return std::find(o.begin(), o.end(), s) != o.end();
}

TEST(BatchSuite, SimulateDatasetsAndBatchDefaultsAreLoaded) {
  const fs::path d = tempDir("load");
  fs::create_directories(d / "exp");
  const std::string exp =
      write(d / "exp" / "suite.ini",
            "[batch]\nseeds = 1 2\nconfig = " + kSource +
                "/config/compare-sonar-suite.ini\nset = output.progress=off\n"
                "[dataset.a]\nsimulate = ../worlds/a.ini\nset = rbpf.progress=off\n"
                "[dataset.b]\nconfig = " +
                kSource + "/config/compare-track.ini\n");
  const Experiment e = loadExperiment(exp);
  ASSERT_EQ(e.datasets.size(), 2u);
  // Relative to the experiment file; a missing simulate file is the runs' error, not the load's.
  EXPECT_EQ(e.datasets[0].simulate, (d / "worlds" / "a.ini").string());
  EXPECT_EQ(e.datasets[0].config, kSource + "/config/compare-sonar-suite.ini");
  EXPECT_EQ(e.datasets[0].overrides,
            (std::vector<std::string>{"output.progress=off", "rbpf.progress=off"}));
  EXPECT_EQ(e.datasets[1].simulate, "");
  EXPECT_EQ(e.datasets[1].config, kSource + "/config/compare-track.ini");
  EXPECT_EQ(e.datasets[1].overrides, (std::vector<std::string>{"output.progress=off"}));

  // Without [batch] config a dataset needs its own.
  try {
    loadExperiment(write(d / "noconfig.ini", "[batch]\n[dataset.a]\nsimulate = a.ini\n"));
    FAIL() << "no config accepted";
  } catch (const UserError& err) {
    EXPECT_NE(std::string(err.what()).find("[dataset.a] config"), std::string::npos) << err.what();
  }
  try {
    loadExperiment(write(d / "empty.ini", "[batch]\nconfig = " + kSource +
                                              "/config/compare-track.ini\n[dataset.a]\n"
                                              "simulate =\n"));
    FAIL() << "empty simulate accepted";
  } catch (const UserError& err) {
    EXPECT_NE(std::string(err.what()).find("[dataset.a] simulate"), std::string::npos)
        << err.what();
  }
}

TEST(BatchSuite, OverridesPointARunAtTheSimulatedData) {
  SimulationRun s;
  s.rawlog = "/d/w.rawlog";
  s.groundtruth_tum = "/d/w.groundtruth.tum";
  s.world_png = "/d/w.world.png";
  s.world_resolution_m = 0.02;
  s.world_origin_x_m = -0.5;
  s.world_origin_y_m = -0.25;
  s.world_max_x_m = 10;
  s.world_max_y_m = 20;
  s.start = {4.3, 0.55, 1.5};
  const auto o = simulatedDataOverrides(s, "G", 1.0);
  EXPECT_TRUE(hasOverride(o, "input.log=/d/w.rawlog"));
  EXPECT_TRUE(hasOverride(o, "groundtruth.trajectory=/d/w.groundtruth.tum"));
  EXPECT_TRUE(hasOverride(o, "groundtruth.map=/d/w.world.png"));
  EXPECT_TRUE(hasOverride(o, "groundtruth.map_resolution_m=0.02"));
  EXPECT_TRUE(hasOverride(o, "groundtruth.map_origin_m=-0.5 -0.25"));
  EXPECT_TRUE(hasOverride(o, "filter.initial_pose=4.2999999999999998 0.55000000000000004 1.5"));
  EXPECT_TRUE(hasOverride(o, "G.min_x=-1.5"));
  EXPECT_TRUE(hasOverride(o, "G.max_x=11"));
  EXPECT_TRUE(hasOverride(o, "G.min_y=-1.25"));
  EXPECT_TRUE(hasOverride(o, "G.max_y=21"));
  EXPECT_EQ(simulatedDataOverrides(s).size(), 6u);  // no grid section: no bounds
}

TEST(BatchSuite, EachSeedIsSimulatedOnceIntoItsOwnFolder) {
  const fs::path d = tempDir("simulate");
  BatchDataset ds;
  ds.name = "track";
  ds.simulate = writeTrackSim(d);
  const std::string out = (d / "batch").string();
  const SimulationRun a = prepareSimulatedData(ds, "1", out);
  EXPECT_EQ(fs::path(a.rawlog).parent_path(), fs::path(out) / "data" / "track" / "seed-1");
  for (const auto& f : {a.rawlog, a.groundtruth_tum, a.odometry_tum, a.world_png, a.effective_ini})
    EXPECT_TRUE(fs::is_regular_file(f)) << f;
  EXPECT_NEAR(a.start.x_m, 4.30, 1e-12);
  EXPECT_NEAR(a.start.theta_rad, 1.5707963267948966, 1e-12);
  EXPECT_DOUBLE_EQ(a.world_resolution_m, 0.02);
  EXPECT_DOUBLE_EQ(a.world_origin_x_m, -0.2);
  EXPECT_NEAR(a.world_max_x_m, 5.2, 1e-9);
  EXPECT_GT(a.steps, 100u);
  // The seed is the simulation's: another seed, other noise (same ground truth path start).
  EXPECT_NE(test::slurp(a.effective_ini).find("seed = 1"), std::string::npos);
  const SimulationRun b = prepareSimulatedData(ds, "2", out);
  EXPECT_NE(test::slurp(a.odometry_tum), test::slurp(b.odometry_tum));
  // Complete: reused as it is (the rawlog is not rewritten).
  const auto t = fs::last_write_time(a.rawlog);
  write(a.rawlog + ".marker", "x");
  const SimulationRun again = prepareSimulatedData(ds, "1", out);
  EXPECT_EQ(again.rawlog, a.rawlog);
  EXPECT_EQ(fs::last_write_time(a.rawlog), t);
  EXPECT_TRUE(fs::exists(a.rawlog + ".marker"));
  // Incomplete (no simulation.json, e.g. a folder left by hand): simulated again from scratch.
  fs::remove(fs::path(a.rawlog).parent_path() / "simulation.json");
  const SimulationRun redo = prepareSimulatedData(ds, "1", out);
  EXPECT_FALSE(fs::exists(a.rawlog + ".marker"));
  EXPECT_EQ(test::slurp(redo.odometry_tum), test::slurp(a.odometry_tum));  // same seed, same data
  // No partial folders are left.
  for (const auto& e : fs::directory_iterator(fs::path(out) / "data" / "track"))
    EXPECT_EQ(e.path().filename().string().find(".partial"), std::string::npos) << e.path();
}

TEST(BatchSuite, SimulationErrorsNameTheDatasetAndTheFile) {
  const fs::path d = tempDir("simerr");
  BatchDataset ds;
  ds.name = "corridor";
  ds.simulate = (d / "worlds" / "corridor.ini").string();
  try {
    prepareSimulatedData(ds, "1", (d / "out").string());
    FAIL() << "missing simulate file accepted";
  } catch (const UserError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("dataset corridor"), std::string::npos) << w;
    EXPECT_NE(w.find(ds.simulate), std::string::npos) << w;
    EXPECT_NE(w.find("no such file"), std::string::npos) << w;
  }
  // A simulation that cannot run (the start inside a wall).
  std::string t = test::slurp(writeTrackSim(d));
  t.replace(t.find("start_x_m = 4.30"), 16, "start_x_m = 2.50");
  t.replace(t.find("start_y_m = 0.55"), 16, "start_y_m = 1.50");
  ds.simulate = write(d / "bad.ini", t);
  try {
    prepareSimulatedData(ds, "1", (d / "out").string());
    FAIL() << "a start inside the block accepted";
  } catch (const UserError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("dataset corridor"), std::string::npos) << w;
    EXPECT_NE(w.find(ds.simulate), std::string::npos) << w;
    EXPECT_EQ(w.find('\n'), std::string::npos) << w;
  }
  EXPECT_FALSE(fs::exists(simulatedDataDir((d / "out").string(), "corridor", "1")));
}

TEST(BatchSuite, CompareWithDpslamConfigUsesThatRunConfigAsItIs) {
  const fs::path d = tempDir("dpslamcfg");
  const std::string cfg = kSource + "/config/compare-sonar-suite.ini";
  const CompareSetup c = loadCompareSetup(
      cfg, {"filter.threads=1", "filter.seed=7", "rbpf.progress=off", "input.max_steps=5"},
      d.string());
  const Config dflt = Config::fromFile(kSource + "/config/default.ini");
  // Every key of default.ini reaches the child, with its value, except the overridden ones.
  const Config child = Config::fromText(c.dpslam_ini, "child");
  for (const auto& s : dflt.sections())
    for (const auto& k : dflt.keys(s)) {
      EXPECT_TRUE(child.has(s, k)) << s << "." << k;
      if (s != "input" && s != "output" && s != "filter") {
        EXPECT_EQ(child.sectionText(s), dflt.sectionText(s)) << s;
      }
    }
  EXPECT_EQ(c.run.filter.particles, 60u);
  EXPECT_EQ(c.run.seed, 7u);
  EXPECT_EQ(c.run.max_steps, 5u);
  EXPECT_EQ(c.rbpf.seed, 7u);  // MRPT follows DP-SLAM's seed
  EXPECT_NE(c.dpslam_ini.find("threads = 1"), std::string::npos);
  EXPECT_NE(c.rbpf_ini.find("max_steps = 5"), std::string::npos);  // the shared [input]
  // Every run section takes --set, [loop_closure] too (it went to the compare file and was
  // refused there as an unknown key).
  const CompareSetup lc = loadCompareSetup(
      cfg, {"loop_closure.min_score=0.8", "loop_closure.rectilinear_walls=off"}, d.string());
  EXPECT_EQ(lc.run.loop_closure_opts.min_score, 0.8);
  EXPECT_FALSE(lc.run.loop_closure_opts.rectilinear);
  EXPECT_TRUE(c.run.loop_closure_opts.rectilinear);  // default.ini: auto

  // The compare file may not hold DP-SLAM sections of its own.
  const std::string bad = write(d / "bad.ini", test::slurp(cfg) + "\n[filter]\nparticles = 10\n");
  fs::copy_file(kSource + "/config/default.ini", d / "default.ini");
  try {
    loadCompareSetup(bad, {});
    FAIL() << "[filter] beside dpslam_config accepted";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("[filter]"), std::string::npos) << e.what();
  }
  const std::string bad_lc =
      write(d / "bad_lc.ini", test::slurp(cfg) + "\n[loop_closure]\nenabled = false\n");
  EXPECT_THROW(loadCompareSetup(bad_lc, {}), UserError);
  // A misspelled key given with --set for the run config is named with that --set.
  try {
    loadCompareSetup(cfg, {"filter.particlez=3"});
    FAIL() << "unknown key accepted";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("--set filter.particlez=3"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("particlez"), std::string::npos) << e.what();
  }
}

int runDpslam(const std::string& args, const fs::path& dir, std::string* err) {
  const std::string cmd =
      std::string(DPSLAM_BINARY) + " " + args + " > /dev/null 2> " + (dir / "stderr.txt").string();
  const int status = std::system(cmd.c_str());
  *err = test::slurp(dir / "stderr.txt");
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// dpslam batch end to end: a dataset whose world file is missing fails its runs (one line
// naming the dataset and the file), the other dataset's runs read their simulated data, and a
// second invocation reuses that data.
TEST(BatchSuite, BatchRunsSimulatedDatasetsAndRecordsAMissingWorldAsFailedRuns) {
  const fs::path d = tempDir("batch");
  const std::string exp =
      write(d / "exp.ini", "[batch]\nmethods = dpslam\nseeds = 3\nconfig = " + kSource +
                               "/config/compare-sonar-suite.ini\nset = input.max_steps=20 "
                               "output.progress=off filter.particles=5\n"
                               "[dataset.square]\nsimulate = " +
                               kSource +
                               "/tests/app/suite/sim-square.ini\n"
                               "[dataset.gone]\nsimulate = worlds/gone.ini\n");
  const fs::path out = d / "out";
  std::string err;
  EXPECT_EQ(runDpslam("batch " + exp + " --jobs 2 --out " + out.string(), d, &err), 1) << err;
  const auto rows = parseResultsCsv(test::slurp(out / "results.csv"), "results.csv");
  ASSERT_EQ(rows.size(), 2u);
  for (const auto& r : rows) {
    if (r.dataset == "gone") {
      EXPECT_EQ(r.status, "failed");
      EXPECT_EQ(r.error, "dataset gone: simulate = " + (d / "worlds" / "gone.ini").string() +
                             ": no such file");
    } else {
      ASSERT_EQ(r.status, "ok") << r.error;
      EXPECT_EQ(r.values.at("steps"), 20);
      EXPECT_TRUE(std::isfinite(r.values.at("ate_ratio")));
      EXPECT_TRUE(std::isfinite(r.values.at("map_free_outside")));
    }
  }
  // The run read seed 3's simulation, from the simulation's start pose.
  const std::string in = test::slurp(out / "runs" / "square__dpslam__seed=3" / "config.in.ini");
  EXPECT_NE(in.find("log = " + (out / "data" / "square" / "seed-3" / "square.rawlog").string()),
            std::string::npos)
      << in;
  EXPECT_NE(in.find("initial_pose = 5 1 1.5707963267948966"), std::string::npos) << in;
  EXPECT_NE(
      test::slurp(out / "data" / "square" / "seed-3" / "square.effective.ini").find("seed = 3"),
      std::string::npos);
  // Started again: the failed run is tried again, the finished one and the data are kept.
  const fs::path log = out / "data" / "square" / "seed-3" / "square.rawlog";
  const auto t = fs::last_write_time(log);
  EXPECT_EQ(runDpslam("batch " + exp + " --jobs 2 --out " + out.string(), d, &err), 1) << err;
  EXPECT_NE(err.find("2 runs (1 finished before, 1 to run)"), std::string::npos) << err;
  EXPECT_EQ(fs::last_write_time(log), t);
  EXPECT_NE(test::slurp(out / "summary.md").find("| square / DP-SLAM | 1/1 |"), std::string::npos);
  fs::remove_all(d);
}

ResultRow row(const std::string& ds, const std::string& method, const std::string& seed,
              double ratio, double precision, const std::string& status = "ok") {
  ResultRow r;
  r.run_id = runId(ds, method, {}, seed);
  r.dataset = ds;
  r.method = method;
  r.seed = seed;
  r.status = status;
  for (const auto& c : resultColumns()) r.values[c] = std::nan("");
  r.values["ate_ratio"] = ratio;
  r.values["map_precision"] = precision;
  return r;
}

TEST(BatchSuite, SummaryGivesTheMeanAndTheWorstSeed) {
  const std::vector<ResultRow> rows = {
      row("a", "dpslam", "1", 0.5, 0.9),         row("a", "dpslam", "2", 0.9, 0.6),
      row("a", "dpslam", "3", 0.7, 0.75),        row("a", "rbpf", "1", 0.4, 0.8),
      row("a", "rbpf", "2", 1.2, 0.8),           row("b", "dpslam", "1", 0.2, 0.5),
      row("b", "dpslam", "2", 0.3, 0.7),         row("b", "rbpf", "1", 0.1, 0.9),
      row("b", "rbpf", "2", 0.1, 0.9, "failed"),
  };
  const SuiteSummary s = summarizeSuite(rows);
  ASSERT_EQ(s.per_dataset.size(), 4u);
  const SuiteEntry& ad = s.per_dataset[0];
  EXPECT_EQ(ad.dataset, "a");
  EXPECT_EQ(ad.method, "dpslam");
  const MeanWorst r = ad.stats.at("ate_ratio");
  EXPECT_EQ(r.n, 3u);
  EXPECT_NEAR(r.mean, 0.7, 1e-12);
  EXPECT_DOUBLE_EQ(r.worst, 0.9);  // an error: the largest
  EXPECT_EQ(r.worst_seed, "2");
  const MeanWorst p = ad.stats.at("map_precision");
  EXPECT_DOUBLE_EQ(p.worst, 0.6);  // a score: the smallest
  EXPECT_EQ(p.worst_seed, "2");
  EXPECT_EQ(ad.stats.at("final_error_m").n, 0u);  // no values: none
  EXPECT_TRUE(std::isnan(ad.stats.at("final_error_m").mean));
  EXPECT_TRUE(ad.beats_odometry_every_seed);
  EXPECT_FALSE(s.per_dataset[1].beats_odometry_every_seed);  // a/rbpf: seed 2 is worse
  EXPECT_TRUE(s.per_dataset[2].beats_odometry_every_seed);   // b/dpslam
  // b/rbpf: a failed seed is not a win, and is left out of the statistics.
  EXPECT_FALSE(s.per_dataset[3].beats_odometry_every_seed);
  EXPECT_EQ(s.per_dataset[3].ok, 1u);
  EXPECT_EQ(s.per_dataset[3].runs, 2u);
  EXPECT_EQ(s.per_dataset[3].stats.at("ate_ratio").n, 1u);

  ASSERT_EQ(s.overall.size(), 2u);
  const SuiteEntry& od = s.overall[0];
  EXPECT_EQ(od.method, "dpslam");
  EXPECT_EQ(od.datasets, 2u);
  EXPECT_EQ(od.datasets_beating_odometry, 2u);
  EXPECT_NEAR(od.stats.at("ate_ratio").mean, (0.5 + 0.9 + 0.7 + 0.2 + 0.3) / 5, 1e-12);
  EXPECT_EQ(od.stats.at("ate_ratio").worst_dataset, "a");
  EXPECT_EQ(od.stats.at("map_precision").worst_dataset, "b");
  EXPECT_EQ(od.stats.at("map_precision").worst_seed, "1");
  EXPECT_EQ(s.overall[1].datasets_beating_odometry, 0u);

  const Json j = toJson(s);
  const Json& first = j.find("per_dataset")->at(0);
  EXPECT_EQ(first.find("metrics")->find("ate_ratio")->find("worst_seed")->asString(), "2");
  EXPECT_TRUE(first.find("beats_odometry_every_seed")->asBool());
  EXPECT_EQ(j.find("overall")->at(0).find("datasets_beating_odometry")->asDouble(), 2.0);
}

}  // namespace
}  // namespace dpslam
