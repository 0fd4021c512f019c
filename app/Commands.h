#pragma once
/// The subcommands of `dpslam`. Each takes the arguments after its name and returns the exit
/// code; user errors are thrown as UserError and printed by main as one line.

#include <string>
#include <vector>

namespace dpslam {

using Args = std::vector<std::string>;

int runCommand(const Args& args);       // dpslam run CONFIG.ini ...
int simulateCommand(const Args& args);  // dpslam simulate CONFIG.ini --out DIR
int evalCommand(const Args& args);      // dpslam eval --traj ... (--gt | --relations | --map)

}  // namespace dpslam
