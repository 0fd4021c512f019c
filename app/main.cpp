// dpslam: DP-SLAM for mobile robots. This file only dispatches subcommands and turns errors
// into one-line messages with a non-zero exit code.

#include "app/CommandMain.h"
#include "app/Commands.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#ifdef DPSLAM_USE_MIMALLOC
#include <mimalloc.h>
#endif

namespace {

struct CommandEntry {
  const char* name;
  int (*fn)(const dpslam::Args&);
  const char* summary;
};

// `dpslam rbpf` is the helper program dpslam-rbpf (app/rbpf_main.cpp): it alone loads mrpt-slam.
int rbpfInHelper(const dpslam::Args& args) {
  dpslam::execHelperProgram("dpslam-rbpf", args);
}

const CommandEntry kCommands[] = {
    {"run", dpslam::runCommand, "run DP-SLAM on a log and write map, trajectory and stats"},
    {"simulate", dpslam::simulateCommand,
     "drive the simulated robot through a world and write a rawlog with ground truth"},
    {"eval", dpslam::evalCommand, "score a trajectory or a map against ground truth"},
    {"rbpf", rbpfInHelper, "MRPT's stock RBPF-SLAM on a log (compare's baseline)"},
    {"compare", dpslam::compareCommand, "DP-SLAM vs MRPT RBPF on one log: report.md/html"},
    {"batch", dpslam::batchCommand, "run an experiment grid in parallel; results.csv, summary.md"},
};

void printHelp() {
  std::printf(
      "dpslam - DP-SLAM (distributed particle SLAM) for mobile robots\n\n"
      "usage: dpslam <command> [options]\n\ncommands:\n");
  for (const auto& c : kCommands) std::printf("  %-10s %s\n", c.name, c.summary);
  std::printf("\n'dpslam <command> --help' describes the options of a command.\n");
}

}  // namespace

int main(int argc, char** argv) {
  dpslam::configureMalloc();
#ifdef DPSLAM_USE_MIMALLOC
  // 2 MiB pages for the heap (transparent huge pages, asked for with madvise): a map's entries
  // spread over hundreds of MB and are read at random (fewer TLB misses is the likely reason;
  // this VM has no TLB counters to show it). 10,000 sonar particles: steps 250-300 7 % faster,
  // 15 MB more resident (docs/benchmarks.md, "The allocator"). MIMALLOC_LARGE_OS_PAGES=0 turns it
  // off.
  if (!std::getenv("MIMALLOC_LARGE_OS_PAGES"))
    mi_option_set_enabled(mi_option_large_os_pages, true);
#endif
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
    printHelp();
    return argc < 2 ? 2 : 0;
  }
  const std::string name = argv[1];
  for (const auto& c : kCommands)
    if (name == c.name)
      return dpslam::runSubcommand(c.name, c.fn, dpslam::Args(argv + 2, argv + argc));
  std::fprintf(stderr, "dpslam: unknown command '%s' (try 'dpslam --help')\n", name.c_str());
  return 2;
}
