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
