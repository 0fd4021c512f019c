#include "app/FileUtil.h"

#include "app/Config.h"

#include <zlib.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace dpslam {
namespace fs = std::filesystem;

namespace {
std::string tempNameFor(const std::string& path) {
  const fs::path p(path);
  return (p.parent_path() / ("." + p.filename().string() + ".tmp" + std::to_string(::getpid())))
      .string();
}
constexpr std::size_t kBlock = 1 << 16;

/// Throws UserError unless `st` is a regular file's.
void requireRegular(const std::string& path, const struct stat& st, const std::string& what) {
  const mode_t m = st.st_mode;
  if (S_ISREG(m)) return;
  if (S_ISDIR(m)) throw UserError(path + ": is a folder, not a " + what);
  const char* kind = S_ISFIFO(m)   ? "a FIFO (named pipe)"
                     : S_ISCHR(m)  ? "a character device"
                     : S_ISBLK(m)  ? "a block device"
                     : S_ISSOCK(m) ? "a socket"
                                   : "a special file";
  throw UserError(path + ": is " + kind + ", not a regular " + what);
}

std::string lineTooLong(const std::string& path, std::size_t line_no) {
  return path + ":" + std::to_string(line_no) + ": line longer than " +
         std::to_string(kMaxLineBytes) + " bytes (1 MiB): not a text file of this format";
}

/// Makes a rename durable: the folder's entry reaches the disk (best effort: some file systems
/// cannot sync folders, and the data itself was synced already).
void syncParentDirectory(const std::string& path) {
  std::string dir = fs::path(path).parent_path().string();
  if (dir.empty()) dir = ".";
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}
}  // namespace

void writeViaTemp(const std::string& path, const std::function<void(const std::string&)>& write) {
  const std::string tmp = tempNameFor(path);
  try {
    write(tmp);
    std::error_code ec;
    if (!fs::exists(tmp, ec)) throw UserError(path + ": writer produced no file");
    fs::rename(tmp, path, ec);
    if (ec) throw UserError(path + ": cannot rename temporary file: " + ec.message());
    syncParentDirectory(path);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

void writeFileAtomic(const std::string& path, const std::string& content) {
  writeViaTemp(path, [&](const std::string& tmp) {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) throw UserError(path + ": cannot write: " + std::strerror(errno));
    errno = 0;
    const size_t n = content.empty() ? 0 : std::fwrite(content.data(), 1, content.size(), f);
    int err = errno;
    // Flushed and synced before the rename, so the final name never shows a file that a full
    // disk or a crash cut short.
    const bool flushed = std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
    if (!err) err = errno;
    const bool closed = std::fclose(f) == 0;
    if (!err) err = errno;
    if (n != content.size() || !flushed || !closed)
      throw UserError(path + ": write failed: " + std::strerror(err ? err : EIO));
  });
}

StreamingOutputFile::StreamingOutputFile(const std::string& path)
    : path_(path), tmp_(tempNameFor(path)) {
  f_ = std::fopen(tmp_.c_str(), "wb");
  if (!f_) throw UserError(path_ + ": cannot write: " + std::strerror(errno));
}

StreamingOutputFile::~StreamingOutputFile() {
  if (!f_) return;
  std::fclose(f_);
  std::error_code ec;
  fs::remove(tmp_, ec);
}

void StreamingOutputFile::fail(int err) {
  if (f_) std::fclose(f_);
  f_ = nullptr;
  std::error_code ec;
  fs::remove(tmp_, ec);
  throw UserError(path_ + ": write failed: " + std::strerror(err ? err : EIO));
}

void StreamingOutputFile::write(const std::string& text) {
  if (!f_) throw UserError(path_ + ": written after it was committed");
  errno = 0;
  if (!text.empty() && std::fwrite(text.data(), 1, text.size(), f_) != text.size()) fail(errno);
}

void StreamingOutputFile::commit() {
  if (!f_) throw UserError(path_ + ": committed twice");
  errno = 0;
  if (std::fflush(f_) != 0 || ::fsync(::fileno(f_)) != 0) fail(errno);
  std::FILE* f = f_;
  f_ = nullptr;  // closed below whatever fclose returns
  if (std::fclose(f) != 0) fail(errno);
  std::error_code ec;
  fs::rename(tmp_, path_, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp_, ignored);
    throw UserError(path_ + ": cannot rename temporary file: " + ec.message());
  }
  syncParentDirectory(path_);
}

bool isTemporaryNameOf(const std::string& name, const std::string& final_name) {
  const std::string prefix = "." + final_name + ".tmp";
  return name.size() > prefix.size() && name.compare(0, prefix.size(), prefix) == 0 &&
         std::all_of(name.begin() + static_cast<std::ptrdiff_t>(prefix.size()), name.end(),
                     [](char c) { return c >= '0' && c <= '9'; });
}

void ensureDirectory(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir, ec))
    throw UserError(dir + ": cannot create output folder: " + ec.message());
  if (::access(dir.c_str(), W_OK) != 0)
    throw UserError(dir + ": output folder is not writable: " + std::strerror(errno));
}

