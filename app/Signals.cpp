#include "app/Signals.h"

#include "app/Config.h"

#include <csignal>
#include <cstdio>
#include <cstring>
#include <string>

#include <unistd.h>

namespace dpslam {
namespace {

volatile std::sig_atomic_t g_received = 0;
constexpr int kStopSignals[] = {SIGINT, SIGTERM, SIGHUP};
struct sigaction g_previous[3];
struct sigaction g_previous_pipe;
char g_abort_path[4096];  // removed by the second signal if g_abort_set
volatile std::sig_atomic_t g_abort_set = 0;
constexpr int kMaxForwarded = 256;
volatile std::sig_atomic_t g_forward[kMaxForwarded];  // children's pids; 0: a free slot
volatile std::sig_atomic_t g_owner = 0;               // the pid that installed the handlers

extern "C" void onStopSignal(int sig) {
  // A child between fork and exec runs this handler too: only the parent forwards (getpid
  // and kill are async-signal-safe).
  if (g_owner != 0 && ::getpid() == g_owner)
    for (int i = 0; i < kMaxForwarded; ++i)
      if (g_forward[i] > 0) ::kill(static_cast<pid_t>(g_forward[i]), sig);
  if (g_received != 0) {
    // Second signal: give up at once, as the default action would (unlink is
    // async-signal-safe).
    if (g_abort_set) ::unlink(g_abort_path);
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  g_received = sig;
}

}  // namespace

StopSignals::StopSignals() {
  g_received = 0;
  g_owner = static_cast<std::sig_atomic_t>(::getpid());
  struct sigaction sa {};
  sa.sa_handler = onStopSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;  // blocking reads and writes resume instead of failing with EINTR
  for (int i = 0; i < 3; ++i) sigaction(kStopSignals[i], &sa, &g_previous[i]);
  struct sigaction ignore {};
  ignore.sa_handler = SIG_IGN;
  sigemptyset(&ignore.sa_mask);
  sigaction(SIGPIPE, &ignore, &g_previous_pipe);
}

StopSignals::~StopSignals() {
  g_abort_set = 0;
  g_owner = 0;
  for (int i = 0; i < 3; ++i) sigaction(kStopSignals[i], &g_previous[i], nullptr);
  sigaction(SIGPIPE, &g_previous_pipe, nullptr);
}

void StopSignals::removeOnAbort(const std::string& path) {
  g_abort_set = 0;
  if (path.empty() || path.size() >= sizeof g_abort_path) return;
  std::memcpy(g_abort_path, path.c_str(), path.size() + 1);
  g_abort_set = 1;
}

void StopSignals::forwardTo(pid_t pid) {
  if (pid <= 0) return;
  for (int i = 0; i < kMaxForwarded; ++i)
    if (g_forward[i] == 0) {
      g_forward[i] = static_cast<std::sig_atomic_t>(pid);
      return;
    }
  throw UserError("more than " + std::to_string(kMaxForwarded) +
                  " child processes to forward stop signals to");
}

void StopSignals::stopForwarding(pid_t pid) {
  for (int i = 0; i < kMaxForwarded; ++i)
    if (g_forward[i] == static_cast<std::sig_atomic_t>(pid)) g_forward[i] = 0;
}

int StopSignals::received() {
  return static_cast<int>(g_received);
}

const char* StopSignals::name(int sig) {
  switch (sig) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    case SIGHUP:
      return "SIGHUP";
    default: {
      static thread_local char buf[32];
      std::snprintf(buf, sizeof buf, "signal %d", sig);
      return buf;
    }
  }
}

}  // namespace dpslam
