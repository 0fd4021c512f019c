#include "app/FileUtil.h"

#include "app/Config.h"

#include <mrpt/io/CFileGZInputStream.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace dpslam {
namespace fs = std::filesystem;

namespace {
std::string tempNameFor(const std::string& path) {
  const fs::path p(path);
  return (p.parent_path() / ("." + p.filename().string() + ".tmp" + std::to_string(::getpid())))
      .string();
}
}  // namespace

void writeViaTemp(const std::string& path,
                  const std::function<void(const std::string&)>& write) {
  const std::string tmp = tempNameFor(path);
  try {
    write(tmp);
    std::error_code ec;
    if (!fs::exists(tmp, ec)) throw UserError(path + ": writer produced no file");
    fs::rename(tmp, path, ec);
    if (ec) throw UserError(path + ": cannot rename temporary file: " + ec.message());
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
    const size_t n = content.empty() ? 0 : std::fwrite(content.data(), 1, content.size(), f);
    const bool flushed = std::fflush(f) == 0;
    const int err = errno;
    const bool closed = std::fclose(f) == 0;
    if (n != content.size() || !flushed || !closed)
      throw UserError(path + ": write failed: " + std::strerror(err ? err : EIO));
  });
}

void ensureDirectory(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw UserError(dir + ": cannot create output folder: " + ec.message());
  if (::access(dir.c_str(), W_OK) != 0)
    throw UserError(dir + ": output folder is not writable: " + std::strerror(errno));
}

std::string readFileMaybeGz(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw UserError(path + ": no such file");
  mrpt::io::CFileGZInputStream in;
  if (!in.open(path)) throw UserError(path + ": cannot open");
  std::string out;
  char buf[1 << 16];
  for (;;) {
    const size_t n = in.Read(buf, sizeof(buf));
    if (n == 0) break;
    out.append(buf, n);
  }
  return out;
}

}  // namespace dpslam
