#include "app/MapWriters.h"
#include "app/Config.h"
#include "app/ProcStatus.h"
#include "tests/app/Sanitized.h"

#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/serialization/CArchive.h>

#include <octomap/OcTree.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using dpslam::GridExport;
using dpslam::UserError;

namespace {

/// 8 x 5 cells of 0.1 m, origin (-0.4, 1.0): row 0 free, an occupied cell at (2,1) and (7,4),
/// unknown column x = 5, a grey cell (0.5) at (0,3), the rest graded.
GridExport sampleGrid() {
  GridExport g;
  g.resolution_m = 0.1;
  g.origin_x_m = -0.4;
  g.origin_y_m = 1.0;
  g.width = 8;
  g.height = 5;
  g.p_occupied.assign(40, 0.1f);
  for (int x = 0; x < 8; ++x) g.p_occupied[x] = 0.0f;
  for (int y = 0; y < 5; ++y) g.p_occupied[y * 8 + 5] = -1.0f;
  g.p_occupied[1 * 8 + 2] = 1.0f;
  g.p_occupied[4 * 8 + 7] = 0.9f;
  g.p_occupied[3 * 8 + 0] = 0.5f;
  return g;
}

class MapWritersTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("dpslam_maps_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& n) const { return (dir_ / n).string(); }
  fs::path dir_;
};

}  // namespace

TEST_F(MapWritersTest, PngNorthUpGreyLevels) {
  const GridExport g = sampleGrid();
  dpslam::writeMapPng(path("m.png"), g);
  const cv::Mat img = cv::imread(path("m.png"), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(img.type(), CV_8UC1);
  ASSERT_EQ(img.cols, 8);
  ASSERT_EQ(img.rows, 5);
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 8; ++x) {
      const float p = g.at(x, y);
      const int expected = p < 0 ? 128 : static_cast<int>(std::lround(255.0 * (1.0 - p)));
      EXPECT_EQ(img.at<unsigned char>(4 - y, x), expected) << x << "," << y;
    }
  EXPECT_EQ(img.at<unsigned char>(4, 0), 255);  // grid row 0 (free) is the bottom image row
  EXPECT_EQ(img.at<unsigned char>(3, 2), 0);    // occupied
}

TEST_F(MapWritersTest, PngWithPathsIsColourAndDrawsThePath) {
  GridExport g;
  g.resolution_m = 0.1;
  g.width = 100;
  g.height = 60;
  g.p_occupied.assign(6000, 0.0f);  // all free (white)
  std::vector<dpmap::Pose2> a = {{1.0, 1.0, 0}, {9.0, 1.0, 0}};
  std::vector<dpmap::Pose2> b = {{1.0, 5.0, 0}, {9.0, 5.0, 0}};
  dpslam::writeMapWithPathPng(path("p.png"), g, a, &b);
  const cv::Mat img = cv::imread(path("p.png"), cv::IMREAD_COLOR);
  ASSERT_EQ(img.cols, 100);
  ASSERT_EQ(img.rows, 60);
  // y = 1.05 m is cell row 10, image row 49; red = (B,G,R) (0,0,255).
  const cv::Vec3b on_a = img.at<cv::Vec3b>(49, 50);
  EXPECT_GT(on_a[2], 200);
  EXPECT_LT(on_a[1], 100);
  const cv::Vec3b on_b = img.at<cv::Vec3b>(9, 50);  // y = 5.05 m -> row 50 -> image row 9
  EXPECT_GT(on_b[0], 200);
  EXPECT_LT(on_b[1], 100);
  const cv::Vec3b blank = img.at<cv::Vec3b>(30, 50);
  EXPECT_EQ(blank, cv::Vec3b(255, 255, 255));
  dpslam::writeMapWithPathPng(path("p1.png"), g, a);  // second path optional
  EXPECT_TRUE(fs::exists(path("p1.png")));
}

