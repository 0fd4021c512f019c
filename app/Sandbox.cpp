#include "app/Sandbox.h"

#include "app/ProcStatus.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <new>
#include <string>
#include <utility>

// In sanitizer and libFuzzer builds: the callback a sanitizer runs before dying, which
// libFuzzer uses to save a crash input. A dying sandbox child must not report itself.
extern "C" void __sanitizer_set_death_callback(void (*callback)(void)) __attribute__((weak));
// In sanitizer builds: where reports go. A sandbox child's reports are about the hostile input
// it contains (e.g. MRPT writing through the null pointer its allocator returned), and must not
// reach the sanitizer log of a CI run; the same code on accepted input runs in the parent.
extern "C" void __sanitizer_set_report_fd(void* fd) __attribute__((weak));

#if defined(__SANITIZE_ADDRESS__)
#define DPSLAM_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DPSLAM_ASAN 1
#endif
#endif

#ifdef DPSLAM_ASAN
// Under AddressSanitizer, a failed `operator new` is a fatal report, never std::bad_alloc, so a
// sandboxed MRPT that asks for gigabytes would die in a slow, noisy report instead of throwing
// (which the reader turns into a clear error). These replacements allocate through malloc,
// which ASan still checks (overflows, use after free, leaks) and which returns null when
// allocator_may_return_null=1 (set below); only new/delete mismatches are no longer reported.
// Plain builds keep the standard operators, which throw already.
extern "C" const char* __asan_default_options() {
  return "allocator_may_return_null=1";
}
namespace {
void* allocateOrThrow(std::size_t n) {
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
}  // namespace
void* operator new(std::size_t n) {
  return allocateOrThrow(n);
}
void* operator new[](std::size_t n) {
  return allocateOrThrow(n);
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  return std::malloc(n ? n : 1);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
#endif

namespace dpslam {
namespace {

bool writeAll(int fd, const void* data, std::size_t n) {
  const auto* p = static_cast<const char*>(data);
  std::size_t done = 0;
  while (done < n) {
    const ssize_t w = ::write(fd, p + done, n - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    done += static_cast<std::size_t>(w);
  }
  return true;
}

/// Reads exactly n bytes; false at EOF or on an error.
bool readAll(int fd, void* data, std::size_t n) {
  auto* p = static_cast<char*>(data);
  std::size_t done = 0;
  while (done < n) {
    const ssize_t r = ::read(fd, p + done, n - done);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    done += static_cast<std::size_t>(r);
  }
  return true;
}

bool sendMessage(int fd, uint8_t status, const std::string& text) {
  const auto n = static_cast<uint32_t>(std::min<std::size_t>(text.size(), 65536));
  return writeAll(fd, &status, 1) && writeAll(fd, &n, 4) && writeAll(fd, text.data(), n);
}

// Reply status bytes.
constexpr uint8_t kReplyOk = 0, kReplyError = 1, kReplyOutOfMemory = 3;

/// The child: serves requests "double memory_mb, uint32 length, request" until its input
/// closes. Each request runs under its own memory limit; an exception is a reply, a crash
/// ends the child (the parent sees EOF and starts a new one next time).
[[noreturn]] void childMain(int in_fd, int out_fd, std::atomic<uint64_t>* progress,
                            const Sandbox::Work& work, pid_t parent) {
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);     // never outlive the reader waiting for us
  if (::getppid() != parent) ::_exit(0);  // it died before prctl
  for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT, SIGTRAP, SIGXCPU, SIGINT, SIGTERM})
    std::signal(sig, SIG_DFL);
  std::signal(SIGPIPE, SIG_IGN);
  if (__sanitizer_set_death_callback) __sanitizer_set_death_callback(nullptr);
  const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
  if (null >= 0) {
    ::dup2(null, 2);
    if (__sanitizer_set_report_fd)
      __sanitizer_set_report_fd(reinterpret_cast<void*>(static_cast<intptr_t>(null)));
  }
  struct rlimit core {};
  ::setrlimit(RLIMIT_CORE, &core);
  for (;;) {
    double memory_mb = 0;
    uint32_t n = 0;
    if (!readAll(in_fd, &memory_mb, sizeof memory_mb) || !readAll(in_fd, &n, 4)) ::_exit(0);
    std::string request(n, '\0');
    if (n > 0 && !readAll(in_fd, request.data(), n)) ::_exit(0);
    progress->store(0, std::memory_order_relaxed);
    limitAddressSpaceGrowth(memory_mb > 0 ? memory_mb : -1);
    uint8_t status = kReplyOk;
    std::string text;
    try {
      work(request, [progress](uint64_t v) { progress->store(v, std::memory_order_relaxed); });
    } catch (const std::bad_alloc&) {
      status = kReplyOutOfMemory;
      text = "out of memory";
    } catch (const std::exception& e) {
      status = kReplyError;
      text = e.what();
    } catch (...) {
      status = kReplyError;
      text = "unknown exception";
    }
    if (!sendMessage(out_fd, status, text)) ::_exit(0);
  }
}

}  // namespace

void limitAddressSpaceGrowth(double memory_mb) {
  // RLIMIT_AS bounds every mapping; RLIMIT_DATA (private writable mappings, Linux >= 4.7) also
  // bounds AddressSanitizer's allocator, which maps its chunks inside a range it reserved at
  // start-up and that RLIMIT_AS therefore does not see. Soft limits only: a later request may
  // raise them again (up to the hard limit).
  for (const auto& [resource, key] : {std::pair{RLIMIT_AS, "VmSize"}, {RLIMIT_DATA, "VmData"}}) {
    struct rlimit r {};
    if (::getrlimit(resource, &r) != 0) continue;
    const double now = static_cast<double>(selfStatusBytes(key).value_or(0));
    if (memory_mb > 0 && now > 0) {
      const double want = now + memory_mb * 1024.0 * 1024.0;
      r.rlim_cur = (r.rlim_max != RLIM_INFINITY && want > static_cast<double>(r.rlim_max))
                       ? r.rlim_max
                       : static_cast<rlim_t>(want);
    } else {
      r.rlim_cur = r.rlim_max;
    }
    ::setrlimit(resource, &r);
  }
}

std::string signalName(int sig) {
  switch (sig) {
    case SIGSEGV:
      return "SIGSEGV";
    case SIGBUS:
      return "SIGBUS";
    case SIGABRT:
      return "SIGABRT";
    case SIGFPE:
      return "SIGFPE";
    case SIGILL:
      return "SIGILL";
    case SIGKILL:
      return "SIGKILL";
    case SIGXCPU:
      return "SIGXCPU";
    default:
      return "signal " + std::to_string(sig);
  }
}

Sandbox::Sandbox(Work work) : work_(std::move(work)) {}

Sandbox::~Sandbox() {
  std::lock_guard<std::mutex> lock(mutex_);
  stop();
  if (shared_) ::munmap(shared_, sizeof(std::atomic<uint64_t>));
}

bool Sandbox::start() {
  if (!shared_) {
    void* m = ::mmap(nullptr, sizeof(std::atomic<uint64_t>), PROT_READ | PROT_WRITE,
                     MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    if (m == MAP_FAILED) return false;
    shared_ = new (m) std::atomic<uint64_t>(0);
  }
  int down[2], up[2];
  if (::pipe2(down, O_CLOEXEC) != 0) return false;
  if (::pipe2(up, O_CLOEXEC) != 0) {
    ::close(down[0]);
    ::close(down[1]);
    return false;
  }
  std::fflush(nullptr);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    for (int fd : {down[0], down[1], up[0], up[1]}) ::close(fd);
    return false;
  }
  if (pid == 0) {
    ::close(down[1]);
    ::close(up[0]);
    childMain(down[0], up[1], static_cast<std::atomic<uint64_t>*>(shared_), work_, parent);
  }
  ::close(down[0]);
  ::close(up[1]);
  pid_ = pid;
  to_child_ = down[1];
  from_child_ = up[0];
  return true;
}

void Sandbox::stop() {
  if (pid_ < 0) return;
  ::close(to_child_);
  ::close(from_child_);
  ::kill(pid_, SIGKILL);
  while (::waitpid(pid_, nullptr, 0) < 0 && errno == EINTR) {
  }
  pid_ = -1;
  to_child_ = from_child_ = -1;
}

SandboxOutcome Sandbox::run(const std::string& request, double memory_mb, double timeout_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  SandboxOutcome out;
  if (pid_ < 0 && !start()) return out;  // kUnavailable
  auto* progress = static_cast<std::atomic<uint64_t>*>(shared_);
  const auto n = static_cast<uint32_t>(request.size());
  if (!writeAll(to_child_, &memory_mb, sizeof memory_mb) || !writeAll(to_child_, &n, 4) ||
      !writeAll(to_child_, request.data(), n)) {
    // The child is gone (it died after its last reply): start another, once.
    stop();
    if (!start() || !writeAll(to_child_, &memory_mb, sizeof memory_mb) ||
        !writeAll(to_child_, &n, 4) || !writeAll(to_child_, request.data(), n)) {
      stop();
      return out;
    }
  }
  // Wait for the reply, the child's death (EOF), or the deadline.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  bool ready = false, timed_out = false;
  for (;;) {
    const double left =
        std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) {
      timed_out = true;
      break;
    }
    struct pollfd p {
      from_child_, POLLIN, 0
    };
    const int r = ::poll(&p, 1, static_cast<int>(std::min(left * 1000.0, 60000.0)) + 1);
    if (r < 0 && errno == EINTR) continue;
    if (r > 0) {
      ready = true;
      break;
    }
  }
  out.progress = progress->load();
  uint8_t status = 0;
  uint32_t len = 0;
  if (ready && readAll(from_child_, &status, 1) && readAll(from_child_, &len, 4)) {
    std::string text(len, '\0');
    if (len == 0 || readAll(from_child_, text.data(), len)) {
      for (char& c : text)
        if (c == '\n' || c == '\r') c = ' ';
      out.message = text;
      out.kind = status == kReplyOk ? SandboxOutcome::Kind::kOk : SandboxOutcome::Kind::kError;
      return out;
    }
  }
  // No reply: the child died, or is stuck.
  if (timed_out) {
    stop();
    out.kind = SandboxOutcome::Kind::kTimedOut;
    return out;
  }
  int wstatus = 0;
  ::close(to_child_);
  ::close(from_child_);
  while (::waitpid(pid_, &wstatus, 0) < 0 && errno == EINTR) {
  }
  pid_ = -1;
  to_child_ = from_child_ = -1;
  out.kind = SandboxOutcome::Kind::kCrashed;
  out.signal = WIFSIGNALED(wstatus) ? WTERMSIG(wstatus) : 0;
  out.exit_code = WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : 0;
  return out;
}

}  // namespace dpslam
