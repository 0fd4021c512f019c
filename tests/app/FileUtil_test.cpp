#include "app/FileUtil.h"
#include "app/Config.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

namespace fs = std::filesystem;
using dpslam::InputFile;
using dpslam::UserError;

namespace {

class FileUtilTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("dpslam_fileutil_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

void writeRaw(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string gzipBytes(const std::string& data) {
  const std::string tmp = fs::temp_directory_path() / ("dpslam_gz_" + std::to_string(::getpid()));
  gzFile f = gzopen(tmp.c_str(), "wb");
  gzwrite(f, data.data(), static_cast<unsigned>(data.size()));
  gzclose(f);
  std::ifstream in(tmp, std::ios::binary);
  std::string out((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  fs::remove(tmp);
  return out;
}

std::string randomText(std::size_t n) {
  std::mt19937 rng(7);
  std::string s;
  for (std::size_t i = 0; i < n; ++i)
    s += static_cast<char>(i % 61 == 60 ? '\n' : 'a' + rng() % 26);
  return s;
}

}  // namespace

TEST_F(FileUtilTest, ReadsPlainAndGzipFilesAlike) {
  const std::string text = randomText(300000);
  writeRaw(path("a.txt"), text);
  writeRaw(path("a.txt.gz"), gzipBytes(text));
  writeRaw(path("gz_without_suffix"), gzipBytes(text));
  EXPECT_EQ(dpslam::readFileMaybeGz(path("a.txt")), text);
  EXPECT_EQ(dpslam::readFileMaybeGz(path("a.txt.gz")), text);
  EXPECT_EQ(dpslam::readFileMaybeGz(path("gz_without_suffix")), text);
  InputFile plain(path("a.txt")), gz(path("a.txt.gz"));
  EXPECT_FALSE(plain.compressed());
  EXPECT_TRUE(gz.compressed());
}

TEST_F(FileUtilTest, TruncatedGzipIsAnError) {
  const std::string gz = gzipBytes(randomText(200000));
  writeRaw(path("cut.gz"), gz.substr(0, gz.size() / 2));
  try {
    dpslam::readFileMaybeGz(path("cut.gz"));
    FAIL() << "no error";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find(path("cut.gz")), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  // Only the 8-byte trailer missing (CRC and length): still truncated.
  writeRaw(path("notrailer.gz"), gz.substr(0, gz.size() - 8));
  EXPECT_THROW(dpslam::readFileMaybeGz(path("notrailer.gz")), UserError);
}

TEST_F(FileUtilTest, CorruptGzipIsAnError) {
  std::string gz = gzipBytes(randomText(200000));
  for (std::size_t i = gz.size() / 3; i < gz.size() / 3 + 64; ++i)
    gz[i] = static_cast<char>(~gz[i]);
  writeRaw(path("bad.gz"), gz);
  try {
    dpslam::readFileMaybeGz(path("bad.gz"));
    ADD_FAILURE() << "accepted";
  } catch (const UserError& e) {
    // zlib's own name of the stream ("<fd:5>: ") is no name the user knows.
    const std::string m = e.what();
    EXPECT_EQ(m.rfind(path("bad.gz") + ": corrupt gzip data (", 0), 0u) << m;
    EXPECT_EQ(m.find("<fd:"), std::string::npos) << m;
  }
  // A wrong CRC in the trailer is caught too.
  std::string crc = gzipBytes("hello\n");
  crc[crc.size() - 6] = static_cast<char>(crc[crc.size() - 6] ^ 0x5a);
  writeRaw(path("crc.gz"), crc);
  EXPECT_THROW(dpslam::readFileMaybeGz(path("crc.gz")), UserError);
}

TEST_F(FileUtilTest, MissingFileAndFolderAreErrors) {
  EXPECT_THROW(dpslam::readFileMaybeGz(path("nope")), UserError);
  EXPECT_THROW(InputFile f(dir_.string()), UserError);
}

TEST_F(FileUtilTest, GetlineHandlesCrLfAndMissingFinalNewline) {
  writeRaw(path("l.txt"), "one\r\ntwo\n\nthree");
  InputFile f(path("l.txt"));
  std::string line;
  ASSERT_TRUE(f.getline(line));
  EXPECT_EQ(line, "one");
  ASSERT_TRUE(f.getline(line));
  EXPECT_EQ(line, "two");
  ASSERT_TRUE(f.getline(line));
  EXPECT_EQ(line, "");
  ASSERT_TRUE(f.getline(line));
  EXPECT_EQ(line, "three");
  EXPECT_FALSE(f.getline(line));
  EXPECT_TRUE(f.atEnd());
}

TEST_F(FileUtilTest, PeekDoesNotConsume) {
  writeRaw(path("p.gz"), gzipBytes("abcdef"));
  InputFile f(path("p.gz"));
  EXPECT_EQ(f.peek(3), "abc");
  char buf[8] = {};
  EXPECT_EQ(f.read(buf, 8), 6u);
  EXPECT_EQ(std::string(buf, 6), "abcdef");
  EXPECT_EQ(f.position(), 6u);
  EXPECT_EQ(f.read(buf, 8), 0u);
}

TEST_F(FileUtilTest, StreamingFileAppearsOnlyWhenCommitted) {
  std::string tmp;
  {
    dpslam::StreamingOutputFile f(path("stats.csv"));
    tmp = f.tempPath();
    f.write("a,b\n");
    f.write("");
    f.write("1,2\n");
    EXPECT_FALSE(fs::exists(path("stats.csv")));
    EXPECT_TRUE(fs::exists(tmp));
    EXPECT_TRUE(dpslam::isTemporaryNameOf(fs::path(tmp).filename().string(), "stats.csv"));
    f.commit();
    EXPECT_THROW(f.write("late\n"), UserError);
    EXPECT_THROW(f.commit(), UserError);
  }
  EXPECT_EQ(dpslam::readFileMaybeGz(path("stats.csv")), "a,b\n1,2\n");
  EXPECT_FALSE(fs::exists(tmp));
  {  // destroyed uncommitted (a failed run): nothing is left, the old file is untouched
    dpslam::StreamingOutputFile f(path("stats.csv"));
    tmp = f.tempPath();
    f.write("half");
  }
  EXPECT_FALSE(fs::exists(tmp));
  EXPECT_EQ(dpslam::readFileMaybeGz(path("stats.csv")), "a,b\n1,2\n");
  EXPECT_THROW(dpslam::StreamingOutputFile(path("no/such/folder/x.csv")), UserError);
}

TEST_F(FileUtilTest, TemporaryNamesAreRecognisedExactly) {
  using dpslam::isTemporaryNameOf;
  EXPECT_TRUE(isTemporaryNameOf(".map.png.tmp123", "map.png"));
  EXPECT_FALSE(isTemporaryNameOf(".map.png.tmp", "map.png"));
  EXPECT_FALSE(isTemporaryNameOf(".map.png.tmp12x", "map.png"));
  EXPECT_FALSE(isTemporaryNameOf("map.png.tmp12", "map.png"));
  EXPECT_FALSE(isTemporaryNameOf(".map.pgm.tmp12", "map.png"));
}

TEST_F(FileUtilTest, AtomicWriteLeavesNoTemporary) {
  dpslam::writeFileAtomic(path("out.txt"), "content");
  EXPECT_EQ(dpslam::readFileMaybeGz(path("out.txt")), "content");
  EXPECT_THROW(dpslam::writeViaTemp(path("x.txt"),
                                    [](const std::string&) { throw UserError("writer failed"); }),
               UserError);
  EXPECT_FALSE(fs::exists(path("x.txt")));
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir_)) n += e.path().filename() != "out.txt";
  EXPECT_EQ(n, 0u);
}
