#include "models/Simulator.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace dpslam::models;

namespace {

// The thesis's track, as in config/sim-track.ini: a 5 x 3 m room with a 1.5 x 0.6 m block.
OccupancyWorld trackWorld() {
  OccupancyWorld w = OccupancyWorld::empty(0.02, -0.2, -0.2, 270, 170);
  w.fillRectangle(-0.05, -0.05, 5.05, 0.0);
  w.fillRectangle(-0.05, 3.0, 5.05, 3.05);
  w.fillRectangle(-0.05, -0.05, 0.0, 3.05);
  w.fillRectangle(5.0, -0.05, 5.05, 3.05);
  w.fillRectangle(1.75, 1.2, 3.25, 1.8);
  return w;
}

SimulationOptions trackRoute() {
  SimulationOptions s;
  s.start_pose = {4.3, 0.55, M_PI / 2};
  s.waypoints = {{4.3, 2.45}, {0.75, 2.45}, {0.75, 0.55}, {4.3, 0.55}};
  s.laps = 1;
  s.max_time_per_waypoint_s = 60;
  return s;
}

}  // namespace

TEST(Simulator, NavigationReachesEveryWaypointOfTheTrackWithoutTouchingAWall) {
  const OccupancyWorld world = trackWorld();
  const RobotDescription robot;
  const Simulator sim(robot, OdometryErrorOptions{}, SonarNoiseOptions{}, LaserNoiseOptions{},
                      NavigationOptions{}, trackRoute());
  EXPECT_EQ(sim.firstBlockedWaypoint(world), -2);
  dpmap::Rng rng(2006);
  const SimResult r = sim.run(world, rng);
  ASSERT_EQ(r.status, SimResult::Status::kOk) << r.message;
  EXPECT_EQ(r.waypoints_reached, 4u);
  double min_clearance = 1e9;
  for (const SimStep& s : r.steps)
    min_clearance = std::min(min_clearance, world.clearance(s.truth.x_m, s.truth.y_m, 1.0));
  EXPECT_GT(min_clearance, robot.body_radius_m);
  // Back at the start (within the waypoint tolerance plus the braking distance).
  EXPECT_NEAR(r.steps.back().truth.x_m, 4.3, 0.2);
  EXPECT_NEAR(r.steps.back().truth.y_m, 0.55, 0.05);
  // One lap of the corridor centre line is 2 * (3.55 + 1.9) = 10.9 m.
  EXPECT_GT(r.distance_travelled_m, 10.0);
  EXPECT_LT(r.distance_travelled_m, 11.5);
  // Steps at 10 Hz, 16 readings each, odometry increments consistent with the poses.
  for (size_t k = 1; k < r.steps.size(); ++k) {
    EXPECT_NEAR(r.steps[k].t_s - r.steps[k - 1].t_s, 0.1, 1e-9);
    EXPECT_EQ(r.steps[k].sonar.size(), 16u);
    const dpmap::Pose2 odo = r.steps[k - 1].odometry.compose(r.steps[k].odometry_increment);
    EXPECT_NEAR(odo.x_m, r.steps[k].odometry.x_m, 1e-9);
  }
}

TEST(Simulator, SameSeedSameRunAndNoiseMakesOdometryDrift) {
  const OccupancyWorld world = trackWorld();
  const Simulator sim(RobotDescription{}, OdometryErrorOptions{}, SonarNoiseOptions{},
                      LaserNoiseOptions{}, NavigationOptions{}, trackRoute());
  dpmap::Rng a(5), b(5);
  const SimResult r1 = sim.run(world, a), r2 = sim.run(world, b);
  ASSERT_EQ(r1.steps.size(), r2.steps.size());
  for (size_t k = 0; k < r1.steps.size(); ++k) {
    ASSERT_EQ(r1.steps[k].odometry.x_m, r2.steps[k].odometry.x_m);
    ASSERT_EQ(r1.steps[k].sonar[3].range_m, r2.steps[k].sonar[3].range_m);
  }
  const auto& last = r1.steps.back();
  EXPECT_GT(std::hypot(last.odometry.x_m - last.truth.x_m, last.odometry.y_m - last.truth.y_m),
            0.01);
}

TEST(Simulator, BlockedAndUnreachableWaypointsAreReported) {
  const OccupancyWorld world = trackWorld();
  SimulationOptions s = trackRoute();
  s.waypoints.insert(s.waypoints.begin() + 1, Waypoint{2.5, 1.5});  // inside the block
  const Simulator blocked(RobotDescription{}, OdometryErrorOptions{}, SonarNoiseOptions{},
                          LaserNoiseOptions{}, NavigationOptions{}, s);
  EXPECT_EQ(blocked.firstBlockedWaypoint(world), 1);
  // Running anyway: the robot meets the block (collision) or never gets there.
  dpmap::Rng rng(1);
  const SimResult r = blocked.run(world, rng);
  EXPECT_NE(r.status, SimResult::Status::kOk);
  EXPECT_FALSE(r.message.empty());

  // A waypoint in a closed room: the wall stops the robot (reactive terms), it is unreachable.
  OccupancyWorld walled = trackWorld();
  walled.fillRectangle(4.0, 1.0, 5.0, 1.05);  // closes the right corridor
  SimulationOptions s2 = trackRoute();
  s2.max_time_per_waypoint_s = 20;
  const Simulator closed(RobotDescription{}, OdometryErrorOptions{}, SonarNoiseOptions{0, 0},
                         LaserNoiseOptions{}, NavigationOptions{}, s2);
  const SimResult r2 = closed.run(walled, rng);
  EXPECT_TRUE(r2.status == SimResult::Status::kUnreachableWaypoint ||
              r2.status == SimResult::Status::kCollision)
      << r2.message;
  EXPECT_NE(r2.message.find("4.300"), std::string::npos) << r2.message;
}
