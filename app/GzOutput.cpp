#include "app/GzOutput.h"

#include "app/Config.h"
#include "app/FileUtil.h"

#include <mrpt/io/CStream.h>
#include <mrpt/serialization/CArchive.h>

#include <zlib.h>

#include <fcntl.h>
#include <unistd.h>
#include <cerrno>
#include <cstring>
#include <limits>

namespace dpslam {
namespace {

/// An mrpt::io::CStream that writes through zlib to a file descriptor and remembers the first
/// error (MRPT turns a short write into an exception; the message kept here is the real one).
class GzFdStream final : public mrpt::io::CStream {
 public:
  GzFdStream(gzFile gz) : gz_(gz) {}
  size_t Read(void*, size_t) override { return 0; }
  size_t Write(const void* buf, size_t n) override {
    const auto* p = static_cast<const char*>(buf);
    size_t done = 0;
    while (done < n) {
      const auto chunk =
          static_cast<unsigned>(std::min<size_t>(n - done, std::numeric_limits<int>::max() / 2));
      const int w = gzwrite(gz_, p + done, chunk);
      if (w <= 0) {
        noteError();
        return done;
      }
      done += static_cast<size_t>(w);
    }
    written_ += done;
    return done;
  }
  uint64_t Seek(int64_t, CStream::TSeekOrigin) override { return written_; }
  uint64_t getTotalBytesCount() const override { return written_; }
  uint64_t getPosition() const override { return written_; }
  std::string getStreamDescription() const override { return "gzip output"; }
  void noteError() {
    if (!error_.empty()) return;
    int zerr = Z_OK;
    const char* msg = gzerror(gz_, &zerr);
    error_ = zerr == Z_ERRNO ? std::strerror(errno ? errno : EIO) : (msg ? msg : "zlib error");
  }
  const std::string& error() const { return error_; }

 private:
  gzFile gz_;
  uint64_t written_ = 0;
  std::string error_;
};

}  // namespace

void writeMrptGz(const std::string& path, const std::string& what,
                 const std::function<void(mrpt::serialization::CArchive&)>& fill, int level) {
  writeViaTemp(path, [&](const std::string& tmp) {
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw UserError(path + ": cannot write: " + std::strerror(errno));
    const int gz_fd = ::dup(fd);
    const char mode[] = {'w', 'b', static_cast<char>('0' + std::max(0, std::min(9, level))), 0};
    gzFile gz = gz_fd >= 0 ? gzdopen(gz_fd, mode) : nullptr;
    if (!gz) {
      if (gz_fd >= 0) ::close(gz_fd);
      ::close(fd);
      throw UserError(path + ": cannot write: cannot start gzip compression");
    }
    GzFdStream stream(gz);
    std::string error;
    try {
      auto arch = mrpt::serialization::archiveFrom(stream);
      fill(arch);
    } catch (const std::exception& e) {
      error = stream.error().empty() ? std::string(e.what()) : stream.error();
    }
    // gzclose flushes the last compressed block: on a full disk this is where it fails.
    const int zc = gzclose(gz);
    if (error.empty() && zc != Z_OK) error = zc == Z_ERRNO ? std::strerror(errno) : "zlib error";
    if (error.empty() && ::fsync(fd) != 0) error = std::strerror(errno);
    if (::close(fd) != 0 && error.empty()) error = std::strerror(errno);
    if (!error.empty()) {
      // MRPT's messages span lines; the first line says enough.
      throw UserError(path + ": cannot write " + what + ": " + error.substr(0, error.find('\n')));
    }
  });
}

}  // namespace dpslam
