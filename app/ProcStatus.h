#pragma once
/// The sizes Linux reports for a process in /proc/PID/status ("VmRSS:    1234 kB").

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace dpslam {

/// The size field `name` ("VmRSS", "VmHWM", "VmSize", "VmData", ... without the colon) of the
/// text of a /proc/PID/status file, in bytes. Empty if the text has no such line or its value
/// is not a number of kB.
std::optional<std::uint64_t> procStatusBytes(std::string_view status_text, std::string_view name);

/// procStatusBytes of this process's /proc/self/status; empty if it cannot be read.
std::optional<std::uint64_t> selfStatusBytes(std::string_view name);

/// Resident set size now (VmRSS) / at its peak (VmHWM), in MB (MiB); 0 if unknown.
double residentMegabytes();
double peakResidentMegabytes();

}  // namespace dpslam
