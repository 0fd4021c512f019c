// End-to-end tests of `dpslam batch`: parallel runs in their own processes, a failing run
// recorded without stopping the others, resume, --emit-jobs/--emit-slurm and --collect.

#include "app/Batch.h"
#include "app/FileUtil.h"
#include "app/Json.h"
#include "tests/app/Processes.h"
#include "tests/app/TestFiles.h"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;

namespace {

const std::string kSource = DPSLAM_SOURCE_DIR;

fs::path tempDir(const std::string& name) {
  return dpslam::test::scratchDir("dpslam_batchrun_test_", name);
}

using dpslam::test::slurp;

int dpslam(const std::string& args, const fs::path& dir, std::string* err = nullptr) {
  const std::string cmd =
      std::string(DPSLAM_BINARY) + " " + args + " > /dev/null 2> " + (dir / "stderr.txt").string();
  const int status = std::system(cmd.c_str());
  if (err) *err = slurp(dir / "stderr.txt");
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// 2 x DP-SLAM (penetration) + 2 x DP-SLAM (laser-grid: fails, no such sensor model) + 2 x
// MRPT = 6 runs of 30 steps.
std::string writeExperiment(const fs::path& d) {
  const std::string p = (d / "exp.ini").string();
  std::ofstream(p) << "[batch]\nseeds = 1\nmethods = dpslam rbpf\n[dataset.track]\nconfig = "
                   << kSource
                   << "/config/compare-track.ini\nset = input.max_steps=30 output.progress=off "
                      "rbpf.progress=off\n[param.particles]\nvalues = 2 4\n"
                      "dpslam = filter.particles\nrbpf = MappingApplication.sampleSize\n"
                      "[param.sensor_model]\nvalues = penetration laser-grid\n"
                      "dpslam = sensor.model\n";
  return p;
}

std::vector<dpslam::ResultRow> results(const fs::path& out) {
  return dpslam::parseResultsCsv(slurp(out / "results.csv"), "results.csv");
}

TEST(BatchRun, RunsInParallelRecordsFailuresAndResumes) {
  const fs::path d = tempDir("run");
  const std::string exp = writeExperiment(d);
  const fs::path out = d / "out";
  std::string err;
  // Some runs fail: the exit code says so, the others ran.
  EXPECT_EQ(dpslam("batch " + exp + " --jobs 2 --out " + out.string(), d, &err), 1) << err;
  auto rows = results(out);
  ASSERT_EQ(rows.size(), 6u);
  std::size_t ok = 0;
  for (const auto& r : rows) {
    if (r.status == "ok") {
      ++ok;
      EXPECT_GT(r.values.at("primary_error_m"), 0) << r.run_id;
      EXPECT_EQ(r.values.at("steps"), 30) << r.run_id;
      EXPECT_GT(r.values.at("peak_rss_mb"), 20) << r.run_id;
      EXPECT_GT(r.values.at("process_wall_s"), 0) << r.run_id;
      // The particle count reached the method.
      EXPECT_EQ(std::to_string(static_cast<int>(r.values.at("particles"))), r.params[0].second);
    } else {
      EXPECT_EQ(r.params[1].second, "laser-grid") << r.run_id;
      EXPECT_NE(r.error.find("[sensor] model"), std::string::npos) << r.error;
    }
  }
  EXPECT_EQ(ok, 4u);
  const std::string md = slurp(out / "summary.md");
  EXPECT_NE(md.find("## Failed runs"), std::string::npos);
  EXPECT_NE(md.find("| DP-SLAM | 2 | penetration | 1/1 |"), std::string::npos) << md;
  EXPECT_TRUE(fs::exists(out / "plots" / "error_vs_particles_track.png"));
  EXPECT_TRUE(fs::exists(out / "plots" / "time_vs_particles_track.png"));

  // Resume: finished runs are skipped (their result files untouched); a run whose summary
  // is gone (half-finished) runs again; failed runs are tried again.
  const std::string keep = "track__rbpf__particles=2__seed=1";
  const std::string broken = "track__dpslam__particles=4__sensor_model=penetration__seed=1";
  const auto keep_time = fs::last_write_time(out / "runs" / keep / "result.json");
  fs::remove(out / "runs" / broken / "summary.json");
  EXPECT_EQ(dpslam::runState((out / "runs" / broken).string()), dpslam::RunState::NotDone);
  EXPECT_EQ(dpslam("batch " + exp + " --list --out " + out.string(), d), 0);
  EXPECT_EQ(dpslam("batch " + exp + " --jobs 2 --out " + out.string(), d, &err), 1);
  EXPECT_NE(err.find("6 runs (3 finished before, 3 to run)"), std::string::npos) << err;
  EXPECT_EQ(fs::last_write_time(out / "runs" / keep / "result.json"), keep_time);
  EXPECT_EQ(dpslam::runState((out / "runs" / broken).string()), dpslam::RunState::Finished);
  EXPECT_EQ(results(out).size(), 6u);

  // --emit-jobs: one command per unfinished run (the two failing ones), runnable as is.
  const fs::path jobs = d / "jobs.txt";
  EXPECT_EQ(dpslam("batch " + exp + " --out " + out.string() + " --emit-jobs " + jobs.string() +
                       " --emit-slurm " + (d / "array.sh").string(),
                   d),
            0);
  const std::string j = slurp(jobs);
  EXPECT_EQ(std::count(j.begin(), j.end(), '\n'), 2);
  EXPECT_NE(j.find("--run-one track__dpslam__particles=2__sensor_model=laser-grid__seed=1"),
            std::string::npos);
  const std::string slurm = slurp(d / "array.sh");
  EXPECT_NE(slurm.find("#SBATCH --array=0-1"), std::string::npos);
  const std::string first = j.substr(0, j.find('\n'));
  EXPECT_EQ(
      std::system(("bash -c " + dpslam::shellQuote(first) + " > /dev/null 2>&1").c_str()) != 0,
      true);  // it runs (and this run fails again, recorded as failed)
  EXPECT_EQ(
      dpslam::runState(
          (out / "runs" / "track__dpslam__particles=2__sensor_model=laser-grid__seed=1").string()),
      dpslam::RunState::Failed);
}

// The tiny batch: 2 datasets (both bundled sonar worlds) x 2 particle counts x 2 seeds
// x both methods = 16 runs of 15 steps. It runs, the summary's mean ± std over seeds is that of
// results.csv, a second invocation resumes (runs nothing), and --collect merges.
TEST(BatchRun, TwoDatasetsTwoParticleCountsTwoSeedsRunResumeAndCollect) {
  const fs::path d = tempDir("grid");
  const std::string exp = (d / "exp.ini").string();
  std::ofstream(exp) << "[batch]\ndatasets = track office\nmethods = dpslam rbpf\nseeds = 1 2\n"
                     << "[dataset.track]\nconfig = " << kSource << "/config/compare-track.ini\n"
                     << "set = input.max_steps=15 output.progress=off rbpf.progress=off\n"
                     << "[dataset.office]\nconfig = " << kSource << "/config/compare-office.ini\n"
                     << "set = input.max_steps=15 output.progress=off rbpf.progress=off\n"
                     << "[param.particles]\nvalues = 2 3\ndpslam = filter.particles\n"
                     << "rbpf = MappingApplication.sampleSize\n";
  const fs::path out = d / "out";
  std::string err;
  ASSERT_EQ(dpslam("batch " + exp + " --jobs 2 --out " + out.string(), d, &err), 0) << err;
  const auto rows = results(out);
  ASSERT_EQ(rows.size(), 16u);
  for (const auto& r : rows) {
    EXPECT_EQ(r.status, "ok") << r.run_id << ": " << r.error;
    EXPECT_EQ(r.values.at("steps"), 15) << r.run_id;
    EXPECT_EQ(std::to_string(static_cast<int>(r.values.at("particles"))), r.params[0].second);
  }
  // Mean ± sample std over the two seeds, as summary.md prints it, from results.csv.
  const std::string md = slurp(out / "summary.md");
  for (const char* ds : {"track", "office"})
    for (const char* method : {"dpslam", "rbpf"})
      for (const char* n : {"2", "3"}) {
        std::vector<double> e;
        for (const auto& r : rows)
          if (r.dataset == ds && r.method == method && r.params[0].second == n)
            e.push_back(r.values.at("primary_error_m"));
        ASSERT_EQ(e.size(), 2u);
        const double mean = (e[0] + e[1]) / 2, sd = std::abs(e[0] - e[1]) / std::sqrt(2.0);
        char want[160];
        std::snprintf(want, sizeof want, "| %s | %s | 2/2 | %.3f ± %.3f |",
                      std::string(method) == "dpslam" ? "DP-SLAM" : "MRPT RBPF", n, mean, sd);
        EXPECT_NE(md.find(want), std::string::npos) << want << "\n" << md;
      }
  for (const char* ds : {"track", "office"}) {
    EXPECT_NE(md.find(std::string("## Dataset ") + ds), std::string::npos);
    EXPECT_TRUE(fs::exists(out / "plots" / ("error_vs_particles_" + std::string(ds) + ".png")));
  }
  // Resume: nothing to run, nothing changed.
  const std::string csv = slurp(out / "results.csv");
  ASSERT_EQ(dpslam("batch " + exp + " --jobs 2 --out " + out.string(), d, &err), 0) << err;
  EXPECT_NE(err.find("16 runs (16 finished before, 0 to run)"), std::string::npos) << err;
  EXPECT_EQ(slurp(out / "results.csv"), csv);
  // Collect: a second machine's copy of the results merges without double counting.
  const fs::path other = d / "other";
  fs::create_directories(other);
  fs::copy_file(out / "results.csv", other / "results.csv");
  ASSERT_EQ(dpslam("batch --collect " + out.string() + " " + other.string(), d, &err), 0) << err;
  EXPECT_EQ(results(out).size(), 16u);
  fs::remove_all(d);
}

// A swept key the method's config does not know is the experiment's error, before any run.
TEST(BatchRun, MisspelledSweptKeyIsRefusedBeforeAnyRun) {
  const fs::path d = tempDir("badkey");
  const std::string exp = (d / "exp.ini").string();
  std::ofstream(exp) << "[batch]\nmethods = dpslam\n[dataset.track]\nconfig = " << kSource
                     << "/config/compare-track.ini\n[param.particles]\nvalues = 2 4\n"
                     << "dpslam = filter.particlez\n";
  for (const char* mode : {" --list", ""}) {
    std::string err;
    EXPECT_EQ(dpslam("batch " + exp + mode + " --out " + (d / "out").string(), d, &err), 1);
    EXPECT_NE(err.find("[param.particles] dpslam: "), std::string::npos) << err;
    EXPECT_NE(err.find("[filter] particlez: unknown key"), std::string::npos) << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    EXPECT_FALSE(fs::exists(d / "out" / "runs"));
  }
  fs::remove_all(d);
}

// A dataset whose log is missing: the run fails before its method starts, and its error names
// where the log was given (the dataset's set = ...) and the path, not the run folder's copy of
// the config.
TEST(BatchRun, AMissingLogIsTheRunsErrorNamingItsKey) {
  const fs::path d = tempDir("nolog");
  const std::string exp = (d / "exp.ini").string();
  const std::string log = (d / "nowhere.rawlog").string();
  std::ofstream(exp) << "[batch]\nmethods = dpslam\n[dataset.track]\nconfig = " << kSource
                     << "/config/compare-track.ini\nset = input.log=" << log << "\n";
  std::string err;
  EXPECT_EQ(dpslam("batch " + exp + " --out " + (d / "out").string(), d, &err), 1) << err;
  const auto rows = results(d / "out");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].status, "failed");
  EXPECT_NE(rows[0].error.find("[input] log: " + log + ": no such file"), std::string::npos)
      << rows[0].error;
  EXPECT_EQ(rows[0].error.find("config.in.ini"), std::string::npos) << rows[0].error;
  fs::remove_all(d);
}

