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
int rbpfCommand(const Args& args);      // dpslam rbpf CONFIG.ini ... (MRPT's RBPF-SLAM)
int compareCommand(const Args& args);   // dpslam compare CONFIG.ini --out DIR
int batchCommand(const Args& args);     // dpslam batch EXPERIMENTS.ini | --collect DIR

}  // namespace dpslam
