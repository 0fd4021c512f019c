#include "app/LogReader.h"
#include "app/Config.h"

#include "tests/app/TestFiles.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;
using dpslam::LogReadOptions;
using dpslam::UserError;

namespace {

std::string fixture(const std::string& name) {
  return std::string(DPSLAM_SOURCE_DIR) + "/datasets/fixtures/" + name;
}
const char* kSena =
    "/usr/share/mrpt/datasets/2006-01ENE-21-SENA_Telecom Faculty_one_loop_only.rawlog";

class LogReaderTest : public dpslam::test::ScratchFolderTest {
 protected:
  LogReaderTest() : ScratchFolderTest("dpslam_logreader_") {}
  std::string write(const std::string& name, const std::string& text) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
};

}  // namespace

TEST_F(LogReaderTest, DetectsFormatsByContent) {
  EXPECT_EQ(dpslam::detectLogFormat(fixture("loop5_head.log")), "dpslam");
  EXPECT_EQ(dpslam::detectLogFormat(fixture("intel_head.clf")), "carmen");
  EXPECT_EQ(dpslam::detectLogFormat(fixture("mit_csail_head.clf")), "carmen");
  EXPECT_EQ(dpslam::detectLogFormat(fixture("carmen_handmade.clf")), "carmen");
  EXPECT_EQ(dpslam::detectLogFormat(fixture("intel_first50.rawlog")), "rawlog");
  // A name does not decide the format.
  std::ifstream in(fixture("loop5_head.log"));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(dpslam::detectLogFormat(write("misnamed.rawlog", text)), "dpslam");
  if (fs::exists(kSena)) {
    EXPECT_EQ(dpslam::detectLogFormat(kSena), "rawlog");
  }
}

TEST_F(LogReaderTest, ReadLogDispatches) {
  LogReadOptions opt;
  EXPECT_EQ(dpslam::readLog(fixture("loop5_head.log"), "auto", opt).format, "dpslam");
  EXPECT_EQ(dpslam::readLog(fixture("intel_head.clf"), "auto", opt).format, "carmen");
  EXPECT_EQ(dpslam::readLog(fixture("intel_first50.rawlog"), "auto", opt).format, "rawlog");
  EXPECT_EQ(dpslam::readLog(fixture("intel_head.clf"), "carmen", opt).steps.size(), 80u);
  // Forcing the wrong reader fails cleanly.
  EXPECT_THROW(dpslam::readLog(fixture("intel_head.clf"), "dpslam", opt), UserError);
  EXPECT_THROW(dpslam::readLog(fixture("loop5_head.log"), "rawlog", opt), UserError);
  EXPECT_THROW(dpslam::readLog(fixture("intel_first50.rawlog"), "carmen", opt), UserError);
}

TEST_F(LogReaderTest, UnknownFormatsAreErrors) {
  EXPECT_THROW(dpslam::readLog(fixture("loop5_head.log"), "bag", LogReadOptions{}), UserError);
  EXPECT_THROW(dpslam::detectLogFormat(write("empty", "")), UserError);
  EXPECT_THROW(dpslam::detectLogFormat(write("text", "hello world\n")), UserError);
  EXPECT_THROW(dpslam::detectLogFormat(write("bin", std::string("\x01\x00\x02", 3))), UserError);
  EXPECT_THROW(dpslam::detectLogFormat((dir_ / "missing").string()), UserError);
  EXPECT_EQ(dpslam::detectLogFormat(write("comments", "# only\n# comments\n")), "carmen");
}

TEST(LogIoHelpers, ParseNumberIsStrict) {
  double v = 0;
  EXPECT_TRUE(dpslam::logio::parseNumber("976052857.337530", v));
  EXPECT_EQ(v, 976052857.337530);
  EXPECT_TRUE(dpslam::logio::parseNumber("+1e3", v));
  EXPECT_EQ(v, 1000.0);
  EXPECT_FALSE(dpslam::logio::parseNumber("1.5x", v));
  EXPECT_FALSE(dpslam::logio::parseNumber("", v));
  EXPECT_FALSE(dpslam::logio::parseNumber("--1", v));
  std::vector<std::string_view> f;
  dpslam::logio::splitFields("  a\tb  c\r", f);
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(f[2], "c");
}
