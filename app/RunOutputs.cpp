#include "app/RunOutputs.h"

#include "app/Config.h"
#include "app/FileUtil.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>
#include <cerrno>
#include <cstring>
#include <filesystem>

namespace dpslam {
namespace fs = std::filesystem;

void lockOutputFolder(const std::string& dir) {
  const std::string path = (fs::path(dir) / ".dpslam.lock").string();
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd < 0)
    throw UserError(path + ": cannot open the output folder's lock: " + std::strerror(errno));
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno;
    ::close(fd);
    if (e == EWOULDBLOCK)
      throw UserError(dir +
                      ": another dpslam run is writing into this folder; wait for it to end or "
                      "give another --out");
    throw UserError(path + ": cannot lock the output folder: " + std::strerror(e));
  }
  // fd stays open on purpose: closing it would release the lock.
}

const std::vector<std::string>& runOutputFiles() {
  static const std::vector<std::string> files = {"trajectory.tum", "trajectory_filtered.tum",
                                                 "map.png",        "map_path.png",
                                                 "map.gridmap.gz", "map.simplemap",
                                                 "map.pgm",        "map.yaml",
                                                 "map.bt",         "stats.csv",
                                                 "summary.json",   "config.ini"};
  return files;
}

void beginRunOutputs(const std::string& dir, const Json& summary,
                     const std::string& effective_ini) {
  ensureDirectory(dir);
  lockOutputFolder(dir);
  // summary.json first: from here on the folder says this run has not completed.
  writeFileAtomic((fs::path(dir) / "summary.json").string(), summary.dump());
  writeFileAtomic((fs::path(dir) / "config.ini").string(), effective_ini);
  for (const std::string& f : runOutputFiles()) {
    if (f == "summary.json" || f == "config.ini") continue;
    const fs::path p = fs::path(dir) / f;
    std::error_code ec;
    if (fs::is_directory(p, ec)) throw UserError(p.string() + ": is a folder, not an output file");
    fs::remove(p, ec);
    if (ec)
      throw UserError(p.string() + ": cannot remove the previous run's output: " + ec.message());
  }
  // Temporaries of a run that was killed (SIGKILL, power loss) before it could remove them.
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    for (const std::string& f : runOutputFiles())
      if (isTemporaryNameOf(name, f)) {
        std::error_code ignored;
        fs::remove(it->path(), ignored);
      }
  }
}

}  // namespace dpslam
