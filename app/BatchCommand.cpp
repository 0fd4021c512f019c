// dpslam batch EXPERIMENTS.ini [--jobs N] [--out DIR] [--emit-jobs FILE] [--emit-slurm FILE]
// dpslam batch --collect DIR [DIR...]
// dpslam batch EXPERIMENTS.ini --run-one RUN_ID [--out DIR]
//
// Expands an experiment file into runs, runs each in its own process (several at once), keeps
// going when one fails, skips finished runs when started again, and merges everything into
// results.csv, summary.md and plots. For clusters it writes the run commands instead
// (GNU parallel, Slurm array) and merges their results with --collect.

#include "app/Batch.h"
#include "app/BatchData.h"
#include "app/BatchReport.h"
#include "app/ChildProcess.h"
#include "app/Commands.h"
#include "app/CompareSetup.h"
#include "app/Config.h"
#include "app/Evaluation.h"
#include "app/FileUtil.h"
#include "app/Json.h"
#include "app/LogReader.h"
#include "app/Signals.h"
#include "app/TrajectoryIO.h"

#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <map>
#include <set>
#include <thread>

namespace dpslam {
namespace fs = std::filesystem;

namespace {

const char* kBatchHelp =
    R"(usage: dpslam batch EXPERIMENTS.ini [--jobs N] [--out DIR]
       dpslam batch EXPERIMENTS.ini --list | --emit-jobs FILE | --emit-slurm FILE
       dpslam batch --collect DIR [MORE_DIRS...]
       dpslam batch EXPERIMENTS.ini --run-one RUN_ID [--out DIR]

Runs the product of an experiment file's datasets, methods (DP-SLAM: dpslam, MRPT RBPF:
rbpf), parameter values and seeds. Each run is its own process ('dpslam batch --run-one',
which runs the method as a child process and measures it like 'dpslam compare': wall time,
CPU time and peak resident memory from wait4's rusage), --jobs at a time, with a progress bar.
Runs are single-threaded (filter.threads = 1) so parallel runs do not compete for cores and
both methods are timed alike. A run that fails or crashes is recorded as failed with its error
and the others go on. Started again, the batch skips finished runs; a run without a complete
result (result.json with status ok and its summary.json completed) is run again from scratch.
SIGINT, SIGTERM or SIGHUP to the batch (or to its process group) is forwarded to the running
runs, which stop as 'dpslam run' does; the batch waits for them, records them as interrupted,
writes results.csv and summary.md, and exits with 128 + the signal (a second signal ends every
process at once). Started again, it runs the interrupted runs again.

Writes in DIR ([batch] dir, or --out):
  runs/RUN_ID/     each run: config.in.ini, the method's outputs, child.log, result.json
  logs/RUN_ID.log  the run process's own messages
  data/NAME/seed-SEED/  a simulated dataset's data for that seed (simulate = FILE)
  results.csv      one row per run: parameters, status, error, errors (also as ratios to
                   dead reckoning), map scores, times, memory
  summary.md       mean ± std over seeds per configuration, failed runs, plots; with a
                   ground-truth trajectory also the suite tables: per dataset and overall,
                   mean over seeds and worst seed, "beats dead reckoning at every seed"
  suite.json       the suite tables' numbers
  plots/           error and time per step against particles, per dataset and method

options:
  --jobs N           runs at once (default: [batch] jobs, else the number of cores)
  --out DIR          output folder (overrides [batch] dir)
  --list             print the runs and their state, run nothing
  --emit-jobs FILE   write one shell command per unfinished run (for GNU parallel, e.g.
                     'parallel --sshloginfile HOSTS < FILE' with DIR on a shared disk),
                     run nothing
  --emit-slurm FILE  write a Slurm job-array script with the same commands ('sbatch FILE')
  --collect DIR...   merge the results of DIR (and of more folders, e.g. copied back from
                     other machines; a folder may hold runs/ or just a results.csv) into
                     DIR/results.csv, DIR/summary.md and DIR/plots/
  --run-one RUN_ID   do one run (what --emit-jobs writes)
  --help             this text

The experiment file (see config/batch-track.ini, which documents every key):
  [batch]          datasets = NAMES (default: every [dataset.*]), methods = dpslam rbpf,
                   seeds = 1 2 3, dir, jobs, config (every dataset's default config), set
                   (overrides of every dataset, before its own)
  [dataset.NAME]   config = a 'dpslam compare' config (log, both methods' settings, ground
                   truth); set = SECTION.key=value ... (overrides; "a=b c" keeps blanks);
                   simulate = a 'dpslam simulate' config: each seed's runs read the data it
                   simulates with simulation.seed = the seed (input.log, [groundtruth]
                   trajectory and map, filter.initial_pose = its start pose, MRPT's grid
                   bounds = the world's; a failed simulation fails that seed's runs only)
  [param.NAME]     values = v1 v2 ...; dpslam = SECTION.key; rbpf = SECTION.key (a parameter
                   without a key for a method does not multiply that method's runs)
)";

struct BatchArgs {
  std::string experiment, out, emit_jobs, emit_slurm, run_one;
  std::vector<std::string> collect;
  long jobs = -1;
  bool list = false;
};

BatchArgs parseArgs(const Args& args) {
  BatchArgs b;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    const auto value = [&](const char* what) -> std::string {
      if (i + 1 >= args.size()) throw UserError(a + " needs " + what);
      return args[++i];
    };
    if (a == "--help" || a == "-h") {
      std::fputs(kBatchHelp, stdout);
      std::exit(0);
    } else if (a == "--jobs" || a == "-j") {
      const std::string v = value("a number");
      char* end = nullptr;
      b.jobs = std::strtol(v.c_str(), &end, 10);
      if (*end != '\0' || b.jobs < 1 || b.jobs > 4096)
        throw UserError("--jobs: '" + v + "' is not a number of jobs (1-4096)");
    } else if (a == "--out") {
      b.out = value("a folder");
      // Empty, it would be taken as "not given", and the outputs would go to the experiment's.
      if (b.out.empty()) throw UserError("--out '': the output folder may not be empty");
    } else if (a == "--emit-jobs") {
      b.emit_jobs = value("a file");
    } else if (a == "--emit-slurm") {
      b.emit_slurm = value("a file");
    } else if (a == "--run-one") {
      b.run_one = value("a run id");
    } else if (a == "--list") {
      b.list = true;
    } else if (a == "--collect") {
      b.collect.push_back(value("a folder"));
      while (i + 1 < args.size() && args[i + 1].rfind("--", 0) != 0) b.collect.push_back(args[++i]);
    } else if (a.rfind("--", 0) == 0) {
      throw UserError("unknown option '" + a + "' (see dpslam batch --help)");
    } else if (b.experiment.empty()) {
      b.experiment = a;
    } else {
      throw UserError("unexpected argument '" + a + "' (one EXPERIMENTS.ini expected)");
    }
  }
  if (!b.collect.empty()) {
    if (!b.experiment.empty() || !b.run_one.empty() || !b.emit_jobs.empty() ||
        !b.emit_slurm.empty() || b.list)
      throw UserError("--collect takes only folders (see dpslam batch --help)");
    return b;
  }
  if (b.experiment.empty()) throw UserError("missing EXPERIMENTS.ini (see dpslam batch --help)");
  return b;
}

std::string nowIso() {
  char b[32];
  const std::time_t t = std::time(nullptr);
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return b;
}

// ---- one run ----------------------------------------------------------------------------

/// The status in a run folder's result.json, or "" if there is none readable.
std::string resultStatus(const std::string& run_dir) {
  const std::string p = (fs::path(run_dir) / "result.json").string();
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) return {};
  try {
    const Json j = Json::parse(readFileMaybeGz(p), p);
    const Json* st = j.find("status");
    return st && st->type() == Json::Type::String ? st->asString() : std::string();
  } catch (const UserError&) {
    return {};
  }
}

/// The run's folder: its config, the method's outputs, child.log, result.json.
std::string runDir(const std::string& out, const BatchRun& run) {
  return (fs::path(out) / "runs" / run.id).string();
}

/// The run process's own messages (the master's spawn writes them there).
std::string runLog(const std::string& out, const BatchRun& run) {
  return (fs::path(out) / "logs" / (run.id + ".log")).string();
}

/// A row naming the run, every measurement NaN.
ResultRow blankRow(const BatchRun& run) {
  ResultRow row;
  row.run_id = run.id;
  row.dataset = run.dataset;
  row.method = run.method;
  row.seed = run.seed;
  row.params = run.params;
  for (const auto& c : resultColumns()) row.values[c] = std::nan("");
  return row;
}

void writeResult(const std::string& run_dir, const ResultRow& row) {
  writeFileAtomic((fs::path(run_dir) / "result.json").string(), toJson(row).dump());
}

const BatchDataset& datasetOf(const Experiment& e, const BatchRun& run) {
  const BatchDataset* ds = nullptr;
  for (const auto& d : e.datasets)
    if (d.name == run.dataset) ds = &d;
  if (!ds) throw UserError(e.path + ": no dataset '" + run.dataset + "'");
  return *ds;
}

/// The overrides of the run's dataset config: for a simulated dataset, first those that make
/// it read this seed's simulated data (simulated here unless already there), then the run's
/// own, which may still replace any of these.
std::vector<std::string> runOverrides(const BatchDataset& ds, const BatchRun& run,
                                      const std::string& out) {
  std::vector<std::string> overrides;
  if (!ds.simulate.empty()) {
    const SimulationRun sim = prepareSimulatedData(ds, run.seed, out);
    const CompareSetup probe = loadCompareSetup(ds.config, run.overrides);
    const std::string grid = probe.rbpf.mrpt_section + "_occupancyGrid_00_creationOpts";
    overrides = simulatedDataOverrides(
        sim, Config::fromFile(ds.config).hasSection(grid) ? grid : std::string());
  }
  overrides.insert(overrides.end(), run.overrides.begin(), run.overrides.end());
  return overrides;
}

/// Runs the method on its config (run_dir/config.in.ini) as a child process writing into
/// run_dir, its messages in child.log, and records its wall time, CPU time and peak resident
/// memory. Throws if it did not end well.
void runMethod(const CompareSetup& c, const BatchRun& run, const std::string& run_dir,
               ResultRow& row) {
  const std::string cfg = (fs::path(run_dir) / "config.in.ini").string();
  writeFileAtomic(cfg, run.method == "dpslam" ? c.dpslam_ini : c.rbpf_ini);
  const std::string log = (fs::path(run_dir) / "child.log").string();
  if (StopSignals::received() != 0) throw UserError("before the run started");
  const ChildResult ch =
      runChild({selfExecutable(), run.method == "dpslam" ? "run" : "rbpf", cfg, "--out", run_dir},
               log, log, ChildSignals::kForward);
  row.values["process_wall_s"] = ch.wall_s;
  row.values["cpu_s"] = ch.cpu_s();
  row.values["peak_rss_mb"] = ch.max_rss_mb;
  if (!ch.ok()) throw UserError(ch.describe() + ": " + lastLine(log));
}

/// The method's own measurements, from its summary.json, which must say completed.
void readSummary(const std::string& run_dir, ResultRow& row) {
  const std::string sp = (fs::path(run_dir) / "summary.json").string();
  const Json s = Json::parse(readFileMaybeGz(sp), sp);
  const Json* done = s.find("completed");
  if (!done || done->type() != Json::Type::Bool || !done->asBool())
    throw UserError(sp + " does not say completed");
  row.values["filter_wall_s"] = s.numberAt("wall_time_s");
  row.values["time_per_step_s"] = s.numberAt("time_per_step_s");
  row.values["peak_vmhwm_mb"] = s.numberAt("peak_rss_mb");
  row.values["steps"] = s.numberAt("steps");
  row.values["particles"] = s.numberAt("particles");
  row.values["resolution_m"] = s.numberAt("resolution_m");
}

/// The range of the sensor the run reads (`sensor`: "sonar" or "laser", as resolved), the
/// longest over the log's steps; 0 for none.
double sensorRange(const Log& log, const std::string& sensor) {
  double range = 0;
  for (const LogStep& step : log.steps) {
    if (sensor == "sonar" && step.has_sonar) range = std::max(range, step.sonar.max_range_m);
    if (sensor == "laser" && step.has_laser) range = std::max(range, step.laser.max_range_m);
  }
  return range;
}

/// The errors of the run's trajectory and map against the ground truth, and of dead reckoning
/// on the same log from the same start: the baseline each error is put against (a ratio
/// below 1 beats it).
void evaluate(const CompareSetup& c, const std::string& run_dir, ResultRow& row) {
  const auto traj = readTum((fs::path(run_dir) / "trajectory.tum").string());
  RunSettings rs;
  const Log input = readCompareLog(c, rs);
  const RunMetrics m =
      evaluateRun(traj, c.gt, (fs::path(run_dir) / "map.png").string(),
                  (fs::path(run_dir) / "map.yaml").string(), sensorRange(input, rs.sensor));
  row.values["primary_error_m"] = m.primaryError();
  row.values["ate_rmse_m"] = m.ate_rmse_m;
  row.values["ate_mean_m"] = m.ate_mean_m;
  row.values["rpe_trans_rmse_m"] = m.rpe_trans_rmse_m;
  row.values["rel_trans_mean_m"] = m.rel_trans_mean_m;
  row.values["rel_rot_mean_deg"] = m.rel_rot_mean_deg;
  row.values["final_error_m"] = m.final_error_m;
  row.values["final_error_deg"] = m.final_error_deg;
  row.values["ate_aligned_rmse_m"] = m.ate_aligned_rmse_m;
  if (m.has_map_score) {
    row.values["map_agreement"] = m.map.agreement;
    row.values["map_precision"] = m.map.precision;
    row.values["map_recall"] = m.map.recall;
    row.values["map_wall_recovery"] = m.map.wall_recovery;
    row.values["map_free_outside"] = m.free_outside.share;
  }
  const RunMetrics odo = evaluateRun(deadReckoning(input, rs), c.gt);
  row.values["odometry_ate_rmse_m"] = odo.ate_rmse_m;
  row.values["odometry_ate_aligned_rmse_m"] = odo.ate_aligned_rmse_m;
  row.values["odometry_final_error_m"] = odo.final_error_m;
  row.values["ate_ratio"] = m.ate_rmse_m / odo.ate_rmse_m;
  row.values["ate_aligned_ratio"] = m.ate_aligned_rmse_m / odo.ate_aligned_rmse_m;
}

/// Does one run from scratch in out/runs/RUN_ID (whatever is there is not a finished run):
/// this seed's simulated data, the method, its measurements and errors. A failure is the
/// run's, recorded in its result.json with the others'.
ResultRow doRun(const Experiment& e, const BatchRun& run, const std::string& out) {
  const std::string run_dir = runDir(out, run);
  std::error_code ec;
  fs::remove_all(run_dir, ec);
  ensureDirectory(run_dir);
  ResultRow row = blankRow(run);
  try {
    const BatchDataset& ds = datasetOf(e, run);
    const CompareSetup c = loadCompareSetup(ds.config, runOverrides(ds, run, out), run_dir);
    requireLogFile(c.run);  // naming the dataset config's [input] log, not the run's copy
    runMethod(c, run, run_dir, row);
    readSummary(run_dir, row);
    evaluate(c, run_dir, row);
    row.status = "ok";
  } catch (const std::exception& ex) {
    row.status = "failed";
    row.error = ex.what();
  }
  // Stopped by a signal (forwarded to the method, which wrote what it completed): not a
  // failure of the run, which is run again when the batch is.
  if (const int sig = StopSignals::received(); sig != 0 && row.status != "ok") {
    row.status = "interrupted";
    row.error = std::string("interrupted by ") + StopSignals::name(sig) + ": " + row.error;
  }
  row.finished_at = nowIso();
  writeResult(run_dir, row);
  return row;
}

/// --run-one: does the run `id`; 0 if it ended ok, 1 if it failed, 128 + the signal if it was
/// interrupted.
int runOne(const Experiment& e, const std::vector<BatchRun>& runs, const std::string& id,
           const std::string& out, const std::string& experiment_arg) {
  const auto r =
      std::find_if(runs.begin(), runs.end(), [&](const BatchRun& x) { return x.id == id; });
  if (r == runs.end())
    throw UserError(experiment_arg + ": no run '" + id + "' (see dpslam batch --list)");
  const StopSignals signals;  // forwarded to the method's process
  const ResultRow row = doRun(e, *r, out);
  std::fprintf(stderr, "dpslam batch: %s: %s%s%s\n", r->id.c_str(), row.status.c_str(),
               row.error.empty() ? "" : ": ", row.error.c_str());
  if (row.status == "interrupted") return StopSignals::exitCode(StopSignals::received());
  return row.status == "ok" ? 0 : 1;
}

// ---- collect: results.csv, summary.md, plots ------------------------------------------

std::vector<ResultRow> readResults(const std::string& dir) {
  std::vector<ResultRow> rows;
  const fs::path runs = fs::path(dir) / "runs";
  std::error_code ec;
  if (fs::is_directory(runs, ec)) {
    for (const auto& ent : fs::directory_iterator(runs)) {
      const fs::path r = ent.path() / "result.json";
      if (!fs::is_regular_file(r, ec)) continue;  // not finished (or not started)
      const std::string text = readFileMaybeGz(r.string());
      rows.push_back(resultFromJson(Json::parse(text, r.string()), r.string()));
      // A result that says ok but has no complete summary is not to be trusted.
      if (rows.back().status == "ok" && runState(ent.path().string()) != RunState::Finished) {
        rows.back().status = "failed";
        rows.back().error = "incomplete run folder (no completed summary.json)";
      }
    }
  } else if (fs::is_regular_file(fs::path(dir) / "results.csv", ec)) {
    const std::string p = (fs::path(dir) / "results.csv").string();
    rows = parseResultsCsv(readFileMaybeGz(p), p);
  } else {
    throw UserError(dir + ": neither a runs/ folder nor a results.csv");
  }
  return rows;
}

int collect(const std::vector<std::string>& dirs) {
  std::vector<ResultRow> all;
  for (const auto& d : dirs) {
    auto r = readResults(d);
    all.insert(all.end(), r.begin(), r.end());
  }
  const auto merged = mergeResults(all);
  writeCollected(dirs.front(), merged);
  std::size_t ok = 0, interrupted = 0;
  for (const auto& r : merged) {
    ok += r.status == "ok";
    interrupted += r.status == "interrupted";
  }
  const std::string stopped =
      interrupted ? ", " + std::to_string(interrupted) + " interrupted" : std::string();
  std::fprintf(
      stderr, "dpslam batch: %zu runs (%zu ok, %zu failed%s) -> %s/results.csv, summary.md\n",
      merged.size(), ok, merged.size() - ok - interrupted, stopped.c_str(), dirs.front().c_str());
  return 0;
}

// ---- the master ------------------------------------------------------------------------

/// The batch's output folder, absolute: --out, else the experiment's [batch] dir.
std::string outputFolder(const BatchArgs& a, const Experiment& e) {
  const std::string out = a.out.empty() ? e.out_dir : a.out;
  return fs::absolute(out).lexically_normal().string();
}

/// Every dataset's config must be valid as it stands, before anything runs, and every swept
/// key must be one the method's config knows (a misspelled key is the experiment's error; a
/// value that makes a run fail is that run's, recorded with it).
void checkExperiment(const Experiment& e, const std::string& experiment_arg) {
  for (const auto& d : e.datasets) {
    loadCompareSetup(d.config, d.overrides);
    for (const auto& p : e.params)
      for (const auto& [method, key] : p.key_for_method) {
        if (std::find(e.methods.begin(), e.methods.end(), method) == e.methods.end()) continue;
        std::vector<std::string> o = d.overrides;
        o.push_back(key + "=" + p.values.front());
        try {
          loadCompareSetup(d.config, o);
        } catch (const UserError& err) {
          const std::string w = err.what();
          if (w.find(": unknown key") != std::string::npos)
            throw UserError(experiment_arg + " [param." + p.name + "] " + method + ": " + w);
        }
      }
  }
}

/// The runs still to do (in the experiment's order) and how many are finished already.
struct RunsToDo {
  std::vector<const BatchRun*> pending;
  std::size_t finished = 0;
};

RunsToDo runsToDo(const std::vector<BatchRun>& runs, const std::string& out) {
  RunsToDo todo;
  for (const auto& r : runs)
    if (runState(runDir(out, r)) == RunState::Finished)
      ++todo.finished;
    else
      todo.pending.push_back(&r);
  return todo;
}

/// --list: each run and its state.
int listRuns(const std::vector<BatchRun>& runs, const std::string& out) {
  for (const auto& r : runs) {
    const RunState st = runState(runDir(out, r));
    std::printf("%-8s %s\n",
                st == RunState::Finished ? "done"
                : st == RunState::Failed ? "failed"
                                         : "todo",
                r.id.c_str());
  }
  return 0;
}

std::string runCommandLine(const Experiment& e, const std::string& out_abs, const BatchRun& r) {
  return "cd " + shellQuote(fs::current_path().string()) + " && " + shellQuote(selfExecutable()) +
         " batch " + shellQuote(e.path) + " --out " + shellQuote(out_abs) + " --run-one " +
         shellQuote(r.id);
}

/// --emit-jobs FILE: one shell command per pending run.
void writeJobList(const std::string& file, const Experiment& e, const std::string& out,
                  const std::vector<const BatchRun*>& pending) {
  std::string lines;
  for (const BatchRun* r : pending) lines += runCommandLine(e, out, *r) + "\n";
  writeFileAtomic(file, lines);
  std::fprintf(stderr,
               "dpslam batch: %zu commands in %s (e.g. parallel --sshloginfile HOSTS < %s), "
               "then: dpslam batch --collect %s\n",
               pending.size(), file.c_str(), file.c_str(), out.c_str());
}

/// --emit-slurm FILE: a Slurm job-array script of the same commands, executable.
void writeSlurmArray(const std::string& file, const Experiment& e, const std::string& out,
                     const std::vector<const BatchRun*>& pending) {
  if (pending.empty()) throw UserError("every run is finished: no Slurm array to write");
  std::string s = "#!/bin/bash\n# dpslam batch " + e.path + ": " + std::to_string(pending.size()) +
                  " runs as a Slurm job array. Submit: sbatch " + file +
                  "\n# then merge: dpslam batch --collect " + out +
                  "\n#SBATCH --job-name=dpslam-batch\n#SBATCH --array=0-" +
                  std::to_string(pending.size() - 1) +
                  "\n#SBATCH --cpus-per-task=1\n#SBATCH --output=" + out +
                  "/logs/slurm-%A_%a.log\nset -euo pipefail\ncmds=(\n";
  for (const BatchRun* r : pending) s += "  " + shellQuote(runCommandLine(e, out, *r)) + "\n";
  s += ")\nmkdir -p " + shellQuote(out + "/logs") + "\nbash -c \"${cmds[$SLURM_ARRAY_TASK_ID]}\"\n";
  writeFileAtomic(file, s);
  fs::permissions(file, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
  std::fprintf(stderr, "dpslam batch: Slurm array of %zu runs in %s\n", pending.size(),
               file.c_str());
}

/// --emit-jobs / --emit-slurm: the commands of the pending runs, for a cluster; runs nothing.
int emitCommands(const BatchArgs& a, const Experiment& e, const std::string& out,
                 const std::vector<const BatchRun*>& pending) {
  if (!a.emit_jobs.empty()) writeJobList(a.emit_jobs, e, out, pending);
  if (!a.emit_slurm.empty()) writeSlurmArray(a.emit_slurm, e, out, pending);
  return 0;
}

/// Runs at once: --jobs, else [batch] jobs, else the number of cores.
long jobCount(const BatchArgs& a, const Experiment& e) {
  return a.jobs > 0   ? a.jobs
         : e.jobs > 0 ? e.jobs
                      : static_cast<long>(std::max(1u, std::thread::hardware_concurrency()));
}

class BatchProgress {
 public:
  BatchProgress(std::size_t total, std::size_t skipped)
      : total_(total),
        done_(skipped),
        skipped0_(skipped),
        tty_(::isatty(2)),
        start_(std::chrono::steady_clock::now()) {}
  void update(std::size_t running, std::size_t failed, const std::string& last) {
    const double el =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const std::size_t fresh = done_ - skipped0_;
    const double eta = fresh ? el / fresh * static_cast<double>(total_ - done_) : 0;
    const int width = 30;
    const int fill = total_ ? static_cast<int>(width * done_ / total_) : width;
    if (tty_)
      std::fprintf(stderr, "\r[%.*s%*s] %zu/%zu runs, %zu failed, %zu running, ETA %.0f s   ", fill,
                   "##############################", width - fill, "", done_, total_, failed,
                   running, eta);
    else if (!last.empty())
      std::fprintf(stderr,
                   "dpslam batch: %zu/%zu runs done (%zu failed, %zu running), ETA %.0f s: %s\n",
                   done_, total_, failed, running, eta, last.c_str());
  }
  void finishOne() { ++done_; }
  void end() {
    if (tty_) std::fputc('\n', stderr);
  }

 private:
  std::size_t total_, done_, skipped0_;
  bool tty_;
  std::chrono::steady_clock::time_point start_;
};

/// What became of the runs the master started.
struct BatchTally {
  std::size_t started = 0, failed = 0, interrupted = 0;
};

/// The folders of the runs and of their logs, and the line saying what is to come.
void announceBatch(std::size_t total, const RunsToDo& todo, long jobs, const std::string& out) {
  ensureDirectory((fs::path(out) / "runs").string());
  ensureDirectory((fs::path(out) / "logs").string());
  std::fprintf(stderr,
               "dpslam batch: %zu runs (%zu finished before, %zu to run), %ld at a time -> %s\n",
               total, todo.finished, todo.pending.size(), jobs, out.c_str());
}

/// Starts `dpslam batch --run-one` of `r` in its own process (its messages in its log).
pid_t spawnRun(const std::string& self, const Experiment& e, const std::string& out,
               const BatchRun& r) {
  const std::string log = runLog(out, r);
  std::error_code ec;
  fs::remove(log, ec);
  return spawnChild({self, "batch", e.path, "--out", out, "--run-one", r.id}, log, log,
                    ChildSignals::kForward);
}

/// The state of `r` once its run process `cr` ended. A process that died before recording a
/// result is recorded here, as failed, or as interrupted if the batch was told to stop (the
/// signal may have ended it first).
RunState settleRun(const std::string& out, const BatchRun& r, const ChildResult& cr) {
  const std::string run_dir = runDir(out, r);
  RunState st = runState(run_dir);
  const int sig = StopSignals::received();
  if (st == RunState::NotDone && resultStatus(run_dir) != "interrupted") {
    ResultRow row = blankRow(r);
    row.status = sig != 0 ? "interrupted" : "failed";
    row.error = (sig != 0 ? std::string("interrupted by ") + StopSignals::name(sig) + ": " : "") +
                "run process " + cr.describe() + ": " + lastLine(runLog(out, r));
    row.finished_at = nowIso();
    ensureDirectory(run_dir);
    writeResult(run_dir, row);
    if (sig == 0) st = RunState::Failed;
  }
  return st;
}

const char* outcomeWord(RunState st) {
  return st == RunState::Failed ? " FAILED" : st == RunState::NotDone ? " interrupted" : " ok";
}

/// Runs the pending runs, `jobs` at a time, each in its own process, with a progress bar,
/// until each has ended; after a stop signal (which the processes get too) no run starts, and
/// the running ones are waited for.
BatchTally runPending(const Experiment& e, const std::string& out, const RunsToDo& todo,
                      std::size_t total, long jobs) {
  const std::string self = selfExecutable();
  BatchProgress progress(total, todo.finished);
  std::map<pid_t, const BatchRun*> running;
  BatchTally t;
  const auto may_start = [&] {
    return t.started < todo.pending.size() && StopSignals::received() == 0;
  };
  progress.update(0, 0, "");
  while (may_start() || !running.empty()) {
    while (may_start() && static_cast<long>(running.size()) < jobs) {
      const BatchRun* r = todo.pending[t.started++];
      running[spawnRun(self, e, out, *r)] = r;
    }
    if (running.empty()) break;
    ChildResult cr;
    const pid_t pid = waitChild(-1, cr);
    if (pid < 0) break;
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const BatchRun* r = it->second;
    running.erase(it);
    const RunState st = settleRun(out, *r, cr);
    t.failed += st == RunState::Failed;
    t.interrupted += st == RunState::NotDone;
    if (st != RunState::NotDone) progress.finishOne();
    progress.update(running.size(), t.failed, r->id + outcomeWord(st));
  }
  progress.end();
  return t;
}

/// The batch's last line and exit code: 128 + the signal if it was stopped, 1 if a run failed.
int reportEnd(const BatchTally& t, std::size_t pending, const std::string& out) {
  if (const int sig = StopSignals::received()) {
    std::fprintf(stderr,
                 "dpslam batch: interrupted by %s: %zu runs interrupted, %zu not started, %zu "
                 "failed; no run is left running; run the batch again to resume (see "
                 "%s/summary.md)\n",
                 StopSignals::name(sig), t.interrupted, pending - t.started, t.failed, out.c_str());
    return StopSignals::exitCode(sig);
  }
  if (t.failed) {
    std::fprintf(stderr, "dpslam batch: %zu of %zu runs failed (see %s/summary.md)\n", t.failed,
                 pending, out.c_str());
    return 1;
  }
  return 0;
}

}  // namespace

int batchCommand(const Args& args) {
  const BatchArgs a = parseArgs(args);
  if (!a.collect.empty()) return collect(a.collect);
  const Experiment e = loadExperiment(a.experiment);
  const std::string out = outputFolder(a, e);
  const std::vector<BatchRun> runs = expandRuns(e);
  if (!a.run_one.empty()) return runOne(e, runs, a.run_one, out, a.experiment);
  checkExperiment(e, a.experiment);
  const RunsToDo todo = runsToDo(runs, out);
  if (a.list) return listRuns(runs, out);
  if (!a.emit_jobs.empty() || !a.emit_slurm.empty()) return emitCommands(a, e, out, todo.pending);
  const long jobs = jobCount(a, e);
  announceBatch(runs.size(), todo, jobs, out);
  // A stop signal is forwarded to the running runs (their own process groups: each gets it
  // once), no run starts after it, and the batch waits for every run before it writes and ends.
  const StopSignals signals;
  const BatchTally tally = runPending(e, out, todo, runs.size(), jobs);
  collect({out});
  return reportEnd(tally, todo.pending.size(), out);
}

}  // namespace dpslam
