#include "app/SimulateConfig.h"

#include "models/MrptGaussianMotionModel.h"
#include "models/OdometryErrorModel.h"
#include "models/ThrunMotionModel.h"

#include <gtest/gtest.h>

#include <string>

using dpslam::Config;
using dpslam::UserError;

namespace {
std::string errorOf(const std::string& text, const std::string& section) {
  try {
    Config cfg = Config::fromText(text, "m.ini");
    dpslam::loadMotionModel(cfg, section);
    cfg.requireAllKeysUsed();
  } catch (const UserError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(SimulateConfig, MotionModelIsSelectableInTheConfig) {
  Config a = Config::fromText("[motion]\nmodel = thesis\nrot_sigma_rad_per_rad = 0.1\n", "m.ini");
  auto m = dpslam::loadMotionModel(a, "motion");
  EXPECT_NE(dynamic_cast<dpslam::models::OdometryErrorModel*>(m.get()), nullptr);
  EXPECT_DOUBLE_EQ(
      dynamic_cast<dpslam::models::OdometryErrorModel*>(m.get())->options().rot_sigma_rad_per_rad,
      0.1);
  Config b = Config::fromText("[motion]\nmodel = mrpt_gaussian\na1 = 0.02\n", "m.ini");
  m = dpslam::loadMotionModel(b, "motion");
  EXPECT_NE(dynamic_cast<dpslam::models::MrptGaussianMotionModel*>(m.get()), nullptr);
  Config c = Config::fromText("[motion]\nmodel = thrun\nalfa1_rot_rot = 0.1\n", "m.ini");
  m = dpslam::loadMotionModel(c, "motion");
  EXPECT_NE(dynamic_cast<dpslam::models::ThrunMotionModel*>(m.get()), nullptr);
  // The chosen model samples deterministically from the passed Rng.
  dpmap::Rng r1(3), r2(3);
  EXPECT_EQ(m->sample({0, 0, 0}, {0.1, 0, 0.1}, r1).x_m,
            m->sample({0, 0, 0}, {0.1, 0, 0.1}, r2).x_m);
}

TEST(SimulateConfig, BadMotionModelKeysNameTheKey) {
  EXPECT_NE(errorOf("[motion]\nmodel = magic\n", "motion").find("model"), std::string::npos);
  EXPECT_NE(errorOf("[motion]\ntrans_sigma_m_per_m = -1\n", "motion").find("trans_sigma_m_per_m"),
            std::string::npos);
  EXPECT_NE(errorOf("[motion]\nmodel = thrun\na1 = 0.1\n", "motion").find("a1"),
            std::string::npos);  // a Gaussian key in a Thrun section is unknown
}

TEST(SimulateConfig, RobotSectionLoadsAnotherRobot) {
  Config cfg = Config::fromText(
      "[pioneer]\nwheel_radius_m = 0.0825\nwheel_separation_m = 0.33\nbody_radius_m = 0.25\n"
      "sonar_count = 8\nsonar_max_range_m = 5\n",
      "r.ini");
  const auto r = dpslam::loadRobotDescription(cfg, "pioneer");
  cfg.requireAllKeysUsed();
  EXPECT_EQ(r.sonar.sonar_count, 8);
  EXPECT_EQ(r.sonarPoses().size(), 8u);
  EXPECT_DOUBLE_EQ(r.body_radius_m, 0.25);
  Config bad = Config::fromText("[robot]\nsonar_max_range_m = 1\nsonar_min_range_m = 2\n", "r.ini");
  EXPECT_THROW(dpslam::loadRobotDescription(bad, "robot"), UserError);
}
