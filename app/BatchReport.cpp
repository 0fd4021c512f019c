#include "app/BatchReport.h"

#include "app/FileUtil.h"
#include "app/Plot.h"
#include "app/Report.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>

namespace dpslam {
namespace fs = std::filesystem;

namespace {

std::string paramsLabel(const std::vector<std::pair<std::string, std::string>>& ps,
                        const std::string& skip) {
  std::string s;
  for (const auto& [k, v] : ps)
    if (!v.empty() && k != skip) s += (s.empty() ? "" : ", ") + k + "=" + v;
  return s;
}

const char* methodName(const std::string& m) {
  return m == "dpslam" ? "DP-SLAM" : m == "rbpf" ? "MRPT RBPF" : m.c_str();
}

// Runs measured against dead reckoning (a ground-truth trajectory): the suite's tables apply.
bool hasSuite(const std::vector<ResultRow>& rows) {
  for (const auto& r : rows) {
    const auto it = r.values.find("ate_ratio");
    if (it != r.values.end() && std::isfinite(it->second)) return true;
  }
  return false;
}

std::string meanWorstText(const MeanWorst& m) {
  if (m.n == 0) return "n/a";
  char b[96];
  if (m.n == 1) {
    std::snprintf(b, sizeof b, "%.3f", m.mean);
    return b;
  }
  std::snprintf(b, sizeof b, "%.3f (%.3f)", m.mean, m.worst);
  return b;
}

std::string configLabel(const SuiteEntry& e) {
  const std::string p = paramsLabel(e.params, "");
  return std::string(methodName(e.method)) + (p.empty() ? "" : " (" + p + ")");
}

// The suite's tables (summary.md) and suite.json: per dataset and over all datasets, each
// measurement as mean over seeds (worst seed), and whether the method beat dead reckoning at
// every seed.
void writeSuite(const std::string& out, const std::vector<ResultRow>& rows, Report& rep) {
  const SuiteSummary s = summarizeSuite(rows);
  writeFileAtomic((fs::path(out) / "suite.json").string(), toJson(s).dump());
  rep.heading("Suite: against dead reckoning and the world");
  rep.paragraph(
      "Each cell: mean over the seeds (worst seed in parentheses; ok runs only). Dead "
      "reckoning = the log's odometry composed from the same start pose; a ratio below 1 "
      "beats it. Aligned = after the least-squares rigid (SE(2)) alignment of the trajectory "
      "to the ground truth. Map scores compare the method's map.png with the world: occupied "
      "precision and recall, walls recovered within one cell (the walls in view: facing the "
      "start's free space and met first by the sensor the run reads, at its range, from the "
      "ground truth's path over the steps run), and the share of the map's free "
      "cells outside the walls (in a wall, or not reachable from the start's free space). "
      "\"Beats DR\": every seed ran and its ATE was below dead reckoning's. All numbers: "
      "`suite.json`.");
  const auto header = [](const std::string& first) {
    std::vector<std::string> h = {first, "runs ok/all"};
    for (const auto& m : suiteMetrics()) h.push_back(m.label);
    return h;
  };
  std::vector<std::vector<std::string>> t = {header("dataset / method")};
  t.front().push_back("beats DR at every seed");
  for (const auto& e : s.per_dataset) {
    std::vector<std::string> row = {e.dataset + " / " + configLabel(e),
                                    std::to_string(e.ok) + "/" + std::to_string(e.runs)};
    for (const auto& m : suiteMetrics()) row.push_back(meanWorstText(e.stats.at(m.column)));
    row.push_back(e.beats_odometry_every_seed ? "yes" : "no");
    t.push_back(row);
  }
  rep.table(t);
  rep.heading("Suite overall", 3);
  std::vector<std::vector<std::string>> o = {header("method")};
  o.front().push_back("datasets beating DR at every seed");
  for (const auto& e : s.overall) {
    std::vector<std::string> row = {configLabel(e),
                                    std::to_string(e.ok) + "/" + std::to_string(e.runs)};
    for (const auto& m : suiteMetrics()) {
      const MeanWorst& w = e.stats.at(m.column);
      row.push_back(meanWorstText(w) + (w.n > 1 ? " " + w.worst_dataset + "/" + w.worst_seed : ""));
    }
    row.push_back(std::to_string(e.datasets_beating_odometry) + "/" + std::to_string(e.datasets));
    o.push_back(row);
  }
  rep.table(o);
  rep.paragraph("Overall: mean over every run of the method, worst run (dataset/seed) after it.");
  for (const auto& e : s.overall) {
    const MeanWorst& r = e.stats.at("ate_ratio");
    std::fprintf(stderr,
                 "dpslam batch: suite: %s beats dead reckoning at every seed in %zu of %zu "
                 "datasets; ATE / dead reckoning mean %.3f, worst %.3f (%s seed %s)\n",
                 configLabel(e).c_str(), e.datasets_beating_odometry, e.datasets, r.mean, r.worst,
                 r.worst_dataset.c_str(), r.worst_seed.c_str());
  }
}

/// A dataset's table: a row per method and parameters, their means ± std over the seeds.
std::vector<std::vector<std::string>> datasetTable(const std::string& d,
                                                   const std::set<std::string>& names,
                                                   const std::vector<ConfigSummary>& sums) {
  std::vector<std::vector<std::string>> t;
  std::vector<std::string> h = {"method"};
  for (const auto& n : names) h.push_back(n);
  for (const char* c : {"runs ok/all", "error [m]", "final error [m]", "wall [s]", "CPU [s]",
                        "time/step [ms]", "peak RSS [MiB]"})
    h.push_back(c);
  t.push_back(h);
  for (const auto& s : sums) {
    if (s.dataset != d) continue;
    std::vector<std::string> row = {methodName(s.method)};
    for (const auto& n : names) {
      std::string v = "–";
      for (const auto& [k, val] : s.params)
        if (k == n && !val.empty()) v = val;
      row.push_back(v);
    }
    row.push_back(std::to_string(s.runs - s.failed) + "/" + std::to_string(s.runs));
    row.push_back(formatMeanStd(s.stats.at("primary_error_m")));
    row.push_back(formatMeanStd(s.stats.at("final_error_m")));
    row.push_back(formatMeanStd(s.stats.at("process_wall_s"), "%.2f"));
    row.push_back(formatMeanStd(s.stats.at("cpu_s"), "%.2f"));
    MeanStdN ms = s.stats.at("time_per_step_s");
    ms.mean *= 1000;
    ms.std *= 1000;
    row.push_back(formatMeanStd(ms, "%.2f"));
    row.push_back(formatMeanStd(s.stats.at("peak_rss_mb"), "%.1f"));
    t.push_back(row);
  }
  return t;
}

/// A dataset's plots of error and time per step against `xparam`, one series per method and
/// combination of the other parameters, into OUT/plots/ and the report.
void plotDataset(const std::string& out, const std::string& d, const std::string& xparam,
                 const std::vector<ConfigSummary>& sums, Report& rep) {
  // One series per method and combination of the other parameters.
  std::map<std::string, PlotSeries> err, tim;
  for (const auto& s : sums) {
    if (s.dataset != d) continue;
    std::string xv;
    for (const auto& [k, v] : s.params)
      if (k == xparam) xv = v;
    char* end = nullptr;
    const double x = std::strtod(xv.c_str(), &end);
    if (xv.empty() || *end != '\0') continue;
    const std::string others = paramsLabel(s.params, xparam);
    const std::string label =
        std::string(methodName(s.method)) + (others.empty() ? "" : " (" + others + ")");
    auto& pe = err[label];
    auto& pt = tim[label];
    pe.label = pt.label = label;
    pe.x.push_back(x);
    pt.x.push_back(x);
    pe.y.push_back(s.stats.at("primary_error_m").mean);
    pt.y.push_back(s.stats.at("time_per_step_s").mean * 1000);
  }
  if (err.empty()) return;
  const auto plot = [&](std::map<std::string, PlotSeries>& series, const std::string& what,
                        const std::string& ylabel, const std::string& file) {
    PlotSpec ps;
    ps.title = d + ": " + what + " against " + xparam + " (mean over seeds)";
    ps.x_label = xparam;
    ps.y_label = ylabel;
    std::size_t k = 0;
    for (auto& [label, series_xy] : series) {
      const auto& s = series_xy;  // a lambda cannot capture a structured binding in C++17
      // Sort by x so the line goes left to right.
      std::vector<std::size_t> order(s.x.size());
      for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
      std::sort(order.begin(), order.end(),
                [&](std::size_t a, std::size_t b) { return s.x[a] < s.x[b]; });
      PlotSeries o;
      o.label = label;
      o.color = seriesColor(k++);
      for (std::size_t i : order) {
        o.x.push_back(s.x[i]);
        o.y.push_back(s.y[i]);
      }
      ps.series.push_back(o);
    }
    try {
      writePlotPng((fs::path(out) / "plots" / file).string(), ps);
      rep.image("plots/" + file, ps.title);
    } catch (const UserError& ex) {
      rep.paragraph(std::string("No plot of ") + what + ": " + ex.what());
    }
  };
  std::string safe = d;
  for (char& ch : safe)
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '-' && ch != '_') ch = '_';
  plot(err, "error", "error [m]", "error_vs_" + xparam + "_" + safe + ".png");
  plot(tim, "time per step", "time per step [ms]", "time_vs_" + xparam + "_" + safe + ".png");
}

/// The runs that failed or were interrupted, each with its message.
void listUnfinished(const std::vector<ResultRow>& rows, Report& rep) {
  std::vector<std::string> fails, stops;
  for (const auto& r : rows)
    if (r.status != "ok")
      (r.status == "interrupted" ? stops : fails).push_back("`" + r.run_id + "`: " + r.error);
  if (!fails.empty()) {
    rep.heading("Failed runs");
    rep.bullets(fails);
  }
  if (!stops.empty()) {
    rep.heading("Interrupted runs");
    rep.paragraph("Not finished: the batch run again runs them.");
    rep.bullets(stops);
  }
}

}  // namespace

