#include "app/NumberLines.h"

#include "app/Config.h"

#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

using dpslam::parseNumberLine;

namespace {

/// The message of the UserError parseNumberLine throws for `line` (4 columns expected), or "".
std::string errorOf(const std::string& line) {
  try {
    parseNumberLine(line, "f.txt", 7, 4, "t x y phi");
  } catch (const dpslam::UserError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(NumberLines, ParsesExactlyTheExpectedColumns) {
  EXPECT_EQ(parseNumberLine("1 -2.5\t3e2  +4", "f.txt", 1, 4, "a b c d"),
            (std::vector<double>{1, -2.5, 300, 4}));
}

TEST(NumberLines, BlankLinesAndCommentsHaveNoValues) {
  for (const std::string line : {"", "   \t", "# t x y phi", "  % MRPT matrix", "#1 2 3 4"}) {
    EXPECT_TRUE(parseNumberLine(line, "f.txt", 1, 4, "t x y phi").empty()) << line;
    EXPECT_EQ(dpslam::countColumns(line), 0u) << line;
  }
  EXPECT_EQ(dpslam::countColumns(" 1\t2  3 "), 3u);
}

TEST(NumberLines, BadLinesNameTheOriginLineAndColumn) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"1 2 3", "f.txt:7: expected 4 columns (t x y phi), got 3"},
      {"1 2 3 4 5", "f.txt:7: expected 4 columns (t x y phi), got 5"},
      {"1 2 x 4", "f.txt:7: column 3 'x' is not a number"},
      {"1 2 3 4m", "f.txt:7: column 4 '4m' is not a number"},
      {"1 nan 3 4", "f.txt:7: column 2 'nan' is not a finite number"},
      {"1 2 3 1e999", "f.txt:7: column 4 '1e999' is not a finite number"},
      {std::string("1 2 3 4\0"
                   "5",
                   9),
       "f.txt:7: column 4 '4\\x005' is not a number"},
  };
  for (const auto& [line, message] : cases) EXPECT_EQ(errorOf(line), message) << line;
}

TEST(NumberLines, ForEachLineNumbersFromOneAndStripsCarriageReturns) {
  std::vector<std::pair<std::string, std::size_t>> seen;
  dpslam::forEachLine("a\r\n\nb\nlast",
                      [&](const std::string& line, std::size_t n) { seen.emplace_back(line, n); });
  const std::vector<std::pair<std::string, std::size_t>> want = {
      {"a", 1}, {"", 2}, {"b", 3}, {"last", 4}};
  EXPECT_EQ(seen, want);
}
