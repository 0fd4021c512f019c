#include "app/ProcStatus.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

using dpslam::procStatusBytes;

namespace {

// The head of a real /proc/PID/status (Linux 6.x), trimmed.
const std::string kStatus =
    "Name:\tdpslam\n"
    "Umask:\t0022\n"
    "State:\tR (running)\n"
    "Pid:\t4242\n"
    "VmPeak:\t  312340 kB\n"
    "VmSize:\t  301220 kB\n"
    "VmHWM:\t   90112 kB\n"
    "VmRSS:\t   81920 kB\n"
    "RssAnon:\t   70000 kB\n"
    "VmData:\t  123456 kB\n"
    "VmStk:\t     132 kB\n"
    "Threads:\t3\n";

}  // namespace

TEST(ProcStatus, ReadsTheNamedSizeInBytes) {
  EXPECT_EQ(procStatusBytes(kStatus, "VmRSS"), 81920ull * 1024);
  EXPECT_EQ(procStatusBytes(kStatus, "VmHWM"), 90112ull * 1024);
  EXPECT_EQ(procStatusBytes(kStatus, "VmSize"), 301220ull * 1024);
  EXPECT_EQ(procStatusBytes(kStatus, "VmData"), 123456ull * 1024);
  EXPECT_EQ(procStatusBytes(kStatus, "VmStk"), 132ull * 1024);
}

TEST(ProcStatus, MatchesTheWholeFieldName) {
  // "Rss" is a prefix of "RssAnon" and "VmRSS" ends in it: neither is the field "Rss".
  EXPECT_FALSE(procStatusBytes(kStatus, "Rss").has_value());
  EXPECT_FALSE(procStatusBytes(kStatus, "VmRS").has_value());
  EXPECT_FALSE(procStatusBytes(kStatus, "vmrss").has_value());
  EXPECT_FALSE(procStatusBytes(kStatus, "").has_value());
}

TEST(ProcStatus, FieldsThatAreNotSizesAreEmpty) {
  EXPECT_FALSE(procStatusBytes(kStatus, "Pid").has_value());      // no unit
  EXPECT_FALSE(procStatusBytes(kStatus, "Threads").has_value());  // no unit
  EXPECT_FALSE(procStatusBytes(kStatus, "Name").has_value());     // not a number
  EXPECT_FALSE(procStatusBytes("", "VmRSS").has_value());
  for (const std::string bad : {"VmRSS:\n", "VmRSS:\t kB\n", "VmRSS:\t12 MB\n", "VmRSS:\t-3 kB\n",
                                "VmRSS:\t12kBx\n", "VmRSS:\t99999999999999999999 kB\n"})
    EXPECT_FALSE(procStatusBytes(bad, "VmRSS").has_value()) << bad;
}

TEST(ProcStatus, ToleratesTheLastLineWithoutNewlineAndCarriageReturns) {
  EXPECT_EQ(procStatusBytes("VmRSS:\t7 kB", "VmRSS"), 7ull * 1024);
  EXPECT_EQ(procStatusBytes("VmRSS: 7 kB\r\n", "VmRSS"), 7ull * 1024);
  EXPECT_EQ(procStatusBytes("VmRSS:\t0 kB\n", "VmRSS"), 0ull);
}

TEST(ProcStatus, ThisProcessHasAResidentSize) {
  const auto rss = dpslam::selfStatusBytes("VmRSS");
  const auto hwm = dpslam::selfStatusBytes("VmHWM");
  ASSERT_TRUE(rss.has_value());
  ASSERT_TRUE(hwm.has_value());
  EXPECT_GT(*rss, 0u);
  EXPECT_GE(*hwm, *rss);
  EXPECT_GT(dpslam::residentMegabytes(), 0.0);
  EXPECT_GE(dpslam::peakResidentMegabytes(), dpslam::residentMegabytes() * 0.999);
}
