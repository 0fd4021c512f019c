// dpslam compare CONFIG.ini [--set SECTION.key=value]... [--out DIR]
//
// Runs DP-SLAM and MRPT's stock RBPF-SLAM on the same log, one after the other, each in its own
// child process (this executable re-executed as `dpslam run` / `dpslam rbpf`), scores both with
// the same metrics against the same ground truth and writes report.md and report.html.

#include "app/ChildProcess.h"
#include "app/CommandArgs.h"
#include "app/CommandMain.h"
#include "app/Commands.h"
#include "app/CompareReport.h"
#include "app/CompareSetup.h"
#include "app/Config.h"
#include "app/EvalIO.h"
#include "app/Evaluation.h"
#include "app/FileUtil.h"
#include "app/Json.h"
#include "app/LogReader.h"
#include "app/Signals.h"
#include "app/TrajectoryIO.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <filesystem>

namespace dpslam {
namespace fs = std::filesystem;

namespace {

const char* kCompareHelp =
    R"(usage: dpslam compare CONFIG.ini [--set SECTION.key=value]... [--out DIR]

Runs DP-SLAM and MRPT's stock RBPF-SLAM (mrpt::slam::CMetricMapBuilderRBPF) on the same
log, read by the same reader, one after the other, each in its own child process (this
program re-executed as 'dpslam run' and 'dpslam rbpf'), so each method's wall time, CPU time
and peak resident memory are its own (measured by the kernel: wait4's rusage). Both results
are scored with the same metrics against the same ground truth. Writes in DIR:
  report.md, report.html   side-by-side table, maps over the ground truth, error over time,
                           how it was measured, the configs used
  compare.json             every number of the report
  maps.png                 both maps side by side over the ground-truth map and path
  error_over_time.png      translation error of both (and of odometry) against time
  dpslam/, rbpf/           each method's full output (trajectories, maps, summary.json,
                           stats.csv, config.in.ini = the child's config, config.ini = its
                           effective config)
DIR is written under a temporary name and renamed when complete: a failed comparison leaves
no half-written folder (an existing DIR is replaced only on success). SIGINT, SIGTERM or SIGHUP,
sent to compare alone or to its process group, is forwarded once to the running method, which
stops; compare waits for it, runs nothing more, writes nothing and exits with 128 + signal.

CONFIG.ini is a 'dpslam run' config plus these sections (see config/compare-track.ini and
config/compare-malaga.ini, which document every key):
  [input] [filter] [motion] [sensor] [output]
            as for 'dpslam run'; [input] is shared by both methods, except
            scan_matching, which refines DP-SLAM's odometry only (MRPT gets the log's
            own odometry; its PF_algorithm decides any scan matching) ([output] dir is
            ignored: DP-SLAM writes to DIR/dpslam)
  [rbpf]    MRPT's side: mrpt_section (MappingApplication) names the MRPT rbpf-slam
            section, which with its '<section>_*' sections is handed to MRPT's own loader
            unchanged (paste your rbpf-slam config); or mrpt_config = FILE for a separate
            MRPT INI (keys of such sections here then override the file's, e.g.
            --set MappingApplication.sampleSize=40); motion_section (motion) names a
            section with the odometry model of MRPT's actions (model = mrpt_gaussian |
            thrun and their parameters);
            seed and initial_pose default to [filter]'s; split_sonar (true): one
            CObservationRange per sonar; progress
  [groundtruth]
            trajectory = TUM or MRPT 't x y phi' file, relations = Kuemmerle
            relations file, final_pose = 'x_m y_m theta_rad' (reference pose at
            the end of the log), map = PNG with
            map_resolution_m and map_origin_m 'x y' (lower-left corner); tolerance_s
            (0.01), relations_tolerance_s (0.001), max_relation_dt_s, rpe_delta_s (1)
  [compare] dir (out/<config name>), title
Relative paths are relative to CONFIG.ini's folder.

options:
  --set SECTION.key=value  override one config value (repeatable), e.g.
                           --set input.max_steps=200 --set filter.particles=30
                           --set MappingApplication.sampleSize=30
  --out DIR                output folder (overrides [compare] dir)
  --help                   this text
)";

// Removes a folder tree; errors are ignored (best effort cleanup).
void removeTree(const std::string& p) {
  std::error_code ec;
  fs::remove_all(p, ec);
}

/// Removes the hidden work folders `.NAME.partial-PID` beside `final_path` that a compare
/// ended by a second signal left behind: those whose process no longer exists.
void removeStalePartials(const fs::path& final_path) {
  const std::string prefix = "." + final_path.filename().string() + ".partial-";
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(final_path.parent_path(), ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string pid = name.substr(prefix.size());
    if (pid.empty() || pid.size() > 9 || pid.find_first_not_of("0123456789") != std::string::npos)
      continue;
    const pid_t p = static_cast<pid_t>(std::stol(pid));
    if (p > 0 && ::kill(p, 0) != 0 && errno == ESRCH) removeTree(e.path().string());
  }
}

}  // namespace

