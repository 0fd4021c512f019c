#include "app/CompareReport.h"

#include "app/EvalIO.h"
#include "app/FileUtil.h"
#include "app/MapCompose.h"
#include "app/Plot.h"
#include "app/Report.h"

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <optional>

namespace dpslam {
namespace fs = std::filesystem;

namespace {

std::string num(double v, const char* f = "%.3f") {
  if (!std::isfinite(v)) return "n/a";
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string summaryString(const Json& j, const char* key) {
  const Json* v = j.find(key);
  return v && v->type() == Json::Type::String ? v->asString() : std::string();
}

/// The report's pictures, and what the report says of them.
struct Pictures {
  std::optional<OccupancyImage> gt_map;
  std::vector<dpmap::Pose2> gt_path;
  std::optional<dpmap::Pose2> gt_final;
  bool error_plot = false;
};

Pictures writePictures(const CompareResults& in, const std::string& work) {
  const CompareSetup& c = in.setup;
  const std::vector<MethodResult>& results = in.methods;
  const RunMetrics& odom_m = in.odometry;
  const Log& log = in.log;
  Pictures pic;
  std::optional<OccupancyImage>& gt_map = pic.gt_map;
  if (!c.gt.map.empty())
    gt_map =
        readOccupancyPng(c.gt.map, c.gt.map_resolution_m, c.gt.map_origin_x_m, c.gt.map_origin_y_m);
  std::vector<dpmap::Pose2>& gt_path = pic.gt_path;
  if (!c.gt.trajectory.empty()) {
    const auto g = readTrajectoryFile(c.gt.trajectory).poses;
    const double t_end = log.steps.back().timestamp_s + c.gt.tolerance_s;
    for (const auto& p : g)
      if (p.t_s <= t_end) gt_path.push_back(p.pose);
  }
  std::optional<dpmap::Pose2>& gt_final = pic.gt_final;
  if (c.gt.has_final_pose) gt_final = c.gt.final_pose;
  std::vector<MapPanel> panels;
  for (std::size_t k = 0; k < results.size(); ++k) {
    MapPanel p;
    p.title = results[k].name;
    p.map = results[k].map;
    p.path = posesOf(results[k].traj);
    p.color = seriesColor(k);
    panels.push_back(std::move(p));
  }
  {
    const cv::Mat img = composeMaps(panels, gt_map ? &*gt_map : nullptr, gt_path, gt_final);
    std::vector<uchar> buf;
    cv::imencode(".png", img, buf);
    writeFileAtomic((fs::path(work) / "maps.png").string(), std::string(buf.begin(), buf.end()));
  }
  pic.error_plot = !c.gt.trajectory.empty();
  if (pic.error_plot) {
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
  return pic;
}

/// The report's table: both methods and the odometry, a row per measure.
std::vector<std::vector<std::string>> resultsTable(const CompareResults& in) {
  const CompareSetup& c = in.setup;
  const std::vector<MethodResult>& results = in.methods;
  const RunMetrics& odom_m = in.odometry;
  const Log& log = in.log;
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
                 num(m.metrics.map.precision, "%.2f") + " / " + num(m.metrics.map.recall, "%.2f") +
                 " / " + num(m.metrics.map.wall_recovery, "%.2f") + " / " +
                 num(m.metrics.free_outside.share, "%.2f");
        },
        "");
  add3(
      "process wall time [s] (parent's clock)",
      [](const MethodResult& m) { return num(m.child.wall_s, "%.2f"); }, "");
  add3(
      "filter wall time [s] (in the child, log read excluded)",
      [](const MethodResult& m) { return num(m.summary.numberAt("wall_time_s"), "%.2f"); }, "");
  add3(
      "CPU time [s] (rusage user + sys)",
      [](const MethodResult& m) { return num(m.child.cpu_s(), "%.2f"); }, "");
  add3(
      "time per step [ms]",
      [](const MethodResult& m) {
        return num(1000 * m.summary.numberAt("time_per_step_s"), "%.2f");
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
      [](const MethodResult& m) { return num(m.summary.numberAt("peak_rss_mb"), "%.1f"); }, "");
  add3(
      "particles",
      [](const MethodResult& m) { return num(m.summary.numberAt("particles"), "%.0f"); }, "");
  add3(
      "map resolution [m]",
      [](const MethodResult& m) { return num(m.summary.numberAt("resolution_m"), "%.4g"); }, "");
  add3(
      "steps", [](const MethodResult& m) { return num(m.summary.numberAt("steps"), "%.0f"); },
      std::to_string(log.steps.size()));
  t.push_back({"model",
               summaryString(d.summary, "sensor_model") + " sensor model, " +
                   num(d.summary.numberAt("filter_steps"), "%.0f") + " filter updates",
               summaryString(r.summary, "pf_algorithm") + ", " +
                   num(r.summary.numberAt("filter_updates"), "%.0f") + " filter updates",
               "dead reckoning"});
  return t;
}

Report buildReport(const CompareResults& in, const Pictures& pic) {
  const CompareSetup& c = in.setup;
  const std::vector<MethodResult>& results = in.methods;
  const MethodResult& d = results[0];
  const std::string gt_kind = RunMetrics::primaryErrorName(c.gt);
  const Log& log = in.log;
  const RunSettings& rs = in.run;
  const std::optional<OccupancyImage>& gt_map = pic.gt_map;
  const std::vector<dpmap::Pose2>& gt_path = pic.gt_path;
  const std::optional<dpmap::Pose2>& gt_final = pic.gt_final;
  const bool have_error_plot = pic.error_plot;
  Report rep("dpslam compare: " + c.title);
  const bool sonar = rs.sensor == "sonar";
  {
    char when[64];
    const std::time_t now = std::time(nullptr);
    std::strftime(when, sizeof when, "%Y-%m-%d %H:%M:%S UTC", std::gmtime(&now));
    rep.paragraph("Config `" + in.config_path + "`, run " + when + ". Log `" + c.run.log_path +
                  "` (" + log.format + ", " + std::to_string(log.steps.size()) + " steps, " +
                  rs.sensor + "). Both methods read it through the same reader (`readLog`) " +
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

  const std::vector<std::vector<std::string>> t = resultsTable(in);
  rep.heading("Results");
  rep.table(t);
  rep.paragraph("Headline error: " + gt_kind + ". Trajectories are each method's final estimate " +
                "(`trajectory.tum`, one pose per log step, with the input's timestamps).");
  rep.heading("Maps");
  rep.paragraph(
      "Each method's final map at the same scale in the same world frame: free white, unknown "
      "grey, occupied black" +
      std::string(gt_map ? ", ground-truth walls blended in blue" : "") +
      (gt_path.empty() ? "" : ", ground-truth path green") +
      (gt_final ? ", reference final pose a green cross" : "") + "; the method's path in colour.");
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
          num(in.idle_rss_mb, "%.1f") +
          " MiB here (shared libraries: MRPT, OpenCV, OctoMap), a floor included in DP-SLAM's "
          "peak; MRPT's RBPF runs in the helper program `dpslam-rbpf` (which `dpslam rbpf` "
          "executes), whose idle peak, with mrpt-slam's libraries, is " +
          num(in.idle_rbpf_rss_mb, "%.1f") +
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
  rep.paragraph("The compare config `" + in.config_path +
                "` was split into one config per method:");
  for (const auto& m : results) {
    rep.heading(m.name + ": `" + m.key + "/config.in.ini` (what the child read)", 3);
    rep.pre(m.config_in);
    rep.heading(m.name + ": `" + m.key + "/config.ini` (effective, defaults filled in)", 3);
    rep.pre(m.config_eff);
  }
  return rep;
}

Json compareJson(const CompareResults& in) {
  const std::vector<MethodResult>& results = in.methods;
  const RunMetrics& odom_m = in.odometry;
  Json cj = Json::object();
  cj.set("config", in.config_path)
      .set("log", in.setup.run.log_path)
      .set("steps", in.log.steps.size());
  cj.set("sensor", in.run.sensor)
      .set("idle_process_max_rss_mb", in.idle_rss_mb)
      .set("idle_rbpf_process_max_rss_mb", in.idle_rbpf_rss_mb);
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
  return cj;
}

}  // namespace

void writeCompareReport(const CompareResults& in, const std::string& work) {
  const Report rep = buildReport(in, writePictures(in, work));
  writeFileAtomic((fs::path(work) / "compare.json").string(), compareJson(in).dump());
  writeFileAtomic((fs::path(work) / "report.md").string(), rep.markdown());
  writeFileAtomic((fs::path(work) / "report.html").string(), rep.html());
}

void printCompareSummary(const CompareResults& in) {
  const std::string gt_kind = RunMetrics::primaryErrorName(in.setup.gt);
  const std::vector<MethodResult>& results = in.methods;
  const RunMetrics& odom_m = in.odometry;
  std::printf("%-10s %14s %14s %10s %10s %10s %12s\n", "method", gt_kind.c_str(), "final err [m]",
              "wall [s]", "cpu [s]", "peak [MiB]", "above idle");
  for (const auto& m : results)
    std::printf("%-10s %14s %14s %10.2f %10.2f %10.1f %12.1f\n", m.key.c_str(),
                num(m.metrics.primaryError()).c_str(), num(m.metrics.final_error_m).c_str(),
                m.child.wall_s, m.child.cpu_s(), m.child.max_rss_mb, m.rssAboveIdleMb());
  std::printf("%-10s %14s %14s\n", "odometry", num(odom_m.primaryError()).c_str(),
              num(odom_m.final_error_m).c_str());
}

}  // namespace dpslam
