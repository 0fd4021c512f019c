#include "app/GridmapReader.h"

#include "app/Config.h"
#include "app/FileUtil.h"
#include "app/MrptRead.h"
#include "app/MrptSandbox.h"

#include <mrpt/serialization/CArchive.h>

#include <cstdint>
#include <functional>

namespace dpslam {
namespace {

/// MRPT's deserialiser on `path`, in this process, with nothing to bound it.
mrpt::maps::COccupancyGridMap2D::Ptr deserialiseGridmap(const std::string& path) {
  InputFile in(path);  // gzip or plain; a corrupt or truncated gzip stream is an error
  InputFileStream stream(in);
  auto archive = mrpt::serialization::archiveFrom(stream);
  if (in.atEnd()) throw UserError(path + ": the file is empty (not an MRPT gridmap)");
  mrpt::serialization::CSerializable::Ptr obj;
  try {
    obj = archive.ReadObject();
  } catch (const std::exception& e) {
    if (!stream.error().empty()) throw UserError(stream.error());
    const bool eof =
        dynamic_cast<const mrpt::serialization::CExceptionEOF*>(&e) != nullptr || in.atEnd();
    // MRPT's text is not shown: it names MRPT's internals, not what is wrong with the file.
    throw UserError(path + ": cannot deserialise the gridmap at byte 0: " +
                    classifyMrptReadError(e, eof).describe("gridmap"));
  }
  if (!obj) throw UserError(path + ": holds a null MRPT object, not a gridmap");
  auto map = std::dynamic_pointer_cast<mrpt::maps::COccupancyGridMap2D>(obj);
  if (!map)
    throw UserError(path + ": holds an MRPT " + obj->GetRuntimeClass()->className +
                    ", not a gridmap (mrpt::maps::COccupancyGridMap2D)");
  return map;
}

/// A child that deserialises a gridmap (request: its path) under the memory budget of an MRPT
/// read, and keeps nothing of it.
Sandbox& gridmapSandbox() {
  static Sandbox sandbox([](const std::string& path, const std::function<void(uint64_t)>&) {
    limitMemoryToReadMrptFile(path, 0);
    deserialiseGridmap(path);
  });
  return sandbox;
}

}  // namespace

mrpt::maps::COccupancyGridMap2D::Ptr readGridmap(const std::string& path) {
  const double timeout_s = mrptReadTimeoutS(path);
  throwIfMrptReadFailed(gridmapSandbox().run(path, 0, timeout_s), path + ": ", "gridmap",
                        timeout_s);
  return deserialiseGridmap(path);
}

}  // namespace dpslam
