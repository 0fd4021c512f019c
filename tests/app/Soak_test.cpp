// The short version of the soak run (tests/soak/run does 100,000 steps): 10 laps of the
// simulated sonar track, about 5,300 steps, with the thesis-binary model. Memory must stay flat
// (stats.csv's rss_mb), and the ancestry tree minimal (<= 2P - 1 nodes) at every step.

#include "tests/app/Sanitized.h"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const std::string kSource = DPSLAM_SOURCE_DIR;

using dpslam::test::kAsan;

int sh(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream ls(line);
  for (std::string c; std::getline(ls, c, ',');) f.push_back(c);
  return f;
}

// The index of a stats.csv column by its header name (header.size() if there is none).
std::size_t column(const std::vector<std::string>& header, const std::string& name) {
  return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
}

TEST(Soak, TenLapsKeepMemoryFlatAndTheTreeMinimal) {
  const fs::path dir = fs::temp_directory_path() / ("dpslam_soak_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  // The soak world, 10 laps instead of 191.
  std::ifstream in(kSource + "/tests/soak/sim-track-soak.ini");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string sim = ss.str();
  sim.replace(sim.find("laps = 191"), 10, "laps = 10");
  std::ofstream(dir / "sim.ini") << sim;
  const std::string bin = DPSLAM_BINARY;
  ASSERT_EQ(sh(bin + " simulate " + (dir / "sim.ini").string() + " --out " +
               (dir / "data").string() + " > /dev/null 2>&1"),
            0);
  std::ofstream(dir / "run.ini") << "[input]\nlog = " << (dir / "data/track-soak.rawlog").string()
                                 << "\nsensor = sonar\n[filter]\nparticles = 30\nthreads = 1\n"
                                 << "initial_pose = 4.30 0.55 1.5707963267948966\n"
                                 << "[sensor]\nmodel = thesis-binary\nresolution_m = 0.01\n"
                                 << "[output]\nprogress = off\n";
  ASSERT_EQ(sh(bin + " run " + (dir / "run.ini").string() + " --out " + (dir / "out").string() +
               " 2> " + (dir / "err.txt").string()),
            0);

  std::ifstream stats(dir / "out/stats.csv");
  std::string line;
  std::getline(stats, line);
  const std::vector<std::string> header = splitCsv(line);
  const std::size_t nodes_col = column(header, "tree_nodes"), rss_col = column(header, "rss_mb");
  ASSERT_LT(nodes_col, header.size());
  ASSERT_LT(rss_col, header.size());
  std::vector<double> rss;
  std::size_t max_nodes = 0;
  while (std::getline(stats, line)) {
    const std::vector<std::string> f = splitCsv(line);
    ASSERT_EQ(f.size(), header.size()) << line;
    max_nodes = std::max<std::size_t>(max_nodes, std::stoul(f[nodes_col]));
    rss.push_back(std::stod(f[rss_col]));
  }
  ASSERT_GT(rss.size(), 5000u);
  EXPECT_LE(max_nodes, 2u * 30 - 1);
  // After the first lap the map is known; from there to the end, memory may only wander a
  // little. Measured (plain build, this core): 104.3 MB at step 530, 125.7 MB at the end
  // (+21 MB over 4,800 steps): the map keeps growing a little as the particles' drift writes
  // endpoints into new 1 cm cells (map entries 17,000 -> 76,000), plus the per-step trajectory
  // and statistics kept for the outputs. tests/soak/run (100,000 steps, 60 particles): +48 MB
  // from step 10,000 to 100,000, slowing down. A leak of a particle set per step (30 path
  // points, ~1.2 KB) would already add 6 MB here; one of a tile (8 KB) per step, 40 MB.
  const double after_first_lap = rss[530], at_end = rss.back();
  // Under AddressSanitizer freed memory goes to a 256 MB quarantine first: RSS grows as it
  // fills, whatever the program does, so only the plain build measures memory.
  if (!kAsan) {
    EXPECT_LT(at_end - after_first_lap, 30.0)
        << "rss " << after_first_lap << " MB at step 530, " << at_end << " MB at the end";
  }
  fs::remove_all(dir);
}

}  // namespace
