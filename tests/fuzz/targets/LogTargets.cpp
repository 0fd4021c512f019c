// Fuzz targets of the log readers: CARMEN, DP-SLAM 0.1.1, MRPT rawlog, format detection. The
// bytes become a file and go through readLog / detectLogFormat, as `dpslam run` reads [input] log.

#include "app/LogReader.h"
#include "app/RunLimits.h"
#include "tests/fuzz/FuzzSupport.h"
#include "tests/fuzz/FuzzTargets.h"

namespace dpslam::fuzz {
namespace {

/// Reads the input as `format`, whole and (text logs) with max_steps = 2 (the readers stop
/// early then, a separate code path), and checks the result or the error.
void readAs(const char* target, const std::string& format, const uint8_t* data, std::size_t size) {
  const std::string& path = inputAsFile(data, size);
  for (const std::size_t max_steps : {std::size_t{0}, std::size_t{2}}) {
    // The rawlog reader's early stop is a plain loop exit, and each rawlog read costs a sandbox
    // round trip: rawlogs are read whole only.
    if (max_steps > 0 && format == "rawlog") break;
    LogReadOptions o;
    o.max_steps = max_steps;
    try {
      const Log log = readLog(path, format, o);
      checkLog(target, log);
      if (max_steps > 0)
        check(log.steps.size() <= max_steps, target, "more steps than max_steps were returned");
      // What dpslam run checks next; its errors must name the log too.
      checkOdometryJumps(log, RunLimits{});
    } catch (const UserError& e) {
      checkUserError(target, e, path);
    }
  }
}

}  // namespace

void carmen(const uint8_t* data, std::size_t size) {
  readAs("carmen", "carmen", data, size);
}

void dpslamLog(const uint8_t* data, std::size_t size) {
  readAs("dpslam_log", "dpslam", data, size);
}

void rawlog(const uint8_t* data, std::size_t size) {
  readAs("rawlog", "rawlog", data, size);
}

void detect(const uint8_t* data, std::size_t size) {
  const std::string& path = inputAsFile(data, size);
  try {
    const std::string f = detectLogFormat(path);
    check(f == "rawlog" || f == "carmen" || f == "dpslam", "detect", "detected '" + f + "'");
  } catch (const UserError& e) {
    checkUserError("detect", e, path);
  }
}

}  // namespace dpslam::fuzz
