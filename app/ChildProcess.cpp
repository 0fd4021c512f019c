#include "app/ChildProcess.h"

#include "app/Config.h"
#include "app/Signals.h"

#include <fcntl.h>
#include <pthread.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <cerrno>
#include <chrono>
#include <climits>
#include <csignal>
#include <cstring>
#include <fstream>

namespace dpslam {

std::string selfExecutable() {
  char buf[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0)
    throw UserError(std::string("cannot resolve /proc/self/exe: ") + std::strerror(errno));
  buf[n] = '\0';
  return buf;
}

std::string ChildResult::describe() const {
  if (signal != 0)
    return "killed by signal " + std::to_string(signal) + " (" + strsignal(signal) + ")";
  return "exit code " + std::to_string(exit_code);
}

pid_t spawnChild(const std::vector<std::string>& argv, const std::string& stdout_path,
                 const std::string& stderr_path, ChildSignals signals) {
  if (argv.empty()) throw UserError("spawnChild: empty command");
  // Everything the child needs is prepared before fork: between fork and exec only
  // async-signal-safe calls are made.
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const int flags = O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC;
  int out_fd = -1, err_fd = -1;
  if (!stdout_path.empty() && (out_fd = ::open(stdout_path.c_str(), flags, 0644)) < 0)
    throw UserError(stdout_path + ": cannot open: " + std::strerror(errno));
  if (!stderr_path.empty() && (err_fd = ::open(stderr_path.c_str(), flags, 0644)) < 0) {
    if (out_fd >= 0) ::close(out_fd);
    throw UserError(stderr_path + ": cannot open: " + std::strerror(errno));
  }
  const int null_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  std::fflush(stdout);
  std::fflush(stderr);
  // With kForward the stop signals wait from before the fork until the child is registered for
  // forwarding: a signal then either came before (received() says so and the child is sent it
  // here) or is delivered after (and the handler forwards it), never both nor neither.
  const bool forward = signals == ChildSignals::kForward;
  constexpr int kStops[] = {SIGINT, SIGTERM, SIGHUP};
  sigset_t stops, old_mask;
  sigemptyset(&stops);
  for (int sig : kStops) sigaddset(&stops, sig);
  if (forward) ::pthread_sigmask(SIG_BLOCK, &stops, &old_mask);
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int e = errno;
    if (forward) ::pthread_sigmask(SIG_SETMASK, &old_mask, nullptr);
    for (int fd : {out_fd, err_fd, null_fd})
      if (fd >= 0) ::close(fd);
    throw UserError(std::string("cannot start a child process: ") + std::strerror(e));
  }
  if (pid == 0) {
    if (forward) {
      // Its own group; a signal forwarded before the exec ends it (the default action), as it
      // would end the program before it installs its own handlers.
      ::setpgid(0, 0);
      for (int sig : kStops) ::signal(sig, SIG_DFL);
      ::pthread_sigmask(SIG_SETMASK, &old_mask, nullptr);
    }
    if (null_fd >= 0) ::dup2(null_fd, 0);
    if (out_fd >= 0) ::dup2(out_fd, 1);
    if (err_fd >= 0) ::dup2(err_fd, 2);
    ::execv(args[0], args.data());
    const char msg[] = "dpslam: cannot execute the child program\n";
    [[maybe_unused]] const ssize_t w = ::write(2, msg, sizeof(msg) - 1);
    ::_exit(127);
  }
  for (int fd : {out_fd, err_fd, null_fd})
    if (fd >= 0) ::close(fd);
  if (forward) {
    ::setpgid(pid, pid);  // also here, so that it holds before anything is sent (EACCES once the
                          // child has exec'd: then the child's own call did it)
    try {
      StopSignals::forwardTo(pid);
    } catch (...) {
      ::kill(pid, SIGKILL);
      ::pthread_sigmask(SIG_SETMASK, &old_mask, nullptr);
      throw;
    }
    if (const int sig = StopSignals::received()) ::kill(pid, sig);
    ::pthread_sigmask(SIG_SETMASK, &old_mask, nullptr);
  }
  return pid;
}

pid_t waitChild(pid_t pid, ChildResult& r) {
  // First wait without reaping: the pid stays the child's until it is no longer forwarded
  // signals, so a signal can never reach another process given the same pid.
  siginfo_t info;
  std::memset(&info, 0, sizeof info);
  int w;
  do {
    w = ::waitid(pid < 0 ? P_ALL : P_PID, pid < 0 ? 0 : static_cast<id_t>(pid), &info,
                 WEXITED | WNOWAIT);
  } while (w < 0 && errno == EINTR);
  if (w < 0) return -1;
  StopSignals::stopForwarding(info.si_pid);
  int status = 0;
  struct rusage ru;
  std::memset(&ru, 0, sizeof ru);
  pid_t got;
  do {
    got = ::wait4(info.si_pid, &status, 0, &ru);
  } while (got < 0 && errno == EINTR);
  if (got < 0) return -1;
  r = ChildResult{};
  if (WIFEXITED(status)) {
    r.exit_code = WEXITSTATUS(status);
  } else if (WIFSIGNALED(status)) {
    r.signal = WTERMSIG(status);
  }
  r.user_s = static_cast<double>(ru.ru_utime.tv_sec) + ru.ru_utime.tv_usec * 1e-6;
  r.sys_s = static_cast<double>(ru.ru_stime.tv_sec) + ru.ru_stime.tv_usec * 1e-6;
  r.max_rss_mb = static_cast<double>(ru.ru_maxrss) / 1024.0;
  return got;
}

ChildResult runChild(const std::vector<std::string>& argv, const std::string& stdout_path,
                     const std::string& stderr_path, ChildSignals signals) {
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = spawnChild(argv, stdout_path, stderr_path, signals);
  ChildResult r;
  if (waitChild(pid, r) != pid) throw UserError("lost the child process " + std::to_string(pid));
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

std::string lastLine(const std::string& path, std::size_t max_chars) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line)) {
    // Progress bars rewrite one line with '\r': keep the last segment.
    const auto cr = line.find_last_of('\r', line.size() > 0 ? line.size() - 1 : 0);
    if (cr != std::string::npos && cr + 1 < line.size()) line = line.substr(cr + 1);
    if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
  }
  while (!last.empty() && (last.back() == '\r' || last.back() == ' ')) last.pop_back();
  if (last.size() > max_chars) last = last.substr(0, max_chars) + "...";
  return last;
}

}  // namespace dpslam