int openRegularFile(const std::string& path, const std::string& what) {
  // stat first, so that a device is never opened (opening some has effects); then the open
  // does not wait (O_NONBLOCK) should the path have become a FIFO since, and fstat checks
  // what was opened.
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    const int err = errno;
    if (err == ENOENT || err == ENOTDIR) throw UserError(path + ": no such file");
    throw UserError(path + ": cannot open: " + std::strerror(err));
  }
  requireRegular(path, st, what);
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
  if (fd < 0) throw UserError(path + ": cannot open: " + std::strerror(errno));
  try {
    if (::fstat(fd, &st) != 0) throw UserError(path + ": cannot open: " + std::strerror(errno));
    requireRegular(path, st, what);
    const int flags = ::fcntl(fd, F_GETFL);
    if (flags < 0 || ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK) != 0)
      throw UserError(path + ": cannot open: " + std::strerror(errno));
  } catch (...) {
    ::close(fd);
    throw;
  }
  return fd;
}

std::string readFileMaybeGz(const std::string& path) {
  InputFile in(path);
  std::string out;
  char buf[kBlock];
  for (;;) {
    const std::size_t n = in.read(buf, sizeof(buf));
    if (n == 0) break;
    out.append(buf, n);
  }
  return out;
}

std::string readTextFileMaybeGz(const std::string& path) {
  InputFile in(path);
  std::string out;
  char buf[kBlock];
  std::size_t line_no = 1, line_bytes = 0;  // the line being read, and its bytes so far
  for (;;) {
    const std::size_t n = in.read(buf, sizeof(buf));
    if (n == 0) break;
    for (const char* p = buf; p < buf + n;) {
      const auto* nl = static_cast<const char*>(std::memchr(p, '\n', buf + n - p));
      const auto k = static_cast<std::size_t>((nl ? nl : buf + n) - p);
      if (line_bytes + k > kMaxLineBytes) throw UserError(lineTooLong(path, line_no));
      if (!nl) {
        line_bytes += k;
        break;
      }
      ++line_no;
      line_bytes = 0;
      p = nl + 1;
    }
    out.append(buf, n);
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// InputFile

InputFile::InputFile(const std::string& path) : path_(path) {
  const int fd = openRegularFile(path);
  gzFile f = gzdopen(fd, "rb");
  if (!f) {
    ::close(fd);
    throw UserError(path + ": cannot open: " + std::strerror(errno ? errno : EIO));
  }
  gzbuffer(f, 1 << 17);
  gz_ = f;
}

InputFile::~InputFile() {
  if (gz_) gzclose_r(static_cast<gzFile>(gz_));
}

bool InputFile::fill(std::size_t min_bytes) {
  while (end_ - begin_ < min_bytes && !eof_) {
    if (begin_ > 0) {  // compact
      std::memmove(buf_.data(), buf_.data() + begin_, end_ - begin_);
      end_ -= begin_;
      begin_ = 0;
    }
    const std::size_t want = std::max(kBlock, min_bytes);
    if (buf_.size() < end_ + want) buf_.resize(end_ + want);
    auto f = static_cast<gzFile>(gz_);
    const int n = gzread(f, buf_.data() + end_, static_cast<unsigned>(want));
    int err = Z_OK;
    const char* msg = gzerror(f, &err);
    if (n < 0 || (err != Z_OK && err != Z_BUF_ERROR)) {
      if (err == Z_ERRNO) throw UserError(path_ + ": read error: " + std::strerror(errno));
      // zlib prefixes its message with the name given to gzdopen: "<fd:5>: ".
      std::string why = msg && *msg ? msg : "zlib error";
      if (why.rfind("<fd:", 0) == 0 && why.find(">: ") != std::string::npos)
        why.erase(0, why.find(">: ") + 3);
      throw UserError(path_ + ": corrupt gzip data (" + why + ")");
    }
    end_ += static_cast<std::size_t>(n);
    if (n == 0) {
      // zlib: Z_BUF_ERROR at the end means the input ended in the middle of a gzip stream.
      if (err == Z_BUF_ERROR)
        throw UserError(path_ + ": truncated gzip file (unexpected end of compressed data)");
      eof_ = true;
    }
  }
  return end_ - begin_ >= min_bytes;
}

std::size_t InputFile::read(void* out, std::size_t n) {
  std::size_t done = 0;
  auto* dst = static_cast<char*>(out);
  while (done < n) {
    if (begin_ == end_ && !fill(1)) break;
    const std::size_t k = std::min(n - done, end_ - begin_);
    std::memcpy(dst + done, buf_.data() + begin_, k);
    begin_ += k;
    done += k;
  }
  consumed_ += done;
  return done;
}

bool InputFile::getline(std::string& line) {
  line.clear();
  for (;;) {
    if (begin_ == end_ && !fill(1)) {
      if (line.empty()) return false;
      break;
    }
    const char* start = buf_.data() + begin_;
    const auto* nl = static_cast<const char*>(std::memchr(start, '\n', end_ - begin_));
    const auto k = static_cast<std::size_t>((nl ? nl : buf_.data() + end_) - start);
    if (line.size() + k > kMaxLineBytes) throw UserError(lineTooLong(path_, lines_ + 1));
    line.append(start, k);
    if (nl) {
      begin_ += k + 1;
      consumed_ += k + 1;
      break;
    }
    consumed_ += k;
    begin_ = end_;
  }
  ++lines_;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return true;
}

bool InputFile::atEnd() {
  return !fill(1);
}

std::string InputFile::peek(std::size_t n) {
  fill(n);
  return std::string(buf_.data() + begin_, std::min(n, end_ - begin_));
}

bool InputFile::compressed() {
  fill(1);
  return gzdirect(static_cast<gzFile>(gz_)) == 0;
}

}  // namespace dpslam
