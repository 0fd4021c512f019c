#pragma once
/// The run as an MRPT simple map (.simplemap): what MRPT's SLAM programs (rbpf-slam, icp-slam,
/// kf-slam) save, and what simplemap-viewer, pf-localization and observations2map read.

#include "app/Log.h"
#include "app/TrajectoryIO.h"

#include <mrpt/obs/CSensoryFrame.h>

#include <string>
#include <vector>

namespace dpslam {

/// Standard deviations of the keyframes' pose PDFs: one path is written, not a distribution,
/// so the covariance only says "this pose, nearly certain" (x, y, z in m; yaw, pitch, roll in
/// rad).
inline constexpr double kSimplemapSigmaXy_m = 0.01;
inline constexpr double kSimplemapSigmaYaw_rad = 0.01;
inline constexpr double kSimplemapSigmaOffPlane = 1e-3;

/// What a keyframe's sensory frame holds: the step's laser scan (a CObservation2DRangeScan)
/// and, with `with_sonar`, its sonar ring (one CObservationRange); see app/MrptObservations.h.
mrpt::obs::CSensoryFrame simplemapFrame(const LogStep& step, bool with_sonar);

/// Writes `path` as MRPT's CSimpleMap::saveToFile does (the serialised CSimpleMap,
/// gzip-compressed), atomically. One keyframe per step of `log` (the steps the filter
/// processed) that `poses` covers: step k's pose is poses[log.sourceStep(k)] (poses index the
/// log as read, as trajectory.tum does), as a CPose3DPDFGaussian in the map frame with the
/// small covariance above; its observations are simplemapFrame(step, with_sonar). Keyframes
/// are built and written one at a time, so the file adds no memory that grows with the log.
/// Throws UserError naming the path.
void writeSimplemap(const std::string& path, const Log& log, const std::vector<StampedPose>& poses,
                    bool with_sonar = true);

}  // namespace dpslam
