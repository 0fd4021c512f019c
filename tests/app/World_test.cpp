#include "app/World.h"

#include "app/Config.h"
#include "app/FileUtil.h"
#include "app/ProcStatus.h"
#include "tests/app/HostileGridmap.h"
#include "tests/app/OwnWords.h"
#include "tests/app/TestFiles.h"

#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/serialization/CArchive.h>

#include <gtest/gtest.h>

#include <unistd.h>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

using dpslam::Config;
using dpslam::UserError;
namespace fs = std::filesystem;

namespace {

fs::path tempDir(const std::string& name) {
  return dpslam::test::scratchDir("dpslam_world_test_", name);
}

dpslam::models::OccupancyWorld sample() {
  auto w = dpslam::models::OccupancyWorld::empty(0.05, -1.0, -0.5, 60, 40);
  w.fillRectangle(-1.0, -0.5, 1.95, -0.4);
  w.fillRectangle(0.5, 0.5, 0.8, 1.2);
  return w;
}

void expectSameCells(const dpslam::models::OccupancyWorld& a,
                     const dpslam::models::OccupancyWorld& b) {
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  EXPECT_NEAR(a.resolution_m, b.resolution_m, 1e-6);
  EXPECT_NEAR(a.origin_x_m, b.origin_x_m, 1e-6);
  EXPECT_NEAR(a.origin_y_m, b.origin_y_m, 1e-6);
  EXPECT_EQ(a.occupied, b.occupied);
}

}  // namespace

TEST(World, PngRoundTrip) {
  const fs::path d = tempDir("png");
  const auto w = sample();
  ASSERT_GT(w.occupiedCount(), 0u);
  dpslam::writeFileAtomic((d / "w.png").string(), dpslam::encodeWorldPng(w));
  const auto back = dpslam::loadWorldPng((d / "w.png").string(), 0.05, -1.0, -0.5, 128);
  expectSameCells(w, back);
  // Row 0 of the image is the top: the wall along the bottom is at the last rows.
  EXPECT_TRUE(back.occupiedAt(0.0, -0.45));
  EXPECT_FALSE(back.occupiedAt(0.0, 1.4));
  fs::remove_all(d);
}

TEST(World, GridmapRoundTrip) {
  const fs::path d = tempDir("gridmap");
  const auto w = sample();
  const std::string path = (d / "w.gridmap.gz").string();
  dpslam::saveWorldGridmap(path, w);
  const auto back = dpslam::loadWorldGridmap(path, 0.5);
  EXPECT_EQ(back.occupiedCount(), w.occupiedCount());
  for (double y = -0.475; y < 1.5; y += 0.05)
    for (double x = -0.975; x < 2.0; x += 0.05)
      ASSERT_EQ(back.occupiedAt(x, y), w.occupiedAt(x, y)) << x << " " << y;
  fs::remove_all(d);
}

TEST(World, RectanglesFromConfig) {
  Config cfg = Config::fromText(
      "[world]\ntype = rectangles\nresolution_m = 0.1\nbounds_m = 0 0 4 3\n"
      "frame_room = 0 0 4 3 0.1\nrect_box = 1 1 2 1.5\n",
      "test.ini");
  const auto w = dpslam::loadWorld(cfg, "world");
  cfg.requireAllKeysUsed();
  EXPECT_EQ(w.width, 40);
  EXPECT_EQ(w.height, 30);
  EXPECT_TRUE(w.occupiedAt(0.05, 1.5));  // left wall
  EXPECT_TRUE(w.occupiedAt(3.95, 1.5));  // right wall
  EXPECT_TRUE(w.occupiedAt(1.5, 1.25));  // the box
  EXPECT_FALSE(w.occupiedAt(0.5, 0.5));
  EXPECT_FALSE(w.occupiedAt(2.5, 2.0));
}

TEST(World, TrackPngEqualsTheTrackConfig) {
  // datasets/worlds/track.png is the world of config/sim-track.ini (its world.png output).
  Config cfg = Config::fromFile(std::string(DPSLAM_SOURCE_DIR) + "/config/sim-track.ini");
  const auto rect = dpslam::loadWorld(cfg, "world");
  const auto png = dpslam::loadWorldPng(
      std::string(DPSLAM_SOURCE_DIR) + "/datasets/worlds/track.png", 0.02, -0.2, -0.2, 128);
  expectSameCells(rect, png);
}

