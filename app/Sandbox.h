#pragma once
/// Running code that may crash, hang or exhaust memory on hostile input in a child process.
///
/// MRPT's deserialiser trusts the lengths it reads: a corrupt rawlog can make it allocate
/// gigabytes (a string or vector length field of 2^32), write through the null pointer its
/// aligned allocator returns when memory runs out, or crash otherwise. The rawlog and gridmap
/// readers first read the file in a Sandbox (MrptSandbox.h): a forked child whose address
/// space may grow only by a budget per request, so that such an input ends as a clear error
/// instead of an out-of-memory kill or a crash. The child serves requests until it dies (then
/// the next request starts a new one), so a program reading many files (or a fuzzer) forks
/// rarely.

#include <sys/types.h>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>

namespace dpslam {

struct SandboxOutcome {
  enum class Kind {
    kOk,          ///< the work returned
    kError,       ///< the work threw; `message` is what() (one line)
    kCrashed,     ///< the child died: `signal` (0 if it exited), `exit_code`
    kTimedOut,    ///< no result within the time limit (the child was killed)
    kUnavailable  ///< no child could be started (fork or pipe failed): run in-process
  };
  Kind kind = Kind::kUnavailable;
  std::string message;
  int signal = 0;
  int exit_code = 0;
  uint64_t progress = 0;  ///< the last value the work reported
};

class Sandbox {
 public:
  /// `work(request, report)` runs in the child for each request; `report(v)` publishes
  /// progress (e.g. the entry being read). It may call limitAddressSpaceGrowth.
  using Work =
      std::function<void(const std::string& request, const std::function<void(uint64_t)>& report)>;
  explicit Sandbox(Work work);
  ~Sandbox();  ///< ends the child
  Sandbox(const Sandbox&) = delete;
  Sandbox& operator=(const Sandbox&) = delete;

  /// Runs the work on `request` in the child, its address space allowed to grow by at most
  /// `memory_mb` (<= 0: no limit) beyond its size when the request starts; waits at most
  /// `timeout_s`. The child keeps no result but the outcome: use it to validate. Thread-safe.
  SandboxOutcome run(const std::string& request, double memory_mb, double timeout_s);

 private:
  bool start();
  void stop();
  Work work_;
  std::mutex mutex_;
  pid_t pid_ = -1;
  int to_child_ = -1, from_child_ = -1;
  void* shared_ = nullptr;  // std::atomic<uint64_t>: the progress
};

/// In a sandbox child: limits the address space to its current size plus `memory_mb` (soft
/// limits, so the next request can set its own).
void limitAddressSpaceGrowth(double memory_mb);

/// "SIGSEGV", "SIGABRT", ... or "signal N".
std::string signalName(int sig);

}  // namespace dpslam
