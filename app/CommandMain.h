#pragma once
/// What the `dpslam` program and its helper `dpslam-rbpf` share: running one subcommand with
/// one-line errors, and handing a subcommand over to a helper program.

#include "app/Commands.h"

#include <string>

namespace dpslam {

/// Runs fn(args) as `dpslam NAME` does: its exit code, or 1 after one line
/// "dpslam NAME: error: ..." on stderr when it throws.
int runSubcommand(const char* name, int (*fn)(const Args&), const Args& args);

/// The path of the helper program `name` in this executable's folder (where the build and an
/// install put both).
std::string helperProgramPath(const std::string& name);

/// Replaces this process by the helper program `name` run with `args` (so its exit code, output
/// and resource use are the command's); throws UserError if it cannot be started.
[[noreturn]] void execHelperProgram(const std::string& name, const Args& args);

/// One malloc arena for all threads, as every dpslam program runs.
void configureMalloc();

}  // namespace dpslam
