// dpslam compare CONFIG.ini [--set SECTION.key=value]... [--out DIR]
//
// Runs DP-SLAM and MRPT's stock RBPF-SLAM on the same log, one after the other, each in its own
// child process (this executable re-executed as `dpslam run` / `dpslam rbpf`), scores both with
// the same metrics against the same ground truth and writes report.md and report.html.

#include "app/ChildProcess.h"
#include "app/CommandArgs.h"
#include "app/CommandMain.h"
#include "app/Commands.h"
#include "app/CompareSetup.h"
#include "app/Config.h"
#include "app/EvalIO.h"
#include "app/Evaluation.h"
#include "app/FileUtil.h"
#include "app/Json.h"
#include "app/LogReader.h"
#include "app/MapCompose.h"
#include "app/Plot.h"
#include "app/Report.h"
#include "app/Signals.h"
#include "app/TrajectoryIO.h"

#include <opencv2/imgcodecs.hpp>

#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <optional>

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

std::string num(double v, const char* f = "%.3f") {
  if (!std::isfinite(v)) return "n/a";
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

struct MethodResult {
  std::string key, name;
  ChildResult child;
  double idle_rss_mb = 0;  // its program's peak doing nothing (`--help`): the shared libraries
  double rssAboveIdleMb() const { return child.max_rss_mb - idle_rss_mb; }
  Json summary;
  RunMetrics metrics;
  std::vector<StampedPose> traj;
  OccupancyImage map;
  std::string config_in, config_eff;
};

double summaryNumber(const Json& j, const char* key) {
  const Json* v = j.find(key);
  return v && (v->type() == Json::Type::Int || v->type() == Json::Type::UInt ||
               v->type() == Json::Type::Double)
             ? v->asDouble()
             : std::nan("");
}

std::string summaryString(const Json& j, const char* key) {
  const Json* v = j.find(key);
  return v && v->type() == Json::Type::String ? v->asString() : std::string();
}

// Removes a folder tree; errors are ignored (best effort cleanup).
void removeTree(const std::string& p) {
  std::error_code ec;
  fs::remove_all(p, ec);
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
  // signal ends compare and its child at once (the hidden partial folder may then remain).
  const StopSignals signals;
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
    std::optional<OccupancyImage> gt_map;
    if (!c.gt.map.empty())
      gt_map = readOccupancyPng(c.gt.map, c.gt.map_resolution_m, c.gt.map_origin_x_m,
                                c.gt.map_origin_y_m);
    std::vector<dpmap::Pose2> gt_path;
    if (!c.gt.trajectory.empty()) {
      const auto g = readTrajectoryFile(c.gt.trajectory).poses;
      const double t_end = log.steps.back().timestamp_s + c.gt.tolerance_s;
      for (const auto& p : g)
        if (p.t_s <= t_end) gt_path.push_back(p.pose);
    }
    std::optional<dpmap::Pose2> gt_final;
    if (c.gt.has_final_pose) gt_final = c.gt.final_pose;
    std::vector<MapPanel> panels;
    for (std::size_t k = 0; k < results.size(); ++k) {
      MapPanel p;
      p.title = results[k].name;
      p.map = results[k].map;
      for (const auto& s : results[k].traj) p.path.push_back(s.pose);
      p.color = seriesColor(k);
      panels.push_back(std::move(p));
    }
    {
      const cv::Mat img = composeMaps(panels, gt_map ? &*gt_map : nullptr, gt_path, gt_final);
      std::vector<uchar> buf;
      cv::imencode(".png", img, buf);
      writeFileAtomic((fs::path(work) / "maps.png").string(), std::string(buf.begin(), buf.end()));
    }
    const bool have_error_plot = !c.gt.trajectory.empty();
    if (have_error_plot) {
      PlotSpec ps;
      ps.title = "Translation error against the ground-truth trajectory";
      ps.x_label = "time since the first step [s]";
      ps.y_label = "error [m]";
      for (std::size_t k = 0; k < results.size(); ++k)
        ps.series.push_back({results[k].name, results[k].metrics.error_t_s,
                             results[k].metrics.error_m, seriesColor(k)});
      ps.series.push_back({"odometry", odom_m.error_t_s, odom_m.error_m, seriesColor(6)});
      writePlotPng((fs::path(work) / "error_over_time.png").string(), ps);
    }

    // ---- the report ----------------------------------------------------------------------
    Report rep("dpslam compare: " + c.title);
    const bool sonar = rs.sensor == "sonar";
    {
      char when[64];
      const std::time_t now = std::time(nullptr);
      std::strftime(when, sizeof when, "%Y-%m-%d %H:%M:%S UTC", std::gmtime(&now));
      rep.paragraph("Config `" + a.config + "`, run " + when + ". Log `" + c.run.log_path + "` (" +
                    log.format + ", " + std::to_string(log.steps.size()) + " steps, " + rs.sensor +
                    "). Both methods read it through the same reader (`readLog`) " +
                    "and start from the same pose in the same frame.");
    }
    if (sonar)
      rep.paragraph(
          std::string("Sonar: MRPT's `COccupancyGridMap2D` inserts a multi-sonar "
                      "`CObservationRange` along the pose of its first sonar only, so MRPT was "
                      "given ") +
          (c.rbpf.split_sonar ? "one `CObservationRange` per sonar (each with its own sensor pose)"
                              : "the whole ring as ONE `CObservationRange` ([rbpf] split_sonar = "
                                "false: MRPT's map then uses the first sonar only)") +
          "; sonars without an echo are left out of MRPT's sensory frames (MRPT's grid ignores "
          "a 0 range on insertion, and its likelihood field would read it as a point at the "
          "sensor). DP-SLAM uses them as no-return beams.");

    const auto& d = results[0];
    const auto& r = results[1];
    const auto row = [&](const std::string& name, auto fn) {
      return std::vector<std::string>{name, fn(d), fn(r)};
    };
    std::vector<std::vector<std::string>> t;
    t.push_back({"", d.name, r.name, "odometry"});
    const auto add3 = [&](const std::string& name, auto fn, const std::string& odo) {
      auto v = row(name, fn);
      v.push_back(odo);
      t.push_back(v);
    };
    const std::string gt_kind = RunMetrics::primaryErrorName(c.gt);
    if (!c.gt.trajectory.empty()) {
      add3(
          "ATE RMSE [m]", [](const MethodResult& m) { return num(m.metrics.ate_rmse_m); },
          num(odom_m.ate_rmse_m));
      add3(
          "ATE mean / max [m]",
          [](const MethodResult& m) {
            return num(m.metrics.ate_mean_m) + " / " + num(m.metrics.ate_max_m);
          },
          num(odom_m.ate_mean_m) + " / " + num(odom_m.ate_max_m));
      add3(
          "ATE RMSE after SE(2) alignment [m]",
          [](const MethodResult& m) { return num(m.metrics.ate_aligned_rmse_m); },
          num(odom_m.ate_aligned_rmse_m));
      add3(
          "ATE rotation RMSE [deg]",
          [](const MethodResult& m) { return num(m.metrics.ate_rot_rmse_deg, "%.2f"); },
          num(odom_m.ate_rot_rmse_deg, "%.2f"));
      add3(
          "RPE (" + num(c.gt.rpe_delta_s, "%g") + " s) RMSE [m]",
          [](const MethodResult& m) { return num(m.metrics.rpe_trans_rmse_m); },
          num(odom_m.rpe_trans_rmse_m));
    }
    if (!c.gt.relations.empty())
      add3(
          "relations: translation mean ± std [m]",
          [](const MethodResult& m) {
            return num(m.metrics.rel_trans_mean_m) + " ± " + num(m.metrics.rel_trans_std_m);
          },
          num(odom_m.rel_trans_mean_m) + " ± " + num(odom_m.rel_trans_std_m));
    if (std::isfinite(d.metrics.final_error_m))
      add3(
          std::string("final pose error [m / deg]") +
              (c.gt.has_final_pose ? " (vs [groundtruth] final_pose)" : ""),
          [](const MethodResult& m) {
            return num(m.metrics.final_error_m) + " / " + num(m.metrics.final_error_deg, "%.1f");
          },
          num(odom_m.final_error_m) + " / " + num(odom_m.final_error_deg, "%.1f"));
    if (d.metrics.has_map_score)
      add3(
          "map vs ground truth: agreement / occupied precision / recall / walls recovered / "
          "free outside the walls",
          [](const MethodResult& m) {
            return num(m.metrics.map.agreement, "%.2f") + " / " +
                   num(m.metrics.map.precision, "%.2f") + " / " +
                   num(m.metrics.map.recall, "%.2f") + " / " +
                   num(m.metrics.map.wall_recovery, "%.2f") + " / " +
                   num(m.metrics.free_outside.share, "%.2f");
          },
          "");
    add3(
        "process wall time [s] (parent's clock)",
        [](const MethodResult& m) { return num(m.child.wall_s, "%.2f"); }, "");
    add3(
        "filter wall time [s] (in the child, log read excluded)",
        [](const MethodResult& m) { return num(summaryNumber(m.summary, "wall_time_s"), "%.2f"); },
        "");
    add3(
        "CPU time [s] (rusage user + sys)",
        [](const MethodResult& m) { return num(m.child.cpu_s(), "%.2f"); }, "");
    add3(
        "time per step [ms]",
        [](const MethodResult& m) {
          return num(1000 * summaryNumber(m.summary, "time_per_step_s"), "%.2f");
        },
        "");
    add3(
        "peak resident memory [MiB] (rusage ru_maxrss)",
        [](const MethodResult& m) { return num(m.child.max_rss_mb, "%.1f"); }, "");
    add3(
        "peak resident memory above its program's idle peak [MiB]",
        [](const MethodResult& m) { return num(m.rssAboveIdleMb(), "%.1f"); }, "");
    add3(
        "peak resident memory [MiB] (child's VmHWM)",
        [](const MethodResult& m) { return num(summaryNumber(m.summary, "peak_rss_mb"), "%.1f"); },
        "");
    add3(
        "particles",
        [](const MethodResult& m) { return num(summaryNumber(m.summary, "particles"), "%.0f"); },
        "");
    add3(
        "map resolution [m]",
        [](const MethodResult& m) { return num(summaryNumber(m.summary, "resolution_m"), "%.4g"); },
        "");
    add3(
        "steps",
        [](const MethodResult& m) { return num(summaryNumber(m.summary, "steps"), "%.0f"); },
        std::to_string(log.steps.size()));
    t.push_back({"model",
                 summaryString(d.summary, "sensor_model") + " sensor model, " +
                     num(summaryNumber(d.summary, "filter_steps"), "%.0f") + " filter updates",
                 summaryString(r.summary, "pf_algorithm") + ", " +
                     num(summaryNumber(r.summary, "filter_updates"), "%.0f") + " filter updates",
                 "dead reckoning"});
    rep.heading("Results");
    rep.table(t);
    rep.paragraph("Headline error: " + gt_kind +
                  ". Trajectories are each method's final estimate " +
                  "(`trajectory.tum`, one pose per log step, with the input's timestamps).");
    rep.heading("Maps");
    rep.paragraph(
        "Each method's final map at the same scale in the same world frame: free white, unknown "
        "grey, occupied black" +
        std::string(gt_map ? ", ground-truth walls blended in blue" : "") +
        (gt_path.empty() ? "" : ", ground-truth path green") +
        (gt_final ? ", reference final pose a green cross" : "") +
        "; the method's path in colour.");
    rep.image("maps.png", "maps of both methods over the ground truth");
    if (d.metrics.has_map_score)
      rep.paragraph(
          "Map scores read each method's `map.png` as `dpslam eval --map` does: a cell is "
          "occupied where P(occupied) > 0.61 (grey < 100), free where P(occupied) < 0.22 (grey "
          "> 200), unknown in between; every ground-truth cell is compared with the estimated "
          "cell at its centre. Free outside the walls: the share of the map's free cells that "
          "lie in a wall, outside the ground-truth map, or in free space not connected to the "
          "robot's start.");
    rep.heading("Error over time");
    if (have_error_plot)
      rep.image("error_over_time.png", "translation error against time");
    else
      rep.paragraph(
          "No ground-truth trajectory ([groundtruth] trajectory): no error-over-time plot; the "
          "table gives the errors the ground truth allows.");
    rep.heading("How it was measured");
    rep.bullets({
        "Each method ran in its own child process, one after the other: this program "
        "re-executed (`/proc/self/exe`) as `dpslam run DIR/dpslam/config.in.ini` and `dpslam rbpf "
        "DIR/rbpf/config.in.ini`. Peak memory and CPU time are the kernel's accounting of that "
        "child alone (`wait4` rusage: `ru_maxrss`, `ru_utime + ru_stime`); the child's own "
        "`VmHWM` is shown as a cross-check.",
        "`ru_maxrss` also counts, for the instant between `fork` and `exec`, the pages the "
        "child shares with this (lean) parent; an idle dpslam process (`dpslam --help`) peaks at " +
            num(idle.max_rss_mb, "%.1f") +
            " MiB here (shared libraries: MRPT, OpenCV, OctoMap), a floor included in DP-SLAM's "
            "peak; MRPT's RBPF runs in the helper program `dpslam-rbpf` (which `dpslam rbpf` "
            "executes), whose idle peak, with mrpt-slam's libraries, is " +
            num(idle_rbpf.max_rss_mb, "%.1f") +
            " MiB. \"Above its program's idle peak\" subtracts that floor: what the method's "
            "own data took.",
        "Process wall time includes reading the log and writing the outputs; filter wall time "
        "and time per step are measured inside the child around the filter loop.",
        "DP-SLAM: the whole map of every particle, stored through the ancestry tree; MRPT RBPF: "
        "`CMetricMapBuilderRBPF` configured by MRPT's own loader from the [" +
            c.rbpf.mrpt_section +
            "] sections (each particle owns a full map). MRPT's actions are built with "
            "`CActionRobotMovement2D::computeFromOdometry` (" +
            c.rbpf.motion_model + " model from [" + c.rbpf.motion_section + "]).",
        "Plots: OpenCV's plot module (`cv::plot::Plot2d`) draws the curves, grid and axes; it "
        "writes no tick values, so the grid lines' values, titles and legend are added with "
        "`cv::putText`.",
        "Odometry: the log's odometry composed from the same start pose (no correction).",
    });
    rep.heading("Configs used");
    rep.paragraph("The compare config `" + a.config + "` was split into one config per method:");
    for (const auto& m : results) {
      rep.heading(m.name + ": `" + m.key + "/config.in.ini` (what the child read)", 3);
      rep.pre(m.config_in);
      rep.heading(m.name + ": `" + m.key + "/config.ini` (effective, defaults filled in)", 3);
      rep.pre(m.config_eff);
    }

    Json cj = Json::object();
    cj.set("config", a.config).set("log", c.run.log_path).set("steps", log.steps.size());
    cj.set("sensor", rs.sensor)
        .set("idle_process_max_rss_mb", idle.max_rss_mb)
        .set("idle_rbpf_process_max_rss_mb", idle_rbpf.max_rss_mb);
    for (const auto& m : results) {
      Json mj = toJson(m.metrics);
      mj.set("process_wall_s", m.child.wall_s)
          .set("cpu_s", m.child.cpu_s())
          .set("rusage_max_rss_mb", m.child.max_rss_mb)
          .set("rss_above_idle_mb", m.rssAboveIdleMb())
          .set("summary", m.summary);
      cj.set(m.key, mj);
    }
    cj.set("odometry", toJson(odom_m));
    writeFileAtomic((fs::path(work) / "compare.json").string(), cj.dump());
    writeFileAtomic((fs::path(work) / "report.md").string(), rep.markdown());
    writeFileAtomic((fs::path(work) / "report.html").string(), rep.html());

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

    std::printf("%-10s %14s %14s %10s %10s %10s %12s\n", "method", gt_kind.c_str(), "final err [m]",
                "wall [s]", "cpu [s]", "peak [MiB]", "above idle");
    for (const auto& m : results)
      std::printf("%-10s %14s %14s %10.2f %10.2f %10.1f %12.1f\n", m.key.c_str(),
                  num(m.metrics.primaryError()).c_str(), num(m.metrics.final_error_m).c_str(),
                  m.child.wall_s, m.child.cpu_s(), m.child.max_rss_mb, m.rssAboveIdleMb());
    std::printf("%-10s %14s %14s\n", "odometry", num(odom_m.primaryError()).c_str(),
                num(odom_m.final_error_m).c_str());
    std::fprintf(stderr, "dpslam compare: report in %s/report.html\n", final_path.c_str());
    return 0;
  } catch (...) {
    removeTree(work);
    throw;
  }
}

}  // namespace dpslam
