#pragma once
/// Reading any supported input log into a dpslam::Log: MRPT rawlogs (both layouts, gzip or
/// not), CARMEN logs (.clf/.log, gzip or not) and DP-SLAM 0.1.1 logs.

#include "app/Log.h"
#include "app/TextFields.h"

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace dpslam {

/// Options common to all readers. A value of 0 means "not set".
struct LogReadOptions {
  /// Stop after this many steps (0 = read the whole log).
  std::size_t max_steps = 0;
  /// If > 0, replaces the laser's maximum range given by the log (m). Readings at or beyond the
  /// maximum range are "no return" (LaserScan::valid false).
  double laser_max_range_m = 0;
  /// If > 0, replaces the sonar's maximum range given by the log (m).
  double sonar_max_range_m = 0;
  /// CARMEN: maximum range of FLASER scans when the log has no PARAM robot_front_laser_max
  /// (CARMEN's own reader assumes 80 m; Intel's no-return value is 81.83, MIT CSAIL's 81.91).
  double carmen_default_max_range_m = 80.0;
  /// DP-SLAM 0.1.1: its usable laser range (MAX_SENSE_RANGE in the released code; loop5.log
  /// writes 8.183 m for "no return").
  double dpslam_max_range_m = 7.95;
  /// DP-SLAM 0.1.1 logs carry no timestamps: step i gets timestamp i * this period (s).
  double dpslam_period_s = 0.1;
  /// If > 0: reading stops with a UserError once the process's resident memory exceeds this
  /// (MB), instead of the log filling the machine's memory ([limits] max_memory_mb).
  double max_memory_mb = 0;
  /// MRPT rawlogs: read the file in a sandbox first (a child process with a memory budget,
  /// see Sandbox.h), so that a corrupt file that makes MRPT's deserialiser crash or allocate
  /// gigabytes is a clear error, not a crash or an out-of-memory kill.
  bool isolate_rawlog = true;
};

/// The formats readLog understands, as named in configs and in Log::format.
/// "auto" detects by content (not by file name).
bool isKnownLogFormat(const std::string& format);

/// Detects the format of `path` from its (decompressed) content: "rawlog", "carmen" or
/// "dpslam". Throws UserError if it is none of them.
std::string detectLogFormat(const std::string& path);

/// Reads `path` in `format` ("auto", "rawlog", "carmen", "dpslam"). Throws UserError with
/// "FILE:LINE: what" (text logs) or "FILE: entry N: what" (rawlogs) on malformed input,
/// truncated or corrupt files, and logs without odometry or range data.
Log readLog(const std::string& path, const std::string& format, const LogReadOptions& options);

}  // namespace dpslam

namespace dpslam::logio {

/// Helpers shared by the text-log readers (and app/TextFields.h).
/// Called by the readers for every step they add: every 4096 steps, throws UserError naming
/// `path` if the resident memory exceeds options.max_memory_mb.
void checkMemory(const std::string& path, std::size_t steps, const LogReadOptions& options);

}  // namespace dpslam::logio
