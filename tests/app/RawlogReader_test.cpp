#include "app/RawlogReader.h"
#include "app/Config.h"
#include "app/FileUtil.h"
#include "tests/app/OwnWords.h"

#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/io/CFileOutputStream.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationComment.h>
#include <mrpt/obs/CObservationOdometry.h>
#include <mrpt/obs/CObservationRange.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/serialization/CArchive.h>
#include <mrpt/system/datetime.h>

#include "tests/app/TestFiles.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;
using dpslam::Log;
using dpslam::LogReadOptions;
using dpslam::readRawlog;
using dpslam::UserError;
using namespace mrpt::obs;

namespace {

constexpr double kPi = 3.14159265358979323846;
const char* kSena =
    "/usr/share/mrpt/datasets/2006-01ENE-21-SENA_Telecom Faculty_one_loop_only.rawlog";

std::string fixture(const std::string& name) {
  return std::string(DPSLAM_SOURCE_DIR) + "/datasets/fixtures/" + name;
}

mrpt::Clock::time_point at(double t) {
  return mrpt::Clock::fromDouble(t);
}

CObservationOdometry::Ptr odometry(double t, double x, double y, double phi) {
  auto o = CObservationOdometry::Create();
  o->timestamp = at(t);
  o->odometry = mrpt::poses::CPose2D(x, y, phi);
  return o;
}

CObservation2DRangeScan::Ptr scan(double t, std::vector<float> r, std::vector<char> valid,
                                  bool right_to_left = true) {
  auto s = CObservation2DRangeScan::Create();
  s->timestamp = at(t);
  s->aperture = static_cast<float>(kPi);
  s->rightToLeft = right_to_left;
  s->maxRange = 10.0f;
  s->sensorPose = mrpt::poses::CPose3D(0.2, 0, 0, 0, 0, 0);
  s->resizeScan(r.size());
  for (std::size_t i = 0; i < r.size(); ++i) {
    s->setScanRange(i, r[i]);
    s->setScanRangeValidity(i, valid[i] != 0);
  }
  return s;
}

CObservationRange::Ptr sonar(double t, const std::vector<std::pair<double, float>>& yaw_range) {
  auto s = CObservationRange::Create();
  s->timestamp = at(t);
  s->minSensorDistance = 0.05f;
  s->maxSensorDistance = 4.0f;
  s->sensorConeApperture = 0.3f;
  int id = 0;
  for (const auto& [yaw, d] : yaw_range) {
    CObservationRange::TMeasurement m;
    m.sensorID = static_cast<uint16_t>(id++);
    m.sensorPose = mrpt::math::TPose3D(0.1 * std::cos(yaw), 0.1 * std::sin(yaw), 0, yaw, 0, 0);
    m.sensedDistance = d;
    s->sensedData.push_back(m);
  }
  return s;
}

CActionCollection::Ptr move(double dx, double dy, double dphi) {
  CActionRobotMovement2D mv;
  mv.computeFromOdometry(mrpt::poses::CPose2D(dx, dy, dphi),
                         CActionRobotMovement2D::TMotionModelOptions());
  auto acts = CActionCollection::Create();
  acts->insert(mv);
  return acts;
}

CSensoryFrame::Ptr frame(const std::vector<CObservation::Ptr>& obs) {
  auto sf = CSensoryFrame::Create();
  for (const auto& o : obs) sf->insert(o);
  return sf;
}

std::string readBytes(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

class RawlogTest : public dpslam::test::ScratchFolderTest {
 protected:
  RawlogTest() : ScratchFolderTest("dpslam_rawlog_") {}
  std::string path(const std::string& n) const { return (dir_ / n).string(); }
  std::string writeRawlog(const std::string& name,
                          const std::vector<mrpt::serialization::CSerializable::Ptr>& objs,
                          bool gz = false) {
    const std::string p = path(name);
    if (gz) {
      mrpt::io::CFileGZOutputStream f(p);
      auto a = mrpt::serialization::archiveFrom(f);
      for (const auto& o : objs) a << *o;
    } else {
      mrpt::io::CFileOutputStream f(p);
      auto a = mrpt::serialization::archiveFrom(f);
      for (const auto& o : objs) a << *o;
    }
    return p;
  }
  std::string writeBytes(const std::string& name, const std::string& bytes) {
    std::ofstream(path(name), std::ios::binary) << bytes;
    return path(name);
  }
  void expectError(const std::string& p, const std::string& part) {
    try {
      readRawlog(p, LogReadOptions{});
      ADD_FAILURE() << "no error for " << p;
    } catch (const UserError& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.rfind(p + ": ", 0), 0u) << m;
      EXPECT_NE(m.find(part), std::string::npos) << m;
      EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    }
  }
};

}  // namespace

