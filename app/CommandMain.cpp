#include "app/CommandMain.h"

#include "app/Config.h"

#include <malloc.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <vector>

namespace dpslam {

int runSubcommand(const char* name, int (*fn)(const Args&), const Args& args) {
  try {
    return fn(args);
  } catch (const std::exception& e) {  // UserError and any other: one line, exit code 1
    std::fprintf(stderr, "dpslam %s: error: %s\n", name, e.what());
    return 1;
  }
}

std::string helperProgramPath(const std::string& name) {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw UserError("cannot locate this program (/proc/self/exe): " + ec.message());
  return (self.parent_path() / name).string();
}

void execHelperProgram(const std::string& name, const Args& args) {
  const std::string path = helperProgramPath(name);
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(path.c_str()));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  std::fflush(nullptr);
  ::execv(path.c_str(), argv.data());
  const int err = errno;
  throw UserError("cannot run the helper program " + path + ": " + std::strerror(err) +
                  (err == ENOENT ? " (it is built and installed next to dpslam)" : ""));
}

void configureMalloc() {
  // One malloc arena for all threads: the map's cells are allocated by whichever thread writes
  // their tile, and a second arena kept ~12 MB more resident on loop5 at 2 threads, no faster.
  mallopt(M_ARENA_MAX, 1);
}

}  // namespace dpslam