void writeCollected(const std::string& out, const std::vector<ResultRow>& rows) {
  ensureDirectory(out);
  writeFileAtomic((fs::path(out) / "results.csv").string(), resultsCsv(rows));
  const auto sums = summarize(rows);
  std::set<std::string> names;
  for (const auto& r : rows)
    for (const auto& [k, v] : r.params) names.insert(k);
  const std::string xparam = names.count("particles") ? "particles"
                             : names.empty()          ? std::string()
                                                      : *names.begin();
  Report rep("dpslam batch: " + fs::path(out).filename().string());
  std::size_t ok = 0, failed = 0, interrupted = 0;
  for (const auto& r : rows)
    (r.status == "ok" ? ok : r.status == "interrupted" ? interrupted : failed)++;
  rep.paragraph(std::to_string(rows.size()) + " runs: " + std::to_string(ok) + " ok, " +
                std::to_string(failed) + " failed" +
                (interrupted ? ", " + std::to_string(interrupted) + " interrupted" : "") +
                ". Mean ± sample standard deviation (n − 1) " +
                "over the seeds of each configuration, ok runs only. Error = ATE RMSE where " +
                "the dataset has a ground-truth trajectory, else the mean relation error, else " +
                "the final pose error. Times and memory are the run's own process (wait4 " +
                "rusage; wall time by the parent's clock), one thread per run.");
  std::set<std::string> datasets;
  for (const auto& s : sums) datasets.insert(s.dataset);
  ensureDirectory((fs::path(out) / "plots").string());
  for (const auto& d : datasets) {
    rep.heading("Dataset " + d);
    rep.table(datasetTable(d, names, sums));
    if (!xparam.empty()) plotDataset(out, d, xparam, sums, rep);
  }
  if (hasSuite(rows)) writeSuite(out, rows, rep);
  listUnfinished(rows, rep);
  rep.paragraph("All rows: `results.csv`. Each run's outputs: `runs/RUN_ID/`.");
  writeFileAtomic((fs::path(out) / "summary.md").string(), rep.markdown());
}

}  // namespace dpslam
