#pragma once
/// Writing MRPT serializations gzip-compressed, with every error checked.
///
/// MRPT's CFileGZOutputStream ignores the result of gzclose, where zlib reports a failed final
/// flush: on a full disk it leaves a truncated .gz that looks written. This writer checks every
/// write, the close and an fsync, and goes through writeViaTemp, so a failure is a UserError
/// naming the path and leaves nothing under the final name.

#include <functional>
#include <string>

namespace mrpt::serialization {
class CArchive;
}

namespace dpslam {

/// Creates `path` (atomically) as the gzip-compressed bytes `fill` writes into the archive.
/// `what` names the content in errors (e.g. "gridmap"). Throws UserError.
void writeMrptGz(const std::string& path, const std::string& what,
                 const std::function<void(mrpt::serialization::CArchive&)>& fill, int level = 6);

}  // namespace dpslam