int compareCommand(const Args& args) {
  const ConfigCommandArgs a = parseConfigCommandArgs(args, "compare", kCompareHelp);
  // Validate everything before any run: both halves, MRPT's sections, the ground truth.
  const CompareSetup probe = loadCompareSetup(a.config, a.overrides);
  const std::string final_dir = a.out.empty() ? probe.out_dir : a.out;
  const CompareSetup c = loadCompareSetup(a.config, a.overrides, final_dir);
  requireLogFile(c.run);  // before any child runs, naming this config's [input] log
  const fs::path final_path = fs::absolute(final_dir).lexically_normal();
  const std::string work = (final_path.parent_path() / ("." + final_path.filename().string() +
                                                        ".partial-" + std::to_string(::getpid())))
                               .string();
  ensureDirectory(final_path.parent_path().string());
  // A stop signal, whether sent to compare alone or to its process group, is forwarded once to
  // the running child (in a process group of its own, ChildSignals::kForward), which stops as
  // its command does; compare waits for it, starts nothing more and leaves no output. A second
  // signal ends compare and its child at once (the hidden partial folder then remains, and the
  // next compare to the same folder removes it).
  const StopSignals signals;
  removeStalePartials(final_path);
  removeTree(work);
  ensureDirectory(work);
  // Once a stop signal was received: the child has been waited for; nothing is kept.
  const auto interrupted = [&](const std::string& during) {
    removeTree(work);
    const int sig = StopSignals::received();
    std::fprintf(stderr,
                 "dpslam compare: interrupted by %s %s (no child process is left running); "
                 "nothing was written to %s\n",
                 StopSignals::name(sig), during.c_str(), final_dir.c_str());
    return StopSignals::exitCode(sig);
  };
  try {
    const std::string self = selfExecutable();
    // What each program holds before doing anything (shared libraries mapped): the floor of
    // its method's peak below. MRPT's RBPF runs in the helper dpslam-rbpf (mrpt-slam).
    const ChildResult idle = runChild({self, "--help"}, "/dev/null", "", ChildSignals::kForward);
    const ChildResult idle_rbpf = runChild({helperProgramPath("dpslam-rbpf"), "--help"},
                                           "/dev/null", "", ChildSignals::kForward);
    if (StopSignals::received()) return interrupted("before any method ran");
    std::vector<MethodResult> results(2);
    results[0].key = "dpslam";
    results[0].name = "DP-SLAM";
    results[0].config_in = c.dpslam_ini;
    results[1].key = "rbpf";
    results[1].name = "MRPT RBPF";
    results[1].config_in = c.rbpf_ini;
    results[0].idle_rss_mb = idle.max_rss_mb;
    results[1].idle_rss_mb = idle_rbpf.max_rss_mb;
    for (auto& m : results) {
      const std::string dir = (fs::path(work) / m.key).string();
      ensureDirectory(dir);
      const std::string cfg_path = (fs::path(dir) / "config.in.ini").string();
      writeFileAtomic(cfg_path, m.config_in);
      std::fprintf(stderr, "dpslam compare: running %s in a child process ...\n", m.name.c_str());
      if (StopSignals::received()) return interrupted("before " + m.name + " ran");
      m.child = runChild({self, m.key == "dpslam" ? "run" : "rbpf", cfg_path, "--out", dir}, "", "",
                         ChildSignals::kForward);
      if (StopSignals::received()) return interrupted("while " + m.name + " ran");
      if (!m.child.ok())
        throw UserError(m.name + " failed (" + m.child.describe() +
                        "; its message is above); nothing was written to " + final_dir);
      m.summary = Json::parse(readFileMaybeGz((fs::path(dir) / "summary.json").string()),
                              dir + "/summary.json");
      const Json* done = m.summary.find("completed");
      if (!done || done->type() != Json::Type::Bool || !done->asBool())
        throw UserError(m.name + ": " + dir + "/summary.json does not say completed");
      m.traj = readTum((fs::path(dir) / "trajectory.tum").string());
      const std::string png = (fs::path(dir) / "map.png").string();
      const std::string yaml = (fs::path(dir) / "map.yaml").string();
      m.metrics = evaluateRun(m.traj, c.gt, png, yaml);
      const MapPlacement mp = readMapYaml(yaml);
      m.map = readOccupancyPng(png, mp.resolution_m, mp.origin_x_m, mp.origin_y_m);
      m.config_eff = readFileMaybeGz((fs::path(dir) / "config.ini").string());
    }

    // The same log as both children read, for the odometry baseline and the report. Read only
    // now: a child's ru_maxrss also counts the parent's pages it shares between fork and exec,
    // so the parent stays lean while the children run.
    RunSettings rs;
    const Log log = readCompareLog(c, rs);

    // Odometry alone (dead reckoning from the same start pose): the baseline to beat.
    const std::vector<StampedPose> odom = deadReckoning(log, rs);
    const RunMetrics odom_m = evaluateRun(odom, c.gt);

    // ---- pictures ------------------------------------------------------------------------
    const CompareResults report{
        c, a.config, log, rs, results, idle.max_rss_mb, idle_rbpf.max_rss_mb, odom_m};
    writeCompareReport(report, work);

    // Complete: put it in place (replacing an older comparison only now), unless told to stop.
    if (StopSignals::received()) return interrupted("while the report was written");
    const std::string old = work + ".old";
    std::error_code ec;
    if (fs::exists(final_path, ec)) {
      fs::rename(final_path, old, ec);
      if (ec) throw UserError(final_path.string() + ": cannot replace: " + ec.message());
    }
    fs::rename(work, final_path, ec);
    if (ec) throw UserError(final_path.string() + ": cannot rename " + work + ": " + ec.message());
    removeTree(old);

    printCompareSummary(report);
    std::fprintf(stderr, "dpslam compare: report in %s/report.html\n", final_path.c_str());
    return 0;
  } catch (...) {
    removeTree(work);
    throw;
  }
}

}  // namespace dpslam
