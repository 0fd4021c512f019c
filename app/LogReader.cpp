#include "app/LogReader.h"

#include "app/CarmenReader.h"
#include "app/Config.h"
#include "app/DpslamLogReader.h"
#include "app/FileUtil.h"
#include "app/ProcStatus.h"
#include "app/RawlogReader.h"

#include <cctype>
#include <cstring>
#include <set>

namespace dpslam {

namespace logio {

void checkMemory(const std::string& path, std::size_t steps, const LogReadOptions& options) {
  if (options.max_memory_mb <= 0 || steps % 4096 != 0) return;
  const double mb = residentMegabytes();
  if (mb > options.max_memory_mb)
    throw UserError(path + ": after " + std::to_string(steps) + " steps the log takes " +
                    std::to_string(static_cast<long>(mb)) +
                    " MB of memory, more than [limits] max_memory_mb = " +
                    std::to_string(static_cast<long>(options.max_memory_mb)) +
                    " MB; read less of it with [input] max_steps");
}

}  // namespace logio

namespace {

bool looksLikeMrptSerialization(const std::string& head) {
  if (head.size() < 2) return false;
  auto isName = [&](std::size_t from, std::size_t len) {
    if (len == 0 || from + len > head.size()) return false;
    for (std::size_t i = from; i < from + len; ++i) {
      const char c = head[i];
      if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == ':')) return false;
    }
    return true;
  };
  const auto b0 = static_cast<unsigned char>(head[0]);
  // MRPT >= 1.x: one byte 0x80 | strlen(class name), then the name ("CSensoryFrame",
  // "mrpt::obs::CActionCollection", ...).
  if ((b0 & 0x80) && isName(1, b0 & 0x7f)) return true;
  // Older format: uint32 little-endian length of the class name, then the name.
  if (head.size() >= 5) {
    const auto len = static_cast<unsigned char>(head[0]);
    if (head[1] == 0 && head[2] == 0 && head[3] == 0 && isName(4, len)) return true;
  }
  return false;
}

const std::set<std::string_view>& carmenKeywords() {
  static const std::set<std::string_view> k = {"PARAM",
                                               "SYNC",
                                               "ODOM",
                                               "FLASER",
                                               "RLASER",
                                               "LASER3",
                                               "LASER4",
                                               "LASER5",
                                               "RAWLASER1",
                                               "RAWLASER2",
                                               "RAWLASER3",
                                               "RAWLASER4",
                                               "ROBOTLASER0",
                                               "ROBOTLASER1",
                                               "ROBOTLASER2",
                                               "TRUEPOS",
                                               "SONAR",
                                               "BUMPER",
                                               "GPSNMEA",
                                               "NMEAGGA",
                                               "NMEARMC",
                                               "IMU",
                                               "ARM",
                                               "SCANMARK",
                                               "POSITIONLASER",
                                               "REMISSIONFLASER",
                                               "REMISSIONRLASER"};
  return k;
}

}  // namespace

bool isKnownLogFormat(const std::string& format) {
  return format == "auto" || format == "rawlog" || format == "carmen" || format == "dpslam";
}

std::string detectLogFormat(const std::string& path) {
  InputFile in(path);
  const std::string head = in.peek(1 << 16);
  if (head.empty()) throw UserError(path + ": the file is empty");
  if (looksLikeMrptSerialization(head)) return "rawlog";
  if (head.find('\0') != std::string::npos)
    throw UserError(path + ": binary file that is not an MRPT rawlog (unknown log format)");
  std::size_t pos = 0, line_no = 0;
  std::vector<std::string_view> f;
  const std::string_view view(head);
  bool saw_comment = false;
  while (pos < view.size() && line_no < 1000) {
    std::size_t nl = view.find('\n', pos);
    if (nl == std::string_view::npos) nl = view.size();
    const std::string_view line = view.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    logio::splitFields(line, f);
    if (f.empty()) continue;
    if (f[0][0] == '#') {
      saw_comment = true;
      continue;
    }
    if (f[0] == "Odometry" || f[0] == "Laser") return "dpslam";
    if (carmenKeywords().count(f[0])) return "carmen";
    throw UserError(logio::where(path, line_no) + "unknown log format: line starts with '" +
                    std::string(f[0].substr(0, 40)) +
                    "' (expected an MRPT rawlog, CARMEN keywords or DP-SLAM 'Odometry'/'Laser' "
                    "lines); set the format explicitly if the file is right");
  }
  if (saw_comment) return "carmen";
  throw UserError(path + ": unknown log format (no data lines at the start of the file)");
}

Log readLog(const std::string& path, const std::string& format, const LogReadOptions& options) {
  if (!isKnownLogFormat(format))
    throw UserError(path + ": unknown log format '" + format +
                    "' (expected auto, rawlog, carmen or dpslam)");
  const std::string fmt = format == "auto" ? detectLogFormat(path) : format;
  if (fmt == "rawlog") return readRawlog(path, options);
  if (fmt == "carmen") return readCarmen(path, options);
  return readDpslamLog(path, options);
}

}  // namespace dpslam
