#pragma once
/// Writing outputs safely: every file goes to a temporary name first, then is renamed, so a
/// failure never leaves a half-written file under its final name.

#include <functional>
#include <string>

namespace dpslam {

/// Writes `content` to `path` atomically (temporary file in the same folder, then rename).
/// Throws UserError naming the path on any failure.
void writeFileAtomic(const std::string& path, const std::string& content);

/// Calls `write(tmp_path)` to produce the file under a temporary name, checks that it exists,
/// then renames it to `path`. Removes the temporary on failure and rethrows.
void writeViaTemp(const std::string& path, const std::function<void(const std::string&)>& write);

/// Creates a folder (and parents). Throws UserError if impossible or not writable.
void ensureDirectory(const std::string& dir);

/// Reads a whole file (transparently gunzipping `.gz`). Throws UserError naming the path.
std::string readFileMaybeGz(const std::string& path);

}  // namespace dpslam
