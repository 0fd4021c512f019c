#pragma once
/// dpslam's range readings (app/Log.h) as MRPT observations, for what MRPT reads: its RBPF
/// (app/Rbpf.h) and the .simplemap of a run (app/SimplemapWriter.h).

#include "app/Log.h"

#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationRange.h>

namespace dpslam {

/// `scan` as a CObservation2DRangeScan labelled "LASER", stamped `timestamp_s` (UNIX s).
/// MRPT's beams are symmetric about the sensor's x axis: the sensor pose (robot frame, z = 0)
/// turns to the middle of the scan, so every beam keeps its bearing; a negative angle step is
/// a left-to-right scan. The maximum range is the scan's; an invalid beam is marked invalid
/// and holds the maximum range.
mrpt::obs::CObservation2DRangeScan::Ptr toMrptLaserScan(const LaserScan& scan, double timestamp_s);

/// `sonar` as one CObservationRange labelled "SONAR", stamped `timestamp_s`: every reading as
/// the log holds it (sensorID = its index in the ring, its pose on the robot with z = 0), with
/// the ring's minimum and maximum range and cone aperture.
mrpt::obs::CObservationRange::Ptr toMrptSonarRing(const SonarScan& sonar, double timestamp_s);

}  // namespace dpslam
