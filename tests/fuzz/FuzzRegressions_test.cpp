// The fuzz targets in the ordinary test suite: every input in tests/fuzz/regressions/<target>/
// (what the fuzzers and sanitizers found, each fixed) and the real files the seed corpora come
// from go through the same checks as under libFuzzer. A broken invariant aborts with the
// target, the reason and the input's name.

#include "tests/fuzz/FuzzSupport.h"
#include "tests/fuzz/FuzzTargets.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const fs::path kSource = DPSLAM_SOURCE_DIR;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void replay(const std::string& target, const fs::path& file) {
  const dpslam::fuzz::Target* t = dpslam::fuzz::findTarget(target);
  ASSERT_NE(t, nullptr) << target;
  const std::string bytes = slurp(file);
  dpslam::fuzz::setCurrentInput(file.string());
  t->fn(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  dpslam::fuzz::setCurrentInput("");
}

std::vector<fs::path> filesIn(const fs::path& dir) {
  std::vector<fs::path> out;
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename() != "README.md") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(FuzzRegressions, EveryTargetHasARegressionFolder) {
  for (const auto& t : dpslam::fuzz::targets())
    EXPECT_TRUE(fs::is_directory(kSource / "tests/fuzz/regressions" / t.name)) << t.name;
}

TEST(FuzzRegressions, EveryFoundInputPasses) {
  std::size_t n = 0;
  for (const auto& t : dpslam::fuzz::targets())
    for (const fs::path& f : filesIn(kSource / "tests/fuzz/regressions" / t.name)) {
      SCOPED_TRACE(f.string());
      replay(t.name, f);
      ++n;
    }
  EXPECT_GT(n, 0u);
}

TEST(FuzzRegressions, TheSeedSourcesPass) {
  // The bundled real files (the seed corpora also cut pieces of ../shared/datasets).
  const fs::path d = kSource / "datasets";
  const std::map<std::string, std::vector<fs::path>> sources = {
      {"carmen",
       {d / "fixtures/carmen_handmade.clf", d / "fixtures/intel_head.clf",
        d / "fixtures/mit_csail_head.clf"}},
      {"dpslam_log", {d / "fixtures/loop5_head.log"}},
      {"rawlog", {d / "fixtures/intel_first50.rawlog", d / "track/track.rawlog"}},
      {"detect",
       {d / "fixtures/intel_head.clf", d / "fixtures/loop5_head.log",
        d / "fixtures/intel_first50.rawlog"}},
      {"tum",
       {d / "track/track.groundtruth.tum", d / "office/office.odometry.tum",
        d / "fixtures/intel/intel-flaser-odometry.tum.gz"}},
      {"relations", {d / "fixtures/intel/intel.relations"}},
      {"config",
       {kSource / "config/default.ini", kSource / "config/loop5.ini",
        kSource / "config/mrpt-malaga.ini", d / "track/track.effective.ini"}},
      {"experiment",
       {kSource / "config/batch-track.ini", kSource / "config/experiments/sonar-worlds.ini"}},
  };
  for (const auto& [target, files] : sources)
    for (const fs::path& f : files) {
      SCOPED_TRACE(f.string());
      ASSERT_TRUE(fs::exists(f)) << f;
      replay(target, f);
    }
}

}  // namespace
