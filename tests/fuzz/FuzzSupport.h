#pragma once
/// Helpers shared by the fuzz targets.

#include "app/Config.h"
#include "app/Log.h"

#include <cstddef>
#include <cstdint>
#include <string>

namespace dpslam::fuzz {

/// Names the input being replayed (a file), so that fail() can say which one broke.
void setCurrentInput(const std::string& name);

/// Prints "fuzz target NAME: invariant violated: WHAT" (and the replayed input) and aborts.
[[noreturn]] void fail(const char* target, const std::string& what);

/// Checks `cond`, else fail(target, what).
inline void check(bool cond, const char* target, const std::string& what) {
  if (!cond) fail(target, what);
}

/// The bytes as a readable file, for readers that take a path: one memfd per process,
/// rewritten for every input; its path is "/proc/self/fd/N".
const std::string& inputAsFile(const uint8_t* data, std::size_t size);

/// A UserError must be one line, non-empty, and start with `origin` (the file or config the
/// message is about).
void checkUserError(const char* target, const UserError& e, const std::string& origin);

/// What the filter needs of a log: steps, finite numbers, sizes that agree, ranges >= 0,
/// "valid" readings inside (0, max range), positive finite maximum ranges.
void checkLog(const char* target, const Log& log);

}  // namespace dpslam::fuzz
