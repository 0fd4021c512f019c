#pragma once
/// Writing outputs safely and reading inputs strictly.
///
/// Every output goes to a temporary name first, then is renamed, so a failure never leaves a
/// half-written file under its final name. Inputs are read through zlib, which reads plain files
/// as they are and gzip files decompressed; unlike MRPT's CFileGZInputStream (which returns 0,
/// i.e. "end of file", on corrupt data) a truncated or corrupt gzip stream is an error.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

namespace dpslam {

/// Writes `content` to `path` atomically (temporary file in the same folder, then rename).
/// Throws UserError naming the path on any failure.
void writeFileAtomic(const std::string& path, const std::string& content);

/// Calls `write(tmp_path)` to produce the file under a temporary name, checks that it exists,
/// then renames it to `path`. Removes the temporary on failure and rethrows.
void writeViaTemp(const std::string& path, const std::function<void(const std::string&)>& write);

/// An output written progressively (one line per step of a long run) under a temporary name in
/// the same folder, and renamed to its final name by commit(). Until then the final name does
/// not exist; destroyed uncommitted (an exception, a failed run), it removes the temporary.
/// Memory use does not grow with what is written. Throws UserError naming the final path.
class StreamingOutputFile {
 public:
  explicit StreamingOutputFile(const std::string& path);
  ~StreamingOutputFile();
  StreamingOutputFile(const StreamingOutputFile&) = delete;
  StreamingOutputFile& operator=(const StreamingOutputFile&) = delete;

  void write(const std::string& text);
  /// Flushes, syncs and renames the file into place. Nothing can be written afterwards.
  void commit();
  /// The temporary's path (for removal on a hard stop, see StopSignals::removeOnAbort).
  const std::string& tempPath() const { return tmp_; }
  const std::string& path() const { return path_; }

 private:
  [[noreturn]] void fail(int err);
  std::string path_, tmp_;
  std::FILE* f_ = nullptr;
};

/// True if `name` is the temporary name (see writeViaTemp) of a file named `final_name`,
/// whichever process wrote it.
bool isTemporaryNameOf(const std::string& name, const std::string& final_name);

/// Creates a folder (and parents). Throws UserError if impossible or not writable.
void ensureDirectory(const std::string& dir);

/// The longest line a line-based reader of input (logs, trajectories, relations, configs)
/// accepts: a longer one is an error naming the file and line, before it fills memory.
constexpr std::size_t kMaxLineBytes = std::size_t{1} << 20;

/// Opens `path` for reading (O_CLOEXEC) and returns the descriptor; throws UserError naming the
/// path unless it is a regular file: missing, a folder, a FIFO (which would block the open or
/// the reads), a device (/dev/zero: endless) or a socket. `what` names the kind of file in the
/// folder error ("file", "config file").
int openRegularFile(const std::string& path, const std::string& what = "file");

/// Reads a whole file, gunzipping it if its content is gzip (whatever its name). Throws
/// UserError naming the path if it is missing, not a regular file, unreadable, or a
/// truncated/corrupt gzip file.
std::string readFileMaybeGz(const std::string& path);

/// readFileMaybeGz for a line-based text: a line longer than kMaxLineBytes is an error naming
/// the path and line, raised once that much of it is read.
std::string readTextFileMaybeGz(const std::string& path);

/// Sequential reader of a plain or gzip-compressed file (detected by content). Reads in blocks,
/// so a large log is never held in memory as a whole. Non-copyable: owns the zlib handle.
class InputFile {
 public:
  /// Opens `path`; throws UserError if it is missing, not a regular file (see openRegularFile)
  /// or cannot be opened.
  explicit InputFile(const std::string& path);
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  /// Reads up to `n` bytes into `buf`; returns fewer only at the end of the data, 0 once the
  /// data is exhausted. Throws UserError "PATH: ..." on a read error, corrupt or truncated gzip.
  std::size_t read(void* buf, std::size_t n);
  /// Reads the next line (without the '\n' and a trailing '\r'); false at the end of the data.
  /// A last line without '\n' is returned too. A line longer than kMaxLineBytes is a UserError
  /// "PATH:LINE: ...", raised before more of it is read.
  bool getline(std::string& line);
  /// True if no byte is left (reads ahead one block if needed; the block is not lost).
  bool atEnd();
  /// Up to `n` bytes from the current position without consuming them.
  std::string peek(std::size_t n);
  /// True if the file is gzip-compressed (known after the first read or peek).
  bool compressed();
  /// Number of decompressed bytes consumed so far.
  std::uint64_t position() const { return consumed_; }
  const std::string& path() const { return path_; }

 private:
  bool fill(std::size_t min_bytes);  // ensures >= min_bytes buffered unless at the end
  std::string path_;
  void* gz_ = nullptr;  // gzFile, opaque here so zlib.h stays out of this header
  std::vector<char> buf_;
  std::size_t begin_ = 0;  // first unconsumed byte in buf_
  std::size_t end_ = 0;    // one past the last valid byte in buf_
  bool eof_ = false;       // zlib reported the clean end of the data
  std::uint64_t consumed_ = 0;
  std::size_t lines_ = 0;  // lines returned by getline
};

}  // namespace dpslam
