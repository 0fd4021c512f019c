#include "app/TrajectoryIO.h"
#include "app/Config.h"

#include "tests/app/TestFiles.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

namespace fs = std::filesystem;
using dpslam::StampedPose;
using dpslam::UserError;

namespace {

class TumTest : public dpslam::test::ScratchFolderTest {
 protected:
  TumTest() : ScratchFolderTest("dpslam_tum_") {}
  std::string path(const std::string& n) const { return (dir_ / n).string(); }
  std::string write(const std::string& text) {
    std::ofstream(path("in.tum")) << text;
    return path("in.tum");
  }
};

}  // namespace

TEST_F(TumTest, RoundTripKeepsTimestampsExactly) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> pos(-500, 500), ang(-3.14159, 3.14159);
  std::vector<StampedPose> traj;
  // Timestamps as they come from the inputs: UNIX seconds with 6 decimals, synthetic 0.1 steps,
  // and arbitrary doubles.
  const double stamps[] = {976052857.337530, 1134864629.895182, 0.0, 0.1 * 37, 1.0 / 3.0, 1e-12,
                           123456789012.5};
  for (double t : stamps) traj.push_back({t, {pos(rng), pos(rng), ang(rng)}});
  traj.push_back({5.0, {1.0, 2.0, 3.14159265358979}});  // heading near pi
  dpslam::writeTum(path("t.tum"), traj);
  const auto back = dpslam::readTum(path("t.tum"));
  ASSERT_EQ(back.size(), traj.size());
  for (std::size_t i = 0; i < traj.size(); ++i) {
    EXPECT_EQ(back[i].t_s, traj[i].t_s) << i;
    EXPECT_NEAR(back[i].pose.x_m, traj[i].pose.x_m, 1e-9);
    EXPECT_NEAR(back[i].pose.y_m, traj[i].pose.y_m, 1e-9);
    EXPECT_NEAR(std::remainder(back[i].pose.theta_rad - traj[i].pose.theta_rad, 2 * M_PI), 0, 1e-9);
  }
}

TEST_F(TumTest, ReadsCommentsAndGeneral3dQuaternions) {
  const auto t =
      dpslam::readTum(write("# header\n\n1.5 1 2 0.3 0 0 0.7071067811865476 0.7071067811865476\n"
                            "  # indented comment\n2.5 0 0 0 0 0 0 1\n"));
  ASSERT_EQ(t.size(), 2u);
  EXPECT_NEAR(t[0].pose.theta_rad, M_PI / 2, 1e-12);
  EXPECT_EQ(t[1].t_s, 2.5);
}

TEST_F(TumTest, StrictErrorsNameFileAndLine) {
  auto expect = [&](const std::string& text, const std::string& where, const std::string& part) {
    const std::string p = write(text);
    try {
      dpslam::readTum(p);
      ADD_FAILURE() << text;
    } catch (const UserError& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.rfind(p + where, 0), 0u) << m;
      EXPECT_NE(m.find(part), std::string::npos) << m;
    }
  };
  expect("# c\n1 2 3 4 5 6 7\n", ":2: ", "expected 8 fields");
  expect("1 2 3 0 0 0 0 1 9\n", ":1: ", "expected 8 fields");
  expect("1 2 x 0 0 0 0 1\n", ":1: ", "field 3");
  expect("1 2 nan 0 0 0 0 1\n", ":1: ", "not a finite");
  expect("1 2 3 0 0 0 0 2\n", ":1: ", "unit length (|q| = 2)");
  // The squares of a 1e308 component overflow: the length is still given (it read "inf"),
  // and in the shortest form (std::to_string printed 309 digits).
  expect("1 2 3 0 0 0 1e308 1\n", ":1: ", "unit length (|q| = 1e+308)");
  EXPECT_THROW(dpslam::readTum(path("missing.tum")), UserError);
  EXPECT_THROW(dpslam::writeTum(path("x.tum"), {{NAN, {}}}), UserError);
}
