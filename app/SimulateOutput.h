#pragma once
/// Writers for the simulator's outputs: the MRPT rawlog (action / sensory-frame layout) and
/// TUM trajectories. Every file is written under a temporary name and renamed at the end.

#include "models/Simulator.h"

#include <mrpt/core/Clock.h>

#include <string>

namespace dpslam {

/// Timestamp of step k of a run starting at `start_unix_s`, at `rate_hz`: integer 100 ns ticks
/// from the start, so that every file of the run carries exactly the same times.
mrpt::Clock::time_point simulationTimestamp(double start_unix_s, double rate_hz, size_t k);

/// One TUM line "t x y z qx qy qz qw" (planar pose: z = 0, rotation about z).
std::string tumLine(double t_s, const dpmap::Pose2& p);
/// The whole TUM file of the true (`truth`) or the dead-reckoning path.
std::string tumTrajectory(const models::SimResult& r, double start_unix_s, double rate_hz,
                          bool truth);

/// Writes `path` as a gzip-compressed MRPT rawlog: per step a CActionCollection holding one
/// CActionRobotMovement2D (the noisy odometry increment, MRPT Gaussian model with MRPT's
/// default parameters) then a CSensoryFrame holding one CObservationRange with one entry per
/// sonar (own sensorPose; no return written as maxSensorDistance) and, if the robot has a
/// laser, a CObservation2DRangeScan. Step 0 carries a zero increment.
void writeSimulationRawlog(const std::string& path, const models::SimResult& r,
                           const models::RobotDescription& robot, double start_unix_s,
                           double rate_hz);

}  // namespace dpslam
