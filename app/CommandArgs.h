#pragma once
/// The command line shared by `dpslam run`, `dpslam rbpf` and `dpslam compare`:
///   CONFIG.ini [--set SECTION.key=value]... [--out DIR] [--help], and for `dpslam rbpf`
///   [--log LOG]

#include "app/Commands.h"

#include <string>
#include <vector>

namespace dpslam {

struct ConfigCommandArgs {
  std::string config;                  ///< the one CONFIG.ini
  std::vector<std::string> overrides;  ///< --set values, in order
  std::string out;                     ///< --out, or empty
  std::string log;                     ///< --log (dpslam rbpf only), or empty
};

/// Parses `args` of `dpslam <command>`; --help prints `help` and exits 0. Throws UserError
/// naming the offending argument.
ConfigCommandArgs parseConfigCommandArgs(const Args& args, const std::string& command,
                                         const char* help);

}  // namespace dpslam
