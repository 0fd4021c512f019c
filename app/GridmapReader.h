#pragma once
/// Reading an MRPT gridmap file: a serialised COccupancyGridMap2D, gzip-compressed or plain.

#include <mrpt/maps/COccupancyGridMap2D.h>

#include <string>

namespace dpslam {

/// The COccupancyGridMap2D in `path`. The file is first read in a sandbox (MrptSandbox.h):
/// MRPT sizes the grid from the header's extent and resolution and allocates it before reading
/// a cell, so a corrupt or hostile header could otherwise take any amount of memory and time.
/// Errors are UserErrors on one line, "PATH: what": the file cannot be read, MRPT cannot
/// deserialise it, it holds another object, or reading it would crash, take more memory than
/// its data could need, or not finish in time.
mrpt::maps::COccupancyGridMap2D::Ptr readGridmap(const std::string& path);

}  // namespace dpslam
