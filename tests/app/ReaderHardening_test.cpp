// Bugs the fuzzers found in the readers of outside input, each with the offending input (the
// fuzzers' originals are in tests/fuzz/regressions/), and the sandbox that contains MRPT's
// deserialiser.

#include "app/Config.h"
#include "app/EvalIO.h"
#include "app/LogReader.h"
#include "app/ProcStatus.h"
#include "app/Sandbox.h"
#include "app/TrajectoryIO.h"

#include <mrpt/io/CFileOutputStream.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/serialization/CArchive.h>

#include <gtest/gtest.h>

#include <unistd.h>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;
using dpslam::LogReadOptions;
using dpslam::UserError;

namespace {

class ReaderHardening : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("dpslam_hardening_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& bytes) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }
  /// The UserError of reading `p` as `format` ("" if none).
  static std::string readError(const std::string& p, const std::string& format) {
    try {
      dpslam::readLog(p, format, LogReadOptions{});
    } catch (const UserError& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

std::string flaser(const std::string& reading) {
  std::string l = "FLASER 4 1.0 " + reading + " 1.0 1.0 0 0 0 0 0 0 1000.5 host 1000.5\n";
  return l;
}

TEST_F(ReaderHardening, TumWriterKeepsHugeCoordinatesOnOneLine) {
  // Found by fuzz_tum: formatTum printed x = 1e300 with "%.9f" into a 256-byte buffer; the
  // line was cut and the file no longer read back (10 fields instead of 8).
  const std::vector<dpslam::StampedPose> poses = {{1.5, {1e300, -2.5e200, 0.5}},
                                                  {2.5, {1.25, 3.0, -1.0}}};
  const std::string p = (dir_ / "huge.tum").string();
  dpslam::writeTum(p, poses);
  const auto back = dpslam::readTum(p);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].pose.x_m, 1e300);
  EXPECT_EQ(back[0].pose.y_m, -2.5e200);
  EXPECT_NEAR(back[0].pose.theta_rad, 0.5, 1e-9);
  EXPECT_EQ(back[1].pose.x_m, 1.25);
  // Ordinary coordinates keep the nanometre format.
  EXPECT_NE(dpslam::formatTum({poses[1]}).find(" 1.250000000 3.000000000 0 0 0 "),
            std::string::npos);
}

TEST_F(ReaderHardening, TumNumbersWithNulBytesInsideAreRefused) {
  // Found by fuzz_tum: strtod stops at a NUL byte, and the check "*end == 0" then accepted
  // "1e300<NUL><garbage>" as 1e300 (dpslam eval's reader).
  std::string text = "1.0 2.0 3.0 0 0 0 0 1\n";
  text.insert(5, std::string("\0zz", 3));  // "1.0 2\0zz.0 ..."
  const std::string p = write("nul.tum", text);
  try {
    dpslam::readTumTrajectory(p);
    ADD_FAILURE() << "accepted a number with a NUL byte inside";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find(p + ":1: column 2"), std::string::npos) << e.what();
  }
}

TEST_F(ReaderHardening, CarmenReadingBeyondFloatIsAnErrorNotInfinity) {
  // Found by fuzz_carmen: 1e39 was stored as a float, i.e. +inf, in a scan the filter uses.
  const std::string p = write("big.clf", flaser("1e39"));
  const std::string e = readError(p, "carmen");
  EXPECT_NE(e.find(p + ":1: FLASER: reading 1 is absurdly large"), std::string::npos) << e;
  // A large but representable reading is kept (it is beyond the maximum range: no return).
  const auto log = dpslam::readLog(write("far.clf", flaser("1e9")), "carmen", LogReadOptions{});
  EXPECT_EQ(log.steps[0].laser.ranges_m[1], 1e9f);
  EXPECT_FALSE(log.steps[0].laser.valid[1]);
}

TEST_F(ReaderHardening, ReadingsAreValidOnlyIfValidAsReadAndAsStored) {
  // Found by fuzz_carmen (regressions/carmen/reading-1e-98-rounds-to-zero): 7.8e-98 is > 0 as
  // a double, so it was flagged valid, but it is stored as the float 0. Likewise a reading just
  // short of the maximum range rounds up to it. Both are no-returns, as is a reading at the
  // maximum that rounds down below it; the DP-SLAM log reader had the same code.
  const auto tiny = dpslam::readLog(write("tiny.clf", flaser("7.8e-98")), "carmen", {});
  EXPECT_EQ(tiny.steps[0].laser.ranges_m[1], 0.0f);
  EXPECT_FALSE(tiny.steps[0].laser.valid[1]);
  EXPECT_EQ(tiny.stats.max_range_readings, 1u);
  LogReadOptions at_81_91;
  at_81_91.laser_max_range_m = 81.91;  // 81.909999999 < 81.91, but as a float it is 81.91f > 81.91
  const auto near = dpslam::readLog(write("near.clf", flaser("81.909999999")), "carmen", at_81_91);
  EXPECT_GE(static_cast<double>(near.steps[0].laser.ranges_m[1]), 81.91);
  EXPECT_FALSE(near.steps[0].laser.valid[1]);
  // And the other way: 8.183 at a maximum of 8.183 is a no-return although 8.183f < 8.183.
  LogReadOptions at_8_183;
  at_8_183.laser_max_range_m = 8.183;
  const auto at = dpslam::readLog(write("at.clf", flaser("8.183")), "carmen", at_8_183);
  EXPECT_LT(static_cast<double>(at.steps[0].laser.ranges_m[1]), 8.183);
  EXPECT_FALSE(at.steps[0].laser.valid[1]);
  const std::string d = write("tiny.log", "Odometry 0 0 0\nLaser 3 1.0 7.8e-98 3.0\n");
  const auto dl = dpslam::readLog(d, "dpslam", {});
  EXPECT_EQ(dl.steps[0].laser.ranges_m[1], 0.0f);
  EXPECT_FALSE(dl.steps[0].laser.valid[1]);
  EXPECT_TRUE(dl.steps[0].laser.valid[0]);
}

TEST_F(ReaderHardening, LinesOfCarriageReturnsAreBlankLines) {
  // Found by fuzz_dpslam_log (UBSan: reference binding to null pointer): a line of '\r' passed
  // the blank-line test, splitFields returned no field, and f[0] read past an empty vector.
  // The CARMEN reader had the same code.
  const std::string d = write("cr.log", "\r\r\nOdometry 0 0 0\n\r\r\r\nLaser 3 1.0 2.0 3.0\n");
  const auto log = dpslam::readLog(d, "dpslam", LogReadOptions{});
  EXPECT_EQ(log.steps.size(), 1u);
  const std::string c = write("cr.clf", "\r\r\n" + flaser("2.0") + "\r\r\r\n");
  EXPECT_EQ(dpslam::readLog(c, "carmen", LogReadOptions{}).steps.size(), 1u);
  const std::string only = write("only-cr.log", "\r\r\n");
  EXPECT_EQ(readError(only, "dpslam"), only + ": no Odometry lines: the log holds no odometry");
}

/// A one-frame rawlog whose laser's sensorLabel claims `label_length` bytes.
std::string rawlogWithLabelLength(const fs::path& dir, uint32_t label_length) {
  using namespace mrpt::obs;
  const std::string p = (dir / "label.rawlog").string();
  {
    mrpt::io::CFileOutputStream f(p);
    auto a = mrpt::serialization::archiveFrom(f);
    CActionCollection acts;
    CActionRobotMovement2D mv;
    mv.computeFromOdometry(mrpt::poses::CPose2D(0.1, 0, 0),
                           CActionRobotMovement2D::TMotionModelOptions());
    acts.insert(mv);
    CSensoryFrame sf;
    auto scan = CObservation2DRangeScan::Create();
    scan->sensorLabel = "LASERXYZ";
    scan->aperture = 3.14f;
    scan->maxRange = 8;
    scan->resizeScan(5);
    for (int i = 0; i < 5; ++i) {
      scan->setScanRange(i, 2.0f);
      scan->setScanRangeValidity(i, true);
    }
    sf.insert(scan);
    a << acts << sf;
  }
  std::ifstream in(p, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string mark = std::string("\x08\0\0\0", 4) + "LASERXYZ";
  const auto at = bytes.find(mark);
  if (at == std::string::npos) return "";
  for (int k = 0; k < 4; ++k) bytes[at + k] = static_cast<char>((label_length >> (8 * k)) & 0xff);
  std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
  return p;
}

TEST_F(ReaderHardening, RawlogLengthFieldOfGigabytesIsAnErrorWithoutTheMemory) {
  // Found by fuzz_rawlog (libFuzzer: malloc(3070901568)): MRPT resizes a string to the length
  // it reads before reading it. In the app this allocated and zero-filled gigabytes (an
  // out-of-memory kill on a smaller machine). The sandbox gives the child a budget; the
  // process itself never holds the memory.
  const std::string ok = rawlogWithLabelLength(dir_, 8);
  ASSERT_FALSE(ok.empty()) << "could not find the label in MRPT's serialization";
  EXPECT_EQ(dpslam::readLog(ok, "rawlog", LogReadOptions{}).steps.size(), 1u);
  const std::string bad = rawlogWithLabelLength(dir_, 0xF0000000u);  // 3.75 GB
  const double before = dpslam::peakResidentMegabytes();
  const std::string e = readError(bad, "rawlog");
  EXPECT_NE(e.find(bad + ": entry 1: cannot deserialise"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  EXPECT_LT(dpslam::peakResidentMegabytes() - before, 500.0);
  // The fuzzer's input too.
  const std::string found = std::string(DPSLAM_SOURCE_DIR) +
                            "/tests/fuzz/regressions/rawlog/string-length-of-3-gigabytes";
  EXPECT_NE(readError(found, "rawlog").find("cannot deserialise"), std::string::npos);
  EXPECT_LT(dpslam::peakResidentMegabytes() - before, 500.0);
}

TEST(Sandbox, ContainsCrashesMemoryAndHangs) {
  using K = dpslam::SandboxOutcome::Kind;
  dpslam::Sandbox box([](const std::string& request, const auto& report) {
    if (request == "ok") report(7);
    if (request == "error") throw UserError("f.rawlog: entry 3: broken");
    if (request == "crash") {
      report(5);
      std::raise(SIGSEGV);
    }
    if (request == "memory") {
      std::vector<char> v(std::size_t{8} << 30, 1);
      (void)v;
    }
    if (request == "hang") std::this_thread::sleep_for(std::chrono::seconds(60));
  });
  const auto ok = box.run("ok", 64, 30);
  EXPECT_EQ(ok.kind, K::kOk);
  EXPECT_EQ(ok.progress, 7u);

  const auto err = box.run("error", 64, 30);
  EXPECT_EQ(err.kind, K::kError);
  EXPECT_EQ(err.message, "f.rawlog: entry 3: broken");

  const auto crash = box.run("crash", 64, 30);
  EXPECT_EQ(crash.kind, K::kCrashed);
  EXPECT_EQ(crash.signal, SIGSEGV);
  EXPECT_EQ(crash.progress, 5u);

  // A new child serves the next request.
  EXPECT_EQ(box.run("ok", 64, 30).kind, K::kOk);

  // 8 GB against a budget of 256 MB: std::bad_alloc in the child (also under AddressSanitizer,
  // see the replacement operator new in Sandbox.cpp), reported as "out of memory".
  const auto oom = box.run("memory", 256, 30);
  EXPECT_EQ(oom.kind, K::kError);
  EXPECT_EQ(oom.message, "out of memory");
  EXPECT_EQ(box.run("ok", 64, 30).kind, K::kOk);  // the limit is per request

  const auto t0 = std::chrono::steady_clock::now();
  const auto hang = box.run("hang", 64, 0.5);
  EXPECT_EQ(hang.kind, K::kTimedOut);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10);
  EXPECT_EQ(box.run("ok", 64, 30).kind, K::kOk);
}

}  // namespace