TEST(BatchRun, CollectMergesResultsFromSeveralMachines) {
  const fs::path d = tempDir("collect");
  const std::string exp = (d / "exp.ini").string();
  std::ofstream(exp) << "[batch]\nseeds = 1 2\nmethods = rbpf\n[dataset.track]\nconfig = "
                     << kSource
                     << "/config/compare-track.ini\nset = input.max_steps=20 rbpf.progress=off\n";
  // Two "machines" each do one of the two runs.
  const fs::path a = d / "a", b = d / "b";
  EXPECT_EQ(dpslam("batch " + exp + " --out " + a.string() + " --run-one track__rbpf__seed=1", d),
            0);
  EXPECT_EQ(dpslam("batch " + exp + " --out " + b.string() + " --run-one track__rbpf__seed=2", d),
            0);
  EXPECT_EQ(dpslam("batch --collect " + a.string() + " " + b.string(), d), 0);
  auto rows = results(a);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].run_id, "track__rbpf__seed=1");
  EXPECT_EQ(rows[1].run_id, "track__rbpf__seed=2");
  // A results.csv alone (no runs/ folder) merges too, and is not double counted.
  const fs::path c = d / "c";
  fs::create_directories(c);
  fs::copy_file(a / "results.csv", c / "results.csv");
  EXPECT_EQ(dpslam("batch --collect " + a.string() + " " + c.string(), d), 0);
  EXPECT_EQ(results(a).size(), 2u);
  const std::string md = slurp(a / "summary.md");
  EXPECT_NE(md.find("| MRPT RBPF | 2/2 |"), std::string::npos) << md;
  std::string err;
  EXPECT_EQ(dpslam("batch --collect " + (d / "nothing").string(), d, &err), 1);
  EXPECT_NE(err.find("neither a runs/ folder nor a results.csv"), std::string::npos) << err;
}

