#pragma once
/// Reading an MRPT file (a rawlog, a gridmap) in a Sandbox (see Sandbox.h): the memory and time
/// such a read may take, and the error its failure is, shared by every reader of MRPT files.

#include "app/Sandbox.h"

#include <string>

namespace dpslam {

/// In a sandbox child, before MRPT reads `path`: limits the child's memory growth to 16 MB plus
/// 16 times the size of the file's (decompressed) data, since a real object never needs much
/// more memory than its bytes; at most `limit_mb` (<= 0: 80 % of the machine's memory), but
/// never below 16 MB. A gzipped file's data is counted only up to where the budget reaches the
/// limit: a small gzip can hold terabytes of zeros.
void limitMemoryToReadMrptFile(const std::string& path, double limit_mb);

/// The time a sandboxed read of `path` may take (s): 120 plus 30 per MB of the file.
double mrptReadTimeoutS(const std::string& path);

/// Throws the UserError that a failed sandboxed read of an MRPT `file_kind` ("rawlog",
/// "gridmap") is: `at` begins it ("PATH: ", "PATH: entry N: "); an error the read threw is
/// passed on as it is. Returns if the read succeeded, or if no sandbox could be started (the
/// read then runs in-process, unguarded).
void throwIfMrptReadFailed(const SandboxOutcome& outcome, const std::string& at,
                           const std::string& file_kind, double timeout_s);

}  // namespace dpslam