TEST_F(MapWritersTest, GridmapGzLoadsInMrptWithPFree) {
  GridExport g = sampleGrid();
  g.origin_x_m = -0.4;  // on the resolution lattice
  dpslam::writeGridmapGz(path("m.gridmap.gz"), g);
  mrpt::maps::COccupancyGridMap2D map;
  mrpt::io::CFileGZInputStream in(path("m.gridmap.gz"));
  auto arch = mrpt::serialization::archiveFrom(in);
  arch >> map;
  ASSERT_EQ(map.getSizeX(), 8u);
  ASSERT_EQ(map.getSizeY(), 5u);
  EXPECT_NEAR(map.getXMin(), -0.4, 1e-5);
  EXPECT_NEAR(map.getYMin(), 1.0, 1e-5);
  EXPECT_NEAR(map.getResolution(), 0.1, 1e-6);
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 8; ++x) {
      const float p = g.at(x, y);
      const float expected_free = p < 0 ? 0.5f : 1.0f - p;
      EXPECT_NEAR(map.getCell(x, y), expected_free, 0.02) << x << "," << y;
    }
  // And by world coordinates: the occupied cell (2,1) has its centre at (-0.15, 1.15).
  EXPECT_LT(map.getPos(-0.15, 1.15), 0.05);
}