// --- Signals -------------------------------------------------------------------------------

/// Starts `dpslam batch ARGS` in a process group of its own (as a shell starts a job), stderr
/// to `err`.
pid_t spawnBatch(const std::vector<std::string>& args, const fs::path& err) {
  std::vector<std::string> argv = {DPSLAM_BINARY, "batch"};
  argv.insert(argv.end(), args.begin(), args.end());
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::setpgid(0, 0);
    const int fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) ::dup2(fd, 2);
    const int devnull = ::open("/dev/null", O_RDWR);
    if (devnull >= 0) ::dup2(devnull, 1);
    std::vector<char*> cargv;
    for (auto& a : argv) cargv.push_back(a.data());
    cargv.push_back(nullptr);
    ::execv(cargv[0], cargv.data());
    ::_exit(127);
  }
  ::setpgid(pid, pid);
  return pid;
}

/// Waits for `pid` at most `timeout_s`; its wait status, or -1 if it was still running (then
/// it is killed).
int waitAtMost(pid_t pid, double timeout_s) {
  const auto t0 = std::chrono::steady_clock::now();
  int status = 0;
  while (::waitpid(pid, &status, WNOHANG) != pid) {
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > timeout_s) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return status;
}

/// Two whole-track DP-SLAM runs at once (about a minute each), stopped by `sig` sent to the
/// batch alone or to its process group (Ctrl-C) once both are under way: every run stops as
/// 'dpslam run' does, the batch waits for them, and when it exits nothing of it still runs.
void checkBatchInterrupted(int sig, bool to_group, const std::string& name) {
  const fs::path d = tempDir(std::string("signal_") + name + (to_group ? "_group" : ""));
  const std::string exp = (d / "exp.ini").string();
  std::ofstream(exp) << "[batch]\nseeds = 1 2\nmethods = dpslam\n[dataset.track]\nconfig = "
                     << kSource << "/config/compare-track.ini\nset = output.progress=off\n";
  const fs::path out = d / "out";
  const std::vector<std::string> ids = {"track__dpslam__seed=1", "track__dpslam__seed=2"};
  const pid_t pid = spawnBatch({exp, "--jobs", "2", "--out", out.string()}, d / "stderr.txt");
  // Both runs under way: their summaries say "running" and they have done some steps.
  for (int i = 0; i < 6000; ++i) {
    bool both = true;
    for (const auto& id : ids)
      both = both &&
             slurp(out / "runs" / id / "summary.json").find("\"running\"") != std::string::npos;
    if (both) break;
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, WNOHANG), 0) << "the batch ended before it was stopped";
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  ASSERT_EQ(::kill(to_group ? -pid : pid, sig), 0);
  const int status = waitAtMost(pid, 300);
  // Nothing the batch started may outlive it (each process names the output folder).
  const std::vector<pid_t> left = dpslam::test::processesMentioning(out.string());
  for (pid_t p : left) ::kill(p, SIGKILL);
  const std::string err = slurp(d / "stderr.txt");
  ASSERT_NE(status, -1) << "the batch did not end: " << err;
  EXPECT_TRUE(left.empty()) << left.size() << " processes still running after the batch ended";
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status) << ": " << err;
  EXPECT_EQ(WEXITSTATUS(status), 128 + sig) << err;
  EXPECT_NE(err.find("dpslam batch: interrupted by " + name), std::string::npos) << err;
  EXPECT_NE(err.find("2 runs interrupted, 0 not started"), std::string::npos) << err;
  // Each run stopped cleanly and says so, and so do the batch's own outputs.
  for (const auto& id : ids) {
    SCOPED_TRACE(id);
    const std::string summary = slurp(out / "runs" / id / "summary.json");
    EXPECT_NE(summary.find("\"status\": \"interrupted\""), std::string::npos) << summary;
    EXPECT_NE(summary.find("\"signal\": \"" + name + "\""), std::string::npos) << summary;
    EXPECT_TRUE(fs::exists(out / "runs" / id / "trajectory.tum"));
    const std::string result = slurp(out / "runs" / id / "result.json");
    EXPECT_NE(result.find("\"status\": \"interrupted\""), std::string::npos) << result;
    EXPECT_EQ(dpslam::runState((out / "runs" / id).string()), dpslam::RunState::NotDone);
  }
  const auto rows = results(out);
  ASSERT_EQ(rows.size(), 2u);
  for (const auto& r : rows) {
    EXPECT_EQ(r.status, "interrupted") << r.run_id;
    EXPECT_NE(r.error.find("interrupted by " + name), std::string::npos) << r.error;
  }
  const std::string md = slurp(out / "summary.md");
  EXPECT_NE(md.find("## Interrupted runs"), std::string::npos) << md;
  EXPECT_EQ(md.find("## Failed runs"), std::string::npos) << md;
  fs::remove_all(d);
}

