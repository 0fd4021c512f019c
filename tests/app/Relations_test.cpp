#include "app/Relations.h"

#include "app/Config.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace dpslam {
namespace {

std::string errorOf(const std::string& text) {
  try {
    parseRelations(text, "r.relations");
  } catch (const UserError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Relations, ParsesLinesCommentsAndBlankLines) {
  const auto r = parseRelations(
      "# header\n"
      "976052905.167303 976052911.885496 -0.056990 -0.128430 0.000000 0.000000 0.000000 "
      "-1.682210\n"
      "\n"
      "  1.5\t2.5 1 2 0 0 0 4.0\r\n",
      "r.relations");
  ASSERT_EQ(r.size(), 2u);
  EXPECT_DOUBLE_EQ(r[0].t1_s, 976052905.167303);
  EXPECT_DOUBLE_EQ(r[0].t2_s, 976052911.885496);
  EXPECT_DOUBLE_EQ(r[0].pose.x_m, -0.056990);
  EXPECT_DOUBLE_EQ(r[0].pose.y_m, -0.128430);
  EXPECT_DOUBLE_EQ(r[0].pose.theta_rad, -1.682210);
  EXPECT_EQ(r[0].line, 2u);
  EXPECT_EQ(r[1].line, 4u);
  EXPECT_DOUBLE_EQ(r[1].t1_s, 1.5);
  EXPECT_NEAR(r[1].pose.theta_rad, 4.0 - 2 * M_PI, 1e-12);  // wrapped to (-pi, pi]
}

TEST(Relations, BadLinesNameFileAndLine) {
  EXPECT_EQ(errorOf("1 2 0 0 0 0 0 0\n1 2 3 4 5 6 7\n"),
            "r.relations:2: expected 8 columns (t1 t2 x y z roll pitch yaw), got 7");
  EXPECT_EQ(errorOf("1 2 0 0 0 0 0 0 9\n"),
            "r.relations:1: expected 8 columns (t1 t2 x y z roll pitch yaw), got 9");
  EXPECT_EQ(errorOf("\n\n1 2 0 x 0 0 0 0\n"), "r.relations:3: column 4 'x' is not a number");
  EXPECT_EQ(errorOf("1 2 0 0.5m 0 0 0 0\n"), "r.relations:1: column 4 '0.5m' is not a number");
  EXPECT_EQ(errorOf("1 2 0 0 0 0 0 nan\n"), "r.relations:1: column 8 'nan' is not a finite number");
  EXPECT_EQ(errorOf("# only a comment\n"),
            "r.relations: no relations (expected lines 't1 t2 x y z roll pitch yaw')");
}

TEST(Relations, MissingFileIsAUserError) {
  EXPECT_THROW(readRelations("/nonexistent/x.relations"), UserError);
}

TEST(Relations, ReadsTheIntelFixture) {
  const auto r = readRelations(DPSLAM_SOURCE_DIR "/datasets/fixtures/intel/intel.relations");
  ASSERT_EQ(r.size(), 2984u);
  EXPECT_DOUBLE_EQ(r.front().t1_s, 976052905.167303);
  EXPECT_DOUBLE_EQ(r.front().pose.theta_rad, -1.682210);
}

}  // namespace
}  // namespace dpslam