TEST_F(RawlogTest, SenaActionSensoryFramePairs) {
  if (!fs::exists(kSena)) GTEST_SKIP() << "mrpt-common dataset not installed";
  const Log log = readRawlog(kSena, LogReadOptions{});
  EXPECT_EQ(log.format, "rawlog");
  // 449 objects (rawlog-edit --info): a first sensory frame, then 224 action/frame pairs. MRPT's
  // rbpf-slam drops the first frame (it reads pairs); we keep it, at odometry (0, 0, 0).
  ASSERT_EQ(log.steps.size(), 225u);
  EXPECT_EQ(log.steps[0].odometry.x_m, 0.0);
  EXPECT_EQ(log.stats.entries, 449u);
  // rawlog-edit's "earliest timestamp" is that of the first pair, i.e. our step 1.
  EXPECT_NEAR(log.steps[0].timestamp_s, 1137834225.7134, 1e-3);
  EXPECT_NEAR(log.steps[1].timestamp_s, 1137834225.97376, 1e-5);
  EXPECT_NEAR(log.steps.back().timestamp_s, 1137834284.788331, 1e-5);
  for (std::size_t i = 1; i < log.steps.size(); ++i)
    EXPECT_GT(log.steps[i].timestamp_s, log.steps[i - 1].timestamp_s);
  const auto& l = log.steps[0].laser;
  ASSERT_TRUE(log.steps[0].has_laser);
  EXPECT_FALSE(log.steps[0].has_sonar);
  EXPECT_GT(l.ranges_m.size(), 100u);
  EXPECT_NEAR(l.angle_min_rad + (l.ranges_m.size() - 1) * l.angle_step_rad, -l.angle_min_rad, 1e-9);
  // Odometry accumulates: the robot drives a loop of some tens of metres.
  double travelled = 0;
  for (std::size_t i = 1; i < log.steps.size(); ++i)
    travelled += std::hypot(log.steps[i].odometry.x_m - log.steps[i - 1].odometry.x_m,
                            log.steps[i].odometry.y_m - log.steps[i - 1].odometry.y_m);
  EXPECT_GT(travelled, 20.0);

  // The same data uncompressed reads identically.
  const std::string plain = writeBytes("sena_plain.rawlog", dpslam::readFileMaybeGz(kSena));
  const Log b = readRawlog(plain, LogReadOptions{});
  ASSERT_EQ(b.steps.size(), log.steps.size());
  for (std::size_t i = 0; i < b.steps.size(); ++i) {
    EXPECT_EQ(b.steps[i].timestamp_s, log.steps[i].timestamp_s);
    EXPECT_EQ(b.steps[i].odometry.x_m, log.steps[i].odometry.x_m);
    EXPECT_EQ(b.steps[i].laser.ranges_m, log.steps[i].laser.ranges_m);
  }
  LogReadOptions opt;
  opt.max_steps = 7;
  EXPECT_EQ(readRawlog(kSena, opt).steps.size(), 7u);
}