TEST(BatchRun, SigtermToTheBatchAloneStopsAndWaitsForItsRuns) {
  checkBatchInterrupted(SIGTERM, false, "SIGTERM");
}

TEST(BatchRun, SigintToTheBatchAloneStopsAndWaitsForItsRuns) {
  checkBatchInterrupted(SIGINT, false, "SIGINT");
}

TEST(BatchRun, CtrlCToTheBatchsProcessGroupReachesEachRunOnce) {
  // Sent to the group, the signal reaches the batch only (its runs have groups of their own)
  // and the batch forwards it once: a second signal would have ended the runs at once,
  // without their outputs.
  checkBatchInterrupted(SIGINT, true, "SIGINT");
}

}  // namespace

namespace {

// Every experiment file shipped in config/experiments/ (those behind the README's numbers) is
// valid as it stands: `--list` checks the experiment, each dataset's compare config and every
// override, and runs nothing. Files reading the Freiburg logs of ../shared/ (not bundled) may
// only fail because that data is absent.
TEST(BatchShipped, ExperimentFilesAreValid) {
  const fs::path d = tempDir("shipped");
  const bool shared = fs::exists(fs::path(kSource) / "../shared/datasets/carmen/intel.clf.gz");
  std::size_t checked = 0;
  for (const auto& e : fs::directory_iterator(fs::path(kSource) / "config/experiments")) {
    if (e.path().extension() != ".ini") continue;
    ++checked;
    std::string err;
    const int rc =
        dpslam("batch " + e.path().string() + " --list --out " + (d / "out").string(), d, &err);
    const std::string text = slurp(e.path());
    const bool needs_shared = text.find("compare-intel") != std::string::npos ||
                              text.find("compare-mit-csail") != std::string::npos ||
                              text.find("shared/datasets/carmen/") != std::string::npos;
    if (rc != 0 && needs_shared && !shared) {
      EXPECT_NE(err.find("shared/datasets/carmen/"), std::string::npos) << err;
      EXPECT_NE(err.find("no such file"), std::string::npos) << err;
      continue;
    }
    EXPECT_EQ(rc, 0) << e.path() << ": " << err;
  }
  EXPECT_GE(checked, 3u);
  fs::remove_all(d);
}

}  // namespace
