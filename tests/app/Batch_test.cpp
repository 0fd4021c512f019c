// dpslam batch's logic: experiment expansion, run ids, resume state, results.csv, merging,
// and the mean ± std summary against hand-worked values.

#include "app/Batch.h"
#include "app/Config.h"
#include "app/FileUtil.h"
#include "tests/app/TestFiles.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

namespace fs = std::filesystem;

namespace dpslam {
namespace {

const std::string kSource = DPSLAM_SOURCE_DIR;

fs::path tempDir(const std::string& name) {
  return dpslam::test::scratchDir("dpslam_batch_test_", name);
}

std::string writeExperiment(const fs::path& dir, const std::string& text) {
  const std::string p = (dir / "exp.ini").string();
  std::ofstream(p) << text;
  return p;
}

const std::string kCompareCfg = kSource + "/config/compare-track.ini";

std::string experimentText(const std::string& extra = "") {
  return "[batch]\nseeds = 1 2\nmethods = dpslam rbpf\n[dataset.track]\nconfig = " + kCompareCfg +
         "\nset = input.max_steps=10\n[param.particles]\nvalues = 50 200 1000\n"
         "dpslam = filter.particles\nrbpf = MappingApplication.sampleSize\n"
         "[param.sensor_model]\nvalues = penetration thesis-binary\ndpslam = sensor.model\n" +
         extra;
}

TEST(Batch, ExpandsTheProductAndSkipsParametersAMethodDoesNotTake) {
  const fs::path d = tempDir("expand");
  const Experiment e = loadExperiment(writeExperiment(d, experimentText()));
  ASSERT_EQ(e.params.size(), 2u);
  EXPECT_EQ(e.params[0].name, "particles");  // sorted by name
  const auto runs = expandRuns(e);
  // DP-SLAM: 3 particle counts x 2 sensor models x 2 seeds; MRPT: 3 x 2 seeds.
  ASSERT_EQ(runs.size(), 12u + 6u);
  std::set<std::string> ids;
  for (const auto& r : runs) ids.insert(r.id);
  EXPECT_EQ(ids.size(), runs.size());
  std::size_t rbpf = 0;
  for (const auto& r : runs) {
    ASSERT_EQ(r.params.size(), 2u);
    if (r.method == "rbpf") {
      ++rbpf;
      EXPECT_EQ(r.params[1].second, "");  // sensor_model does not apply
      EXPECT_EQ(r.id.find("sensor_model"), std::string::npos);
    }
  }
  EXPECT_EQ(rbpf, 6u);
  const BatchRun& first = runs.front();
  EXPECT_EQ(first.id, "track__dpslam__particles=50__sensor_model=penetration__seed=1");
  const std::vector<std::string> want = {
      "input.max_steps=10", "filter.particles=50", "sensor.model=penetration",
      "filter.seed=1",      "rbpf.seed=1",         "filter.threads=1"};
  EXPECT_EQ(first.overrides, want);
  // The MRPT run takes the particle count through MRPT's own key.
  const BatchRun* r1000 = nullptr;
  for (const auto& r : runs)
    if (r.method == "rbpf" && r.params[0].second == "1000" && r.seed == "2") r1000 = &r;
  ASSERT_NE(r1000, nullptr);
  EXPECT_EQ(r1000->id, "track__rbpf__particles=1000__seed=2");
  EXPECT_NE(std::find(r1000->overrides.begin(), r1000->overrides.end(),
                      "MappingApplication.sampleSize=1000"),
            r1000->overrides.end());
  // Without parameters: datasets x methods x seeds.
  const Experiment e2 = loadExperiment(writeExperiment(
      d, "[batch]\nseeds = 3\nmethods = rbpf\n[dataset.a]\nconfig = " + kCompareCfg + "\n"));
  ASSERT_EQ(expandRuns(e2).size(), 1u);
  EXPECT_EQ(expandRuns(e2)[0].id, "a__rbpf__seed=3");
}

TEST(Batch, ExperimentErrorsNameTheKey) {
  const fs::path d = tempDir("errors");
  const auto err = [&](const std::string& text) {
    try {
      loadExperiment(writeExperiment(d, text));
    } catch (const UserError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(err(experimentText("[batch]\nsede = 1\n")).find("[batch] sede: unknown key"),
            std::string::npos);
  EXPECT_NE(err("[batch]\nmethods = dpslam gmapping\n[dataset.a]\nconfig = " + kCompareCfg)
                .find("'gmapping' is not a method"),
            std::string::npos);
  EXPECT_NE(err("[batch]\ndatasets = b\n[dataset.a]\nconfig = " + kCompareCfg)
                .find("no [dataset.b] section"),
            std::string::npos);
  EXPECT_NE(err("[batch]\n[dataset.a]\nconfig = nowhere.ini\n").find("[dataset.a] config"),
            std::string::npos);
  // A name longer than the file system allows (found by fuzz_experiment: std::filesystem threw
  // past the one-line errors, and the process aborted).
  EXPECT_NE(err("[batch]\n[dataset.a]\nconfig = /" + std::string(300, 'x') + "\n")
                .find("[dataset.a] config: /xxx"),
            std::string::npos);
  EXPECT_NE(err("[batch]\nseeds = x\n[dataset.a]\nconfig = " + kCompareCfg).find("[batch] seeds"),
            std::string::npos);
  EXPECT_NE(err("[batch]\n[dataset.a]\nconfig = " + kCompareCfg +
                "\n[param.p]\nvalues = 1\ndpslam = nodot\n")
                .find("[param.p] dpslam"),
            std::string::npos);
  EXPECT_NE(err("[batch]\n[dataset.a]\nconfig = " + kCompareCfg +
                "\n[param.p]\nvalues = 1 1\n"
                "dpslam = filter.particles\n")
                .find("[param.p] values: '1' repeated"),
            std::string::npos);
  // A product too large to expand is refused before it is (seen while writing fuzz_experiment:
  // three lists of a few hundred values asked for tens of millions of runs, gigabytes of memory).
  std::string many;
  for (int i = 0; i < 100; ++i) many += std::to_string(i) + " ";
  const std::string huge =
      "[batch]\nseeds = 1 2\nmethods = dpslam\n[dataset.a]\nconfig = " + kCompareCfg +
      "\n[param.p]\nvalues = " + many + "\ndpslam = filter.particles\n[param.q]\nvalues = " + many +
      "\ndpslam = sensor.sigma_m\n[param.r]\nvalues = " + many + "\ndpslam = sensor.resolution_m\n";
  EXPECT_NE(err(huge).find("the experiment has 2000000 runs"), std::string::npos) << err(huge);
  // Just at the limit is fine: 100 x 100 x 5 seeds x 2 methods = 100,000 runs.
  const std::string limit = "[batch]\nseeds = 1 2 3 4 5\n[dataset.a]\nconfig = " + kCompareCfg +
                            "\n[param.p]\nvalues = " + many +
                            "\ndpslam = filter.particles\nrbpf = MappingApplication.sampleSize\n"
                            "[param.q]\nvalues = " +
                            many + "\ndpslam = sensor.sigma_m\nrbpf = MappingApplication.BETA\n";
  EXPECT_EQ(err(limit), "no error");
}

// A set value may quote an override holding blanks (a log path with spaces, a start pose):
// it reaches the run as one override, quotes removed; an unclosed quote names the key.
TEST(Batch, QuotedOverridesKeepTheirBlanks) {
  const fs::path d = tempDir("quoted");
  const Experiment e = loadExperiment(
      writeExperiment(d, "[batch]\nmethods = dpslam\n[dataset.a]\nconfig = " + kCompareCfg +
                             "\nset = \"input.log=/a b/c d.rawlog\" input.max_steps=10, "
                             "\"filter.initial_pose=6 4 0\"\n"));
  const auto runs = expandRuns(e);
  ASSERT_EQ(runs.size(), 1u);
  const std::vector<std::string> want = {"input.log=/a b/c d.rawlog",
                                         "input.max_steps=10",
                                         "filter.initial_pose=6 4 0",
                                         "filter.seed=1",
                                         "rbpf.seed=1",
                                         "filter.threads=1"};
  EXPECT_EQ(runs[0].overrides, want);
  try {
    loadExperiment(writeExperiment(
        d, "[batch]\n[dataset.a]\nconfig = " + kCompareCfg + "\nset = \"input.max_steps=10\n"));
    ADD_FAILURE() << "an unclosed quote was accepted";
  } catch (const UserError& err) {
    EXPECT_NE(std::string(err.what()).find("[dataset.a] set: a double quote is not closed"),
              std::string::npos)
        << err.what();
  }
}

void writeText(const fs::path& p, const std::string& s) {
  std::ofstream(p) << s;
}

TEST(Batch, RunStateTrustsOnlyACompleteResult) {
  const fs::path d = tempDir("state");
  EXPECT_EQ(runState((d / "missing").string()), RunState::NotDone);
  writeText(d / "summary.json", R"({"completed": true})");
  EXPECT_EQ(runState(d.string()), RunState::NotDone);  // no result.json yet
  writeText(d / "result.json", R"({"status": "ok")");  // truncated
  EXPECT_EQ(runState(d.string()), RunState::NotDone);
  writeText(d / "result.json", R"({"status": "ok"})");
  EXPECT_EQ(runState(d.string()), RunState::Finished);
  writeText(d / "summary.json", R"({"completed": false})");  // half-finished run
  EXPECT_EQ(runState(d.string()), RunState::NotDone);
  fs::remove(d / "summary.json");
  EXPECT_EQ(runState(d.string()), RunState::NotDone);
  writeText(d / "result.json", R"({"status": "failed", "error": "x"})");
  EXPECT_EQ(runState(d.string()), RunState::Failed);
}

TEST(Batch, MeanAndSampleStdAgainstHandWorkedValues) {
  // {1, 2, 3, 4}: mean 2.5; squared deviations 2.25 + 0.25 + 0.25 + 2.25 = 5; 5 / 3 -> 1.290994.
  MeanStdN m = meanStd({1, 2, 3, 4});
  EXPECT_EQ(m.n, 4u);
  EXPECT_DOUBLE_EQ(m.mean, 2.5);
  EXPECT_NEAR(m.std, 1.2909944487358056, 1e-15);
  // {0.10, 0.14}: mean 0.12, std sqrt(0.0008) = 0.028284; NaN values are left out.
  m = meanStd({0.10, std::nan(""), 0.14});
  EXPECT_EQ(m.n, 2u);
  EXPECT_NEAR(m.mean, 0.12, 1e-15);
  EXPECT_NEAR(m.std, 0.028284271247461905, 1e-15);
  EXPECT_EQ(formatMeanStd(m), "0.120 ± 0.028");
  m = meanStd({7});
  EXPECT_EQ(m.mean, 7);
  EXPECT_TRUE(std::isnan(m.std));
  EXPECT_EQ(formatMeanStd(m, "%.1f"), "7.0");
  EXPECT_EQ(formatMeanStd(meanStd({})), "n/a");
}

ResultRow row(const std::string& id, const std::string& method, const std::string& particles,
              const std::string& seed, const std::string& status, double err,
              const std::string& at = "2026-01-01T00:00:00Z") {
  ResultRow r;
  r.run_id = id;
  r.dataset = "track";
  r.method = method;
  r.seed = seed;
  r.status = status;
  r.error = status == "ok" ? "" : "exit code 1: boom, \"quoted\"";
  r.params = {{"particles", particles}};
  for (const auto& c : resultColumns()) r.values[c] = std::nan("");
  r.values["primary_error_m"] = err;
  r.values["peak_rss_mb"] = 100 + err;
  r.finished_at = at;
  return r;
}

TEST(Batch, SummaryGroupsBySeedsAndIgnoresFailedRuns) {
  const std::vector<ResultRow> rows = {row("a1", "dpslam", "50", "1", "ok", 1),
                                       row("a2", "dpslam", "50", "2", "ok", 2),
                                       row("a3", "dpslam", "50", "3", "ok", 3),
                                       row("a4", "dpslam", "50", "4", "ok", 4),
                                       row("a5", "dpslam", "50", "5", "failed", std::nan("")),
                                       row("b1", "dpslam", "200", "1", "ok", 0.10),
                                       row("b2", "dpslam", "200", "2", "ok", 0.14),
                                       row("c1", "rbpf", "50", "1", "ok", 9)};
  const auto s = summarize(rows);
  ASSERT_EQ(s.size(), 3u);
  // Sorted: dpslam 50, dpslam 200 (numeric order), rbpf 50.
  EXPECT_EQ(s[0].params[0].second, "50");
  EXPECT_EQ(s[0].runs, 5u);
  EXPECT_EQ(s[0].failed, 1u);
  EXPECT_DOUBLE_EQ(s[0].stats.at("primary_error_m").mean, 2.5);
  EXPECT_NEAR(s[0].stats.at("primary_error_m").std, 1.2909944487358056, 1e-15);
  EXPECT_EQ(s[1].params[0].second, "200");
  EXPECT_NEAR(s[1].stats.at("primary_error_m").std, 0.028284271247461905, 1e-15);
  EXPECT_EQ(s[2].method, "rbpf");
  EXPECT_EQ(s[2].stats.at("primary_error_m").n, 1u);
}

TEST(Batch, ResultsCsvRoundTripsAndMergeKeepsTheBestRowPerRun) {
  const std::vector<ResultRow> a = {
      row("r1", "dpslam", "50", "1", "failed", std::nan(""), "2026-01-01T00:00:00Z"),
      row("r2", "dpslam", "50", "2", "ok", 0.5, "2026-01-01T00:00:00Z")};
  const std::vector<ResultRow> b = {
      row("r1", "dpslam", "50", "1", "ok", 0.25, "2026-01-01T00:00:01Z"),
      row("r2", "dpslam", "50", "2", "ok", 0.75, "2026-01-02T00:00:00Z"),
      row("r3", "rbpf", "50", "1", "failed", std::nan(""))};
  std::vector<ResultRow> all = a;
  all.insert(all.end(), b.begin(), b.end());
  const auto merged = mergeResults(all);
  ASSERT_EQ(merged.size(), 3u);
  EXPECT_EQ(merged[0].run_id, "r1");
  EXPECT_EQ(merged[0].status, "ok");  // ok beats failed
  EXPECT_EQ(merged[0].values.at("primary_error_m"), 0.25);
  EXPECT_EQ(merged[1].values.at("primary_error_m"), 0.75);  // the later of two ok rows
  EXPECT_EQ(merged[2].status, "failed");
  // An ok row is not replaced by a later failed one.
  const auto kept =
      mergeResults({row("x", "dpslam", "5", "1", "ok", 1, "2026-01-01T00:00:00Z"),
                    row("x", "dpslam", "5", "1", "failed", 0, "2027-01-01T00:00:00Z")});
  EXPECT_EQ(kept[0].status, "ok");

  const std::string csv = resultsCsv(merged);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "run_id,dataset,method,param_particles,seed,status,error,primary_error_m,ate_rmse_m,"
            "ate_mean_m,rpe_trans_rmse_m,rel_trans_mean_m,rel_rot_mean_deg,final_error_m,"
            "final_error_deg,map_agreement,process_wall_s,filter_wall_s,cpu_s,time_per_step_s,"
            "peak_rss_mb,peak_vmhwm_mb,steps,particles,resolution_m,ate_aligned_rmse_m,"
            "odometry_ate_rmse_m,odometry_ate_aligned_rmse_m,ate_ratio,ate_aligned_ratio,"
            "odometry_final_error_m,map_precision,map_recall,map_wall_recovery,"
            "map_free_outside,finished_at");
  EXPECT_NE(csv.find("\"exit code 1: boom, \"\"quoted\"\"\""), std::string::npos);
  const auto back = parseResultsCsv(csv, "results.csv");
  ASSERT_EQ(back.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(back[i].run_id, merged[i].run_id);
    EXPECT_EQ(back[i].status, merged[i].status);
    EXPECT_EQ(back[i].error, merged[i].error);
    EXPECT_EQ(back[i].params, merged[i].params);
    for (const auto& c : resultColumns()) {
      const double x = merged[i].values.at(c), y = back[i].values.at(c);
      if (std::isnan(x))
        EXPECT_TRUE(std::isnan(y)) << c;
      else
        EXPECT_EQ(x, y) << c;  // shortest round-trip text: exact
    }
  }
  // The JSON record round-trips too.
  const ResultRow j = resultFromJson(toJson(merged[2]), "result.json");
  EXPECT_EQ(j.error, merged[2].error);
  EXPECT_THROW(resultFromJson(Json::object(), "result.json"), UserError);
  EXPECT_THROW(parseResultsCsv("run_id,x\n1,2\n", "r.csv"), UserError);
  EXPECT_THROW(parseResultsCsv(csv + "only,three,fields\n", "r.csv"), UserError);
}

TEST(Batch, ShellQuote) {
  EXPECT_EQ(shellQuote("abc/d-e_f.ini"), "abc/d-e_f.ini");
  EXPECT_EQ(shellQuote("a b"), "'a b'");
  EXPECT_EQ(shellQuote("it's"), "'it'\\''s'");
  EXPECT_EQ(shellQuote(""), "''");
  EXPECT_EQ(runId("d s", "dpslam", {{"p", "1/2"}}, "3"), "d_s__dpslam__p=1_2__seed=3");
}

}  // namespace
}  // namespace dpslam
