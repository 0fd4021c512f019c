#pragma once
/// Exporting an occupancy grid: PNG (plain and with paths), MRPT .gridmap.gz, ROS map_server
/// PGM+YAML and OctoMap .bt. Every writer is atomic (temporary file, then rename) and throws
/// UserError naming the path on failure.

#include "dpmap/Types.h"

#include <string>
#include <vector>

namespace dpslam {

/// A finished map as a plain grid, independent of how the filter stores it.
struct GridExport {
  double resolution_m = 0.05;
  /// World coordinates of the lower-left corner of cell (0,0) (m).
  double origin_x_m = 0;
  double origin_y_m = 0;
  int width = 0;   ///< cells along x
  int height = 0;  ///< cells along y
  /// P(occupied) per cell, row-major, row 0 = lowest y. A value < 0 means unknown.
  std::vector<float> p_occupied;

  /// Throws UserError (prefixed by `what`) unless sizes and values are consistent.
  void validate(const std::string& what) const;
  float at(int x, int y) const { return p_occupied[static_cast<std::size_t>(y) * width + x]; }
};

/// Thresholds of the trinary exports (ROS map_server's defaults).
inline constexpr double kOccupiedThreshold = 0.65;
inline constexpr double kFreeThreshold = 0.196;

/// Grey-level PNG, one pixel per cell, north up (last row of the grid at the top):
/// 255 * (1 - p) for known cells (free white, occupied black), unknown 128.
void writeMapPng(const std::string& path, const GridExport& grid);

/// Colour PNG of the map (as writeMapPng) with `path_poses` drawn in red and, if given,
/// `second_path` in blue (e.g. ground truth or raw odometry); a dot marks each path's start.
void writeMapWithPathPng(const std::string& path, const GridExport& grid,
                         const std::vector<dpmap::Pose2>& path_poses,
                         const std::vector<dpmap::Pose2>* second_path = nullptr);

/// MRPT COccupancyGridMap2D, serialised and gzip-compressed (what MRPT's tools load as
/// .gridmap.gz). MRPT cells hold P(free) = 1 - p; unknown cells 0.5. MRPT places the grid's
/// limits on multiples of the resolution, so an origin off that lattice is rounded to it.
void writeGridmapGz(const std::string& path, const GridExport& grid);

/// ROS map_server map: a trinary PGM (occupied 0 where p >= 0.65, free 254 where p <= 0.196,
/// else unknown 205; north up) and its YAML (image, resolution, origin [x, y, 0], negate 0,
/// occupied_thresh 0.65, free_thresh 0.196). The YAML names the image relative to its folder
/// when both are in the same folder.
void writePgmYaml(const std::string& pgm_path, const std::string& yaml_path,
                  const GridExport& grid);

/// OctoMap OcTree (.bt, binary max-likelihood) with the grid's resolution: every occupied cell
/// (p >= 0.65) becomes a column of occupied voxels from z = 0 up to `height_m`; with
/// `include_free`, free cells (p <= 0.196) become columns of free voxels too.
void writeOctomapBt(const std::string& path, const GridExport& grid, double height_m,
                    bool include_free = false);

}  // namespace dpslam
