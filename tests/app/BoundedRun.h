#pragma once
// Runs the real dpslam binary as a hostile input would meet it: in a folder of its own, stderr
// captured, under an address-space limit (not under AddressSanitizer, which reserves terabytes),
// and killed after a timeout. Used by the hostile-input and mutation tests.

#include "tests/app/Sanitized.h"
#include "tests/app/TestFiles.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>
#include <vector>

namespace dpslam::test {

struct BoundedResult {
  bool exited = false;  ///< normal exit (else killed by a signal)
  int code = -1;        ///< exit code, or the signal that killed it
  bool timed_out = false;
  double seconds = 0;
  long max_resident_kb = 0;
  std::string err;
  int lines() const { return static_cast<int>(std::count(err.begin(), err.end(), '\n')); }
};

/// Runs `dpslam ARGS` in `dir`, stderr to dir/stderr.txt, under `address_space_bytes`; killed
/// after `timeout_s`, polled every `poll`. `while_running`, if given, is called at every poll
/// while the process runs, with its pid and the seconds since it started (e.g. to signal it).
inline BoundedResult runBounded(
    const std::vector<std::string>& args, const std::filesystem::path& dir, double timeout_s,
    rlim_t address_space_bytes, std::chrono::milliseconds poll,
    const std::function<void(pid_t pid, double elapsed_s)>& while_running = {}) {
  std::vector<std::string> argv = {DPSLAM_BINARY};
  argv.insert(argv.end(), args.begin(), args.end());
  const std::filesystem::path err = dir / "stderr.txt";
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::chdir(dir.c_str()) != 0) ::_exit(126);
    const int fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) ::dup2(fd, 2);
    const int devnull = ::open("/dev/null", O_RDWR);
    if (devnull >= 0) {
      ::dup2(devnull, 0);
      ::dup2(devnull, 1);
    }
    if (!kAsan) {
      struct rlimit rl {};
      rl.rlim_cur = rl.rlim_max = address_space_bytes;
      ::setrlimit(RLIMIT_AS, &rl);
    }
    std::vector<char*> cargv;
    for (auto& a : argv) cargv.push_back(a.data());
    cargv.push_back(nullptr);
    ::execv(cargv[0], cargv.data());
    ::_exit(127);
  }
  BoundedResult r;
  const auto t0 = std::chrono::steady_clock::now();
  const auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  int status = 0;
  struct rusage usage {};
  for (;;) {
    if (::wait4(pid, &status, WNOHANG, &usage) == pid) break;
    if (elapsed() > timeout_s) {
      ::kill(pid, SIGKILL);
      ::wait4(pid, &status, 0, &usage);
      r.timed_out = true;
      break;
    }
    if (while_running) while_running(pid, elapsed());
    std::this_thread::sleep_for(poll);
  }
  r.seconds = elapsed();
  r.max_resident_kb = usage.ru_maxrss;
  if (!r.timed_out) {
    r.exited = WIFEXITED(status);
    r.code = r.exited ? WEXITSTATUS(status) : WTERMSIG(status);
  }
  r.err = slurp(err);
  return r;
}

}  // namespace dpslam::test
