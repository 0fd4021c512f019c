#pragma once
/// Stopping a long run cleanly on SIGINT, SIGTERM or SIGHUP.
///
/// While a StopSignals object lives, the first such signal only records itself; the run checks
/// stopRequested() between steps, stops, and writes what it completed, marked incomplete. A
/// second signal restores the default action and re-raises it, so pressing Ctrl-C twice still
/// ends the process at once (outputs already renamed into place stay whole; nothing is left
/// under a final name half-written, because every output is written to a temporary name
/// first). SIGPIPE is ignored meanwhile, so a closed pipe on stderr cannot kill a run.
///
/// A process that runs children (dpslam batch) forwards both signals to them (forwardTo):
/// started in their own process group (spawnChild), they get each signal once, from it, whether
/// it was sent to the parent alone or to its process group (Ctrl-C).

#include <sys/types.h>

#include <string>

namespace dpslam {

class StopSignals {
 public:
  StopSignals();   ///< installs the handlers
  ~StopSignals();  ///< restores the previous handlers
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

  /// The first stop signal received since construction, or 0.
  static int received();
  static bool stopRequested() { return received() != 0; }
  /// "SIGINT", "SIGTERM", "SIGHUP" or "signal N".
  static const char* name(int sig);
  /// A file the second signal removes before ending the process (a temporary being streamed,
  /// which nothing else would clean up); an empty path clears it. One at a time.
  static void removeOnAbort(const std::string& path);
  /// Sends every stop signal this process receives from now on (the first and the second) to
  /// `pid` too, until stopForwarding(pid); a no-op while no StopSignals object lives. Throws
  /// UserError beyond 256 children at a time.
  static void forwardTo(pid_t pid);
  static void stopForwarding(pid_t pid);
  /// The conventional exit code of a process stopped by `sig`: 128 + sig.
  static int exitCode(int sig) { return 128 + sig; }
};

}  // namespace dpslam
