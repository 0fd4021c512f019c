#pragma once
/// What `dpslam compare` writes from its two methods' results: maps.png, error_over_time.png,
/// report.md, report.html and compare.json, and the summary it prints.

#include "app/ChildProcess.h"
#include "app/CompareSetup.h"
#include "app/EvalMetrics.h"
#include "app/Evaluation.h"
#include "app/Json.h"
#include "app/Log.h"
#include "app/RunSupport.h"
#include "app/TrajectoryIO.h"

#include <string>
#include <vector>

namespace dpslam {

/// One method's run in its child process, read back and scored.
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

/// Everything the report is made of.
struct CompareResults {
  const CompareSetup& setup;
  const std::string& config_path;            ///< the compare config, as given
  const Log& log;                            ///< the log both methods read
  const RunSettings& run;                    ///< its settings (the sensor used)
  const std::vector<MethodResult>& methods;  ///< DP-SLAM, then MRPT RBPF
  double idle_rss_mb, idle_rbpf_rss_mb;      ///< `dpslam --help`'s and `dpslam-rbpf --help`'s peaks
  const RunMetrics& odometry;                ///< dead reckoning from the same start, scored
};

/// Writes maps.png, error_over_time.png (with a ground-truth trajectory), report.md,
/// report.html and compare.json into `dir`.
void writeCompareReport(const CompareResults& r, const std::string& dir);

/// The summary table on standard output: each method's headline error, final error, times and
/// peaks, and the odometry's errors.
void printCompareSummary(const CompareResults& r);

}  // namespace dpslam
