#include "app/MrptSandbox.h"

#include "app/FileUtil.h"
#include "app/RunLimits.h"

#include <algorithm>
#include <filesystem>
#include <system_error>
#include <vector>

namespace dpslam {
namespace {

constexpr double kMb = 1048576.0;
constexpr double kFloorMb = 16.0;      // what any small file may need
constexpr double kBytesFactor = 16.0;  // memory per byte of data a real object may take

/// The size of `path`'s data (bytes): a plain file's from the file system; a gzipped one's
/// counted, but only up to `cap_bytes` (counting terabytes of zeros, before the parser finds
/// the first bad object, took minutes). 0 if the file cannot be read: its reader reports that.
double dataBytes(const std::string& path, double cap_bytes) {
  double bytes = 0;
  try {
    InputFile f(path);
    f.peek(1);
    if (!f.compressed()) return static_cast<double>(std::filesystem::file_size(path));
    std::vector<char> buf(1 << 16);
    while (bytes < cap_bytes)
      if (const std::size_t n = f.read(buf.data(), buf.size()))
        bytes += static_cast<double>(n);
      else
        break;
  } catch (const std::exception&) {
    // A broken file: the reader reports it, with where.
  }
  return bytes;
}

}  // namespace

void limitMemoryToReadMrptFile(const std::string& path, double limit_mb) {
  // A limit below the floor (more so under AddressSanitizer, whose allocator maps in large
  // chunks) is the caller's to report, with its key, not this reader's as a corrupt file.
  const double limit = limit_mb > 0 ? limit_mb : 0.8 * machineMemoryMb();
  const double cap_bytes = std::max(0.0, (limit - kFloorMb) / kBytesFactor) * kMb + 1.0;
  const double bytes = dataBytes(path, cap_bytes);
  limitAddressSpaceGrowth(
      std::min(std::max(limit, kFloorMb), kFloorMb + kBytesFactor * bytes / kMb));
}

double mrptReadTimeoutS(const std::string& path) {
  std::error_code ec;
  const double file_mb = static_cast<double>(std::filesystem::file_size(path, ec)) / kMb;
  return 120.0 + (ec ? 0.0 : 30.0 * file_mb);
}

void throwIfMrptReadFailed(const SandboxOutcome& r, const std::string& at,
                           const std::string& file_kind, double timeout_s) {
  switch (r.kind) {
    case SandboxOutcome::Kind::kOk:
    case SandboxOutcome::Kind::kUnavailable:
      return;
    case SandboxOutcome::Kind::kError:
      if (r.message == "out of memory")
        throw UserError(at +
                        "cannot deserialise: an object claims more memory than its data "
                        "could need (a corrupt length field?)");
      throw UserError(r.message);
    case SandboxOutcome::Kind::kCrashed:
      throw UserError(at + "cannot deserialise: MRPT's deserialiser " +
                      (r.signal ? "crashed (" + signalName(r.signal) + ")"
                                : "failed (exit code " + std::to_string(r.exit_code) + ")") +
                      " on this object: the " + file_kind +
                      " is corrupt, or an object needs more memory than allowed");
    case SandboxOutcome::Kind::kTimedOut:
      throw UserError(at + "reading the " + file_kind + " did not finish within " +
                      std::to_string(static_cast<long>(timeout_s)) + " s");
  }
}

}  // namespace dpslam
