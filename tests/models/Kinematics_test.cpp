#include "models/Kinematics.h"

#include <gtest/gtest.h>

#include <random>

using dpslam::models::BodyVelocity;
using dpslam::models::DiffDriveKinematics;
using dpslam::models::WheelSpeeds;

TEST(Kinematics, Eq8ThenEq11IsTheIdentity) {
  const DiffDriveKinematics k(0.06, 0.36);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  for (int i = 0; i < 1000; ++i) {
    const WheelSpeeds w{u(rng), u(rng)};
    const WheelSpeeds back = k.wheelsFromBody(k.bodyFromWheels(w));
    EXPECT_NEAR(back.right_radps, w.right_radps, 1e-12);
    EXPECT_NEAR(back.left_radps, w.left_radps, 1e-12);
  }
}

TEST(Kinematics, BodySpeedsOfKnownWheelSpeeds) {
  const DiffDriveKinematics k(0.05, 0.40);  // R = 0.05, L = 0.2
  // Equal wheels: pure translation V = R omega.
  BodyVelocity b = k.bodyFromWheels({10.0, 10.0});
  EXPECT_DOUBLE_EQ(b.v_mps, 0.5);
  EXPECT_DOUBLE_EQ(b.w_radps, 0.0);
  // Opposite wheels: pure rotation (V_r - V_l) / 2L = (0.5 + 0.5) / 0.4.
  b = k.bodyFromWheels({10.0, -10.0});
  EXPECT_DOUBLE_EQ(b.v_mps, 0.0);
  EXPECT_DOUBLE_EQ(b.w_radps, 2.5);
  EXPECT_THROW(DiffDriveKinematics(0.0, 0.3), dpmap::InvalidArgument);
  EXPECT_THROW(DiffDriveKinematics(0.05, -1.0), dpmap::InvalidArgument);
}

TEST(Kinematics, StraightCommandIntegratesToTheExactPose) {
  dpmap::Pose2 p{1.0, 2.0, 0.5};
  const BodyVelocity v{0.3, 0.0};
  for (int i = 0; i < 100; ++i) p = DiffDriveKinematics::integrate(p, v, v, 10.0);
  // 10 s at 0.3 m/s along heading 0.5 rad.
  EXPECT_NEAR(p.x_m, 1.0 + 3.0 * std::cos(0.5), 1e-12);
  EXPECT_NEAR(p.y_m, 2.0 + 3.0 * std::sin(0.5), 1e-12);
  EXPECT_NEAR(p.theta_rad, 0.5, 1e-12);
}

TEST(Kinematics, PureRotationIntegratesToTheExactPose) {
  dpmap::Pose2 p{1.0, 2.0, 0.0};
  const BodyVelocity w{0.0, 0.4};
  for (int i = 0; i < 25; ++i) p = DiffDriveKinematics::integrate(p, w, w, 10.0);
  EXPECT_DOUBLE_EQ(p.x_m, 1.0);
  EXPECT_DOUBLE_EQ(p.y_m, 2.0);
  EXPECT_NEAR(p.theta_rad, 1.0, 1e-12);
}

TEST(Kinematics, TrapezoidalIntegrationOfARamp) {
  // Eq. 9: speeds 0 -> 0.2 m/s over 0.1 s travel (0 + 0.2) / (2 * 10) = 0.01 m; the rotation
  // is applied first (eq. 10), so the translation is along the new heading.
  const dpmap::Pose2 p = DiffDriveKinematics::integrate({0, 0, 0}, {0.0, 0.0}, {0.2, 1.0}, 10.0);
  EXPECT_NEAR(p.theta_rad, 0.05, 1e-15);
  EXPECT_NEAR(p.x_m, 0.01 * std::cos(0.05), 1e-15);
  EXPECT_NEAR(p.y_m, 0.01 * std::sin(0.05), 1e-15);
}
