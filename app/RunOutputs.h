#pragma once
/// The output folder of `dpslam run`, kept honest: at any moment either summary.json says
/// "completed": true and every output belongs to that finished run, or it says
/// "completed": false (running, interrupted, stopped at a limit, failed).

#include "app/Json.h"

#include <string>
#include <vector>

namespace dpslam {

/// Every file `dpslam run` writes into its output folder.
const std::vector<std::string>& runOutputFiles();

/// Takes the exclusive lock of `dir` (its file .dpslam.lock) for the rest of the process, or
/// refuses the run with a UserError: two runs writing into one folder would remove and rename
/// each other's outputs. The lock ends with the process, however it ends.
void lockOutputFolder(const std::string& dir);

/// Prepares `dir` for a run, before any computing: creates and locks it (lockOutputFolder); writes
/// summary.json with `summary` (which must say "completed": false), proving the folder is writable;
/// writes config.ini (`effective_ini`); and removes the other outputs a previous run left there, so
/// the folder never mixes two runs. Throws UserError naming the folder or file.
void beginRunOutputs(const std::string& dir, const Json& summary, const std::string& effective_ini);

}  // namespace dpslam