TEST_F(RawlogTest, IntelFixture) {
  const Log log = readRawlog(fixture("intel_first50.rawlog"), LogReadOptions{});
  EXPECT_EQ(log.stats.entries, 100u);
  EXPECT_GE(log.steps.size(), 49u);
  for (const auto& s : log.steps) {
    ASSERT_TRUE(s.has_laser);
    EXPECT_EQ(s.laser.ranges_m.size(), s.laser.valid.size());
  }
}

TEST_F(RawlogTest, PairsAccumulateIncrementsAndFoldEmptyFrames) {
  const std::string p =
      writeRawlog("pairs.rawlog",
                  {move(1, 0, 0), frame({scan(10.0, {1, 2, 3}, {1, 1, 1})}), move(0, 0, kPi / 2),
                   frame({CObservationComment::Create()}), move(1, 0, 0),
                   frame({scan(10.2, {1, 2, 3}, {1, 1, 1}), sonar(10.2, {{0.0, 1.0f}})})},
                  true);
  const Log log = readRawlog(p, LogReadOptions{});
  ASSERT_EQ(log.steps.size(), 2u);
  EXPECT_EQ(log.stats.empty_frames, 1u);
  EXPECT_EQ(log.stats.skipped_entries, 1u);  // the comment
  EXPECT_NEAR(log.steps[0].odometry.x_m, 1.0, 1e-9);
  EXPECT_NEAR(log.steps[1].odometry.x_m, 1.0, 1e-9);
  EXPECT_NEAR(log.steps[1].odometry.y_m, 1.0, 1e-9);
  EXPECT_NEAR(log.steps[1].odometry.theta_rad, kPi / 2, 1e-9);
  EXPECT_TRUE(log.steps[1].has_laser);
  EXPECT_TRUE(log.steps[1].has_sonar);
  EXPECT_NEAR(log.steps[1].timestamp_s, 10.2, 1e-6);
}

TEST_F(RawlogTest, ObservationOnlyWithSonarAndLeftToRightLaser) {
  const std::string p = writeRawlog(
      "obs.rawlog",
      {sonar(999.0, {{0.0, 1.0f}}),  // before any odometry: cannot be placed, skipped
       odometry(1000.0, 1, 2, 0.5), scan(1000.1, {1, 2, 3}, {1, 1, 0}, false),
       sonar(1000.1, {{0.0, 1.5f}, {kPi / 2, 0.0f}, {kPi, 4.0f}}), CObservationComment::Create(),
       odometry(1000.2, 2, 2, 0), sonar(1000.3, {{0.0, 2.0f}})});
  const Log log = readRawlog(p, LogReadOptions{});
  ASSERT_EQ(log.steps.size(), 2u);
  EXPECT_EQ(log.stats.entries, 7u);
  EXPECT_EQ(log.stats.skipped_entries, 2u);
  EXPECT_EQ(log.stats.max_range_readings, 3u);

  const auto& a = log.steps[0];  // laser and sonar of the same instant share the step
  EXPECT_NEAR(a.timestamp_s, 1000.1, 1e-6);
  EXPECT_EQ(a.odometry.x_m, 1.0);
  EXPECT_EQ(a.odometry.theta_rad, 0.5);
  ASSERT_TRUE(a.has_laser);
  ASSERT_TRUE(a.has_sonar);
  // Left-to-right scan stored in ascending angle: reversed.
  EXPECT_EQ(a.laser.ranges_m, (std::vector<float>{3, 2, 1}));
  EXPECT_EQ(a.laser.valid, (std::vector<bool>{false, true, true}));
  EXPECT_NEAR(a.laser.angle_min_rad, -kPi / 2, 1e-6);
  EXPECT_NEAR(a.laser.angle_step_rad, kPi / 2, 1e-6);
  EXPECT_DOUBLE_EQ(a.laser.max_range_m, 10.0);
  EXPECT_NEAR(a.laser.sensor_pose.x_m, 0.2, 1e-12);
  ASSERT_EQ(a.sonar.beams.size(), 3u);
  EXPECT_DOUBLE_EQ(a.sonar.max_range_m, 4.0);
  EXPECT_NEAR(a.sonar.min_range_m, 0.05, 1e-7);
  EXPECT_NEAR(a.sonar.cone_aperture_rad, 0.3, 1e-7);
  EXPECT_FALSE(a.sonar.beams[0].no_return);
  EXPECT_DOUBLE_EQ(a.sonar.beams[0].range_m, 1.5);
  EXPECT_TRUE(a.sonar.beams[1].no_return);  // 0 = no echo
  EXPECT_TRUE(a.sonar.beams[2].no_return);  // at max range
  EXPECT_NEAR(a.sonar.beams[1].sensor_pose.y_m, 0.1, 1e-9);
  EXPECT_NEAR(a.sonar.beams[1].sensor_pose.theta_rad, kPi / 2, 1e-9);

  const auto& b = log.steps[1];
  EXPECT_EQ(b.odometry.x_m, 2.0);
  EXPECT_FALSE(b.has_laser);
  EXPECT_TRUE(b.has_sonar);

  LogReadOptions opt;
  opt.sonar_max_range_m = 1.0;
  const Log c = readRawlog(p, opt);
  EXPECT_TRUE(c.steps[0].sonar.beams[0].no_return);  // 1.5 >= 1.0
}