TEST(World, BadFilesAreUserErrorsNamingTheFile) {
  const fs::path d = tempDir("bad");
  const std::string missing = (d / "missing.png").string();
  try {
    dpslam::loadWorldPng(missing, 0.05, 0, 0, 128);
    FAIL() << "no error";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  const std::string garbage = (d / "garbage.png").string();
  std::ofstream(garbage) << "this is not a PNG";
  try {
    dpslam::loadWorldPng(garbage, 0.05, 0, 0, 128);
    FAIL() << "no error";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find(garbage), std::string::npos) << e.what();
  }
  try {
    dpslam::loadWorldGridmap(garbage, 0.5);
    FAIL() << "no error";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find(garbage), std::string::npos) << e.what();
  }
  Config cfg = Config::fromText("[world]\ntype = rectangles\nbounds_m = 0 0 1\n", "t.ini");
  try {
    dpslam::loadWorld(cfg, "world");
    FAIL() << "no error";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("bounds_m"), std::string::npos) << e.what();
  }
  fs::remove_all(d);
}

TEST(World, UnreadableGridmapsAreOneLineErrorsInOwnWords) {
  // MRPT's deserialiser explains a failure in terms of its internals, over many lines ("bug in
  // deserialization", "Cannot read requested number of bytes", stack traces): the loader says
  // what is wrong with the file instead, on one line naming it.
  const fs::path d = tempDir("unreadable_gridmap");
  const std::string good_gz = (d / "good.gridmap.gz").string();
  dpslam::saveWorldGridmap(good_gz, sample());
  const std::string good = dpslam::readFileMaybeGz(good_gz);
  const std::string good_gz_bytes = dpslam::test::slurp(good_gz);
  ASSERT_GT(good.size(), 100u);
  const auto write = [&](const std::string& name, const std::string& bytes) {
    const std::string p = (d / name).string();
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  };
  const auto gzip = [&](const std::string& name, const std::string& bytes) {
    const std::string p = (d / name).string();
    mrpt::io::CFileGZOutputStream f(p);
    f.Write(bytes.data(), bytes.size());
    return p;
  };
  const auto check = [&](const std::string& p, const std::vector<std::string>& parts) {
    SCOPED_TRACE(p);
    std::string m;
    try {
      dpslam::loadWorldGridmap(p, 0.5);
      ADD_FAILURE() << "no error";
      return;
    } catch (const UserError& e) {
      m = e.what();
    }
    dpslam::test::expectOwnOneLineError(m, p, parts);
  };
  const std::string half = good.substr(0, good.size() / 2);
  const std::string garbage = "this is not a gridmap, only some text\n" + std::string(200, 'x');
  check(write("cut.gridmap", half), {"truncated gridmap"});
  check(gzip("cut.gridmap.gz", half), {"truncated gridmap"});
  check(write("cut-gzip.gridmap.gz", good_gz_bytes.substr(0, good_gz_bytes.size() / 2)),
        {"truncated gzip file"});
  check(write("garbage.gridmap", garbage), {"not an MRPT gridmap"});
  check(gzip("garbage.gridmap.gz", garbage), {"not an MRPT gridmap"});
  check(write("empty.gridmap", ""), {"empty"});
  // An MRPT object of another class.
  const std::string pose = (d / "pose.gridmap.gz").string();
  {
    mrpt::io::CFileGZOutputStream f(pose);
    auto arch = mrpt::serialization::archiveFrom(f);
    arch << mrpt::poses::CPose2D(1, 2, 0.5);
  }
  check(pose, {"holds an MRPT mrpt::poses::CPose2D, not a gridmap"});
  // The good file still reads.
  EXPECT_EQ(dpslam::loadWorldGridmap(write("good.gridmap", good), 0.5).occupiedCount(),
            sample().occupiedCount());
  fs::remove_all(d);
}

TEST(World, GridmapClaimingAHugeGridIsAnErrorWithoutTheMemory) {
  // MRPT sizes the grid from the header and fills it before it reads a cell: 65535 x 65535
  // cells in a file of 300 bytes took 4 GB and 5 s in-process (an out-of-memory kill on a
  // smaller machine). The sandbox's budget follows the file's size, so only its child fails.
  const fs::path d = tempDir("huge_gridmap");
  const std::string huge = dpslam::test::gridmapClaimingCells(d / "huge.gridmap", 65535);
  ASSERT_FALSE(huge.empty()) << "the gridmap header is not where MRPT 2 puts it";
  const double before = dpslam::peakResidentMegabytes();
  const auto t0 = std::chrono::steady_clock::now();
  std::string m;
  try {
    dpslam::loadWorldGridmap(huge, 0.5);
    ADD_FAILURE() << "no error";
  } catch (const UserError& e) {
    m = e.what();
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  dpslam::test::expectOwnOneLineError(m, huge, {"claims more memory than its data could need"});
  EXPECT_LT(dpslam::peakResidentMegabytes() - before, 500.0);
  EXPECT_LT(seconds, 60.0) << "a hang";
  // A gridmap of the same few cells that says so still reads.
  EXPECT_EQ(
      dpslam::loadWorldGridmap(dpslam::test::gridmapClaimingCells(d / "ok.gridmap", 10), 0.5).width,
      10);
  fs::remove_all(d);
}
