#pragma once
/// The processes running now, for tests that check a command left none of its children behind.

#include "tests/app/TestFiles.h"

#include <sys/types.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

namespace dpslam::test {

/// The pids (this process's excepted) whose command line contains `needle`. A zombie (exited,
/// not yet reaped) holds no command line: it runs nothing, and is not listed.
inline std::vector<pid_t> processesMentioning(const std::string& needle) {
  std::vector<pid_t> found;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/proc", ec)) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    const pid_t pid = static_cast<pid_t>(std::stol(name));
    if (pid == ::getpid()) continue;
    std::string cmd = slurp(e.path() / "cmdline");
    std::replace(cmd.begin(), cmd.end(), '\0', ' ');
    if (cmd.find(needle) != std::string::npos) found.push_back(pid);
  }
  return found;
}

}  // namespace dpslam::test