TEST_F(RawlogTest, BrokenFilesAreErrors) {
  if (!fs::exists(kSena)) GTEST_SKIP() << "mrpt-common dataset not installed";
  const std::string gz = readBytes(kSena);
  const std::string plain = dpslam::readFileMaybeGz(kSena);
  expectError(writeBytes("cut.rawlog.gz", gz.substr(0, gz.size() / 2)), "truncated gzip");
  expectError(writeBytes("cut.rawlog", plain.substr(0, plain.size() / 2 + 17)), "truncated");
  std::string garbage = plain.substr(0, plain.size() / 3);
  // Cut at an object boundary is hard to find; append junk after a complete small log instead.
  const std::string small =
      writeRawlog("small.rawlog", {odometry(1, 0, 0, 0), scan(1.1, {1, 2}, {1, 1})});
  expectError(writeBytes("junk.rawlog", readBytes(small) + std::string(64, '\x7f')), "entry 2: ");
  std::string corrupt = gz;
  for (std::size_t i = corrupt.size() / 2; i < corrupt.size() / 2 + 32; ++i)
    corrupt[i] = static_cast<char>(corrupt[i] ^ 0x55);
  expectError(writeBytes("corrupt.rawlog.gz", corrupt), "entry ");
}

TEST_F(RawlogTest, ReadErrorsNameTheFileEntryAndByteInOwnWordsNotMrpts) {
  // MRPT's deserialiser explains its failures in terms of its internals (multi-line, with
  // "bug in deserialization", "streaming header", stack traces): the reader says what is
  // wrong with the file instead, naming the entry and the byte where its object starts.
  const std::vector<mrpt::serialization::CSerializable::Ptr> objs = {
      odometry(1, 0, 0, 0), scan(1.1, {1, 2}, {1, 1}), odometry(2, 1, 0, 0)};
  const std::string good = readBytes(writeRawlog("good.rawlog", objs));
  const std::size_t first = readBytes(writeRawlog("first.rawlog", {objs[0]})).size();
  const std::size_t two = readBytes(writeRawlog("two.rawlog", {objs[0], objs[1]})).size();
  ASSERT_GT(two, first);
  const std::string at1 = "entry 1: cannot deserialise the object at byte " + std::to_string(first);
  const std::string cls = "CObservation2DRangeScan";
  const auto cls_at = good.find(cls);
  ASSERT_NE(cls_at, std::string::npos);
  const auto check = [&](const std::string& name, const std::string& bytes,
                         const std::vector<std::string>& parts) {
    SCOPED_TRACE(name);
    const std::string p = writeBytes(name, bytes);
    std::string m;
    try {
      readRawlog(p, LogReadOptions{});
      ADD_FAILURE() << "no error";
      return;
    } catch (const UserError& e) {
      m = e.what();
    }
    dpslam::test::expectOwnOneLineError(m, p, parts);
  };
  // Cut inside the scan.
  check("cut.rawlog", good.substr(0, (first + two) / 2), {at1, "truncated rawlog"});
  // A class MRPT does not know.
  std::string unknown = good;
  unknown[cls_at + cls.size() - 1] = 'X';
  check("unknown.rawlog", unknown, {at1, "unknown class 'mrpt::obs::CObservation2DRangeScaX'"});
  // A format version the class does not have (the byte after the class name).
  std::string version = good;
  version[cls_at + cls.size()] = static_cast<char>(200);
  check("version.rawlog", version,
        {at1, "unknown format version 200", "while reading mrpt::obs::" + cls});
  // The scan's end marker (its last byte) overwritten.
  std::string end = good;
  end[two - 1] = '\0';
  check("end.rawlog", end,
        {at1, "does not end where its format says", "while reading mrpt::obs::" + cls});
  // Junk after the last object: no object header there.
  check("junk.rawlog", good + std::string(64, '\x7f'),
        {"entry 3: cannot deserialise the object at byte " + std::to_string(good.size()),
         "no MRPT object starts there (corrupt, or not an MRPT rawlog)"});
  // Inside a sensory frame: the classes being read are named.
  const std::string framed = readBytes(
      writeRawlog("framed.rawlog", {odometry(1, 0, 0, 0), frame({scan(1.1, {1, 2}, {1, 1})})}));
  std::string nested = framed;
  const auto nested_at = nested.find(cls);
  ASSERT_NE(nested_at, std::string::npos);
  nested[nested_at + cls.size() - 1] = 'X';
  check("nested.rawlog", nested,
        {"entry 1: cannot deserialise the object at byte " + std::to_string(first),
         "unknown class 'mrpt::obs::CObservation2DRangeScaX'",
         "while reading mrpt::obs::CSensoryFrame"});
  // Gzipped: the byte is counted in the decompressed data.
  {
    mrpt::io::CFileGZOutputStream f(path("unknown.gz.tmp"));
    f.Write(unknown.data(), unknown.size());
  }
  check("unknown.rawlog.gz", readBytes(path("unknown.gz.tmp")),
        {at1 + " of the decompressed data", "unknown class"});
}

