#pragma once
/// Running dpslam subcommands as child processes and measuring them honestly: wall time from
/// the parent's clock, CPU time and peak resident set from the kernel's accounting of that one
/// child (wait4's rusage: ru_utime + ru_stime, ru_maxrss). A child that exec'd a fresh image
/// reports its own peak, not the parent's.

#include <sys/types.h>
#include <string>
#include <vector>

namespace dpslam {

/// The path of the running executable (/proc/self/exe resolved), for re-executing ourselves.
std::string selfExecutable();

struct ChildResult {
  int exit_code = -1;     ///< the exit status, or -1 if the child was killed by a signal
  int signal = 0;         ///< the signal that killed it (0 if it exited)
  double wall_s = 0;      ///< from spawn to reaping, measured by the parent
  double user_s = 0;      ///< ru_utime of the child
  double sys_s = 0;       ///< ru_stime of the child
  double max_rss_mb = 0;  ///< ru_maxrss of the child (MiB; the kernel reports KiB)

  bool ok() const { return exit_code == 0; }
  double cpu_s() const { return user_s + sys_s; }
  /// "exit code 3" / "killed by signal 9 (Killed)".
  std::string describe() const;
};

/// What a child gets of the parent's stop signals.
enum class ChildSignals {
  kShared,   ///< the parent's process group: a signal to the group reaches it directly
  kForward,  ///< its own process group, and StopSignals forwards the parent's to it (so it gets
             ///< each once, and a signal sent to the parent alone does not orphan it)
};

/// Starts `argv` (argv[0] is the program path, not searched in PATH) with stdin from /dev/null
/// and stdout/stderr appended to the given files (empty: inherited). Returns the pid. Throws
/// UserError if the process cannot be created. A program that cannot be executed shows up as
/// a child exiting with code 127 and a message in its stderr file. With kForward, a stop signal
/// the parent received before the child could be registered is sent to it at once.
pid_t spawnChild(const std::vector<std::string>& argv, const std::string& stdout_path,
                 const std::string& stderr_path, ChildSignals signals = ChildSignals::kShared);

/// Waits for the child `pid` (or any child, pid = -1) and fills `result` (wall_s is left 0:
/// the caller knows when it started the child). Returns the reaped pid; -1 if there is none.
/// The child's stop signals are no longer forwarded before its pid can be reused.
pid_t waitChild(pid_t pid, ChildResult& result);

/// spawnChild + waitChild, with wall_s filled in.
ChildResult runChild(const std::vector<std::string>& argv, const std::string& stdout_path,
                     const std::string& stderr_path, ChildSignals signals = ChildSignals::kShared);

/// The last non-empty line of a text file (e.g. a child's one-line error), at most `max_chars`.
std::string lastLine(const std::string& path, std::size_t max_chars = 400);

}  // namespace dpslam
