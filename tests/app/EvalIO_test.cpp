#include "app/EvalIO.h"

#include "app/Config.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

namespace dpslam {
namespace {

std::string tumError(const std::string& text) {
  try {
    parseTumTrajectory(text, "est.tum");
  } catch (const UserError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(EvalIO, ReadsTumPosesWithYawFromTheQuaternion) {
  const double h = 0.5 * 1.2;  // yaw 1.2 rad
  char q[128];
  std::snprintf(q, sizeof(q), "%.17g %.17g", std::sin(h), std::cos(h));
  const std::string text = std::string("# t x y z qx qy qz qw\n") +
                           "10.0 1 2 0 0 0 0 1\n"
                           "\n"
                           "10.5 3 -4 0.7 0 0 " +
                           q +
                           "\r\n"
                           "11 0 0 0 0 0 1.0005 0\n";  // within 1e-3 of unit length: yaw pi
  const auto p = parseTumTrajectory(text, "est.tum");
  ASSERT_EQ(p.size(), 3u);
  EXPECT_DOUBLE_EQ(p[0].t_s, 10.0);
  EXPECT_DOUBLE_EQ(p[0].pose.theta_rad, 0.0);
  EXPECT_DOUBLE_EQ(p[1].pose.x_m, 3);
  EXPECT_DOUBLE_EQ(p[1].pose.y_m, -4);
  EXPECT_NEAR(p[1].pose.theta_rad, 1.2, 1e-15);
  EXPECT_NEAR(std::abs(p[2].pose.theta_rad), M_PI, 1e-12);
}

TEST(EvalIO, BadTumLinesNameFileAndLine) {
  EXPECT_EQ(tumError("0 0 0 0 0 0 0 1\n1 0 0 0 0 0 1\n"),
            "est.tum:2: expected 8 columns (t x y z qx qy qz qw), got 7");
  EXPECT_EQ(tumError("0 0 0 0 0 0 0 1\n\n1 0 zero 0 0 0 0 1\n"),
            "est.tum:3: column 3 'zero' is not a number");
  EXPECT_EQ(tumError("0 0 0 0 0 0 0 0\n"), "est.tum:1: quaternion is not of unit length (|q| = 0)");
  EXPECT_EQ(tumError("0 1 2 0.5 0 0 0 2\n"),
            "est.tum:1: quaternion is not of unit length (|q| = 2)");
  EXPECT_EQ(tumError("1 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n"),
            "est.tum:2: timestamp 1 is not after the previous one (timestamps must increase)");
  EXPECT_EQ(tumError("0 inf 0 0 0 0 0 1\n"), "est.tum:1: column 2 'inf' is not a finite number");
  EXPECT_EQ(tumError(""), "est.tum: no poses (expected lines 't x y z qx qy qz qw')");
  EXPECT_THROW(readTumTrajectory("/nonexistent/est.tum"), UserError);
}

TEST(EvalIO, QuaternionOfHugeComponentsGivesItsLength) {
  // Found by MutatedInput.EvalTrajectory: the squares of a 1e308 component overflowed and the
  // error read "|q| = null".
  EXPECT_EQ(tumError("0 0 0 0 0 0 1e308 1\n"),
            "est.tum:1: quaternion is not of unit length (|q| = 1e+308)");
  const std::string big = tumError("0 0 0 0 1e200 1e200 0 0\n");
  EXPECT_EQ(big.rfind("est.tum:1: quaternion is not of unit length (|q| = 1.41421356", 0), 0u)
      << big;
  EXPECT_NE(big.find("e+200)"), std::string::npos) << big;
  // Tiny components do not underflow to |q| = 0 either.
  const std::string tiny = tumError("0 0 0 0 0 0 3e-200 4e-200\n");
  EXPECT_EQ(tiny.rfind("est.tum:1: quaternion is not of unit length (|q| = 5", 0), 0u) << tiny;
  EXPECT_NE(tiny.find("e-200)"), std::string::npos) << tiny;
}

std::string trajectoryError(const std::string& text) {
  try {
    parseTrajectoryFile(text, "gt.txt");
  } catch (const UserError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(EvalIO, ColumnCountTellsTheTrajectoryFormat) {
  // MRPT's ground truth (GridMapNavSimul, graphslam-engine): "t x y phi", phi in radians.
  const auto m = parseTrajectoryFile(
      "% MRPT ground truth\n1464600320.989009 0.000 0.000 0.000\n"
      "1464600321.041046 1.5 -2.25 3.5\n",
      "gt.txt");
  EXPECT_EQ(m.format, TrajectoryFormat::MrptPose2d);
  EXPECT_STREQ(describeTrajectoryFormat(m.format), "MRPT 't x y phi'");
  ASSERT_EQ(m.poses.size(), 2u);
  EXPECT_DOUBLE_EQ(m.poses[0].t_s, 1464600320.989009);
  EXPECT_DOUBLE_EQ(m.poses[1].pose.x_m, 1.5);
  EXPECT_DOUBLE_EQ(m.poses[1].pose.y_m, -2.25);
  EXPECT_NEAR(m.poses[1].pose.theta_rad, 3.5 - 2 * M_PI, 1e-12);  // wrapped into (-pi, pi]
  // CPose3DInterpolator's text: "t x y z yaw pitch roll".
  const auto p3 = parseTrajectoryFile("10 1 2 0.5 0.25 0 0\n11 2 3 0.5 -0.5 0 0\n", "gt.txt");
  EXPECT_EQ(p3.format, TrajectoryFormat::MrptPose3d);
  ASSERT_EQ(p3.poses.size(), 2u);
  EXPECT_DOUBLE_EQ(p3.poses[0].pose.theta_rad, 0.25);
  EXPECT_DOUBLE_EQ(p3.poses[1].pose.y_m, 3);
  // TUM, as before.
  const auto t = parseTrajectoryFile("# t x y z qx qy qz qw\n5 1 2 0 0 0 0 1\n", "gt.txt");
  EXPECT_EQ(t.format, TrajectoryFormat::Tum);
  EXPECT_STREQ(describeTrajectoryFormat(t.format), "TUM 't x y z qx qy qz qw'");
  ASSERT_EQ(t.poses.size(), 1u);
  EXPECT_DOUBLE_EQ(t.poses[0].pose.x_m, 1);
}

TEST(EvalIO, BadMrptTrajectoryLinesNameFileAndLine) {
  EXPECT_EQ(trajectoryError("1 0 0 0\n2 0 0 0 0\n"),
            "gt.txt:2: expected 4 columns (t x y phi), got 5");
  EXPECT_EQ(trajectoryError("1 0 0 0\n2 0 x 0\n"), "gt.txt:2: column 3 'x' is not a number");
  EXPECT_EQ(trajectoryError("2 0 0 0\n1 0 0 0\n"),
            "gt.txt:2: timestamp 1 is not after the previous one (timestamps must increase)");
  EXPECT_EQ(trajectoryError("1 2e9 0 0\n"),
            "gt.txt:1: column 2 is 2e+09 m, beyond the 1e9 m a trajectory may reach");
  EXPECT_EQ(trajectoryError("# x y z yaw pitch roll\n0 0 0 0 0 0\n"),
            "gt.txt:2: 6 columns: not a trajectory format (8 columns TUM 't x y z qx qy qz qw', "
            "4 columns MRPT 't x y phi', 7 columns MRPT 't x y z yaw pitch roll'); MRPT's 'x y z "
            "yaw pitch roll' path files have no timestamps to match poses by");
  EXPECT_EQ(trajectoryError("1 2 3\n"),
            "gt.txt:1: 3 columns: not a trajectory format (8 columns TUM 't x y z qx qy qz qw', "
            "4 columns MRPT 't x y phi', 7 columns MRPT 't x y z yaw pitch roll')");
  EXPECT_EQ(trajectoryError("% only a comment\n"),
            "gt.txt: no poses (expected lines 't x y z qx qy qz qw' (TUM) or 't x y phi' (MRPT))");
  EXPECT_EQ(trajectoryError("0 0 0 0 0 0 0 1\n1 0 0 0\n"),
            "gt.txt:2: expected 8 columns (t x y z qx qy qz qw), got 4");
}

TEST(EvalIO, ReadsMrptsSimulatorGroundTruth) {
  const std::string gt =
      "/usr/share/mrpt/datasets/graphslam-engine-demos/action_observations_map/"
      "simul.rawlog.GT.txt";
  if (!std::filesystem::exists(gt)) GTEST_SKIP() << "mrpt-common's datasets not installed";
  const TrajectoryFile f = readTrajectoryFile(gt);
  EXPECT_EQ(f.format, TrajectoryFormat::MrptPose2d);
  ASSERT_EQ(f.poses.size(), 1734u);
  EXPECT_DOUBLE_EQ(f.poses.front().t_s, 1464600320.989009);
  EXPECT_DOUBLE_EQ(f.poses.back().pose.x_m, -9.498);
  EXPECT_DOUBLE_EQ(f.poses.back().pose.theta_rad, -2.522);
}

TEST(EvalIO, ReadsTheGzippedIntelFixture) {
  const auto p =
      readTumTrajectory(DPSLAM_SOURCE_DIR "/datasets/fixtures/intel/intel-flaser-odometry.tum.gz");
  ASSERT_EQ(p.size(), 13631u);
  EXPECT_DOUBLE_EQ(p.front().t_s, 976052857.337530);
  EXPECT_NEAR(p.front().pose.theta_rad, -0.002458, 1e-9);
}

TEST(EvalIO, ReadsAndClassifiesAPng) {
  cv::Mat img(2, 3, CV_8UC1);
  img.at<uint8_t>(0, 0) = 0;
  img.at<uint8_t>(0, 1) = 99;
  img.at<uint8_t>(0, 2) = 100;
  img.at<uint8_t>(1, 0) = 200;
  img.at<uint8_t>(1, 1) = 201;
  img.at<uint8_t>(1, 2) = 255;
  const auto path = (std::filesystem::temp_directory_path() /
                     ("evalio_test_" + std::to_string(::getpid()) + ".png"))
                        .string();
  ASSERT_TRUE(cv::imwrite(path, img));
  const OccupancyImage o = readOccupancyPng(path, 0.05, 1.0, 2.0);
  std::filesystem::remove(path);
  ASSERT_EQ(o.width, 3);
  ASSERT_EQ(o.height, 2);
  EXPECT_DOUBLE_EQ(o.resolution_m, 0.05);
  EXPECT_DOUBLE_EQ(o.origin_x_m, 1.0);
  EXPECT_EQ(o.at(0, 0), CellState::Occupied);
  EXPECT_EQ(o.at(1, 0), CellState::Occupied);
  EXPECT_EQ(o.at(2, 0), CellState::Unknown);
  EXPECT_EQ(o.at(0, 1), CellState::Unknown);
  EXPECT_EQ(o.at(1, 1), CellState::Free);
  EXPECT_EQ(o.at(2, 1), CellState::Free);
  EXPECT_EQ(o.at(3, 1), CellState::Unknown);  // outside
  EXPECT_THROW(readOccupancyPng(DPSLAM_SOURCE_DIR "/CMakeLists.txt", 1, 0, 0), UserError);
}

}  // namespace
}  // namespace dpslam
