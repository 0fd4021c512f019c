#include "app/ProcStatus.h"

#include <charconv>
#include <fstream>
#include <iterator>
#include <limits>

namespace dpslam {

std::optional<std::uint64_t> procStatusBytes(std::string_view status_text, std::string_view name) {
  std::size_t pos = 0;
  while (pos < status_text.size()) {
    std::size_t end = status_text.find('\n', pos);
    if (end == std::string_view::npos) end = status_text.size();
    std::string_view line = status_text.substr(pos, end - pos);
    pos = end + 1;
    // "Name:<blanks>VALUE kB": the name is everything before the first colon.
    const std::size_t colon = line.find(':');
    if (colon == std::string_view::npos || line.substr(0, colon) != name) continue;
    line.remove_prefix(colon + 1);
    while (!line.empty() && (line.front() == ' ' || line.front() == '\t')) line.remove_prefix(1);
    std::uint64_t kb = 0;
    const auto r = std::from_chars(line.data(), line.data() + line.size(), kb);
    if (r.ec != std::errc() || r.ptr == line.data()) return std::nullopt;
    line.remove_prefix(static_cast<std::size_t>(r.ptr - line.data()));
    while (!line.empty() && (line.front() == ' ' || line.front() == '\t')) line.remove_prefix(1);
    while (!line.empty() && (line.back() == ' ' || line.back() == '\r')) line.remove_suffix(1);
    // The kernel writes every size in kB (KiB); a line in another unit is not a size.
    if (line != "kB" || kb > std::numeric_limits<std::uint64_t>::max() / 1024) return std::nullopt;
    return kb * 1024;
  }
  return std::nullopt;
}

std::optional<std::uint64_t> selfStatusBytes(std::string_view name) {
  std::ifstream f("/proc/self/status");
  if (!f) return std::nullopt;
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  return procStatusBytes(text, name);
}

namespace {
double selfStatusMegabytes(std::string_view name) {
  const auto bytes = selfStatusBytes(name);
  return bytes ? static_cast<double>(*bytes) / (1024.0 * 1024.0) : 0.0;
}
}  // namespace

double residentMegabytes() {
  return selfStatusMegabytes("VmRSS");
}
double peakResidentMegabytes() {
  return selfStatusMegabytes("VmHWM");
}

}  // namespace dpslam