TEST_F(MapWritersTest, PgmYamlFollowsMapServer) {
  const GridExport g = sampleGrid();
  dpslam::writePgmYaml(path("m.pgm"), path("m.yaml"), g);
  const cv::Mat img = cv::imread(path("m.pgm"), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(img.type(), CV_8UC1);
  ASSERT_EQ(img.cols, 8);
  ASSERT_EQ(img.rows, 5);
  EXPECT_EQ(img.at<unsigned char>(4, 0), 254);  // free
  EXPECT_EQ(img.at<unsigned char>(3, 2), 0);    // occupied (p = 1)
  EXPECT_EQ(img.at<unsigned char>(0, 7), 0);    // occupied (p = 0.9), top-right
  EXPECT_EQ(img.at<unsigned char>(2, 5), 205);  // unknown
  EXPECT_EQ(img.at<unsigned char>(1, 0), 205);  // p = 0.5: neither free nor occupied
  EXPECT_EQ(img.at<unsigned char>(3, 3), 254);  // p = 0.1 <= 0.196
  std::ifstream y(path("m.yaml"));
  std::stringstream ss;
  ss << y.rdbuf();
  const std::string yaml = ss.str();
  EXPECT_NE(yaml.find("image: m.pgm\n"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("resolution: 0.1\n"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("origin: [-0.400000000, 1.000000000, 0.0]"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("negate: 0"), std::string::npos);
  EXPECT_NE(yaml.find("occupied_thresh: 0.65"), std::string::npos);
  EXPECT_NE(yaml.find("free_thresh: 0.196"), std::string::npos);
}

TEST_F(MapWritersTest, OctomapHasColumnsAtOccupiedCells) {
  GridExport g = sampleGrid();
  dpslam::writeOctomapBt(path("m.bt"), g, 0.3, /*include_free=*/true);
  octomap::OcTree tree(0.1);
  ASSERT_TRUE(tree.readBinary(path("m.bt")));
  EXPECT_NEAR(tree.getResolution(), 0.1, 1e-9);
  auto occupiedAt = [&](double x, double y, double z) {
    const octomap::OcTreeNode* n = tree.search(x, y, z);
    return n ? (tree.isNodeOccupied(n) ? 1 : 0) : -1;  // -1 unknown
  };
  // Cell (2,1): centre (-0.15, 1.15); extruded through z in (0, 0.3).
  for (double z : {0.05, 0.15, 0.25}) EXPECT_EQ(occupiedAt(-0.15, 1.15, z), 1) << z;
  EXPECT_EQ(occupiedAt(-0.15, 1.15, 0.35), -1);  // above the height
  EXPECT_EQ(occupiedAt(0.35, 1.45, 0.15), 1);    // cell (7,4), p = 0.9
  EXPECT_EQ(occupiedAt(-0.35, 1.05, 0.15), 0);   // a free cell
  EXPECT_EQ(occupiedAt(0.15, 1.25, 0.15), -1);   // unknown column x = 5
  EXPECT_EQ(occupiedAt(-0.35, 1.35, 0.15), -1);  // p = 0.5: not written
  std::size_t occupied = 0;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it)
    if (tree.isNodeOccupied(*it))
      occupied += static_cast<std::size_t>(std::lround(std::pow(it.getSize() / 0.1, 3)));
  EXPECT_EQ(occupied, 2u * 3u);

  dpslam::writeOctomapBt(path("occ.bt"), g, 0.3);
  octomap::OcTree only(0.1);
  ASSERT_TRUE(only.readBinary(path("occ.bt")));
  EXPECT_EQ(only.search(-0.35, 1.05, 0.15), nullptr);  // free cells not written by default
}

TEST_F(MapWritersTest, InvalidGridsAreErrors) {
  GridExport g = sampleGrid();
  g.p_occupied.pop_back();
  EXPECT_THROW(dpslam::writeMapPng(path("a.png"), g), UserError);
  g = sampleGrid();
  g.resolution_m = 0;
  EXPECT_THROW(dpslam::writeGridmapGz(path("a.gridmap.gz"), g), UserError);
  g = sampleGrid();
  g.p_occupied[3] = NAN;
  EXPECT_THROW(dpslam::writePgmYaml(path("a.pgm"), path("a.yaml"), g), UserError);
  EXPECT_THROW(dpslam::writeOctomapBt(path("a.bt"), sampleGrid(), 0.0), UserError);
  EXPECT_THROW(dpslam::writeMapPng((dir_ / "no" / "such" / "dir.png").string(), sampleGrid()),
               UserError);
  EXPECT_FALSE(fs::exists(path("a.png")));
}

using dpslam::test::kAsan;

// Found by the soak run (100,000 steps, thesis-binary at 1 cm): writing map.bt took 490 MB, as
// OctoMap held every voxel of every column (187,000 occupied cells x 50 layers) before pruning.
// Pruning as the columns are added keeps it to the pruned tree (here 4.4 million voxels: about
// 230 MB unpruned). Measured in a child process (peak RSS is a per-process high-water mark).
TEST_F(MapWritersTest, OctomapOfALargeDenseMapStaysSmallInMemory) {
  dpslam::GridExport g;
  g.resolution_m = 0.01;
  g.width = 320;
  g.height = 300;
  g.p_occupied.assign(static_cast<std::size_t>(g.width) * g.height, 0.0f);
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x)
      // Occupied, but for a free line every 50 cells (what the degenerate soak map looks like:
      // large occupied areas).
      if (x % 50 != 7 && y % 50 != 5) g.p_occupied[static_cast<std::size_t>(y) * g.width + x] = 1;
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const double before = dpslam::peakResidentMegabytes();
    dpslam::writeOctomapBt(path("dense.bt"), g, 0.5);
    const double grew = dpslam::peakResidentMegabytes() - before;
    if (::write(fds[1], &grew, sizeof grew) != sizeof grew) ::_exit(1);
    ::_exit(0);
  }
  double grew = -1;
  ASSERT_EQ(::read(fds[0], &grew, sizeof grew), static_cast<ssize_t>(sizeof grew));
  int status = 0;
  ::waitpid(pid, &status, 0);
  EXPECT_GE(grew, 0);
  // AddressSanitizer keeps freed memory in quarantine (256 MB): RSS says nothing there.
  if (!kAsan) {
    EXPECT_LT(grew, 60.0) << "MB";
  }
  std::printf(
      "map.bt of %zu occupied voxels: peak RSS grew by %.1f MB\n",
      static_cast<std::size_t>(std::count(g.p_occupied.begin(), g.p_occupied.end(), 1.0f)) * 50,
      grew);
  octomap::OcTree tree(path("dense.bt"));
  EXPECT_GT(tree.getNumLeafNodes(), 1000u);
  // A voxel of a column is occupied, one on a free line is not.
  const auto* inside = tree.search(0.005, 0.005, 0.25);
  ASSERT_NE(inside, nullptr);
  EXPECT_TRUE(tree.isNodeOccupied(inside));
  EXPECT_EQ(tree.search(0.075, 0.105, 0.25), nullptr);
}