TEST_F(RawlogTest, MissingOdometryOrRangeDataAreErrors) {
  expectError(writeRawlog("noodo.rawlog", {scan(1, {1, 2}, {1, 1})}), "no odometry");
  expectError(writeRawlog("norange.rawlog", {odometry(1, 0, 0, 0), odometry(2, 1, 0, 0)}),
              "no range data");
  expectError(writeBytes("empty.rawlog", ""), "no odometry");
  expectError(writeRawlog("nan.rawlog", {odometry(1, 0, 0, 0), scan(1.1, {1, NAN}, {1, 1})}),
              "not finite");
  expectError(writeRawlog("neg.rawlog", {odometry(1, 0, 0, 0), sonar(1.1, {{0.0, -1.0f}})}),
              "negative");
}

TEST(RawlogShared, IntelRawlog) {
  const std::string p = std::string(DPSLAM_SOURCE_DIR) + "/../shared/datasets/mrpt/intel.rawlog";
  if (!fs::exists(p)) GTEST_SKIP() << "no " << p;
  const Log log = readRawlog(p, LogReadOptions{});
  // CRawlog::loadFromRawLogFile also reads 5452 objects: a leading sensory frame, 2725 action/
  // frame pairs and a final action (rawlog-edit --info prints 5451 objects and 2725 frames).
  EXPECT_EQ(log.stats.entries, 5452u);
  EXPECT_EQ(log.steps.size() + log.stats.empty_frames, 2726u);
}
