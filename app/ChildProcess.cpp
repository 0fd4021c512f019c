#include "app/ChildProcess.h"

#include "app/Config.h"

#include <fcntl.h>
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
                 const std::string& stderr_path) {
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
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int e = errno;
    for (int fd : {out_fd, err_fd, null_fd})
      if (fd >= 0) ::close(fd);
    throw UserError(std::string("cannot start a child process: ") + std::strerror(e));
  }
  if (pid == 0) {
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
  return pid;
}

pid_t waitChild(pid_t pid, ChildResult& r) {
  int status = 0;
  struct rusage ru;
  std::memset(&ru, 0, sizeof ru);
  pid_t got;
  do {
    got = ::wait4(pid, &status, 0, &ru);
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
                     const std::string& stderr_path) {
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = spawnChild(argv, stdout_path, stderr_path);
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
