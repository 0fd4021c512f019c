// dpslam-rbpf: the helper program behind `dpslam rbpf` (and the baseline of `dpslam compare`).
// MRPT's RBPF-SLAM lives in mrpt-slam, which pulls in some 120 shared libraries that DP-SLAM
// does not need; keeping it in its own program keeps them out of every `dpslam run`.

#include "app/CommandMain.h"

int main(int argc, char** argv) {
  dpslam::configureMalloc();
  return dpslam::runSubcommand("rbpf", dpslam::rbpfCommand, dpslam::Args(argv + 1, argv + argc));
}
