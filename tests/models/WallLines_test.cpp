#include "models/WallLines.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

using dpslam::models::rectilinearAxis;
using dpslam::models::rectilinearResidual;
using dpslam::models::wallLines;

namespace {

constexpr double kPi = 3.14159265358979323846;
using Points = std::vector<Eigen::Vector2f>;

/// Points every 10 cm along a segment from (x, y) at `angle` for `length`, with noise across.
void addWall(Points& pts, double x, double y, double angle, double length, double sigma,
             std::mt19937& rng) {
  std::normal_distribution<double> noise(0, sigma);
  for (double s = 0; s <= length; s += 0.1) {
    const double n = noise(rng);
    pts.emplace_back(static_cast<float>(x + s * std::cos(angle) - n * std::sin(angle)),
                     static_cast<float>(y + s * std::sin(angle) + n * std::cos(angle)));
  }
}

double angleOff(double a, double b) {  // between two line directions (mod pi)
  const double d = std::fmod(std::abs(a - b), kPi);
  return std::min(d, kPi - d);
}

}  // namespace

TEST(WallLines, FindsTheWallsOfACornerAtTheirAngles) {
  std::mt19937 rng(3);
  Points pts;
  const double a = 0.3;  // the corner's walls at 0.3 rad and 0.3 + pi/2
  addWall(pts, 0, 0, a, 5, 0.05, rng);
  addWall(pts, 0, 0, a + kPi / 2, 3, 0.05, rng);
  std::uniform_real_distribution<double> anywhere(-3, 3);
  for (int i = 0; i < 20; ++i)  // clutter
    pts.emplace_back(static_cast<float>(anywhere(rng)), static_cast<float>(anywhere(rng)));
  const auto lines = wallLines(pts);
  ASSERT_GE(lines.size(), 2u);
  EXPECT_LT(angleOff(lines[0].angle_rad, a), 0.02) << lines[0].angle_rad;
  EXPECT_NEAR(lines[0].length_m, 5, 0.3);
  EXPECT_LT(angleOff(lines[1].angle_rad, a + kPi / 2), 0.03) << lines[1].angle_rad;
  for (const auto& l : lines) {
    EXPECT_GE(l.angle_rad, 0);
    EXPECT_LT(l.angle_rad, kPi);
    EXPECT_GE(l.sigma_rad, 0.01);
    EXPECT_LT(l.sigma_rad, 0.05);
  }
}

TEST(WallLines, ScatteredPointsAndShortWallsGiveNoLine) {
  std::mt19937 rng(5);
  Points pts;
  std::uniform_real_distribution<double> anywhere(-4, 4);
  for (int i = 0; i < 150; ++i)
    pts.emplace_back(static_cast<float>(anywhere(rng)), static_cast<float>(anywhere(rng)));
  EXPECT_TRUE(wallLines(pts).empty());
  Points short_wall;
  addWall(short_wall, 0, 0, 1.0, 1.0, 0.01, rng);  // 1 m: below min_length_m
  EXPECT_TRUE(wallLines(short_wall).empty());
  // Two 1 m pieces on one line 2 m apart are not one wall (max_gap_m).
  Points broken;
  addWall(broken, 0, 0, 0, 1.0, 0.01, rng);
  addWall(broken, 3, 0, 0, 1.0, 0.01, rng);
  EXPECT_TRUE(wallLines(broken).empty());
}

TEST(WallLines, RectilinearResidualIsTheOffsetFromTheNearestAxis) {
  EXPECT_NEAR(rectilinearResidual(0.1, 0), 0.1, 1e-12);
  EXPECT_NEAR(rectilinearResidual(kPi / 2 - 0.1, 0), -0.1, 1e-12);
  EXPECT_NEAR(rectilinearResidual(-kPi - 0.05, 0.2), -0.25, 1e-12);
  EXPECT_NEAR(rectilinearResidual(3 * kPi + 0.3, 0.2), 0.1, 1e-12);
  for (double a = -7; a < 7; a += 0.37) {
    const double r = rectilinearResidual(a, 0.4);
    EXPECT_GE(r, -kPi / 4);
    EXPECT_LT(r, kPi / 4);
    const double k = (a - 0.4 - r) / (kPi / 2);
    EXPECT_NEAR(k, std::round(k), 1e-9);
  }
}

TEST(WallLines, RectilinearAxisIsTheDirectionTheWallsShare) {
  // Walls at 0.2, 0.2 + pi/2 and 0.2 + pi (mod pi/2 all 0.2), one outlier at 0.9.
  EXPECT_NEAR(rectilinearAxis({0.2, 0.2 + kPi / 2, 0.2 + kPi, 0.9}, {1, 1, 1, 0.1}), 0.2, 0.03);
  // Either side of the axis's wrap: -0.05 and 0.05 share 0 (not pi/4).
  EXPECT_NEAR(rectilinearResidual(rectilinearAxis({-0.05, 0.05}, {1, 1}), 0), 0, 1e-9);
}
